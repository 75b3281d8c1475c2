// One source for all ISAs: included by kernels_scalar.cpp, kernels_avx2.cpp and kernels_avx512.cpp,
// each compiled with its own target flags. The portable parts (magnification, quantisation, compass
// sums) are plain C++ that the compiler vectorises for the TU's ISA; -ffp-contract=off and a fixed
// operation order keep every float result bit-identical across the three builds. The scale-plane SAD
// and the search have explicit intrinsics under __AVX512BW__ / __AVX2__ and a scalar loop otherwise.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "kernels.hpp"

#if defined(PN_ISA_AVX512) || defined(PN_ISA_AVX2)
#include <immintrin.h>
#elif defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace pn {
namespace PN_NS {

// ---------------------------------------------------------------------------------------------
// Quantisation of one pair
// ---------------------------------------------------------------------------------------------

// Quantise one (optionally magnified) float image [h, w, c] into row-major bytes
// rows[r * RW + cj] (RW = w * c rounded up to 8; rows h..8G-1 and the row tails hold off):
// q = trunc((|v| or v) * scale + off + 0.5), clamped to [0, 255]. Magnified rows are
// v = src[row0] * (1 - f) + src[row0 + 1] * f (float32, fixed order). float arithmetic when the scale
// is representable in float, double otherwise (tiny or huge inputs).
static void quantise(const Geometry& g, const float* src, int k, bool absval, double scale, int off, uint8_t* rows,
                     float* rowbuf) {
    const int h = g.h, Hp = g.G * 8;
    const std::size_t rw = static_cast<std::size_t>(g.w) * g.c, RW = (rw + 7) / 8 * 8;
    const bool use_float = scale == 0.0 || (scale > 1e-30 && scale < 1e30);
    const float sf = static_cast<float>(scale), of = static_cast<float>(off) + 0.5f;
    for (int r = 0; r < h; ++r) {
        const float* v = rowbuf;
        if (k >= 0) {
            const std::size_t kr = static_cast<std::size_t>(k) * h + r;
            const float f = g.frac[kr], f1 = 1.0f - f;
            const float* a = src + g.row0[kr] * rw;
            const float* b = a + rw;
            for (std::size_t j = 0; j < rw; ++j) rowbuf[j] = a[j] * f1 + b[j] * f;
        } else {
            v = src + r * rw;
        }
        uint8_t* q = rows + r * RW;
        if (use_float) {
            for (std::size_t j = 0; j < rw; ++j) {
                int qi = static_cast<int>((absval ? std::fabs(v[j]) : v[j]) * sf + of);
                q[j] = static_cast<uint8_t>(qi < 0 ? 0 : (qi > 255 ? 255 : qi));
            }
        } else {
            for (std::size_t j = 0; j < rw; ++j) {
                const double x = absval ? std::fabs(static_cast<double>(v[j])) : static_cast<double>(v[j]);
                int qi = static_cast<int>(x * scale + (off + 0.5));
                q[j] = static_cast<uint8_t>(qi < 0 ? 0 : (qi > 255 ? 255 : qi));
            }
        }
        std::memset(q + rw, off, RW - rw);
    }
    std::memset(rows + h * RW, off, (Hp - h) * RW);
}

// 8 x 8 byte transpose: rows[i * RW + l] (i, l < 8) -> col[l] = the 8 bytes of column l (row 0 first);
// sums[l] = sum_i |byte - off|.
static inline void transpose8(const uint8_t* rows, std::size_t RW, int off, uint64_t* col, uint32_t* sums) {
#if defined(__SSE2__)
    const __m128i r0 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(rows));
    const __m128i r1 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(rows + RW));
    const __m128i r2 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(rows + 2 * RW));
    const __m128i r3 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(rows + 3 * RW));
    const __m128i r4 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(rows + 4 * RW));
    const __m128i r5 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(rows + 5 * RW));
    const __m128i r6 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(rows + 6 * RW));
    const __m128i r7 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(rows + 7 * RW));
    const __m128i a0 = _mm_unpacklo_epi8(r0, r1), a1 = _mm_unpacklo_epi8(r2, r3);
    const __m128i a2 = _mm_unpacklo_epi8(r4, r5), a3 = _mm_unpacklo_epi8(r6, r7);
    const __m128i b0 = _mm_unpacklo_epi16(a0, a1), b1 = _mm_unpackhi_epi16(a0, a1);
    const __m128i b2 = _mm_unpacklo_epi16(a2, a3), b3 = _mm_unpackhi_epi16(a2, a3);
    const __m128i c[4] = {_mm_unpacklo_epi32(b0, b2), _mm_unpackhi_epi32(b0, b2), _mm_unpacklo_epi32(b1, b3),
                          _mm_unpackhi_epi32(b1, b3)};
    const __m128i ov = _mm_set1_epi8(static_cast<char>(off));
    for (int u = 0; u < 4; ++u) {
        _mm_storeu_si128(reinterpret_cast<__m128i*>(col + 2 * u), c[u]);
        const __m128i sd = _mm_sad_epu8(c[u], ov);
        sums[2 * u] = static_cast<uint32_t>(_mm_cvtsi128_si32(sd));
        sums[2 * u + 1] = static_cast<uint32_t>(_mm_cvtsi128_si32(_mm_srli_si128(sd, 8)));
    }
