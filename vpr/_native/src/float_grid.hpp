// Internal to the float32 kernels of the torch backend (float_kernels.cpp, float_softmin.cpp): the
// GCC vector type they compute in, its exp and log, the per-call layout of a MinWarping hypothesis
// grid and the per-row build of sliding-window levels in that layout (described in float_kernels.cpp),
// the run-time ISA check and the thread pool of batch items.
//
// Everything here is PN_INLINE so that it is compiled into the AVX-512, AVX2 and baseline wrappers
// of each kernel (a baseline always-inline function may inline into a function with more ISA).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "float_kernels.hpp"

namespace pn {
namespace floatgrid {

constexpr int kLanes = 16;  // floats per vector (one zmm; two ymm or four xmm where narrower)
typedef float VecF __attribute__((vector_size(kLanes * sizeof(float))));
typedef int32_t VecI __attribute__((vector_size(kLanes * sizeof(int32_t))));

#define PN_INLINE inline __attribute__((always_inline))

PN_INLINE VecF load(const float* p) {
    VecF v;
    std::memcpy(&v, p, sizeof(v));
    return v;
}
PN_INLINE void store(float* p, VecF v) { std::memcpy(p, &v, sizeof(v)); }
PN_INLINE VecF vmin(VecF a, VecF b) { return b < a ? b : a; }
PN_INLINE VecF vabs(VecF x) { return (VecF)((VecI)x & 0x7fffffff); }  // clear the sign bits
PN_INLINE VecF splat(float v) { return VecF{} + v; }

// floor of |x| < 2^31 (truncation, then one down where it rounded up)
PN_INLINE VecF vfloor(VecF x) {
    const VecF t = __builtin_convertvector(__builtin_convertvector(x, VecI), VecF);
    return t > x ? t - 1.0f : t;
}

// e^x, relative error about 2e-7 on [-87.3, 88.3] (x clamped to it; NaN stays NaN): 2^n e^r with
// n = floor(x log2 e + 1/2), r = x - n ln 2 in two parts, e^r by its degree-7 Taylor-like polynomial
// (Cephes' expf coefficients).
PN_INLINE VecF vexp(VecF x) {
    const VecF nan = x;
    x = x < -87.3f ? splat(-87.3f) : x;
    x = x > 88.3f ? splat(88.3f) : x;
    const VecF n = vfloor(x * 1.44269504088896341f + 0.5f);
    x = x - n * 0.693359375f;
    x = x - n * -2.12194440e-4f;
    const VecF z = x * x;
    VecF y = 1.9875691500e-4f * x + 1.3981999507e-3f;
    y = y * x + 8.3334519073e-3f;
    y = y * x + 4.1665795894e-2f;
    y = y * x + 1.6666665459e-1f;
    y = y * x + 5.0000001201e-1f;
    y = y * z + x + 1.0f;
    const VecF pow2n = (VecF)((__builtin_convertvector(n, VecI) + 127) << 23);
    y = y * pow2n;
    return nan != nan ? nan : y;
}

// ln x for normal x > 0, relative error about 2e-7 (NaN stays NaN): x = m 2^e with m in
// [sqrt(1/2), sqrt(2)), ln m by a degree-9 polynomial in m - 1 (Cephes' logf coefficients). Zero,
// subnormal, negative and infinite x give meaningless values: callers keep x normal.
PN_INLINE VecF vlog(VecF x) {
    const VecI bits = (VecI)x;
    VecI e = ((bits >> 23) & 0xff) - 126;                 // x = m 2^e, m in [1/2, 1)
    VecF m = (VecF)((bits & 0x007fffff) | 0x3f000000);
    const auto low = m < 0.707106781186547524f;
    e = low ? e - 1 : e;
    m = low ? m + m - 1.0f : m - 1.0f;
    const VecF z = m * m;
    VecF y = 7.0376836292e-2f * m - 1.1514610310e-1f;
    y = y * m + 1.1676998740e-1f;
    y = y * m - 1.2420140846e-1f;
    y = y * m + 1.4249322787e-1f;
    y = y * m - 1.6668057665e-1f;
    y = y * m + 2.0000714765e-1f;
    y = y * m - 2.4999993993e-1f;
    y = y * m + 3.3333331174e-1f;
    y = y * m * z;
    const VecF fe = __builtin_convertvector(e, VecF);
    y = y + fe * -2.12194440e-4f;
    y = y - 0.5f * z;
    const VecF r = m + y + fe * 0.693359375f;
    return x != x ? x : r;
}

// Per-call layout derived from the template and the grid (see float_kernels.cpp).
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

// `what` names the calling kernel in the error messages.
inline Layout make_layout(const FloatTemplate& t, int planes, int na, int np, const char* what) {
    const int w = t.w;
    if (w < 1 || na < 1 || np < 1 || w % na != 0 || w % np != 0)
        throw std::invalid_argument(std::string(what) + ": the width " + std::to_string(w) +
                                    " must be a multiple of n_alpha and n_psi (>= 1), got " + std::to_string(na) +
                                    " and " + std::to_string(np));
    Layout L;
    L.w = w, L.na = na, L.np = np, L.sa = w / na, L.sp = w / np;
    L.npad = (np + kLanes - 1) / kLanes * kLanes;
    L.V = np + L.npad;
    const int n_entries = t.offsets[w];
    if (t.offsets[0] != 0 || n_entries < 0)
        throw std::invalid_argument(std::string(what) + ": template offsets must start at 0");
    std::vector<int> top(planes, -1);
    for (int x = 0; x < w; ++x)
        if (t.offsets[x + 1] < t.offsets[x])
            throw std::invalid_argument(std::string(what) + ": template offsets must not decrease");
    for (int e = 0; e < n_entries; ++e) {
        const int k = t.plane[e], j = t.level[e], y = t.shift[e];
        if (k < 0 || k >= planes || j < 0 || j > 30 || (1 << j) > w || y < 0 || y >= w)
            throw std::invalid_argument(std::string(what) + ": template entry " + std::to_string(e) +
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

// The stack column that residue row r, position m of a row-i level holds: (i + r - sp m) mod w.
PN_INLINE int layout_column(const Layout& L, int i, int r, int m) {
    long col = (static_cast<long>(i) + r - static_cast<long>(L.sp) * m) % L.w;
    return static_cast<int>(col < 0 ? col + L.w : col);
}

// Fill the levels of stack row i (see float_kernels.cpp) into `block`: level 0 holds
// level0(stack value) (a functor on whole vectors: npad is a multiple of kLanes), level j the
// combine (min, or +) of two level j - 1 windows of 2^(j - 1) shifts.
template <class Level0, class Combine>
PN_INLINE void build_row(const float* stack, int i, const Layout& L, float* block, const Level0& level0,
                         const Combine& combine) {
    const int w = L.w, np = L.np, sp = L.sp, V = L.V;
    for (std::size_t u = 0; u < L.planes.size(); ++u) {
        const float* srow = stack + (static_cast<std::size_t>(L.planes[u]) * w + i) * w;
        float* r0 = block + static_cast<std::size_t>(L.first_chan[u]) * sp * V;
        for (int r = 0; r < sp; ++r) {
            float* dst = r0 + static_cast<std::size_t>(r) * V;
            // column (i + r - sp * m) mod w for m = np .. V - 1, stepping down by sp
            int col = layout_column(L, i, r, np);
            for (int m = np; m < V; ++m) {
                dst[m] = srow[col];
                col -= sp;
                if (col < 0) col += w;
            }
            for (int m = np; m < V; m += kLanes) store(dst + m, level0(load(dst + m)));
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
                for (int m = np; m < V; ++m) d[m] = combine(a[m], b[m]);
                std::memcpy(d, d + np, sizeof(float) * np);
            }
        }
    }
}

struct Identity {
    PN_INLINE VecF operator()(VecF v) const { return v; }
};
struct Min {
    PN_INLINE float operator()(float a, float b) const { return std::min(a, b); }
};
struct Plus {
    PN_INLINE float operator()(float a, float b) const { return a + b; }
};

#if defined(__x86_64__) || defined(__i386__)
inline bool cpu_has_avx512() {
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
           __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq");
}
inline bool cpu_has_avx2() { return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"); }
#endif

// One kernel body, three builds. PN_ISA_BUILDS(body, (params), (args)) defines the void functions
// body_avx512, body_avx2 (x86 only) and body_generic, each calling the PN_INLINE function
// body(args) compiled for its instruction set; PN_PICK_ISA(body) is the best of them that this CPU
// runs (AVX-512 F/BW/VL/DQ, else AVX2 + FMA, else the portable build).
#if defined(__x86_64__) || defined(__i386__)
#define PN_ISA_BUILDS(body, params, args)                                                                   \
    __attribute__((target("avx512f,avx512bw,avx512vl,avx512dq,avx2,fma"))) void body##_avx512 params { \
        body args;                                                                                          \
    }                                                                                                       \
    __attribute__((target("avx2,fma"))) void body##_avx2 params { body args; }                              \
    void body##_generic params { body args; }
#define PN_PICK_ISA(body)                                                                  \
    (::pn::floatgrid::cpu_has_avx512() ? body##_avx512                                     \
     : ::pn::floatgrid::cpu_has_avx2() ? body##_avx2                                       \
                                       : body##_generic)
#else
#define PN_ISA_BUILDS(body, params, args) \
    void body##_generic params { body args; }
#define PN_PICK_ISA(body) (body##_generic)
#endif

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

}  // namespace floatgrid
}  // namespace pn
