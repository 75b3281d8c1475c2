// Float32 kernels of the torch backend's CPU forward (float_kernels.hpp).
//
// NSAD planes: per plane the current view's columns are transposed to rows [h, w] so that the L1
// numerators of 4 snapshot columns against 16-column vectors of the current view accumulate in
// registers over the h rows; the normalisation by the separable denominator follows in the same pass.
//
// Grid search: the native WarpKernel quantises its stack to uint8/uint16; training needs the float
// stack that autograd differentiates, so this kernel reads float32 [K, w, w] directly. Per pair it
// walks the stack rows i (snapshot columns) once. For row i it builds, in a small buffer that stays
// in cache, every sliding-min level the template's windows read, in a "residue-reversed" layout:
// for plane k, level j, residue r < sp = w / n_psi and m < V,
//   R[k, j][r][m] = min_{s < 2^j} stack[k, i, (i + r - sp * m + s) mod w],
// so that a window starting at shift y = sp * c + r reads the n_psi psi steps t = 0 .. n_psi - 1 as
// the contiguous run R[k, j][r][n_psi - c + t]. Then every grid row a with column offset
// x = (i - a * sa) mod w (sa = w / n_alpha) takes the min over x's windows (one vector run each)
// and adds it to its scores. Levels build from the previous one in the same layout: a shift by h
// columns moves residue r to (r + h) mod sp and m by (r + h) / sp.
//
// Pairs (the fine search): the same row walk with each row's levels in the sheared layout
// (L[k, j][d] = min_{s < 2^j} stack[k, i, (i + d + s) mod w], doubled), every pair's window min
// read scalar. Winners (the backward): per hypothesis and column offset, the first smallest raw
// entry. Nonzero positions: one vector compare per 16 floats of a gradient.
//
// The vector loops use GCC vector extensions inside functions compiled for AVX-512, AVX2 and the
// baseline, chosen at run time (like hamming.cpp). Results are float32 sums over rows in order.
#include "float_kernels.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace pn {
namespace {

constexpr int kLanes = 16;  // floats per vector (one zmm; two ymm or four xmm where narrower)
typedef float VecF __attribute__((vector_size(kLanes * sizeof(float))));

#define PN_INLINE inline __attribute__((always_inline))

PN_INLINE VecF load(const float* p) {
    VecF v;
    std::memcpy(&v, p, sizeof(v));
    return v;
}
PN_INLINE void store(float* p, VecF v) { std::memcpy(p, &v, sizeof(v)); }
PN_INLINE VecF vmin(VecF a, VecF b) { return b < a ? b : a; }
typedef int32_t VecI __attribute__((vector_size(kLanes * sizeof(int32_t))));
PN_INLINE VecF vabs(VecF x) { return (VecF)((VecI)x & 0x7fffffff); }  // clear the sign bits

// Per-call layout derived from the template and the grid.
struct Layout {
    int w = 0, na = 0, np = 0, sa = 0, sp = 0;
    int npad = 0;  // n_psi rounded up to whole vectors
    int V = 0;     // floats per residue row of a channel: n_psi + npad
    int channels = 0;
    std::vector<int> planes, first_chan, top;  // per used plane: stack plane, first channel, top level
    std::vector<int32_t> offsets;              // [w + 1] CSR of the entries' block offsets
    std::vector<int32_t> block_off;            // [E] (channel * sp + r) * V + n_psi - c
    std::size_t block_floats() const { return static_cast<std::size_t>(channels) * sp * V; }
};

Layout make_layout(const FloatTemplate& t, int planes, int na, int np) {
    const int w = t.w;
    if (w < 1 || na < 1 || np < 1 || w % na != 0 || w % np != 0)
        throw std::invalid_argument("grid_min_scores: the width " + std::to_string(w) +
                                    " must be a multiple of n_alpha and n_psi (>= 1), got " + std::to_string(na) +
                                    " and " + std::to_string(np));
    Layout L;
    L.w = w, L.na = na, L.np = np, L.sa = w / na, L.sp = w / np;
    L.npad = (np + kLanes - 1) / kLanes * kLanes;
    L.V = np + L.npad;
    const int n_entries = t.offsets[w];
    if (t.offsets[0] != 0 || n_entries < 0)
        throw std::invalid_argument("grid_min_scores: template offsets must start at 0");
    std::vector<int> top(planes, -1);
    for (int x = 0; x < w; ++x)
        if (t.offsets[x + 1] < t.offsets[x])
            throw std::invalid_argument("grid_min_scores: template offsets must not decrease");
    for (int e = 0; e < n_entries; ++e) {
        const int k = t.plane[e], j = t.level[e], y = t.shift[e];
        if (k < 0 || k >= planes || j < 0 || j > 30 || (1 << j) > w || y < 0 || y >= w)
            throw std::invalid_argument("grid_min_scores: template entry " + std::to_string(e) +
                                        " out of range (plane " + std::to_string(k) + ", level " +
                                        std::to_string(j) + ", shift " + std::to_string(y) + ")");
        top[k] = std::max(top[k], j);
    }
    std::vector<int> chan_of(planes, -1);
    for (int k = 0; k < planes; ++k) {
        if (top[k] < 0) continue;
        chan_of[k] = L.channels;
        L.planes.push_back(k);
        L.first_chan.push_back(L.channels);
        L.top.push_back(top[k]);
        L.channels += top[k] + 1;
    }
    L.offsets.assign(t.offsets, t.offsets + w + 1);
    L.block_off.resize(n_entries);
    for (int e = 0; e < n_entries; ++e) {
        const int y = t.shift[e], c = y / L.sp, r = y % L.sp;
        const int chan = chan_of[t.plane[e]] + t.level[e];
        L.block_off[e] = (chan * L.sp + r) * L.V + np - c;
    }
    return L;
}

// Fill the sliding-min levels of stack row i (see the file comment) into `block`.
PN_INLINE void build_row(const float* stack, int i, const Layout& L, float* block) {
    const int w = L.w, np = L.np, sp = L.sp, V = L.V;
    for (std::size_t u = 0; u < L.planes.size(); ++u) {
        const float* srow = stack + (static_cast<std::size_t>(L.planes[u]) * w + i) * w;
        float* r0 = block + static_cast<std::size_t>(L.first_chan[u]) * sp * V;
        for (int r = 0; r < sp; ++r) {
            float* dst = r0 + static_cast<std::size_t>(r) * V;
            // column (i + r - sp * m) mod w for m = np .. V - 1, stepping down by sp
            long col = (static_cast<long>(i) + r - static_cast<long>(sp) * np) % w;
            if (col < 0) col += w;
            for (int m = np; m < V; ++m) {
                dst[m] = srow[col];
                col -= sp;
                if (col < 0) col += w;
            }
            std::memcpy(dst, dst + np, sizeof(float) * np);
        }
        for (int j = 1; j <= L.top[u]; ++j) {
            const float* prev = r0 + static_cast<std::size_t>(j - 1) * sp * V;
            float* cur = r0 + static_cast<std::size_t>(j) * sp * V;
            const int h = 1 << (j - 1);
            for (int r = 0; r < sp; ++r) {
                const int r2 = (r + h) % sp, q = (r + h) / sp;
                const float* a = prev + static_cast<std::size_t>(r) * V;
                const float* b = prev + static_cast<std::size_t>(r2) * V - q;
                float* d = cur + static_cast<std::size_t>(r) * V;
                for (int m = np; m < V; ++m) d[m] = std::min(a[m], b[m]);
                std::memcpy(d, d + np, sizeof(float) * np);
            }
        }
    }
}

// acc[a] += min over x's entries, NV vectors at a time.
template <int NV>
PN_INLINE void add_min(const float* block, const int32_t* off, int n, float* acc, int nvec) {
    for (int v0 = 0; v0 < nvec; v0 += NV) {
        const float* p = block + off[0] + v0 * kLanes;
        VecF m[NV];
        for (int v = 0; v < NV; ++v) m[v] = load(p + v * kLanes);
        for (int e = 1; e < n; ++e) {
            const float* q = block + off[e] + v0 * kLanes;
            for (int v = 0; v < NV; ++v) m[v] = vmin(m[v], load(q + v * kLanes));
        }
        for (int v = 0; v < NV; ++v) store(acc + (v0 + v) * kLanes, load(acc + (v0 + v) * kLanes) + m[v]);
    }
}

template <int NV>
PN_INLINE void pair_scores_nv(const float* stack, const Layout& L, float* block, float* acc) {
    const int w = L.w, nvec = L.npad / kLanes;
    std::fill(acc, acc + static_cast<std::size_t>(L.na) * L.npad, 0.0f);
    for (int i = 0; i < w; ++i) {
        build_row(stack, i, L, block);
        for (int a = 0; a < L.na; ++a) {
            int x = i - a * L.sa;
            if (x < 0) x += w;
            const int o0 = L.offsets[x], n = L.offsets[x + 1] - o0;
            if (n > 0) add_min<NV>(block, L.block_off.data() + o0, n, acc + static_cast<std::size_t>(a) * L.npad, nvec);
        }
    }
}

PN_INLINE void pair_scores(const float* stack, const Layout& L, float* block, float* acc) {
    const int nvec = L.npad / kLanes;
    if (nvec % 6 == 0) pair_scores_nv<6>(stack, L, block, acc);
    else if (nvec % 4 == 0) pair_scores_nv<4>(stack, L, block, acc);
    else if (nvec % 3 == 0) pair_scores_nv<3>(stack, L, block, acc);
    else if (nvec % 2 == 0) pair_scores_nv<2>(stack, L, block, acc);
    else pair_scores_nv<1>(stack, L, block, acc);
}

#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("avx512f,avx512bw,avx512vl,avx512dq,avx2,fma")))
void pair_scores_avx512(const float* s, const Layout& L, float* b, float* acc) { pair_scores(s, L, b, acc); }
__attribute__((target("avx2,fma")))
void pair_scores_avx2(const float* s, const Layout& L, float* b, float* acc) { pair_scores(s, L, b, acc); }
#endif
void pair_scores_generic(const float* s, const Layout& L, float* b, float* acc) { pair_scores(s, L, b, acc); }

using PairFn = void (*)(const float*, const Layout&, float*, float*);

#if defined(__x86_64__) || defined(__i386__)
bool cpu_has_avx512() {
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
           __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq");
}
#endif

PairFn pick_pair_fn() {
#if defined(__x86_64__) || defined(__i386__)
    if (cpu_has_avx512()) return pair_scores_avx512;
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return pair_scores_avx2;
#endif
    return pair_scores_generic;
}


// NSAD of one plane: out[i, j] (+)= weight * L1(a_i, b_j) / (|a_i| + |b_j| + eps), a [w, h], bt [h, wpad]
// (b transposed, zero-padded), norms sa [w], sb [wpad]; row [NI x wpad] scratch.
template <int NI, int NV>
PN_INLINE void nsad_rows(const float* a, const float* bt, const float* sa, const float* sb, int i0, int w, int h,
                         int wpad, float eps, float weight, bool accumulate, float* out, float* row) {
    const int nvec = wpad / kLanes;
    for (int v0 = 0; v0 < nvec; v0 += NV) {
        VecF acc[NI][NV];
        for (int ii = 0; ii < NI; ++ii)
            for (int v = 0; v < NV; ++v) acc[ii][v] = VecF{};
        for (int r = 0; r < h; ++r) {
            VecF bv[NV];
            for (int v = 0; v < NV; ++v) bv[v] = load(bt + static_cast<std::size_t>(r) * wpad + (v0 + v) * kLanes);
            for (int ii = 0; ii < NI; ++ii) {
                const float av = a[static_cast<std::size_t>(i0 + ii) * h + r];
                for (int v = 0; v < NV; ++v) {
                    acc[ii][v] += vabs(bv[v] - av);
                }
            }
        }
        for (int ii = 0; ii < NI; ++ii)
            for (int v = 0; v < NV; ++v) {
                const VecF den = load(sb + (v0 + v) * kLanes) + (sa[i0 + ii] + eps);
                store(row + static_cast<std::size_t>(ii) * wpad + (v0 + v) * kLanes, acc[ii][v] / den * weight);
            }
    }
    for (int ii = 0; ii < NI; ++ii) {
        float* o = out + static_cast<std::size_t>(i0 + ii) * w;
        const float* src = row + static_cast<std::size_t>(ii) * wpad;
        if (accumulate)
            for (int j = 0; j < w; ++j) o[j] += src[j];
        else
            std::memcpy(o, src, sizeof(float) * w);
    }
}

template <int NV>
PN_INLINE void nsad_plane_nv(const float* a, const float* bt, const float* sa, const float* sb, int w, int h, int wpad,
                             float eps, float weight, bool accumulate, float* out, float* row) {
    constexpr int kRows = 4;
    int i = 0;
    for (; i + kRows <= w; i += kRows)
        nsad_rows<kRows, NV>(a, bt, sa, sb, i, w, h, wpad, eps, weight, accumulate, out, row);
    for (; i < w; ++i) nsad_rows<1, NV>(a, bt, sa, sb, i, w, h, wpad, eps, weight, accumulate, out, row);
}

PN_INLINE void nsad_plane(const float* a, const float* bt, const float* sa, const float* sb, int w, int h, int wpad,
                          float eps, float weight, bool accumulate, float* out, float* row) {
    const int nvec = wpad / kLanes;
    if (nvec % 3 == 0) nsad_plane_nv<3>(a, bt, sa, sb, w, h, wpad, eps, weight, accumulate, out, row);
    else if (nvec % 2 == 0) nsad_plane_nv<2>(a, bt, sa, sb, w, h, wpad, eps, weight, accumulate, out, row);
    else nsad_plane_nv<1>(a, bt, sa, sb, w, h, wpad, eps, weight, accumulate, out, row);
}

#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("avx512f,avx512bw,avx512vl,avx512dq,avx2,fma")))
void nsad_plane_avx512(const float* a, const float* bt, const float* sa, const float* sb, int w, int h, int wpad,
                       float eps, float weight, bool acc, float* out, float* row) {
    nsad_plane(a, bt, sa, sb, w, h, wpad, eps, weight, acc, out, row);
}
__attribute__((target("avx2,fma")))
void nsad_plane_avx2(const float* a, const float* bt, const float* sa, const float* sb, int w, int h, int wpad,
                     float eps, float weight, bool acc, float* out, float* row) {
    nsad_plane(a, bt, sa, sb, w, h, wpad, eps, weight, acc, out, row);
}
#endif
void nsad_plane_generic(const float* a, const float* bt, const float* sa, const float* sb, int w, int h, int wpad,
                        float eps, float weight, bool acc, float* out, float* row) {
    nsad_plane(a, bt, sa, sb, w, h, wpad, eps, weight, acc, out, row);
}

using NsadFn = void (*)(const float*, const float*, const float*, const float*, int, int, int, float, float, bool,
                        float*, float*);

NsadFn pick_nsad_fn() {
#if defined(__x86_64__) || defined(__i386__)
    if (cpu_has_avx512()) return nsad_plane_avx512;
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return nsad_plane_avx2;
#endif
    return nsad_plane_generic;
}


PN_INLINE void nonzero_scan(const float* x, std::size_t n, std::vector<int64_t>& out) {
    std::size_t i = 0;
    for (; i + kLanes <= n; i += kLanes) {
        const VecI bits = (VecI)load(x + i) & 0x7fffffff;  // +0 and -0 are zero
        bool any = false;
        for (int l = 0; l < kLanes; ++l) any |= bits[l] != 0;
        if (!any) continue;
        for (int l = 0; l < kLanes; ++l)
            if (bits[l] != 0) out.push_back(static_cast<int64_t>(i + l));
    }
    for (; i < n; ++i)
        if (x[i] != 0.0f || x[i] != x[i]) out.push_back(static_cast<int64_t>(i));
}

#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("avx512f,avx512bw,avx512vl,avx512dq,avx2,fma")))
void nonzero_avx512(const float* x, std::size_t n, std::vector<int64_t>& out) { nonzero_scan(x, n, out); }
__attribute__((target("avx2,fma")))
void nonzero_avx2(const float* x, std::size_t n, std::vector<int64_t>& out) { nonzero_scan(x, n, out); }
#endif
void nonzero_generic(const float* x, std::size_t n, std::vector<int64_t>& out) { nonzero_scan(x, n, out); }


// Pairs: per stack row, the sliding-min levels in the natural (sheared) layout, doubled:
// levels[chan][d] = min_{s < 2^j} stack[k, i, (i + d + s) mod w] for d in [0, 2w).
struct PairLayout {
    int w = 0, channels = 0;
    std::vector<int> planes, first_chan, top;
    std::vector<int32_t> offsets, chan, shift;  // CSR per column offset: channel and first shift of each window
};

PairLayout make_pair_layout(const FloatTemplate& t, int planes) {
    // the grid layout's plane and level bookkeeping, on a 1 x 1 grid
    const Layout g = make_layout(t, planes, 1, 1);
    PairLayout L;
    L.w = t.w, L.channels = g.channels, L.planes = g.planes, L.first_chan = g.first_chan, L.top = g.top;
    L.offsets = g.offsets;
    const int n_entries = t.offsets[t.w];
    std::vector<int> chan_of(planes, -1);
    for (std::size_t u = 0; u < g.planes.size(); ++u) chan_of[g.planes[u]] = g.first_chan[u];
    L.chan.resize(n_entries);
    L.shift.assign(t.shift, t.shift + n_entries);
    for (int e = 0; e < n_entries; ++e) L.chan[e] = chan_of[t.plane[e]] + t.level[e];
    return L;
}

PN_INLINE void build_row_pairs(const float* stack, int i, const PairLayout& L, float* levels) {
    const int w = L.w;
    const std::size_t stride = 2 * static_cast<std::size_t>(w);
    for (std::size_t u = 0; u < L.planes.size(); ++u) {
        const float* srow = stack + (static_cast<std::size_t>(L.planes[u]) * w + i) * w;
        float* l0 = levels + static_cast<std::size_t>(L.first_chan[u]) * stride;
        std::memcpy(l0, srow + i, sizeof(float) * (w - i));  // d = 0 .. w - i - 1: columns i .. w - 1
        std::memcpy(l0 + (w - i), srow, sizeof(float) * i);
        std::memcpy(l0 + w, l0, sizeof(float) * w);
        for (int j = 1; j <= L.top[u]; ++j) {
            const float* prev = l0 + (j - 1) * stride;
            float* cur = l0 + j * stride;
            const int h = 1 << (j - 1);
            for (int d = 0; d < w; ++d) cur[d] = std::min(prev[d], prev[d + h]);
            std::memcpy(cur + w, cur, sizeof(float) * w);
        }
    }
}

PN_INLINE void pair_scores_one(const float* stack, const PairLayout& L, const int32_t* alpha, const int32_t* psi,
                               int n_hyp, float* levels, float* acc) {
    const int w = L.w;
    const std::size_t stride = 2 * static_cast<std::size_t>(w);
    std::fill(acc, acc + n_hyp, 0.0f);
    for (int i = 0; i < w; ++i) {
        build_row_pairs(stack, i, L, levels);
        for (int h = 0; h < n_hyp; ++h) {
            int x = i - alpha[h];
            if (x < 0) x += w;
            const int o0 = L.offsets[x], o1 = L.offsets[x + 1];
            if (o0 == o1) continue;
            float m = std::numeric_limits<float>::infinity();
            for (int e = o0; e < o1; ++e) {
                int d = L.shift[e] - psi[h];
                if (d < 0) d += w;
                m = std::min(m, levels[L.chan[e] * stride + d]);
            }
            acc[h] += m;
        }
    }
}

#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("avx512f,avx512bw,avx512vl,avx512dq,avx2,fma")))
void pair_scores_one_avx512(const float* s, const PairLayout& L, const int32_t* a, const int32_t* p, int n, float* lv,
                            float* acc) {
    pair_scores_one(s, L, a, p, n, lv, acc);
}
__attribute__((target("avx2,fma")))
void pair_scores_one_avx2(const float* s, const PairLayout& L, const int32_t* a, const int32_t* p, int n, float* lv,
                          float* acc) {
    pair_scores_one(s, L, a, p, n, lv, acc);
}
#endif
void pair_scores_one_generic(const float* s, const PairLayout& L, const int32_t* a, const int32_t* p, int n, float* lv,
                             float* acc) {
    pair_scores_one(s, L, a, p, n, lv, acc);
}

// Run work(item, thread) for item = 0 .. n - 1 on up to `threads` threads.
template <class F>
void parallel_items(int n, int threads, F&& work) {
    std::atomic<int> next{0};
    auto loop = [&](int t) {
        for (int item = next++; item < n; item = next++) work(item, t);
    };
    const int n_threads = std::max(1, std::min(threads, n));
    std::vector<std::thread> pool;
    for (int t = 1; t < n_threads; ++t) pool.emplace_back(loop, t);
    loop(0);
    for (auto& th : pool) th.join();
}

}  // namespace