#else
    for (int l = 0; l < 8; ++l) {
        uint8_t b[8];
        uint32_t sum = 0;
        for (int i = 0; i < 8; ++i) {
            b[i] = rows[i * RW + l];
            const int d = static_cast<int>(b[i]) - off;
            sum += static_cast<uint32_t>(d < 0 ? -d : d);
        }
        std::memcpy(col + l, b, 8);
        sums[l] = sum;
    }
#endif
}

// Column-major, decimated, row-group layout (see kernels.hpp) plus per-column denominators.
static void layout(const Geometry& g, const uint8_t* rows, int T, uint8_t* dst, float* den, uint32_t* colden,
                   int off) {
    const int w = g.w, c = g.c, sa = g.sa, G = g.G, na = g.na;
    const std::size_t rw = static_cast<std::size_t>(w) * c, RW = (rw + 7) / 8 * 8;
    std::fill(colden, colden + rw, 0u);
    uint64_t col[8];
    uint32_t sums[8];
    for (int gg = 0; gg < G; ++gg) {
        const uint8_t* rg = rows + static_cast<std::size_t>(gg) * 8 * RW;
        for (std::size_t cj0 = 0; cj0 < rw; cj0 += 8) {
            transpose8(rg + cj0, RW, off, col, sums);
            const std::size_t nl = std::min<std::size_t>(8, rw - cj0);
            for (std::size_t l = 0; l < nl; ++l) {
                const std::size_t cj = cj0 + l;
                const int j = static_cast<int>(cj / c), ch = static_cast<int>(cj % c);
                const std::size_t o = ((static_cast<std::size_t>(ch) * G + gg) * sa + j % sa) * T * 8 +
                                      static_cast<std::size_t>(j / sa) * 8;
                std::memcpy(dst + o, col + l, 8);
                colden[static_cast<std::size_t>(ch) * w + j] += sums[l];
            }
        }
    }
    // wrapped blocks t >= na repeat block t mod na
    for (int ch = 0; ch < c; ++ch)
        for (int ph = 0; ph < sa; ++ph) {
            for (int gg = 0; gg < G; ++gg) {
                uint8_t* row = dst + ((static_cast<std::size_t>(ch) * G + gg) * sa + ph) * T * 8;
                for (int t = na; t < T; t += na)
                    std::memcpy(row + static_cast<std::size_t>(t) * 8, row,
                                static_cast<std::size_t>(std::min(na, T - t)) * 8);
            }
            float* dr = den + (static_cast<std::size_t>(ch) * sa + ph) * T;
            const uint32_t* cd = colden + static_cast<std::size_t>(ch) * w;
            for (int t = 0; t < na; ++t) dr[t] = static_cast<float>(cd[ph + sa * t]);
            for (int t = na; t < T; ++t) dr[t] = dr[t - na];
        }
}

// Inputs derived from 8-bit images are integer multiples of 1/255 (or of 1). On such a grid the
// quantisation maps one grid step to one quantum (lossless up to 127 or 255 steps), which avoids the
// systematic rounding distortion of a scale 127 / max that is not commensurate with the grid.
struct GridInfo {
    double step = 0.0;                    // 1, 1/255, or 0 (no grid)
    std::size_t over127 = 0, over255 = 0;  // values with |v| > 127.5 resp. 255.5 steps
};

