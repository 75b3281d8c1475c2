// Geometry, scratch, quantisation choice, template covers, run-time ISA choice and the search steps
// that are the same on every ISA (they call the ISA's Ops).
#include <algorithm>
#include <numeric>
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

Geometry make_geometry(int h, int w, int c, const int8_t* side, int n_planes, const int32_t* row0,
                       const float* frac, int distance, int alpha_step, bool search_layout) {
    if (h < 2 || w < 2 || c < 1 || n_planes < 1) throw std::invalid_argument("need h >= 2, w >= 2, c >= 1, K >= 1");
    if (static_cast<long>(h) * c > 1 << 14 || w > 1 << 14)
        throw std::invalid_argument("image too large for the native kernel (h * c and w must be <= 16384)");
    if (distance < 0 || distance > 2) throw std::invalid_argument("distance must be 0 (nsad), 1 (nsada) or 2 (mean)");
    if (alpha_step < 1 || w % alpha_step != 0) throw std::invalid_argument("w must be a multiple of the alpha step");
    Geometry g;
    g.h = h;
    g.w = w;
    g.c = c;
    g.n_planes = n_planes;
    g.side.assign(side, side + n_planes);
    g.row0.assign(row0, row0 + static_cast<std::size_t>(n_planes) * h);
    g.frac.assign(frac, frac + static_cast<std::size_t>(n_planes) * h);
    for (int k = 0; k < n_planes; ++k) {
        if (g.side[k] < kNoSide || g.side[k] > kCurrentSide) throw std::invalid_argument("side values must be 0, 1 or 2");
        for (int r = 0; r < h; ++r) {
            int r0 = g.row0[static_cast<std::size_t>(k) * h + r];
            float f = g.frac[static_cast<std::size_t>(k) * h + r];
            if (r0 < 0 || r0 > h - 2) throw std::invalid_argument("row0 values must lie in [0, h - 2]");
            if (!(f >= 0.0f && f <= 1.0f)) throw std::invalid_argument("frac values must lie in [0, 1]");
        }
    }
    g.distance = distance;
    g.n_sets = distance == kMean ? 2 : 1;
    g.alpha_step = alpha_step;
    g.n_lanes = w / alpha_step;
    g.snap_blocks = round_up(g.n_lanes, 16);
    g.cur_blocks = g.snap_blocks + g.n_lanes;
    g.row_groups = (h + 7) / 8;
    g.search_layout = search_layout;
    // search layout: lane reads start anywhere in [0, n_lanes] and span up to round_up(n_lanes, 32)
    g.plane_row_bytes = search_layout ? round_up(g.n_lanes + round_up(g.n_lanes, 32), 64) : round_up(g.snap_blocks, 64);
    g.qmax = std::min(255, 65535 / w);
    if (g.qmax < 1) throw std::invalid_argument("w too large");
    g.qscale = static_cast<float>(g.qmax) / static_cast<float>(c);
    g.snap_image_bytes = static_cast<std::size_t>(c) * g.row_groups * alpha_step * g.snap_blocks * 8;
    g.cur_image_bytes = static_cast<std::size_t>(c) * g.row_groups * alpha_step * g.cur_blocks * 8;
    g.snap_den_floats = static_cast<std::size_t>(c) * alpha_step * g.snap_blocks;
    g.cur_den_floats = static_cast<std::size_t>(c) * alpha_step * g.cur_blocks;
    g.plane_bytes = static_cast<std::size_t>(n_planes) * w * alpha_step * g.plane_row_bytes;
    g.mirrored = true;
    for (int k = 0; k < n_planes && g.mirrored; ++k) {
        const int m = n_planes - 1 - k;
        const int8_t other = g.side[m] == kSnapshotSide ? kCurrentSide : (g.side[m] == kCurrentSide ? kSnapshotSide : kNoSide);
        g.mirrored = g.side[k] == other &&
                     std::equal(g.row0.begin() + static_cast<std::ptrdiff_t>(k) * h, g.row0.begin() + static_cast<std::ptrdiff_t>(k + 1) * h,
                                g.row0.begin() + static_cast<std::ptrdiff_t>(m) * h) &&
                     std::equal(g.frac.begin() + static_cast<std::ptrdiff_t>(k) * h, g.frac.begin() + static_cast<std::ptrdiff_t>(k + 1) * h,
                                g.frac.begin() + static_cast<std::ptrdiff_t>(m) * h);
    }
    g.levels = search_layout ? kSearchLevels : 1;
    for (int l = 0; l < g.levels; ++l) g.level_width[l] = kLevelWidth[l];
    return g;
}

static std::size_t align64(const void* p) {
    return static_cast<std::size_t>((64 - reinterpret_cast<std::uintptr_t>(p) % 64) % 64);
}