void nsad_planes(const float* a, const float* b, int n, int w, int h, int channels, float eps, float* out,
                 int threads) {
    if (n < 1 || w < 1 || h < 1 || channels < 1 || n % channels != 0)
        throw std::invalid_argument("nsad_planes: expected N >= 1 planes in groups of channels >= 1, w, h >= 1");
    const NsadFn fn = pick_nsad_fn();
    const int wpad = (w + kLanes - 1) / kLanes * kLanes;
    const int groups = n / channels;
    std::vector<std::vector<float>> scratch(std::max(1, std::min(threads, groups)));
    parallel_items(groups, threads, [&](int g, int t) {
        std::vector<float>& buf = scratch[t];
        buf.resize(static_cast<std::size_t>(h) * wpad + 2 * static_cast<std::size_t>(wpad) + 4 * wpad);
        float* bt = buf.data();
        float* sa = bt + static_cast<std::size_t>(h) * wpad;
        float* sb = sa + wpad;
        float* row = sb + wpad;
        float* o = out + static_cast<std::size_t>(g) * w * w;
        for (int c = 0; c < channels; ++c) {
            const std::size_t plane = static_cast<std::size_t>(g) * channels + c;
            const float* pa = a + plane * w * h;
            const float* pb = b + plane * w * h;
            std::fill(bt, bt + static_cast<std::size_t>(h) * wpad, 0.0f);
            std::fill(sb, sb + wpad, 0.0f);
            for (int j = 0; j < w; ++j) {
                float s = 0.0f;
                for (int r = 0; r < h; ++r) {
                    const float v = pb[static_cast<std::size_t>(j) * h + r];
                    bt[static_cast<std::size_t>(r) * wpad + j] = v;
                    s += std::abs(v);
                }
                sb[j] = s;
            }
            for (int i = 0; i < w; ++i) {
                float s = 0.0f;
                for (int r = 0; r < h; ++r) s += std::abs(pa[static_cast<std::size_t>(i) * h + r]);
                sa[i] = s;
            }
            fn(pa, bt, sa, sb, w, h, wpad, eps, 1.0f / static_cast<float>(channels), c > 0, o, row);
        }
    });
}