static GridInfo detect_grid(const float* a, const float* b, std::size_t n, float mx) {
    GridInfo gi;
    if (!(mx > 0.0f) || mx > 1e6f) return gi;
    // off-grid flags: distance to the nearest multiple of 1 / of 1/255 above tol (float32 k / 255
    // differences stay within ~2e-5 steps); blocks of 256 so that the inner loop vectorises and
    // off-grid inputs stop early
    const float tol = 1e-4f;
    bool off1 = false, off255 = false;
    for (const float* p : {a, b})
        for (std::size_t i0 = 0; i0 < n && !(off1 && off255); i0 += 256) {
            const std::size_t i1 = std::min(n, i0 + 256);
            int o1 = 0, o255 = 0;
            for (std::size_t i = i0; i < i1; ++i) {
                const float v = p[i], t = v * 255.0f;
                o1 |= std::fabs(v - std::nearbyint(v)) > tol ? 1 : 0;
                o255 |= std::fabs(t - std::nearbyint(t)) > tol ? 1 : 0;
            }
            off1 |= o1 != 0;
            off255 |= o255 != 0;
        }
    // at least one value of a full step: tiny inputs are not a grid
    gi.step = !off1 && mx >= 1.0f ? 1.0 : (!off255 && mx * 255.0f >= 1.0f ? 1.0 / 255.0 : 0.0);
    if (gi.step > 0.0) {
        const float t127 = static_cast<float>(127.5 * gi.step), t255 = static_cast<float>(255.5 * gi.step);
        std::size_t o127 = 0, o255 = 0;
        for (const float* p : {a, b})
            for (std::size_t i = 0; i < n; ++i) {
                const float x = std::fabs(p[i]);
                o127 += x > t127 ? 1 : 0;
                o255 += x > t255 ? 1 : 0;
            }
        gi.over127 = o127;
        gi.over255 = o255;
    }
    return gi;
}

// Quantisation scale of one value set: lim / max, or one quantum per grid step when the inputs lie
// on a grid and at most 1% of the values saturate.
static double choose_scale(const GridInfo& gi, float mx, bool nonneg, std::size_t n_values) {
    const double lim = nonneg ? 255.0 : 127.0;
    if (!(mx > 0.0f)) return 0.0;
    if (gi.step > 0.0) {
        const std::size_t over = nonneg ? gi.over255 : gi.over127;
        if (over * 100 <= n_values) return 1.0 / gi.step;
    }
    return lim / static_cast<double>(mx);
}

static bool prepare(const Geometry& g, const float* snap, const float* cur, Scratch& s) {
    const std::size_t n = static_cast<std::size_t>(g.h) * g.w * g.c;
    float mx = 0.0f, mn = 0.0f;
    bool finite = true;
    for (std::size_t i = 0; i < n; ++i) {
        const float a = snap[i], b = cur[i];
        finite &= std::isfinite(a) & std::isfinite(b);
        mx = std::max(mx, std::max(std::fabs(a), std::fabs(b)));
        mn = std::min(mn, std::min(a, b));
    }
    if (!finite) return false;
    const GridInfo gi = detect_grid(snap, cur, n, mx);
    const int K = g.K;
    const std::size_t dsz_s = static_cast<std::size_t>(g.c) * g.sa * g.napad;
    const std::size_t dsz_c = static_cast<std::size_t>(g.c) * g.sa * g.tc;
    for (int set = 0; set < g.nsets; ++set) {
        const bool absval = g.distance == kNsada || (g.distance == kMean && set == 1);
        const bool nonneg = absval || mn >= 0.0f;
        const int off = nonneg ? 0 : 128;
        const double scale = choose_scale(gi, mx, nonneg, 2 * n);
        for (int side = 1; side <= 2; ++side) {
            const float* src = side == 1 ? snap : cur;
            const int T = side == 1 ? g.napad : g.tc;
            const std::size_t ib = side == 1 ? g.img_bytes_s : g.img_bytes_c;
            const std::size_t dsz = side == 1 ? dsz_s : dsz_c;
            uint8_t* qbase = side == 1 ? s.QS() : s.QC();
            float* dbase = side == 1 ? s.ds.data() : s.dc.data();
            for (int slot = 0; slot <= K; ++slot) {
                if (slot < K && g.side[slot] != side) continue;
                quantise(g, src, slot < K ? slot : -1, absval, scale, off, s.tq.data(), s.rowbuf.data());
                const std::size_t idx = static_cast<std::size_t>(set) * (K + 1) + slot;
                layout(g, s.tq.data(), T, qbase + idx * ib, dbase + idx * dsz, s.colden.data(), off);
            }
        }
    }
    return true;
}