PairQuant pair_quant(const Geometry& g, const ImageStats& s, const ImageStats& c) {
    const float mx = std::max(s.max_abs, c.max_abs), mn = std::min(s.min, c.min);
    const std::size_t n_values = 2 * static_cast<std::size_t>(g.h) * g.w * g.c;
    // grid step of the pair: 1, 1/255 or none; at least one value of a full step (tiny inputs are not a grid)
    double step = 0.0;
    int gi = -1;
    if (mx > 0.0f && !(mx > 1e6f)) {
        const bool off1 = s.off_int || c.off_int, off255 = s.off_255 || c.off_255;
        if (!off1 && mx >= 1.0f) {
            step = 1.0;
            gi = 0;
        } else if (!off255 && mx * 255.0f >= 1.0f) {
            step = 1.0 / 255.0;
            gi = 1;
        }
    }
    PairQuant q;
    q.n_sets = g.n_sets;
    for (int set = 0; set < g.n_sets; ++set) {
        SetQuant& sq = q.set[set];
        sq.absval = g.distance == kNsada || (g.distance == kMean && set == 1);
        const bool nonneg = sq.absval || mn >= 0.0f;
        sq.offset = nonneg ? 0 : 128;
        // lim / max, or one quantum per grid step when at most 1% of the values saturate
        const double lim = nonneg ? 255.0 : 127.0;
        if (!(mx > 0.0f)) {
            sq.scale = 0.0;
        } else if (gi >= 0 && (nonneg ? s.over255[gi] + c.over255[gi] : s.over127[gi] + c.over127[gi]) * 100 <= n_values) {
            sq.scale = 1.0 / step;
        } else {
            sq.scale = lim / static_cast<double>(mx);
        }
    }
    return q;
}

void SideImages::init(const Geometry& g, int which_side) {
    side = which_side;
    const std::size_t slots = static_cast<std::size_t>(g.n_sets) * (g.n_planes + 1);
    const bool snap = which_side == kSnapshotSide;
    bytes.assign(slots * (snap ? g.snap_image_bytes : g.cur_image_bytes) + 64, 0);
    den.assign(slots * (snap ? g.snap_den_floats : g.cur_den_floats) + 16, 0.0f);
    bytes_off = align64(bytes.data());
}

static std::size_t slot_index(const Geometry& g, int set, int slot) {
    return static_cast<std::size_t>(set) * (g.n_planes + 1) + slot;
}

uint8_t* SideImages::slot_image(const Geometry& g, int set, int slot) {
    const std::size_t ib = side == kSnapshotSide ? g.snap_image_bytes : g.cur_image_bytes;
    return bytes.data() + bytes_off + slot_index(g, set, slot) * ib;
}

float* SideImages::slot_den(const Geometry& g, int set, int slot) {
    const std::size_t nd = side == kSnapshotSide ? g.snap_den_floats : g.cur_den_floats;
    return den.data() + slot_index(g, set, slot) * nd;
}

const uint8_t* SideImages::image(const Geometry& g, int set, int k) const {
    return const_cast<SideImages*>(this)->slot_image(g, set, g.side[k] == side ? k : g.n_planes);
}

const float* SideImages::denominators(const Geometry& g, int set, int k) const {
    return const_cast<SideImages*>(this)->slot_den(g, set, g.side[k] == side ? k : g.n_planes);
}

void Scratch::init(const Geometry& g) {
    rows_q.assign((static_cast<std::size_t>(g.c) * g.w + 7) / 8 * 8 * g.row_groups * 8, 0);
    row_f.assign(static_cast<std::size_t>(g.w) * g.c, 0.0f);
    col_den.assign(static_cast<std::size_t>(g.c) * g.w, 0);
    snap.init(g, kSnapshotSide);
    cur.init(g, kCurrentSide);
    planes.assign(g.plane_bytes * g.levels + 64, 0);
    planes_off = align64(planes.data());
}

bool build_stack(const Geometry& g, const Ops& ops, const float* snap, const float* cur, Scratch& s) {
    const ImageStats ss = ops.stats(g, snap), cs = ops.stats(g, cur);
    if (!ss.finite || !cs.finite) return false;
    const PairQuant q = pair_quant(g, ss, cs);
    ops.quantise(g, snap, q, s, s.snap);
    ops.quantise(g, cur, q, s, s.cur);
    ops.planes(g, s.snap, s.cur, s);
    return true;
}