void nonzero_positions(const float* x, std::size_t n, std::vector<int64_t>& out) {
#if defined(__x86_64__) || defined(__i386__)
    if (cpu_has_avx512()) return nonzero_avx512(x, n, out);
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return nonzero_avx2(x, n, out);
#endif
    nonzero_generic(x, n, out);
}

void grid_min_scores(const float* stack, int batch, int planes, const FloatTemplate& tmpl, int n_alpha, int n_psi,
                     float* scores, int threads) {
    const Layout L = make_layout(tmpl, planes, n_alpha, n_psi);
    const PairFn fn = pick_pair_fn();
    const std::size_t per_pair = static_cast<std::size_t>(planes) * L.w * L.w;
    struct Buffers {
        std::vector<float> block, acc;
    };
    std::vector<Buffers> scratch(std::max(1, std::min(threads, batch)));
    parallel_items(batch, threads, [&](int b, int t) {
        Buffers& buf = scratch[t];
        buf.block.resize(L.block_floats() + kLanes);
        buf.acc.resize(static_cast<std::size_t>(L.na) * L.npad);
        fn(stack + per_pair * b, L, buf.block.data(), buf.acc.data());
        float* out = scores + static_cast<std::size_t>(b) * L.na * L.np;
        for (int a = 0; a < L.na; ++a)
            std::memcpy(out + static_cast<std::size_t>(a) * L.np, buf.acc.data() + static_cast<std::size_t>(a) * L.npad,
                        sizeof(float) * L.np);
    });
}