// Levels 1.. (after the planes): level l row delta = min of level-0 rows delta .. delta + width[l] - 1
// (mod w) of the same plane, built from width[l] / width[l-1] rows of level l-1.
static void min_levels(const Geometry& g, uint8_t* P) {
    const std::size_t RS = static_cast<std::size_t>(g.sa) * g.LP;
    for (int l = 1; l < g.levels; ++l) {
        const uint8_t* src = P + static_cast<std::size_t>(l - 1) * g.plane_bytes;
        uint8_t* dst = P + static_cast<std::size_t>(l) * g.plane_bytes;
        const int step = g.level_width[l - 1], m = g.level_width[l] / g.level_width[l - 1];
        for (int k = 0; k < g.K; ++k)
            for (int d = 0; d < g.w; ++d) {
                uint8_t* o = dst + (static_cast<std::size_t>(k) * g.w + d) * RS;
                const uint8_t* a = src + (static_cast<std::size_t>(k) * g.w + d) * RS;
                std::memcpy(o, a, RS);
                for (int u = 1; u < m; ++u) {
                    const uint8_t* b = src + (static_cast<std::size_t>(k) * g.w + (d + u * step) % g.w) * RS;
                    for (std::size_t i = 0; i < RS; ++i) o[i] = b[i] < o[i] ? b[i] : o[i];
                }
            }
    }
}

// Repeat lanes t >= na of every level-0 plane row (P[t] = P[t mod na]).
static void duplicate_lanes(const Geometry& g, uint8_t* P) {
    if (!g.dup) return;
    const std::size_t rows = static_cast<std::size_t>(g.K) * g.w * g.sa;
    const int na = g.na, LP = g.LP;
    for (std::size_t r = 0; r < rows; ++r) {
        uint8_t* row = P + r * LP;
        int t = na;
        if (na >= 32)
            for (; t + 32 <= LP; t += 32) std::memcpy(row + t, row + t - na, 32);  // no overlap: na >= 32
        for (; t < LP; ++t) row[t] = row[t - na];
    }
}

struct PlanePtrs {
    const uint8_t* qs;
    const uint8_t* qc;
    const float* ds;
    const float* dc;
};

static PlanePtrs plane_ptrs(const Geometry& g, const Scratch& s, int set, int k) {
    const int K = g.K;
    const std::size_t slot_s = g.side[k] == 1 ? k : K, slot_c = g.side[k] == 2 ? k : K;
    const std::size_t is = static_cast<std::size_t>(set) * (K + 1) + slot_s;
    const std::size_t ic = static_cast<std::size_t>(set) * (K + 1) + slot_c;
    const std::size_t dsz_s = static_cast<std::size_t>(g.c) * g.sa * g.napad;
    const std::size_t dsz_c = static_cast<std::size_t>(g.c) * g.sa * g.tc;
    return {s.QS() + is * g.img_bytes_s, s.QC() + ic * g.img_bytes_c, s.ds.data() + is * dsz_s,
            s.dc.data() + ic * dsz_c};
}

// ---------------------------------------------------------------------------------------------
// Scale planes: D = sum over sets and channels of SAD / max(den, 1), quantised
// ---------------------------------------------------------------------------------------------

#if defined(PN_ISA_AVX512)
// Fast path for one set and one channel: the snapshot blocks of (ph, t0) stay in registers while
// delta runs over all w shifts; G = row groups (<= 8).
template <int G>
static void plane_fast(const Geometry& g, const Scratch& s, int k, uint8_t* P) {
    const int w = g.w, sa = g.sa;
    const std::size_t TS = g.napad, TC = g.tc, LP = g.LP;
    const PlanePtrs pp = plane_ptrs(g, s, 0, k);
    const std::size_t sgs = static_cast<std::size_t>(sa) * TS * 8, cgs = static_cast<std::size_t>(sa) * TC * 8;
    const __m512i idx = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
    const __m512 one = _mm512_set1_ps(1.0f), qsc = _mm512_set1_ps(g.qscale), half = _mm512_set1_ps(0.5f);
    for (int ph = 0; ph < sa; ++ph) {
        for (std::size_t t0 = 0; t0 < TS; t0 += 16) {
            __m512i sv[2 * G];
            const uint8_t* sp = pp.qs + static_cast<std::size_t>(ph) * TS * 8 + t0 * 8;
            for (int gg = 0; gg < G; ++gg) {
                sv[2 * gg] = _mm512_loadu_si512(sp + gg * sgs);
                sv[2 * gg + 1] = _mm512_loadu_si512(sp + gg * sgs + 64);
            }
            const __m512 dS = _mm512_loadu_ps(pp.ds + static_cast<std::size_t>(ph) * TS + t0);
            uint8_t* out = P + (static_cast<std::size_t>(k) * w * sa + ph) * LP + t0;
            int dq = 0, dr = 0;
            for (int delta = 0; delta < w; ++delta) {
                int phj = ph + dr;
                const int carry = phj >= sa ? 1 : 0;
                phj -= carry * sa;
                const std::size_t toff = static_cast<std::size_t>(dq + carry);
                const uint8_t* cp = pp.qc + (static_cast<std::size_t>(phj) * TC + t0 + toff) * 8;
                __m512i a0 = _mm512_sad_epu8(sv[0], _mm512_loadu_si512(cp));
                __m512i a1 = _mm512_sad_epu8(sv[1], _mm512_loadu_si512(cp + 64));
                for (int gg = 1; gg < G; ++gg) {
                    a0 = _mm512_add_epi64(a0, _mm512_sad_epu8(sv[2 * gg], _mm512_loadu_si512(cp + gg * cgs)));
                    a1 = _mm512_add_epi64(a1, _mm512_sad_epu8(sv[2 * gg + 1], _mm512_loadu_si512(cp + gg * cgs + 64)));
                }
                const __m512 num = _mm512_cvtepi32_ps(_mm512_permutex2var_epi32(a0, idx, a1));
                __m512 den = _mm512_add_ps(dS, _mm512_loadu_ps(pp.dc + static_cast<std::size_t>(phj) * TC + t0 + toff));
                den = _mm512_max_ps(den, one);
                const __m512 D = _mm512_div_ps(num, den);
                const __m512i q = _mm512_cvttps_epi32(_mm512_add_ps(_mm512_mul_ps(D, qsc), half));
                _mm_storeu_si128(reinterpret_cast<__m128i*>(out + static_cast<std::size_t>(delta) * sa * LP),
                                 _mm512_cvtepi32_epi8(q));
                if (++dr == sa) {
                    dr = 0;
                    ++dq;
                }
            }
        }
    }
}

