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

#include "float_grid.hpp"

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

using namespace floatgrid;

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
        build_row(stack, i, L, block, Identity{}, Min{});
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

PN_ISA_BUILDS(pair_scores, (const float* s, const Layout& L, float* b, float* acc), (s, L, b, acc))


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

PN_ISA_BUILDS(nsad_plane,
              (const float* a, const float* bt, const float* sa, const float* sb, int w, int h, int wpad, float eps,
               float weight, bool acc, float* out, float* row),
              (a, bt, sa, sb, w, h, wpad, eps, weight, acc, out, row))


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

PN_ISA_BUILDS(nonzero_scan, (const float* x, std::size_t n, std::vector<int64_t>& out), (x, n, out))


// Pairs: per stack row, the sliding-min levels in the natural (sheared) layout, doubled:
// levels[chan][d] = min_{s < 2^j} stack[k, i, (i + d + s) mod w] for d in [0, 2w).
struct PairLayout {
    int w = 0, channels = 0;
    std::vector<int> planes, first_chan, top;
    std::vector<int32_t> offsets, chan, shift;  // CSR per column offset: channel and first shift of each window
};

PairLayout make_pair_layout(const FloatTemplate& t, int planes) {
    // the grid layout's plane and level bookkeeping, on a 1 x 1 grid
    const Layout g = make_layout(t, planes, 1, 1, "pair_min_scores");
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

PN_ISA_BUILDS(pair_scores_one,
              (const float* s, const PairLayout& L, const int32_t* a, const int32_t* p, int n, float* lv, float* acc),
              (s, L, a, p, n, lv, acc))


}  // namespace

void nsad_planes(const float* a, const float* b, int n, int w, int h, int channels, float eps, float* out,
                 int threads) {
    if (n < 1 || w < 1 || h < 1 || channels < 1 || n % channels != 0)
        throw std::invalid_argument("nsad_planes: expected N >= 1 planes in groups of channels >= 1, w, h >= 1");
    const auto fn = PN_PICK_ISA(nsad_plane);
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
    PN_PICK_ISA(nonzero_scan)(x, n, out);
}

void grid_min_scores(const float* stack, int batch, int planes, const FloatTemplate& tmpl, int n_alpha, int n_psi,
                     float* scores, int threads) {
    const Layout L = make_layout(tmpl, planes, n_alpha, n_psi, "grid_min_scores");
    const auto fn = PN_PICK_ISA(pair_scores);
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
    const auto fn = PN_PICK_ISA(pair_scores_one);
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