void pair_min_scores(const float* stack, int batch, int planes, const FloatTemplate& tmpl, const int64_t* alpha_col,
                     const int64_t* psi_col, int n_hyp, bool shared, float* scores, int threads) {
    const PairLayout L = make_pair_layout(tmpl, planes);
    using Fn = void (*)(const float*, const PairLayout&, const int32_t*, const int32_t*, int, float*, float*);
    Fn fn = pair_scores_one_generic;
#if defined(__x86_64__) || defined(__i386__)
    if (cpu_has_avx512()) fn = pair_scores_one_avx512;
    else if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) fn = pair_scores_one_avx2;
#endif
    const int w = L.w;
    const std::size_t per_pair = static_cast<std::size_t>(planes) * w * w;
    struct Buffers {
        std::vector<float> levels;
        std::vector<int32_t> alpha, psi;
    };
    std::vector<Buffers> scratch(std::max(1, std::min(threads, batch)));
    parallel_items(batch, threads, [&](int b, int t) {
        Buffers& buf = scratch[t];
        buf.levels.resize(static_cast<std::size_t>(L.channels) * 2 * w);
        buf.alpha.resize(n_hyp);
        buf.psi.resize(n_hyp);
        const std::size_t row = shared ? 0 : static_cast<std::size_t>(b) * n_hyp;
        for (int h = 0; h < n_hyp; ++h) {
            buf.alpha[h] = static_cast<int32_t>(((alpha_col[row + h] % w) + w) % w);
            buf.psi[h] = static_cast<int32_t>(((psi_col[row + h] % w) + w) % w);
        }
        fn(stack + per_pair * b, L, buf.alpha.data(), buf.psi.data(), n_hyp, buf.levels.data(),
           scores + static_cast<std::size_t>(b) * n_hyp);
    });
}