static bool planes_fast(const Geometry& g, const Scratch& s, uint8_t* P) {
    if (g.nsets != 1 || g.c != 1 || g.G > 8) return false;
    for (int k = 0; k < g.K; ++k) {
        switch (g.G) {
            case 1: plane_fast<1>(g, s, k, P); break;
            case 2: plane_fast<2>(g, s, k, P); break;
            case 3: plane_fast<3>(g, s, k, P); break;
            case 4: plane_fast<4>(g, s, k, P); break;
            case 5: plane_fast<5>(g, s, k, P); break;
            case 6: plane_fast<6>(g, s, k, P); break;
            case 7: plane_fast<7>(g, s, k, P); break;
            default: plane_fast<8>(g, s, k, P); break;
        }
    }
    return true;
}
#endif

static void planes(const Geometry& g, Scratch& s) {
    const int w = g.w, sa = g.sa, K = g.K, c = g.c, G = g.G;
    const std::size_t TS = g.napad, TC = g.tc, LP = g.LP;
    const float mh = g.nsets == 2 ? 0.5f : 1.0f;
    uint8_t* P = s.P();
#if defined(PN_ISA_AVX512)
    if (planes_fast(g, s, P)) {
        duplicate_lanes(g, P);
        min_levels(g, P);
        return;
    }
#endif
    for (int k = 0; k < K; ++k) {
        PlanePtrs pp[2];
        for (int set = 0; set < g.nsets; ++set) pp[set] = plane_ptrs(g, s, set, k);
        for (int delta = 0; delta < w; ++delta) {
            const int dq = delta / sa, dr = delta % sa;
            for (int ph = 0; ph < sa; ++ph) {
                const int phj = (ph + dr) % sa;
                const std::size_t toff = static_cast<std::size_t>(dq + (ph + dr) / sa);
                uint8_t* out = P + ((static_cast<std::size_t>(k) * w + delta) * sa + ph) * LP;
#if defined(PN_ISA_AVX512)
                const __m512 one = _mm512_set1_ps(1.0f), qsc = _mm512_set1_ps(g.qscale);
                const __m512 half = _mm512_set1_ps(0.5f), vmh = _mm512_set1_ps(mh);
                for (std::size_t t0 = 0; t0 < TS; t0 += 16) {
                    __m512 D = _mm512_setzero_ps();
                    for (int set = 0; set < g.nsets; ++set) {
                        for (int ch = 0; ch < c; ++ch) {
                            __m512i a0 = _mm512_setzero_si512(), a1 = _mm512_setzero_si512();
                            for (int gg = 0; gg < G; ++gg) {
                                const uint8_t* sp =
                                    pp[set].qs + ((static_cast<std::size_t>(ch) * G + gg) * sa + ph) * TS * 8 + t0 * 8;
                                const uint8_t* cp = pp[set].qc +
                                                    ((static_cast<std::size_t>(ch) * G + gg) * sa + phj) * TC * 8 +
                                                    (t0 + toff) * 8;
                                a0 = _mm512_add_epi64(a0, _mm512_sad_epu8(_mm512_loadu_si512(sp),
                                                                          _mm512_loadu_si512(cp)));
                                a1 = _mm512_add_epi64(a1, _mm512_sad_epu8(_mm512_loadu_si512(sp + 64),
                                                                          _mm512_loadu_si512(cp + 64)));
                            }
                            __m512i n32 = _mm512_inserti64x4(_mm512_castsi256_si512(_mm512_cvtepi64_epi32(a0)),
                                                             _mm512_cvtepi64_epi32(a1), 1);
                            __m512 num = _mm512_cvtepi32_ps(n32);
                            __m512 den = _mm512_add_ps(
                                _mm512_loadu_ps(pp[set].ds + (static_cast<std::size_t>(ch) * sa + ph) * TS + t0),
                                _mm512_loadu_ps(pp[set].dc + (static_cast<std::size_t>(ch) * sa + phj) * TC + t0 +
                                                toff));
                            den = _mm512_max_ps(den, one);
                            D = _mm512_add_ps(D, _mm512_div_ps(num, den));
                        }
                    }
                    D = _mm512_mul_ps(D, vmh);
                    __m512i q = _mm512_cvttps_epi32(_mm512_add_ps(_mm512_mul_ps(D, qsc), half));
                    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + t0), _mm512_cvtepi32_epi8(q));
                }
#elif defined(PN_ISA_AVX2)
                const __m256 one = _mm256_set1_ps(1.0f), qsc = _mm256_set1_ps(g.qscale);
                const __m256 half = _mm256_set1_ps(0.5f), vmh = _mm256_set1_ps(mh);
                const __m256i pick = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
                for (std::size_t t0 = 0; t0 < TS; t0 += 8) {
                    __m256 D = _mm256_setzero_ps();
                    for (int set = 0; set < g.nsets; ++set) {
                        for (int ch = 0; ch < c; ++ch) {
                            __m256i a0 = _mm256_setzero_si256(), a1 = _mm256_setzero_si256();
                            for (int gg = 0; gg < G; ++gg) {
                                const uint8_t* sp =
                                    pp[set].qs + ((static_cast<std::size_t>(ch) * G + gg) * sa + ph) * TS * 8 + t0 * 8;
                                const uint8_t* cp = pp[set].qc +
                                                    ((static_cast<std::size_t>(ch) * G + gg) * sa + phj) * TC * 8 +
                                                    (t0 + toff) * 8;
                                a0 = _mm256_add_epi64(
                                    a0, _mm256_sad_epu8(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(sp)),
                                                        _mm256_loadu_si256(reinterpret_cast<const __m256i*>(cp))));
                                a1 = _mm256_add_epi64(
                                    a1,
                                    _mm256_sad_epu8(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(sp + 32)),
                                                    _mm256_loadu_si256(reinterpret_cast<const __m256i*>(cp + 32))));
                            }
                            __m128i l0 = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(a0, pick));
                            __m128i l1 = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(a1, pick));
                            __m256 num = _mm256_cvtepi32_ps(_mm256_inserti128_si256(_mm256_castsi128_si256(l0), l1, 1));
                            __m256 den = _mm256_add_ps(
                                _mm256_loadu_ps(pp[set].ds + (static_cast<std::size_t>(ch) * sa + ph) * TS + t0),
                                _mm256_loadu_ps(pp[set].dc + (static_cast<std::size_t>(ch) * sa + phj) * TC + t0 +
                                                toff));
                            den = _mm256_max_ps(den, one);
                            D = _mm256_add_ps(D, _mm256_div_ps(num, den));
                        }
                    }
                    D = _mm256_mul_ps(D, vmh);
                    __m256i q = _mm256_cvttps_epi32(_mm256_add_ps(_mm256_mul_ps(D, qsc), half));
                    __m128i p16 = _mm_packus_epi32(_mm256_castsi256_si128(q), _mm256_extracti128_si256(q, 1));
                    _mm_storel_epi64(reinterpret_cast<__m128i*>(out + t0), _mm_packus_epi16(p16, p16));
                }
