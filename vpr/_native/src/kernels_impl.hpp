// The algorithms of the native kernels, written once and templated on the vector traits V of an ISA
// (simd_scalar.hpp states the traits' contract; simd_avx2.hpp, simd_avx512.hpp implement it).
// kernels_scalar.cpp, kernels_avx2.cpp and kernels_avx512.cpp each include one traits header and this
// file, compiled with that ISA's flags, and export the Ops table of kernel_ops<V>(). Everything here
// lives in an anonymous namespace, so the per-ISA copies never meet at link time.
// The portable parts (statistics, magnification, quantisation, min levels, compass sums) are plain
// C++; -ffp-contract=off and a fixed operation order keep every float result bit-identical across the
// builds, and the traits' float operations are IEEE single operations in the same order.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <utility>

#include "kernels.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>  // the baseline x86-64 ISA: the 8 x 8 byte transpose of every build
#endif

namespace pn {
namespace {

// ---------------------------------------------------------------------------------------------
// Statistics and quantisation of one image
// ---------------------------------------------------------------------------------------------

// Inputs derived from 8-bit images are integer multiples of 1/255 (or of 1). On such a grid the
// quantisation maps one grid step to one quantum (lossless up to 127 or 255 steps), which avoids the
// systematic rounding distortion of a scale 127 / max that is not commensurate with the grid.
ImageStats image_stats(const Geometry& g, const float* img) {
    const std::size_t n = static_cast<std::size_t>(g.h) * g.w * g.c;
    ImageStats st;
    float mx = 0.0f, mn = 0.0f;
    bool finite = true;
    for (std::size_t i = 0; i < n; ++i) {
        const float a = img[i];
        finite &= std::isfinite(a);
        mx = std::max(mx, std::fabs(a));
        mn = std::min(mn, a);
    }
    st.finite = finite;
    st.max_abs = mx;
    st.min = mn;
    if (!finite) return st;
    // off-grid flags: distance to the nearest multiple of 1 / of 1/255 above tol (float32 k / 255
    // differences stay within ~2e-5 steps); blocks of 256 so that the inner loop vectorises and
    // off-grid inputs stop early
    const float tol = 1e-4f;
    bool off1 = false, off255 = false;
    for (std::size_t i0 = 0; i0 < n && !(off1 && off255); i0 += 256) {
        const std::size_t i1 = std::min(n, i0 + 256);
        int o1 = 0, o255 = 0;
        for (std::size_t i = i0; i < i1; ++i) {
            const float v = img[i], t = v * 255.0f;
            o1 |= std::fabs(v - std::nearbyint(v)) > tol ? 1 : 0;
            o255 |= std::fabs(t - std::nearbyint(t)) > tol ? 1 : 0;
        }
        off1 |= o1 != 0;
        off255 |= o255 != 0;
    }
    st.off_int = off1;
    st.off_255 = off255;
    // saturation counts for both grids (only a grid the image lies on can be chosen)
    for (int gi = 0; gi < 2; ++gi) {
        if (gi == 0 ? off1 : off255) continue;
        const double step = gi == 0 ? 1.0 : 1.0 / 255.0;
        const float t127 = static_cast<float>(127.5 * step), t255 = static_cast<float>(255.5 * step);
        std::size_t o127 = 0, o255 = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const float x = std::fabs(img[i]);
            o127 += x > t127 ? 1 : 0;
            o255 += x > t255 ? 1 : 0;
        }
        st.over127[gi] = o127;
        st.over255[gi] = o255;
    }
    return st;
}

// Quantise one (optionally magnified) float image [h, w, c] into row-major bytes
// rows[r * RW + cj] (RW = w * c rounded up to 8; rows h..8G-1 and the row tails hold the offset):
// q = trunc((|v| or v) * scale + off + 0.5), clamped to [0, 255]. Magnified rows are
// v = src[row0] * (1 - f) + src[row0 + 1] * f (float32, fixed order). float arithmetic when the scale
// is representable in float, double otherwise (tiny or huge inputs).
void quantise_rows(const Geometry& g, const float* src, int k, const SetQuant& q, uint8_t* rows, float* row_f) {
    const int h = g.h, rows_padded = g.row_groups * 8;
    const std::size_t rw = static_cast<std::size_t>(g.w) * g.c, RW = (rw + 7) / 8 * 8;
    const double scale = q.scale;
    const int off = q.offset;
    const bool absval = q.absval;
    const bool use_float = scale == 0.0 || (scale > 1e-30 && scale < 1e30);
    const float sf = static_cast<float>(scale), of = static_cast<float>(off) + 0.5f;
    for (int r = 0; r < h; ++r) {
        const float* v = row_f;
        if (k >= 0) {
            const std::size_t kr = static_cast<std::size_t>(k) * h + r;
            const float f = g.frac[kr], f1 = 1.0f - f;
            const float* a = src + g.row0[kr] * rw;
            const float* b = a + rw;
            for (std::size_t j = 0; j < rw; ++j) row_f[j] = a[j] * f1 + b[j] * f;
        } else {
            v = src + r * rw;
        }
        uint8_t* out = rows + r * RW;
        if (use_float) {
            for (std::size_t j = 0; j < rw; ++j) {
                int qi = static_cast<int>((absval ? std::fabs(v[j]) : v[j]) * sf + of);
                out[j] = static_cast<uint8_t>(qi < 0 ? 0 : (qi > 255 ? 255 : qi));
            }
        } else {
            for (std::size_t j = 0; j < rw; ++j) {
                const double x = absval ? std::fabs(static_cast<double>(v[j])) : static_cast<double>(v[j]);
                int qi = static_cast<int>(x * scale + (off + 0.5));
                out[j] = static_cast<uint8_t>(qi < 0 ? 0 : (qi > 255 ? 255 : qi));
            }
        }
        std::memset(out + rw, off, RW - rw);
    }
    std::memset(rows + h * RW, off, (rows_padded - h) * RW);
}

// 8 x 8 byte transpose: rows[i * RW + l] (i, l < 8) -> col[l] = the 8 bytes of column l (row 0 first);
// sums[l] = sum_i |byte - off|.
inline void transpose8(const uint8_t* rows, std::size_t RW, int off, uint64_t* col, uint32_t* sums) {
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

// Column-major, decimated, row-group layout (kernels.hpp) plus per-column denominators.
void layout(const Geometry& g, const uint8_t* rows, int blocks, uint8_t* dst, float* den, uint32_t* col_den,
            int off) {
    const int w = g.w, c = g.c, sa = g.alpha_step, G = g.row_groups, na = g.n_lanes;
    const std::size_t rw = static_cast<std::size_t>(w) * c, RW = (rw + 7) / 8 * 8;
    std::fill(col_den, col_den + rw, 0u);
    uint64_t col[8];
    uint32_t sums[8];
    for (int grp = 0; grp < G; ++grp) {
        const uint8_t* rg = rows + static_cast<std::size_t>(grp) * 8 * RW;
        for (std::size_t cj0 = 0; cj0 < rw; cj0 += 8) {
            transpose8(rg + cj0, RW, off, col, sums);
            const std::size_t nl = std::min<std::size_t>(8, rw - cj0);
            for (std::size_t l = 0; l < nl; ++l) {
                const std::size_t cj = cj0 + l;
                const int j = static_cast<int>(cj / c), ch = static_cast<int>(cj % c);
                const std::size_t o = ((static_cast<std::size_t>(ch) * G + grp) * sa + j % sa) * blocks * 8 +
                                      static_cast<std::size_t>(j / sa) * 8;
                std::memcpy(dst + o, col + l, 8);
                col_den[static_cast<std::size_t>(ch) * w + j] += sums[l];
            }
        }
    }
    // wrapped blocks t >= na repeat block t mod na
    for (int ch = 0; ch < c; ++ch)
        for (int ph = 0; ph < sa; ++ph) {
            for (int grp = 0; grp < G; ++grp) {
                uint8_t* row = dst + ((static_cast<std::size_t>(ch) * G + grp) * sa + ph) * blocks * 8;
                for (int t = na; t < blocks; t += na)
                    std::memcpy(row + static_cast<std::size_t>(t) * 8, row,
                                static_cast<std::size_t>(std::min(na, blocks - t)) * 8);
            }
            float* dr = den + (static_cast<std::size_t>(ch) * sa + ph) * blocks;
            const uint32_t* cd = col_den + static_cast<std::size_t>(ch) * w;
            for (int t = 0; t < na; ++t) dr[t] = static_cast<float>(cd[ph + sa * t]);
            for (int t = na; t < blocks; ++t) dr[t] = dr[t - na];
        }
}

void quantise_side(const Geometry& g, const float* img, const PairQuant& q, Scratch& work, SideImages& out) {
    const int K = g.n_planes;
    const int blocks = out.side == kSnapshotSide ? g.snap_blocks : g.cur_blocks;
    for (int set = 0; set < g.n_sets; ++set)
        for (int slot = 0; slot <= K; ++slot) {
            if (slot < K && g.side[slot] != out.side) continue;
            quantise_rows(g, img, slot < K ? slot : -1, q.set[set], work.rows_q.data(), work.row_f.data());
            layout(g, work.rows_q.data(), blocks, out.slot_image(g, set, slot), out.slot_den(g, set, slot),
                   work.col_den.data(), q.set[set].offset);
        }
    out.quant = q;
}

// ---------------------------------------------------------------------------------------------
// Scale planes: D = sum over sets and channels of SAD / max(den, 1), quantised
// ---------------------------------------------------------------------------------------------

// Level-0 rows of plane k for phase ph and the column block t0 .. t0 + V::kCols - 1, all w shifts
// delta. The snapshot block stays fixed while delta runs; with one set and one channel (ONE) and
// G = row groups known at compile time (G > 0) it is held in registers.
template <class V, int G, bool ONE>
void plane_block(const Geometry& g, const SideImages& snap, const SideImages& cur, int k, int ph, int t0,
                 uint8_t* P) {
    const int w = g.w, sa = g.alpha_step, c = g.c, groups = G > 0 ? G : g.row_groups;
    const std::size_t TS = g.snap_blocks, TC = g.cur_blocks, LP = g.plane_row_bytes;
    const std::size_t snap_group = static_cast<std::size_t>(sa) * TS * 8, cur_group = static_cast<std::size_t>(sa) * TC * 8;
    const typename V::F one = V::set1_f(1.0f), qsc = V::set1_f(g.qscale), half = V::set1_f(0.5f);
    const typename V::F mean_half = V::set1_f(0.5f);
    const uint8_t* sq[2];
    const uint8_t* cq[2];
    const float* sd[2];
    const float* cd[2];
    for (int set = 0; set < g.n_sets; ++set) {
        sq[set] = snap.image(g, set, k);
        cq[set] = cur.image(g, set, k);
        sd[set] = snap.denominators(g, set, k);
        cd[set] = cur.denominators(g, set, k);
    }
    typename V::Block held[G > 0 && ONE ? G : 1];
    typename V::F held_den = V::set1_f(0.0f);
    if constexpr (G > 0 && ONE) {
        const uint8_t* sp = sq[0] + static_cast<std::size_t>(ph) * TS * 8 + static_cast<std::size_t>(t0) * 8;
        for (int grp = 0; grp < G; ++grp) held[grp] = V::load_block(sp + grp * snap_group);
        held_den = V::load_f(sd[0] + static_cast<std::size_t>(ph) * TS + t0);
    }
    uint8_t* out = P + (static_cast<std::size_t>(k) * w * sa + ph) * LP + t0;
    int dq = 0, dr = 0;
    for (int delta = 0; delta < w; ++delta) {
        int phj = ph + dr;
        const int carry = phj >= sa ? 1 : 0;
        phj -= carry * sa;
        const std::size_t tc = static_cast<std::size_t>(t0 + dq + carry);
        typename V::F D;
        if constexpr (G > 0 && ONE) {
            const uint8_t* cp = cq[0] + (static_cast<std::size_t>(phj) * TC + tc) * 8;
            typename V::Sums num = V::sad(held[0], V::load_block(cp));
            for (int grp = 1; grp < G; ++grp) num = V::add(num, V::sad(held[grp], V::load_block(cp + grp * cur_group)));
            const typename V::F den = V::max_f(V::add_f(held_den, V::load_f(cd[0] + static_cast<std::size_t>(phj) * TC + tc)), one);
            D = V::div_f(V::to_float(num), den);
        } else {
            D = V::set1_f(0.0f);
            for (int set = 0; set < g.n_sets; ++set)
                for (int ch = 0; ch < c; ++ch) {
                    const std::size_t chan = static_cast<std::size_t>(ch) * groups;
                    const uint8_t* sp = sq[set] + ((chan * sa + ph) * TS + t0) * 8;
                    const uint8_t* cp = cq[set] + ((chan * sa + phj) * TC + tc) * 8;
                    typename V::Sums num = V::sad(V::load_block(sp), V::load_block(cp));
                    for (int grp = 1; grp < groups; ++grp)
                        num = V::add(num, V::sad(V::load_block(sp + grp * snap_group), V::load_block(cp + grp * cur_group)));
                    const typename V::F den = V::max_f(
                        V::add_f(V::load_f(sd[set] + (static_cast<std::size_t>(ch) * sa + ph) * TS + t0),
                                 V::load_f(cd[set] + (static_cast<std::size_t>(ch) * sa + phj) * TC + tc)),
                        one);
                    D = V::add_f(D, V::div_f(V::to_float(num), den));
                }
            if (g.n_sets == 2) D = V::mul_f(D, mean_half);  // the mean of the two sets' distances
        }
        V::store_q(out + static_cast<std::size_t>(delta) * sa * LP, V::add_f(V::mul_f(D, qsc), half));
        if (++dr == sa) {
            dr = 0;
            ++dq;
        }
    }
}

template <class V, int G, bool ONE>
void plane_blocks(const Geometry& g, const SideImages& snap, const SideImages& cur, uint8_t* P) {
    for (int k = 0; k < g.n_planes; ++k)
        for (int ph = 0; ph < g.alpha_step; ++ph)
            for (int t0 = 0; t0 < g.snap_blocks; t0 += V::kCols) plane_block<V, G, ONE>(g, snap, cur, k, ph, t0, P);
}

// Levels 1.. (after the planes): level l row delta = min of level-0 rows delta .. delta + width[l] - 1
// (mod w) of the same plane, built from width[l] / width[l-1] rows of level l-1.
void min_levels(const Geometry& g, uint8_t* P) {
    const std::size_t RS = static_cast<std::size_t>(g.alpha_step) * g.plane_row_bytes;
    for (int l = 1; l < g.levels; ++l) {
        const uint8_t* src = P + static_cast<std::size_t>(l - 1) * g.plane_bytes;
        uint8_t* dst = P + static_cast<std::size_t>(l) * g.plane_bytes;
        const int step = g.level_width[l - 1], m = g.level_width[l] / g.level_width[l - 1];
        for (int k = 0; k < g.n_planes; ++k)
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

// Repeat lanes t >= n_lanes of every level-0 plane row (P[t] = P[t mod n_lanes]).
void duplicate_lanes(const Geometry& g, uint8_t* P) {
    if (!g.search_layout) return;
    const std::size_t rows = static_cast<std::size_t>(g.n_planes) * g.w * g.alpha_step;
    const int na = g.n_lanes, LP = g.plane_row_bytes;
    for (std::size_t r = 0; r < rows; ++r) {
        uint8_t* row = P + r * LP;
        int t = na;
        if (na >= 32)
            for (; t + 32 <= LP; t += 32) std::memcpy(row + t, row + t - na, 32);  // no overlap: na >= 32
        for (; t < LP; ++t) row[t] = row[t - na];
    }
}

template <class V>
void planes(const Geometry& g, const SideImages& snap, const SideImages& cur, Scratch& s) {
    uint8_t* P = s.P();
    const bool one = g.n_sets == 1 && g.c == 1;
    if (!one) {
        plane_blocks<V, 0, false>(g, snap, cur, P);
    } else {
        switch (g.row_groups) {
            case 1: plane_blocks<V, 1, true>(g, snap, cur, P); break;
            case 2: plane_blocks<V, 2, true>(g, snap, cur, P); break;
            case 3: plane_blocks<V, 3, true>(g, snap, cur, P); break;
            case 4: plane_blocks<V, 4, true>(g, snap, cur, P); break;
            case 5: plane_blocks<V, 5, true>(g, snap, cur, P); break;
            case 6: plane_blocks<V, 6, true>(g, snap, cur, P); break;
            case 7: plane_blocks<V, 7, true>(g, snap, cur, P); break;
            case 8: plane_blocks<V, 8, true>(g, snap, cur, P); break;
            default: plane_blocks<V, 0, false>(g, snap, cur, P); break;
        }
    }
    duplicate_lanes(g, P);
    min_levels(g, P);
}

// The planes of the swapped pair (current, snapshot) from the planes src of (snapshot, current):
// with mirrored tables (Geometry::mirrored) plane k of the swapped pair is plane K-1-k transposed,
// D'_k(i, i + delta) = D_{K-1-k}(i + delta, i), bit for bit (same quantisation, |a - b| and den_a + den_b
// are symmetric). Row (k, delta, phase ph) of the result is row (K-1-k, -delta) of src read from
// column i + delta, i.e. from phase (ph + delta) mod alpha_step and lane offset (ph + delta) / alpha_step.
void swapped_planes(const Geometry& g, const uint8_t* src, Scratch& s) {
    const int w = g.w, sa = g.alpha_step, na = g.n_lanes, K = g.n_planes;
    const std::size_t LP = g.plane_row_bytes;
    uint8_t* P = s.P();
    for (int k = 0; k < K; ++k)
        for (int delta = 0; delta < w; ++delta) {
            const int sd = (w - delta) % w;
            for (int ph = 0; ph < sa; ++ph) {
                const int q = ph + delta, sph = q % sa, off = (q / sa) % na;
                const uint8_t* from = src + ((static_cast<std::size_t>(K - 1 - k) * w + sd) * sa + sph) * LP;
                uint8_t* to = P + ((static_cast<std::size_t>(k) * w + delta) * sa + ph) * LP;
                std::memcpy(to, from + off, static_cast<std::size_t>(na - off));
                std::memcpy(to + (na - off), from, static_cast<std::size_t>(off));
            }
        }
    duplicate_lanes(g, P);
    min_levels(g, P);
}

// ---------------------------------------------------------------------------------------------
// Search: scores of consecutive alpha lanes for one shift
// ---------------------------------------------------------------------------------------------

// NU units of 32 lanes from lane0: as many wide vectors as fit, then one narrow (32-lane) vector;
// adds the column offsets x of positions xi0 .. xi1 - 1 of the phase-major order to out[lane].
template <class V, int NU>
void search_chunk(const Geometry& g, const Covers& cv, const uint8_t* P, int p, int residue, int lane0, int xi0,
                  int xi1, uint16_t* out) {
    constexpr int NW = NU * 32 / V::kWide;
    constexpr bool NARROW = NU * 32 % V::kWide != 0;
    // cover e of shift p: row (first - p) mod w (see Covers)
    const int32_t* offset = cv.offset.data();
    const ShiftRows rows(g, cv, p);
    const uint16_t* wrap = rows.wrap;
    const std::ptrdiff_t back = rows.back, ahead = rows.ahead;
    const int sa = g.alpha_step;
    const uint8_t qmax = static_cast<uint8_t>(g.qmax);
    typename V::WideAcc acc[NW > 0 ? NW : 1];
    for (int z = 0; z < NW; ++z) acc[z] = V::load_wide_acc(out + lane0 + V::kWide * z);
    typename V::NarrowAcc acc_n = V::zero_narrow_acc();
    if constexpr (NARROW) acc_n = V::load_narrow_acc(out + lane0 + V::kWide * NW);
    // x in phase-major order: consecutive x share most rows and cache lines (lanes shift by one byte)
    for (int xi = xi0; xi < xi1; ++xi) {
        const int x = (xi % g.n_lanes) * sa + xi / g.n_lanes;
        if (cv.empty_column(x)) continue;  // an empty template column contributes 0
        typename V::Wide m[NW > 0 ? NW : 1];
        for (auto& v : m) v = V::fill_wide(qmax);
        typename V::Narrow m_n = V::fill_narrow(qmax);
        const int col = x + residue;  // snapshot column of lane 0 is col (mod w)
        const uint8_t* xb = P + static_cast<std::ptrdiff_t>(col % sa) * g.plane_row_bytes + col / sa + lane0;
        const int e0 = cv.begin[x], e1 = cv.begin[x + 1], ew = e0 + wrap[x];
        auto reads = [&](const uint8_t* base, int from, int to) {
            for (int e = from; e < to; ++e) {
                const uint8_t* ptr = base + offset[e];
                for (int z = 0; z < NW; ++z) m[z] = V::min_wide(m[z], V::load_wide(ptr + V::kWide * z));
                if constexpr (NARROW) m_n = V::min_narrow(m_n, V::load_narrow(ptr + V::kWide * NW));
            }
        };
        reads(xb + ahead, e0, ew);  // rows first - p + w
        reads(xb + back, ew, e1);   // rows first - p
        for (int z = 0; z < NW; ++z) V::widen_add_wide(acc[z], m[z]);
        if constexpr (NARROW) V::widen_add_narrow(acc_n, m_n);
    }
    for (int z = 0; z < NW; ++z) V::store_wide_acc(out + lane0 + V::kWide * z, acc[z]);
    if constexpr (NARROW) V::store_narrow_acc(out + lane0 + V::kWide * NW, acc_n);
}

// search_chunk for two shifts pa < pb at once: each cover's offset is loaded once for both. Covers of
// x wrap for the first wrap[p * w + x] positions, a count that grows with p, so the cover range splits
// into three runs with fixed row bases (both wrap, only pb wraps, neither). (Written out for two:
// a loop over an array of shifts kept them out of registers and was slower than one at a time.)
template <class V, int NU>
void search_chunk2(const Geometry& g, const Covers& cv, const uint8_t* P, int pa, int pb, int xi0, int xi1,
                   uint16_t* out_a, uint16_t* out_b) {
    constexpr int NW = NU * 32 / V::kWide;
    constexpr bool NARROW = NU * 32 % V::kWide != 0;
    constexpr int NWA = NW > 0 ? NW : 1;
    if (pa > pb) {
        std::swap(pa, pb);
        std::swap(out_a, out_b);
    }
    const int32_t* offset = cv.offset.data();
    const ShiftRows rows_a(g, cv, pa), rows_b(g, cv, pb);
    const uint16_t *wrap_a = rows_a.wrap, *wrap_b = rows_b.wrap;
    const std::ptrdiff_t back_a = rows_a.back, ahead_a = rows_a.ahead, back_b = rows_b.back, ahead_b = rows_b.ahead;
    const int sa = g.alpha_step;
    const uint8_t qmax = static_cast<uint8_t>(g.qmax);
    typename V::WideAcc acc_a[NWA], acc_b[NWA];
    typename V::NarrowAcc accn_a = V::zero_narrow_acc(), accn_b = V::zero_narrow_acc();
    for (int z = 0; z < NW; ++z) {
        acc_a[z] = V::load_wide_acc(out_a + V::kWide * z);
        acc_b[z] = V::load_wide_acc(out_b + V::kWide * z);
    }
    if constexpr (NARROW) {
        accn_a = V::load_narrow_acc(out_a + V::kWide * NW);
        accn_b = V::load_narrow_acc(out_b + V::kWide * NW);
    }
    for (int xi = xi0; xi < xi1; ++xi) {
        const int x = (xi % g.n_lanes) * sa + xi / g.n_lanes;
        if (cv.empty_column(x)) continue;
        typename V::Wide m_a[NWA], m_b[NWA];
        for (int z = 0; z < NWA; ++z) m_a[z] = m_b[z] = V::fill_wide(qmax);
        typename V::Narrow mn_a = V::fill_narrow(qmax), mn_b = V::fill_narrow(qmax);
        const uint8_t* xb = P + static_cast<std::ptrdiff_t>(x % sa) * g.plane_row_bytes + x / sa;
        const int e0 = cv.begin[x], e1 = cv.begin[x + 1], ea = e0 + wrap_a[x], eb = e0 + wrap_b[x];
        auto reads = [&](const uint8_t* base_a, const uint8_t* base_b, int from, int to) {
            for (int e = from; e < to; ++e) {
                const std::ptrdiff_t off = offset[e];
                const uint8_t* qa = base_a + off;
                const uint8_t* qb = base_b + off;
                for (int z = 0; z < NW; ++z) {
                    m_a[z] = V::min_wide(m_a[z], V::load_wide(qa + V::kWide * z));
                    m_b[z] = V::min_wide(m_b[z], V::load_wide(qb + V::kWide * z));
                }
                if constexpr (NARROW) {
                    mn_a = V::min_narrow(mn_a, V::load_narrow(qa + V::kWide * NW));
                    mn_b = V::min_narrow(mn_b, V::load_narrow(qb + V::kWide * NW));
                }
            }
        };
        reads(xb + ahead_a, xb + ahead_b, e0, ea);
        reads(xb + back_a, xb + ahead_b, ea, eb);
        reads(xb + back_a, xb + back_b, eb, e1);
        for (int z = 0; z < NW; ++z) {
            V::widen_add_wide(acc_a[z], m_a[z]);
            V::widen_add_wide(acc_b[z], m_b[z]);
        }
        if constexpr (NARROW) {
            V::widen_add_narrow(accn_a, mn_a);
            V::widen_add_narrow(accn_b, mn_b);
        }
    }
    for (int z = 0; z < NW; ++z) {
        V::store_wide_acc(out_a + V::kWide * z, acc_a[z]);
        V::store_wide_acc(out_b + V::kWide * z, acc_b[z]);
    }
    if constexpr (NARROW) {
        V::store_narrow_acc(out_a + V::kWide * NW, accn_a);
        V::store_narrow_acc(out_b + V::kWide * NW, accn_b);
    }
}

// Coarse search: uint16 scores of all alpha lanes of n shifts, out[s * stride + lane] (stride = lanes
// rounded up to 32). The columns are taken in blocks of kSearchBlock positions (of the phase-major
// order) and every shift is searched per block, so a block's plane rows stay in the cache across the
// shifts (288x47, 96x96, AVX-512, CPU time of the search: no blocks 0.69 ms, blocks of 24 0.63, of 8
// 0.61, of 2 0.71).
#ifndef PN_SEARCH_BLOCK
#define PN_SEARCH_BLOCK 8
#endif
template <class V>
void search_shifts(const Geometry& g, const Covers& cv, const uint8_t* P, const int* shifts, int n, uint16_t* out) {
    constexpr int kSearchBlock = PN_SEARCH_BLOCK;
    const int units = (g.n_lanes + 31) / 32, stride = 32 * units;
    std::fill(out, out + static_cast<std::size_t>(n) * stride, uint16_t{0});
    for (int xi0 = 0; xi0 < g.w; xi0 += kSearchBlock) {
        const int xi1 = std::min(g.w, xi0 + kSearchBlock);
        int s = 0;
        // two shifts per pass (up to 3 units of 32 lanes; 288x47, 96x96 search, CPU time: AVX-512
        // 0.61 -> 0.48 ms, AVX2 0.70 -> 0.57 ms, the scalar build no slower)
        for (; units <= 3 && s + 1 < n; s += 2) {
            uint16_t* oa = out + static_cast<std::size_t>(s) * stride;
            uint16_t* ob = oa + stride;
            switch (units) {
                case 1: search_chunk2<V, 1>(g, cv, P, shifts[s], shifts[s + 1], xi0, xi1, oa, ob); break;
                case 2: search_chunk2<V, 2>(g, cv, P, shifts[s], shifts[s + 1], xi0, xi1, oa, ob); break;
                default: search_chunk2<V, 3>(g, cv, P, shifts[s], shifts[s + 1], xi0, xi1, oa, ob); break;
            }
        }
        for (; s < n; ++s) {
            uint16_t* o = out + static_cast<std::size_t>(s) * stride;
            for (int u0 = 0; u0 < units; u0 += 4) {
                const int l0 = 32 * u0;
                switch (std::min(4, units - u0)) {
                    case 1: search_chunk<V, 1>(g, cv, P, shifts[s], 0, l0, xi0, xi1, o); break;
                    case 2: search_chunk<V, 2>(g, cv, P, shifts[s], 0, l0, xi0, xi1, o); break;
                    case 3: search_chunk<V, 3>(g, cv, P, shifts[s], 0, l0, xi0, xi1, o); break;
                    default: search_chunk<V, 4>(g, cv, P, shifts[s], 0, l0, xi0, xi1, o); break;
                }
            }
        }
    }
}

// Fine search: M windows of 32 lanes for one shift p, window j starting at alpha lane lane0[j] of
// alpha residue residue[j]; one pass over the covers serves all M (the cover and row-offset loads are
// shared), out[32 * j + l] = score of lane lane0[j] + l.
template <class V, int M>
void window_chunk(const Geometry& g, const Covers& cv, const uint8_t* P, int p, const int* residue, const int* lane0,
                  uint16_t* out) {
    const int32_t* offset = cv.offset.data();
    const ShiftRows rows(g, cv, p);
    const uint16_t* wrap = rows.wrap;
    const std::ptrdiff_t back = rows.back, ahead = rows.ahead;
    const int sa = g.alpha_step;
    const uint8_t qmax = static_cast<uint8_t>(g.qmax);
    typename V::NarrowAcc acc[M];
    for (auto& a : acc) a = V::zero_narrow_acc();
    for (int xi = 0; xi < g.w; ++xi) {
        const int x = (xi % g.n_lanes) * sa + xi / g.n_lanes;
        if (cv.empty_column(x)) continue;
        const uint8_t* xb[M];
        typename V::Narrow m[M];
        for (int j = 0; j < M; ++j) {
            const int col = x + residue[j];
            xb[j] = P + static_cast<std::ptrdiff_t>(col % sa) * g.plane_row_bytes + col / sa + lane0[j];
            m[j] = V::fill_narrow(qmax);
        }
        const int e0 = cv.begin[x], e1 = cv.begin[x + 1], ew = e0 + wrap[x];
        for (int e = e0; e < e1; ++e) {
            const std::ptrdiff_t off = offset[e] + (e < ew ? ahead : back);
            for (int j = 0; j < M; ++j) m[j] = V::min_narrow(m[j], V::load_narrow(xb[j] + off));
        }
        for (int j = 0; j < M; ++j) V::widen_add_narrow(acc[j], m[j]);
    }
    for (int j = 0; j < M; ++j) V::store_narrow_acc(out + 32 * j, acc[j]);
}

template <class V>
void search_windows(const Geometry& g, const Covers& cv, const uint8_t* P, int p, int n_windows, const int* residue,
                    const int* lane0, uint16_t* out) {
    constexpr int kMax = 6;  // windows per pass (accumulators and minima stay in registers)
    for (int j0 = 0; j0 < n_windows; j0 += kMax) {
        const int* r = residue + j0;
        const int* l = lane0 + j0;
        uint16_t* o = out + 32 * j0;
        switch (std::min(kMax, n_windows - j0)) {
            case 1: window_chunk<V, 1>(g, cv, P, p, r, l, o); break;
            case 2: window_chunk<V, 2>(g, cv, P, p, r, l, o); break;
            case 3: window_chunk<V, 3>(g, cv, P, p, r, l, o); break;
            case 4: window_chunk<V, 4>(g, cv, P, p, r, l, o); break;
            case 5: window_chunk<V, 5>(g, cv, P, p, r, l, o); break;
            default: window_chunk<V, 6>(g, cv, P, p, r, l, o); break;
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Compass sums
// ---------------------------------------------------------------------------------------------

void compass(const Geometry& g, const uint8_t* P, uint32_t* out) {
    const int w = g.w, sa = g.alpha_step, na = g.n_lanes, K = g.n_planes;
    const std::size_t LP = g.plane_row_bytes;
    uint8_t m[1024];  // na <= w; rows longer than 1024 lanes are processed in pieces
    for (int psi = 0; psi < w; ++psi) {
        const int delta = (w - psi) % w;
        uint32_t sum = 0;
        for (int ph = 0; ph < sa; ++ph) {
            for (int t0 = 0; t0 < na; t0 += 1024) {
                const int nl = std::min(1024, na - t0);
                const uint8_t* row0 = P + (static_cast<std::size_t>(delta) * sa + ph) * LP + t0;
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

template <class V>
const Ops& kernel_ops() {
    static const Ops ops{V::kName,        &image_stats,       &quantise_side, &planes<V>,     &swapped_planes,
                         &search_shifts<V>, &search_windows<V>, &compass};
    return ops;
}

}  // namespace
}  // namespace pn
