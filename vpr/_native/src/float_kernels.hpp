// Float32 kernels of the differentiable torch backend's CPU path (see float_kernels.cpp and
// float_softmin.cpp): the NSAD scale planes of magnified column sets, the hard-min scores of a
// MinWarping hypothesis grid straight from a float stack, the winning stack entries of chosen
// hypotheses (the backward scatters the gradient to them), and the soft-min grid scores with their
// gradient.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pn {

// NSAD between all column pairs, averaged over groups of `channels` consecutive planes:
//   out[n, i, j] = mean_{c < channels} sum_r |a[n C + c, i, r] - b[n C + c, j, r]|
//                                        / (sum_r |a[n C + c, i, r]| + sum_r |b[n C + c, j, r]| + eps)
// for a, b float32 [N, w, h] (C order, N = groups * channels); out float32 [groups, w, w].
void nsad_planes(const float* a, const float* b, int n, int w, int h, int channels, float eps, float* out,
                 int threads);

// Flat positions of the nonzero entries of x[n] (NaN counts as nonzero), ascending, appended to out.
void nonzero_positions(const float* x, std::size_t n, std::vector<int64_t>& out);

// The template as per-column-offset lists (CSR: entries of offset x are [offsets[x], offsets[x+1])).
struct FloatTemplate {
    int w = 0;                        // image width (columns); the stack is [K, w, w]
    const int32_t* offsets = nullptr;  // [w + 1]
    const int32_t* level = nullptr;    // [E] window entries: sliding-min level j (window of 2^j shifts)
    const int32_t* plane = nullptr;    // [E] scale plane
    const int32_t* shift = nullptr;    // [E] first shift of the window, in [0, w)
};

// scores[b, a, t] = sum_x min over the window entries of x of
//   min_{s < 2^j} stack[b, k, i, (i + y + s - t * w / n_psi) mod w],   i = (x + a * w / n_alpha) mod w
// for a float32 stack [B, K, w, w] (C order); scores float32 [B, n_alpha, n_psi]. w must be a multiple
// of n_alpha and n_psi. Batch items are spread over `threads` threads (>= 1).
void grid_min_scores(const float* stack, int batch, int planes, const FloatTemplate& tmpl, int n_alpha,
                     int n_psi, float* scores, int threads);

// scores[b, h] of H arbitrary hypotheses (alpha_col[b', h], psi_col[b', h] with b' = b, or 0 when
// `shared`: one set for the whole batch), the same sum as grid_min_scores (the fine search).
// alpha_col, psi_col are taken modulo w.
void pair_min_scores(const float* stack, int batch, int planes, const FloatTemplate& tmpl, const int64_t* alpha_col,
                     const int64_t* psi_col, int n_hyp, bool shared, float* scores, int threads);

// Soft-min grid scores (float_softmin.cpp): scores[b, a, t] = sum_x softmin_T over the raw entries of
// column offset x of stack[b, k, i, (i + y - t * w / n_psi) mod w], i = (x + a * w / n_alpha) mod w,
// with softmin_T(v) = -T log sum exp(-v / T). The template lists disjoint sliding-sum windows (level j:
// the 2^j consecutive shifts from `shift`, mod w) that hold every raw entry once. float32 stack
// [B, K, w, w], scores [B, n_alpha, n_psi]; temperature T > 0 in the units of the stack.
void grid_softmin_scores(const float* stack, int batch, int planes, const FloatTemplate& tmpl, int n_alpha,
                         int n_psi, float temperature, float* scores, int threads);

// The gradient of sum_{b,a,t} grad[b, a, t] * scores[b, a, t] of grid_softmin_scores with respect to
// the stack, added to gstack float32 [B, K, w, w] (zeroed by the caller); grad float32 [B, n_alpha, n_psi].
void grid_softmin_grad(const float* stack, int batch, int planes, const FloatTemplate& tmpl, int n_alpha, int n_psi,
                       float temperature, const float* grad, float* gstack, int threads);

// For H hypotheses (alpha_col[b, h], psi_col[b, h]) and every column offset x: the flat index
// k * w * w + i * w + j into stack[b] of the first smallest raw entry (level 0 windows: one per
// shift), or -1 where offset x has no entries. out int64 [B, H, w].
void grid_winners(const float* stack, int batch, int planes, const FloatTemplate& raw, const int64_t* alpha_col,
                  const int64_t* psi_col, int n_hyp, int64_t* out);

}  // namespace pn