Covers make_covers(const Geometry& g, const int32_t* offsets, const int32_t* shift, const int32_t* plane,
                   int n_entries) {
    const int w = g.w, K = g.n_planes;
    if (offsets[0] != 0 || offsets[w] != n_entries) throw std::invalid_argument("template offsets must run from 0 to E");
    const std::ptrdiff_t RS = static_cast<std::ptrdiff_t>(g.alpha_step) * g.plane_row_bytes;
    if (static_cast<double>(g.plane_bytes) * g.levels > 2e9) throw std::invalid_argument("planes too large for the search");
    Covers cv;
    cv.w = w;
    cv.begin.push_back(0);
    std::vector<std::pair<int, int32_t>> col;  // (first row, offset) of one column offset's covers
    auto cover = [&](int level, int k, int row) {
        const int first = ((row % w) + w) % w;
        col.emplace_back(first, static_cast<int32_t>(static_cast<std::ptrdiff_t>(level) * static_cast<std::ptrdiff_t>(g.plane_bytes) +
                                                     (static_cast<std::ptrdiff_t>(k) * w + first) * RS));
    };
    std::vector<std::vector<int>> firsts(w);
    for (int x = 0; x < w; ++x) {
        const int lo = offsets[x], hi = offsets[x + 1];
        if (hi < lo) throw std::invalid_argument("template offsets must not decrease");
        for (int e = lo; e < hi; ++e) {
            if (plane[e] < 0 || plane[e] >= K) throw std::invalid_argument("template plane index out of range");
            if (shift[e] <= -w || shift[e] >= w) throw std::invalid_argument("template shifts must lie in (-w, w)");
        }
        col.clear();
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
        std::stable_sort(col.begin(), col.end(), [](const auto& u, const auto& v) { return u.first < v.first; });
        for (const auto& c : col) {
            cv.offset.push_back(c.second);
            firsts[x].push_back(c.first);
        }
        if (col.size() > 65535) throw std::invalid_argument("template column too long for the search");
        cv.begin.push_back(static_cast<int32_t>(cv.offset.size()));
    }
    cv.wrap.assign(static_cast<std::size_t>(w) * w, 0);
    for (int p = 0; p < w; ++p)
        for (int x = 0; x < w; ++x)
            cv.wrap[static_cast<std::size_t>(p) * w + x] = static_cast<uint16_t>(
                std::lower_bound(firsts[x].begin(), firsts[x].end(), p) - firsts[x].begin());
    return cv;
}

void fine_scores(const Geometry& g, const Covers& cv, const Ops& ops, const uint8_t* P, const int32_t* pairs,
                 std::size_t n, uint32_t* out) {
    const int w = g.w, sa = g.alpha_step;
    std::vector<int32_t> shift(n), residue(n), lane(n);
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) {
        const int a = ((pairs[2 * i] % w) + w) % w;
        shift[i] = ((pairs[2 * i + 1] % w) + w) % w;
        residue[i] = a % sa;
        lane[i] = a / sa;
    }
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t u, std::size_t v) {
        if (shift[u] != shift[v]) return shift[u] < shift[v];
        if (residue[u] != residue[v]) return residue[u] < residue[v];
        return lane[u] < lane[v];
    });
    const int max_start = g.max_window_start();
    std::vector<int> win_residue, win_lane0;
    std::vector<std::size_t> win_first;  // first position in order of each window's hypotheses
    std::vector<uint16_t> buf;
    for (std::size_t i = 0; i < n;) {
        // the windows of one shift p: per residue, greedy runs of lanes within 32 of the run's start
        const int p = shift[order[i]];
        win_residue.clear();
        win_lane0.clear();
        win_first.clear();
        std::size_t end = i;
        while (end < n && shift[order[end]] == p) {
            const std::size_t j = order[end];
            const bool open = !win_lane0.empty() && win_residue.back() == residue[j] &&
                              lane[j] < win_lane0.back() + Geometry::kWindowLanes;
            if (!open) {
                win_residue.push_back(residue[j]);
                win_lane0.push_back(std::min(lane[j], max_start));
                win_first.push_back(end);
            }
            ++end;
        }
        const int nw = static_cast<int>(win_lane0.size());
        buf.assign(static_cast<std::size_t>(nw) * 32, 0);
        ops.search_windows(g, cv, P, p, nw, win_residue.data(), win_lane0.data(), buf.data());
        for (int wi = 0; wi < nw; ++wi) {
            const std::size_t stop = wi + 1 < nw ? win_first[wi + 1] : end;
            for (std::size_t u = win_first[wi]; u < stop; ++u) {
                const std::size_t j = order[u];
                out[j] = buf[static_cast<std::size_t>(wi) * 32 + (lane[j] - win_lane0[wi])];
            }
        }
        i = end;
    }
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
    if (s.empty()) return best_isa();
    Isa isa;
    if (s == "avx512") isa = Isa::avx512;
    else if (s == "avx2") isa = Isa::avx2;
    else if (s == "scalar") isa = Isa::scalar;
    else throw std::invalid_argument("isa must be 'avx512', 'avx2' or 'scalar', got '" + s + "'");
    if (!cpu_has(isa)) throw std::invalid_argument("this CPU does not support isa '" + s + "'");
    return isa;
}

}  // namespace pn