#else
                for (std::size_t t = 0; t < TS; ++t) {
                    float D = 0.0f;
                    for (int set = 0; set < g.nsets; ++set) {
                        for (int ch = 0; ch < c; ++ch) {
                            uint32_t num = 0;
                            for (int gg = 0; gg < G; ++gg) {
                                const uint8_t* sp =
                                    pp[set].qs + ((static_cast<std::size_t>(ch) * G + gg) * sa + ph) * TS * 8 + t * 8;
                                const uint8_t* cp = pp[set].qc +
                                                    ((static_cast<std::size_t>(ch) * G + gg) * sa + phj) * TC * 8 +
                                                    (t + toff) * 8;
                                for (int b = 0; b < 8; ++b) {
                                    int d = static_cast<int>(sp[b]) - static_cast<int>(cp[b]);
                                    num += static_cast<uint32_t>(d < 0 ? -d : d);
                                }
                            }
                            float den = pp[set].ds[(static_cast<std::size_t>(ch) * sa + ph) * TS + t] +
                                        pp[set].dc[(static_cast<std::size_t>(ch) * sa + phj) * TC + t + toff];
                            den = den < 1.0f ? 1.0f : den;
                            D = D + static_cast<float>(static_cast<int32_t>(num)) / den;
                        }
                    }
                    D = D * mh;
                    out[t] = static_cast<uint8_t>(static_cast<int32_t>(D * g.qscale + 0.5f));
                }
