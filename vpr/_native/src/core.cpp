// Geometry, scratch, template runs, run-time ISA dispatch and the scalar fine-search score.
#include <algorithm>
#include <stdexcept>
#include <string>

#include "kernels.hpp"

namespace pn {

static int round_up(int v, int m) { return (v + m - 1) / m * m; }

// Min levels of the search kernel: level l holds minima over kLevelWidth[l] consecutive rows. Wider
// levels mean fewer reads per search but one more 1.5 MB pass per stack (measured at 288x47, 96x96).
#ifndef PN_LEVEL_WIDTHS
#define PN_LEVEL_WIDTHS 1, 4
#endif
constexpr int kLevelWidth[] = {PN_LEVEL_WIDTHS};
constexpr int kSearchLevels = static_cast<int>(sizeof(kLevelWidth) / sizeof(int));
static_assert(kSearchLevels <= 4, "at most 4 levels");

Geometry make_geometry(int h, int w, int c, const int8_t* side, int K, const int32_t* row0,
                       const float* frac, int distance, int sa, bool dup) {
    if (h < 2 || w < 2 || c < 1 || K < 1) throw std::invalid_argument("need h >= 2, w >= 2, c >= 1, K >= 1");
    if (static_cast<long>(h) * c > 1 << 14 || w > 1 << 14)
        throw std::invalid_argument("image too large for the native kernel (h * c and w must be <= 16384)");
    if (distance < 0 || distance > 2) throw std::invalid_argument("distance must be 0 (nsad), 1 (nsada) or 2 (mean)");
    if (sa < 1 || w % sa != 0) throw std::invalid_argument("w must be a multiple of the alpha step");
    Geometry g;
    g.h = h; g.w = w; g.c = c; g.K = K;
    g.side.assign(side, side + K);
    g.row0.assign(row0, row0 + static_cast<std::size_t>(K) * h);
    g.frac.assign(frac, frac + static_cast<std::size_t>(K) * h);
    for (int k = 0; k < K; ++k) {
        if (g.side[k] < 0 || g.side[k] > 2) throw std::invalid_argument("side values must be 0, 1 or 2");
        for (int r = 0; r < h; ++r) {
            int r0 = g.row0[static_cast<std::size_t>(k) * h + r];
            float f = g.frac[static_cast<std::size_t>(k) * h + r];
            if (r0 < 0 || r0 > h - 2) throw std::invalid_argument("row0 values must lie in [0, h - 2]");
            if (!(f >= 0.0f && f <= 1.0f)) throw std::invalid_argument("frac values must lie in [0, 1]");
        }
    }
    g.distance = distance;
    g.nsets = distance == kMean ? 2 : 1;
    g.sa = sa;
    g.na = w / sa;
    g.napad = round_up(g.na, 16);
    g.tc = g.napad + g.na;
    g.G = (h + 7) / 8;
    g.dup = dup;
    g.LP = dup ? round_up(g.na + round_up(g.na, 32), 64) : round_up(g.napad, 64);
    g.qmax = std::min(255, 65535 / w);
    if (g.qmax < 1) throw std::invalid_argument("w too large");
    g.qscale = static_cast<float>(g.qmax) / static_cast<float>(c);
    g.img_bytes_s = static_cast<std::size_t>(c) * g.G * sa * g.napad * 8;
    g.img_bytes_c = static_cast<std::size_t>(c) * g.G * sa * g.tc * 8;
    g.plane_bytes = static_cast<std::size_t>(K) * w * sa * g.LP;
    g.levels = dup ? kSearchLevels : 1;
    for (int l = 0; l < g.levels; ++l) g.level_width[l] = kLevelWidth[l];
    return g;
}

void Scratch::init(const Geometry& g) {
    const std::size_t slots = static_cast<std::size_t>(g.nsets) * (g.K + 1);
    tq.assign((static_cast<std::size_t>(g.c) * g.w + 7) / 8 * 8 * g.G * 8, 0);
    rowbuf.assign(static_cast<std::size_t>(g.w) * g.c, 0.0f);
    colden.assign(static_cast<std::size_t>(g.c) * g.w, 0);
    qs.assign(slots * g.img_bytes_s + 64, 0);
    qc.assign(slots * g.img_bytes_c + 64, 0);
    ds.assign(slots * g.c * g.sa * g.napad + 16, 0.0f);
    dc.assign(slots * g.c * g.sa * g.tc + 16, 0.0f);
    planes.assign(g.plane_bytes * g.levels + 64, 0);
    auto align = [](const uint8_t* p) {
        return static_cast<std::size_t>((64 - reinterpret_cast<std::uintptr_t>(p) % 64) % 64);
    };
    planes_off = align(planes.data());
    qs_off = align(qs.data());
    qc_off = align(qc.data());
}

Runs make_runs(const Geometry& g, const int32_t* offsets, const int32_t* shift, const int32_t* plane,
               int n_entries) {
    const int w = g.w, K = g.K;
    if (offsets[0] != 0 || offsets[w] != n_entries) throw std::invalid_argument("template offsets must run from 0 to E");
    Runs r;
    r.w = w;
    r.e_off.assign(offsets, offsets + w + 1);
    r.e_y.resize(n_entries);
    r.e_k.assign(plane, plane + n_entries);
    r.c_off.push_back(0);
    auto cover = [&](int level, int k, int row) {
        r.c_idx.push_back((level * K + k) * 2 * w + ((row % w) + w) % w);
    };
    for (int x = 0; x < w; ++x) {
        const int lo = offsets[x], hi = offsets[x + 1];
        if (hi < lo) throw std::invalid_argument("template offsets must not decrease");
        for (int e = lo; e < hi; ++e) {
            if (plane[e] < 0 || plane[e] >= K) throw std::invalid_argument("template plane index out of range");
            if (shift[e] <= -w || shift[e] >= w) throw std::invalid_argument("template shifts must lie in (-w, w)");
            r.e_y[e] = (shift[e] + w) % w;
        }
        for (int e = lo; e < hi;) {
            int len = 1, dir = 1;
            if (g.levels > 1 && e + 1 < hi && plane[e + 1] == plane[e] &&
                (shift[e + 1] - shift[e] == 1 || shift[e + 1] - shift[e] == -1)) {
                dir = shift[e + 1] - shift[e];
                while (e + len < hi && plane[e + len] == plane[e] && shift[e + len] - shift[e + len - 1] == dir) ++len;
            }
            int level = 0;
            while (level + 1 < g.levels && g.level_width[level + 1] <= len) ++level;
            const int win = g.level_width[level];
            const int first = dir > 0 ? shift[e] : shift[e] - (len - 1);  // lowest shift of the run
            int s0 = 0;
            for (; s0 + win <= len; s0 += win) cover(level, plane[e], first + s0);
            if (s0 < len) cover(level, plane[e], first + len - win);  // overlapping last window
            e += len;
        }
        r.c_off.push_back(static_cast<int32_t>(r.c_idx.size()));
    }
    const std::ptrdiff_t RS = static_cast<std::ptrdiff_t>(g.sa) * g.LP;
    r.row_off.resize(static_cast<std::size_t>(g.levels) * K * 2 * w);
    for (int level = 0; level < g.levels; ++level)
        for (int k = 0; k < K; ++k)
            for (int rr = 0; rr < 2 * w; ++rr)
                r.row_off[(static_cast<std::size_t>(level) * K + k) * 2 * w + rr] =
                    static_cast<std::ptrdiff_t>(level) * static_cast<std::ptrdiff_t>(g.plane_bytes) +
                    (static_cast<std::ptrdiff_t>(k) * w + rr % w) * RS;
    return r;
}

uint32_t score_pair(const Geometry& g, const Runs& r, const uint8_t* P, int a, int p) {
    const int w = g.w;
    a = ((a % w) + w) % w;
    p = ((p % w) + w) % w;
    const std::ptrdiff_t* ro = r.row_off.data() + (w - p);
    uint32_t sum = 0;
    for (int x = 0; x < w; ++x) {
        if (r.c_off[x] == r.c_off[x + 1]) continue;  // empty template column contributes 0
        int i = x + a;
        if (i >= w) i -= w;
        const uint8_t* col = P + static_cast<std::ptrdiff_t>(i % g.sa) * g.LP + i / g.sa;
        uint8_t m = static_cast<uint8_t>(g.qmax);
        for (int e = r.c_off[x]; e < r.c_off[x + 1]; ++e) {
            const uint8_t v = col[ro[r.c_idx[e]]];
            m = v < m ? v : m;
        }
        sum += m;
    }
    return sum;
}

bool cpu_has(Isa isa) {
#if defined(__x86_64__) || defined(__i386__)
    switch (isa) {
        case Isa::scalar: return true;
        case Isa::avx2:
            return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi2");
        case Isa::avx512:
            return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                   __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
                   cpu_has(Isa::avx2);
    }
    return false;
#else
    return isa == Isa::scalar;
#endif
}

Isa best_isa() {
    if (cpu_has(Isa::avx512)) return Isa::avx512;
    if (cpu_has(Isa::avx2)) return Isa::avx2;
    return Isa::scalar;
}

const Ops& ops_for(Isa isa) {
    switch (isa) {
        case Isa::avx512: return ops_avx512();
        case Isa::avx2: return ops_avx2();
        default: return ops_scalar();
    }
}

const char* isa_name(Isa isa) {
    switch (isa) {
        case Isa::avx512: return "avx512";
        case Isa::avx2: return "avx2";
        default: return "scalar";
    }
}

Isa parse_isa(const char* name) {
    const std::string s(name);
    Isa isa;
    if (s == "avx512") isa = Isa::avx512;
    else if (s == "avx2") isa = Isa::avx2;
    else if (s == "scalar") isa = Isa::scalar;
    else throw std::invalid_argument("isa must be 'avx512', 'avx2' or 'scalar', got '" + s + "'");
    if (!cpu_has(isa)) throw std::invalid_argument("this CPU does not support isa '" + s + "'");
    return isa;
}

}  // namespace pn