void grid_winners(const float* stack, int batch, int planes, const FloatTemplate& raw, const int64_t* alpha_col,
                  const int64_t* psi_col, int n_hyp, int64_t* out) {
    const int w = raw.w;
    const int n_entries = raw.offsets[w];
    for (int e = 0; e < n_entries; ++e)
        if (raw.plane[e] < 0 || raw.plane[e] >= planes || raw.shift[e] < 0 || raw.shift[e] >= w)
            throw std::invalid_argument("grid_winners: template entry " + std::to_string(e) + " out of range");
    const std::size_t ww = static_cast<std::size_t>(w) * w;
    for (int b = 0; b < batch; ++b) {
        const float* s = stack + ww * planes * b;
        for (int h = 0; h < n_hyp; ++h) {
            const std::size_t bh = static_cast<std::size_t>(b) * n_hyp + h;
            const long ac = ((alpha_col[bh] % w) + w) % w, pc = ((psi_col[bh] % w) + w) % w;
            int64_t* o = out + bh * w;
            for (int x = 0; x < w; ++x) {
                const long i = (x + ac) % w;
                int64_t arg = -1;
                float best = std::numeric_limits<float>::infinity();
                for (int e = raw.offsets[x]; e < raw.offsets[x + 1]; ++e) {
                    long j = (i + raw.shift[e] - pc) % w;
                    if (j < 0) j += w;
                    const int64_t idx = static_cast<int64_t>(raw.plane[e]) * ww + i * w + j;
                    if (arg < 0 || s[idx] < best) {
                        best = s[idx];
                        arg = idx;
                    }
                }
                o[x] = arg;
            }
        }
    }
}

}  // namespace pn
