// Soft-min MinWarping grid scores of a float32 stack and their gradient (float_kernels.hpp): the
// differentiable torch backend's CPU path for a soft min over the template entries.
//
// The soft min of a column offset's entries, -T log sum_e exp(-v_e / T), does not decompose into
// sliding minima, but its sum does into sliding sums. Per stack row i the kernel takes a stabiliser
// M_i (the row's smallest value over the planes read), puts E = exp((M_i - v) / T) <= 1 into the grid
// layout of float_kernels.cpp and builds sliding-sum levels (level j: sums of 2^j shifts) in place
// of the sliding minima. A column offset's entries are a few disjoint windows (runs of consecutive
// shifts on one plane, split by the binary digits of their length), so every grid row a reads n_psi
// sums S per window as vector runs and adds M_i - T ln S to its scores. Where S underflows (below
// kTiny: entries more than ~70 T above the row's floor, which NSAD stacks with T >= 0.015 never
// reach) that cell is recomputed from the raw entries with its own minimum.
//
// Gradient: d(M_i - T ln S) / dv_e = E_e / S (the stabiliser cancels). The backward rebuilds a row's
// levels, spreads G = grad / S of every cell over its windows' positions in an adjoint block of the
// same layout, runs the level recursion backwards (each level-j value was the sum of two level
// j - 1 values; the first n_psi positions of a residue row were copies of the next n_psi) and
// multiplies the level-0 adjoint by E. exp and ln are vector polynomials (float_grid.hpp), about
// 2e-7 relative; sums are float32 in order.
#include <cmath>
#include <limits>

#include "float_grid.hpp"
#include "float_kernels.hpp"