#endif
            }
        }
    }
    duplicate_lanes(g, P);
    min_levels(g, P);
}

// ---------------------------------------------------------------------------------------------
// Search over all alpha lanes for one shift p
// ---------------------------------------------------------------------------------------------

#if defined(PN_ISA_AVX512)
template <int NU>
static void search_chunk(const Geometry& g, const Runs& r, const uint8_t* P, int p, int lane0, uint16_t* out) {
    constexpr int NZ = NU / 2;
    constexpr bool HY = (NU % 2) != 0;
    // entry e of shift p reads row offset ro[ei[e]] (see Runs::row_off)
    const int32_t* ei = r.c_idx.data();
    const std::ptrdiff_t* ro = r.row_off.data() + (g.w - p);
    __m512i acc[NU];
    for (int u = 0; u < NU; ++u) acc[u] = _mm512_setzero_si512();
    const __m512i initz = _mm512_set1_epi8(static_cast<char>(g.qmax));
    const __m256i inity = _mm256_set1_epi8(static_cast<char>(g.qmax));
    // x in phase-major order: consecutive x share most rows and cache lines (lanes shift by one byte)
    for (int xi = 0; xi < g.w; ++xi) {
        const int x = (xi % g.na) * g.sa + xi / g.na;
        if (r.c_off[x] == r.c_off[x + 1]) continue;  // empty template column contributes 0
        __m512i mz[NZ > 0 ? NZ : 1];
        for (int z = 0; z < (NZ > 0 ? NZ : 1); ++z) mz[z] = initz;
        __m256i my = inity;
        const uint8_t* xb = P + static_cast<std::ptrdiff_t>(x % g.sa) * g.LP + x / g.sa + lane0;
        for (int e = r.c_off[x]; e < r.c_off[x + 1]; ++e) {
            const uint8_t* ptr = xb + ro[ei[e]];
            for (int z = 0; z < NZ; ++z) mz[z] = _mm512_min_epu8(mz[z], _mm512_loadu_si512(ptr + 64 * z));
            if (HY) my = _mm256_min_epu8(my, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ptr + 64 * NZ)));
        }
        for (int z = 0; z < NZ; ++z) {
            acc[2 * z] = _mm512_add_epi16(acc[2 * z], _mm512_cvtepu8_epi16(_mm512_castsi512_si256(mz[z])));
            acc[2 * z + 1] =
                _mm512_add_epi16(acc[2 * z + 1], _mm512_cvtepu8_epi16(_mm512_extracti64x4_epi64(mz[z], 1)));
        }
        if (HY) acc[NU - 1] = _mm512_add_epi16(acc[NU - 1], _mm512_cvtepu8_epi16(my));
    }
    for (int u = 0; u < NU; ++u) _mm512_storeu_si512(out + lane0 + 32 * u, acc[u]);
}
#elif defined(PN_ISA_AVX2)
template <int NU>
static void search_chunk(const Geometry& g, const Runs& r, const uint8_t* P, int p, int lane0, uint16_t* out) {
    // entry e of shift p reads row offset ro[ei[e]] (see Runs::row_off)
    const int32_t* ei = r.c_idx.data();
    const std::ptrdiff_t* ro = r.row_off.data() + (g.w - p);
    __m256i acc[2 * NU];
    for (int u = 0; u < 2 * NU; ++u) acc[u] = _mm256_setzero_si256();
    const __m256i init = _mm256_set1_epi8(static_cast<char>(g.qmax));
    // x in phase-major order: consecutive x share most rows and cache lines (lanes shift by one byte)
    for (int xi = 0; xi < g.w; ++xi) {
        const int x = (xi % g.na) * g.sa + xi / g.na;
        if (r.c_off[x] == r.c_off[x + 1]) continue;  // empty template column contributes 0
        __m256i m[NU];
        for (int u = 0; u < NU; ++u) m[u] = init;
        const uint8_t* xb = P + static_cast<std::ptrdiff_t>(x % g.sa) * g.LP + x / g.sa + lane0;
        for (int e = r.c_off[x]; e < r.c_off[x + 1]; ++e) {
            const uint8_t* ptr = xb + ro[ei[e]];
            for (int u = 0; u < NU; ++u)
                m[u] = _mm256_min_epu8(m[u], _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ptr + 32 * u)));
        }
        for (int u = 0; u < NU; ++u) {
            acc[2 * u] = _mm256_add_epi16(acc[2 * u], _mm256_cvtepu8_epi16(_mm256_castsi256_si128(m[u])));
            acc[2 * u + 1] = _mm256_add_epi16(acc[2 * u + 1], _mm256_cvtepu8_epi16(_mm256_extracti128_si256(m[u], 1)));
        }
    }
    for (int u = 0; u < 2 * NU; ++u)
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + lane0 + 16 * u), acc[u]);
}
#else
template <int NU>
static void search_chunk(const Geometry& g, const Runs& r, const uint8_t* P, int p, int lane0, uint16_t* out) {
    constexpr int NL = 32 * NU;
    // entry e of shift p reads row offset ro[ei[e]] (see Runs::row_off)
    const int32_t* ei = r.c_idx.data();
    const std::ptrdiff_t* ro = r.row_off.data() + (g.w - p);
    uint16_t acc[NL] = {};
    uint8_t m[NL];
    // x in phase-major order: consecutive x share most rows and cache lines (lanes shift by one byte)
    for (int xi = 0; xi < g.w; ++xi) {
        const int x = (xi % g.na) * g.sa + xi / g.na;
        if (r.c_off[x] == r.c_off[x + 1]) continue;  // empty template column contributes 0
        std::memset(m, g.qmax, NL);
        const uint8_t* xb = P + static_cast<std::ptrdiff_t>(x % g.sa) * g.LP + x / g.sa + lane0;
        for (int e = r.c_off[x]; e < r.c_off[x + 1]; ++e) {
            const uint8_t* ptr = xb + ro[ei[e]];
            for (int l = 0; l < NL; ++l) m[l] = ptr[l] < m[l] ? ptr[l] : m[l];
        }
        for (int l = 0; l < NL; ++l) acc[l] = static_cast<uint16_t>(acc[l] + m[l]);
    }
    std::memcpy(out + lane0, acc, sizeof(acc));
}
#endif