namespace pn {
namespace {

using namespace floatgrid;

constexpr float kTiny = 1e-30f;  // window sums below this are recomputed from the raw entries

// level 0 of the sums: exp((M - v) / T)
struct Weight {
    float base, inv_t;
    PN_INLINE VecF operator()(VecF v) const { return vexp((base - v) * inv_t); }
};

// The stabiliser M_i: the smallest value of stack row i over the planes read, NaN skipped (0 where
// the row has no finite value).
PN_INLINE float row_floor(const float* stack, int i, const Layout& L) {
    float m = std::numeric_limits<float>::infinity();
    for (int k : L.planes) {
        const float* srow = stack + (static_cast<std::size_t>(k) * L.w + i) * L.w;
        for (int c = 0; c < L.w; ++c) m = srow[c] < m ? srow[c] : m;  // NaN is skipped
    }
    return std::isfinite(m) ? m : 0.0f;
}

// The soft min of column offset x at stack row i and psi column pc from the raw entries (min m,
// then m - T ln sum exp((m - v) / T) in double); with gstack, also adds g * exp((soft - v) / T) to
// the entries' stack positions.
float exact_soft(const float* stack, const FloatTemplate& t, int i, int x, int pc, float temperature, float g,
                 float* gstack) {
    const int w = t.w;
    auto each = [&](auto&& f) {
        for (int e = t.offsets[x]; e < t.offsets[x + 1]; ++e) {
            const std::size_t row = (static_cast<std::size_t>(t.plane[e]) * w + i) * w;
            for (int s = 0; s < (1 << t.level[e]); ++s) {
                int col = (i + t.shift[e] + s - pc) % w;
                if (col < 0) col += w;
                f(row + col);
            }
        }
    };
    double m = std::numeric_limits<double>::infinity();
    each([&](std::size_t p) { m = std::min(m, static_cast<double>(stack[p])); });
    double sum = 0.0;
    each([&](std::size_t p) { sum += std::exp((m - stack[p]) / temperature); });
    const double soft = m - temperature * std::log(sum);
    if (gstack != nullptr)
        each([&](std::size_t p) { gstack[p] += static_cast<float>(g * std::exp((soft - stack[p]) / temperature)); });
    return static_cast<float>(soft);
}

// sum over the n windows at block offsets off of vector v
PN_INLINE VecF window_sum(const float* block, const int32_t* off, int n, int v) {
    VecF s = load(block + off[0] + v * kLanes);
    for (int e = 1; e < n; ++e) s += load(block + off[e] + v * kLanes);
    return s;
}

// scores of one pair into acc [n_alpha x npad]
PN_INLINE void soft_scores(const float* stack, const Layout& L, const FloatTemplate& t, float temperature,
                           float* block, float* acc) {
    const int w = L.w, nvec = L.npad / kLanes;
    const float inv_t = 1.0f / temperature;
    std::fill(acc, acc + static_cast<std::size_t>(L.na) * L.npad, 0.0f);
    for (int i = 0; i < w; ++i) {
        const float base = row_floor(stack, i, L);
        build_row(stack, i, L, block, Weight{base, inv_t}, Plus{});
        for (int a = 0; a < L.na; ++a) {
            int x = i - a * L.sa;
            if (x < 0) x += w;
            const int o0 = L.offsets[x], n = L.offsets[x + 1] - o0;
            if (n == 0) continue;
            float* out = acc + static_cast<std::size_t>(a) * L.npad;
            for (int v = 0; v < nvec; ++v) {
                const VecF s = window_sum(block, L.block_off.data() + o0, n, v);
                VecF soft = base - temperature * vlog(s);
                for (int l = 0; l < kLanes; ++l) {
                    const int tp = v * kLanes + l;
                    if (s[l] < kTiny && tp < L.np) soft[l] = exact_soft(stack, t, i, x, tp * L.sp, temperature, 0, nullptr);
                }
                store(out + v * kLanes, load(out + v * kLanes) + soft);
            }
        }
    }
}

// gradient of one pair: grad [n_alpha x npad] (zero padded) into gstack [K, w, w]
PN_INLINE void soft_grad(const float* stack, const Layout& L, const FloatTemplate& t, float temperature,
                         const float* grad, float* block, float* adj, float* gstack) {
    const int w = L.w, np = L.np, sp = L.sp, V = L.V, nvec = L.npad / kLanes;
    const float inv_t = 1.0f / temperature;
    for (int i = 0; i < w; ++i) {
        const float base = row_floor(stack, i, L);
        build_row(stack, i, L, block, Weight{base, inv_t}, Plus{});
        std::fill(adj, adj + L.block_floats(), 0.0f);
        for (int a = 0; a < L.na; ++a) {
            int x = i - a * L.sa;
            if (x < 0) x += w;
            const int o0 = L.offsets[x], n = L.offsets[x + 1] - o0;
            if (n == 0) continue;
            const int32_t* off = L.block_off.data() + o0;
            const float* g = grad + static_cast<std::size_t>(a) * L.npad;
            for (int v = 0; v < nvec; ++v) {
                const VecF s = window_sum(block, off, n, v), gv = load(g + v * kLanes);
                const auto tiny = s < kTiny;
                VecF share = tiny ? VecF{} : gv / s;
                for (int l = 0; l < kLanes; ++l) {
                    const int tp = v * kLanes + l;
                    if (tiny[l] && tp < np && gv[l] != 0.0f)
                        exact_soft(stack, t, i, x, tp * sp, temperature, gv[l], gstack);
                }
                for (int e = 0; e < n; ++e) {
                    float* p = adj + off[e] + v * kLanes;
                    store(p, load(p) + share);
                }
            }
        }
        for (std::size_t u = 0; u < L.planes.size(); ++u) {
            float* r0 = adj + static_cast<std::size_t>(L.first_chan[u]) * sp * V;
            for (int j = L.top[u]; j >= 0; --j) {
                float* cur = r0 + static_cast<std::size_t>(j) * sp * V;
                float* prev = j > 0 ? r0 + static_cast<std::size_t>(j - 1) * sp * V : nullptr;
                const int h = j > 0 ? 1 << (j - 1) : 0;
                for (int r = 0; r < sp; ++r) {
                    float* d = cur + static_cast<std::size_t>(r) * V;
                    for (int m = 0; m < np; ++m) d[np + m] += d[m];  // the copies
                    if (prev == nullptr) continue;
                    const int r2 = (r + h) % sp, q = (r + h) / sp;
                    float* pa = prev + static_cast<std::size_t>(r) * V;
                    float* pb = prev + static_cast<std::size_t>(r2) * V - q;
                    for (int m = np; m < V; ++m) pa[m] += d[m];
                    for (int m = np; m < V; ++m) pb[m] += d[m];
                }
            }
            const float* e0 = block + static_cast<std::size_t>(L.first_chan[u]) * sp * V;
            float* grow = gstack + (static_cast<std::size_t>(L.planes[u]) * w + i) * w;
            for (int r = 0; r < sp; ++r) {
                const float* d = r0 + static_cast<std::size_t>(r) * V;
                const float* e = e0 + static_cast<std::size_t>(r) * V;
                int col = layout_column(L, i, r, np);
                for (int m = np; m < V; ++m) {
                    grow[col] += d[m] * e[m];
                    col -= sp;
                    if (col < 0) col += w;
                }
            }
        }
    }
}

PN_ISA_BUILDS(soft_scores,
              (const float* s, const Layout& L, const FloatTemplate& t, float T, float* b, float* acc),
              (s, L, t, T, b, acc))
PN_ISA_BUILDS(soft_grad,
              (const float* s, const Layout& L, const FloatTemplate& t, float T, const float* g, float* b, float* adj,
               float* gs),
              (s, L, t, T, g, b, adj, gs))

Layout soft_layout(const FloatTemplate& t, int planes, int na, int np, float temperature, const char* what) {
    if (!(temperature > 0.0f) || !std::isfinite(temperature))
        throw std::invalid_argument(std::string(what) + ": temperature must be a positive finite float, got " +
                                    std::to_string(temperature));
    return make_layout(t, planes, na, np, what);
}

}  // namespace

void grid_softmin_scores(const float* stack, int batch, int planes, const FloatTemplate& tmpl, int n_alpha,
                         int n_psi, float temperature, float* scores, int threads) {
    const Layout L = soft_layout(tmpl, planes, n_alpha, n_psi, temperature, "grid_softmin_scores");
    const auto fn = PN_PICK_ISA(soft_scores);
    const std::size_t per_pair = static_cast<std::size_t>(planes) * L.w * L.w;
    struct Buffers {
        std::vector<float> block, acc;
    };
    std::vector<Buffers> scratch(std::max(1, std::min(threads, batch)));
    parallel_items(batch, threads, [&](int b, int th) {
        Buffers& buf = scratch[th];
        buf.block.resize(L.block_floats() + kLanes);
        buf.acc.resize(static_cast<std::size_t>(L.na) * L.npad);
        fn(stack + per_pair * b, L, tmpl, temperature, buf.block.data(), buf.acc.data());
        float* out = scores + static_cast<std::size_t>(b) * L.na * L.np;
        for (int a = 0; a < L.na; ++a)
            std::memcpy(out + static_cast<std::size_t>(a) * L.np, buf.acc.data() + static_cast<std::size_t>(a) * L.npad,
                        sizeof(float) * L.np);
    });
}

void grid_softmin_grad(const float* stack, int batch, int planes, const FloatTemplate& tmpl, int n_alpha, int n_psi,
                       float temperature, const float* grad, float* gstack, int threads) {
    const Layout L = soft_layout(tmpl, planes, n_alpha, n_psi, temperature, "grid_softmin_grad");
    const auto fn = PN_PICK_ISA(soft_grad);
    const std::size_t per_pair = static_cast<std::size_t>(planes) * L.w * L.w;
    struct Buffers {
        std::vector<float> block, adj, grad;
    };
    std::vector<Buffers> scratch(std::max(1, std::min(threads, batch)));
    parallel_items(batch, threads, [&](int b, int th) {
        Buffers& buf = scratch[th];
        buf.block.resize(L.block_floats() + kLanes);
        buf.adj.resize(L.block_floats() + kLanes);
        buf.grad.assign(static_cast<std::size_t>(L.na) * L.npad, 0.0f);
        const float* g = grad + static_cast<std::size_t>(b) * L.na * L.np;
        for (int a = 0; a < L.na; ++a)
            std::memcpy(buf.grad.data() + static_cast<std::size_t>(a) * L.npad, g + static_cast<std::size_t>(a) * L.np,
                        sizeof(float) * L.np);
        fn(stack + per_pair * b, L, tmpl, temperature, buf.grad.data(), buf.block.data(), buf.adj.data(),
           gstack + per_pair * b);
    });
}

}  // namespace pn