static void search_p(const Geometry& g, const Runs& r, const uint8_t* P, int p, uint16_t* out) {
    const int U = (g.na + 31) / 32;
    for (int u0 = 0; u0 < U; u0 += 4) {
        const int nu = std::min(4, U - u0);
        const int lane0 = 32 * u0;
        switch (nu) {
            case 1: search_chunk<1>(g, r, P, p, lane0, out); break;
            case 2: search_chunk<2>(g, r, P, p, lane0, out); break;
            case 3: search_chunk<3>(g, r, P, p, lane0, out); break;
            default: search_chunk<4>(g, r, P, p, lane0, out); break;
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Compass sums
// ---------------------------------------------------------------------------------------------

static void compass(const Geometry& g, const uint8_t* P, uint32_t* out) {
    const int w = g.w, sa = g.sa, na = g.na, K = g.K;
    const std::size_t LP = g.LP;
    uint8_t m[1024];  // na <= w; rows longer than 1024 lanes are processed in pieces
    for (int psi = 0; psi < w; ++psi) {
        const int delta = (w - psi) % w;
        uint32_t sum = 0;
        for (int ph = 0; ph < sa; ++ph) {
            for (int t0 = 0; t0 < na; t0 += 1024) {
                const int nl = std::min(1024, na - t0);
                const uint8_t* row0 = P + ((static_cast<std::size_t>(delta)) * sa + ph) * LP + t0;
                std::memcpy(m, row0, nl);
                for (int k = 1; k < K; ++k) {
                    const uint8_t* row = P + ((static_cast<std::size_t>(k) * w + delta) * sa + ph) * LP + t0;
                    for (int l = 0; l < nl; ++l) m[l] = row[l] < m[l] ? row[l] : m[l];
                }
                for (int l = 0; l < nl; ++l) sum += m[l];
            }
        }
        out[psi] = sum;
    }
}

}  // namespace PN_NS
}  // namespace pn
