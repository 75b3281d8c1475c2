// AVX-512 (F/BW/VL) vector traits of the native kernels (the contract: simd_scalar.hpp). Compile with
// -mavx512f -mavx512bw -mavx512vl.
#pragma once

#include <immintrin.h>

#include <cstdint>

namespace pn {

struct SimdAvx512 {
    static constexpr const char* kName = "avx512";

    static constexpr int kCols = 16;
    struct Block {
        __m512i lo, hi;  // columns 0-7, 8-15
    };
    using Sums = Block;  // one uint64 sum per column
    using F = __m512;

    static Block load_block(const uint8_t* p) { return {_mm512_loadu_si512(p), _mm512_loadu_si512(p + 64)}; }
    static Sums sad(const Block& a, const Block& b) { return {_mm512_sad_epu8(a.lo, b.lo), _mm512_sad_epu8(a.hi, b.hi)}; }
    static Sums add(const Sums& x, const Sums& y) { return {_mm512_add_epi64(x.lo, y.lo), _mm512_add_epi64(x.hi, y.hi)}; }
    static F to_float(const Sums& x) {
        const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
        return _mm512_cvtepi32_ps(_mm512_permutex2var_epi32(x.lo, even, x.hi));
    }
    static F load_f(const float* p) { return _mm512_loadu_ps(p); }
    static F set1_f(float v) { return _mm512_set1_ps(v); }
    static F add_f(F a, F b) { return _mm512_add_ps(a, b); }
    static F mul_f(F a, F b) { return _mm512_mul_ps(a, b); }
    static F div_f(F a, F b) { return _mm512_div_ps(a, b); }
    static F max_f(F a, F b) { return _mm512_max_ps(a, b); }
    static void store_q(uint8_t* out, F x) {
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out), _mm512_cvtepi32_epi8(_mm512_cvttps_epi32(x)));
    }

    static constexpr int kWide = 64;
    using Wide = __m512i;
    using Narrow = __m256i;
    struct WideAcc {
        __m512i lo, hi;  // uint16 lanes 0-31, 32-63
    };
    using NarrowAcc = __m512i;

    static Wide load_wide(const uint8_t* p) { return _mm512_loadu_si512(p); }
    static Narrow load_narrow(const uint8_t* p) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)); }
    static Wide fill_wide(uint8_t v) { return _mm512_set1_epi8(static_cast<char>(v)); }
    static Narrow fill_narrow(uint8_t v) { return _mm256_set1_epi8(static_cast<char>(v)); }
    static Wide min_wide(Wide a, Wide b) { return _mm512_min_epu8(a, b); }
    static Narrow min_narrow(Narrow a, Narrow b) { return _mm256_min_epu8(a, b); }
    static WideAcc zero_wide_acc() { return {_mm512_setzero_si512(), _mm512_setzero_si512()}; }
    static NarrowAcc zero_narrow_acc() { return _mm512_setzero_si512(); }
    static void widen_add_wide(WideAcc& acc, Wide v) {
        acc.lo = _mm512_add_epi16(acc.lo, _mm512_cvtepu8_epi16(_mm512_castsi512_si256(v)));
        acc.hi = _mm512_add_epi16(acc.hi, _mm512_cvtepu8_epi16(_mm512_extracti64x4_epi64(v, 1)));
    }
    static void widen_add_narrow(NarrowAcc& acc, Narrow v) { acc = _mm512_add_epi16(acc, _mm512_cvtepu8_epi16(v)); }
    static void store_wide_acc(uint16_t* out, const WideAcc& acc) {
        _mm512_storeu_si512(out, acc.lo);
        _mm512_storeu_si512(out + 32, acc.hi);
    }
    static void store_narrow_acc(uint16_t* out, const NarrowAcc& acc) { _mm512_storeu_si512(out, acc); }
    static WideAcc load_wide_acc(const uint16_t* p) { return {_mm512_loadu_si512(p), _mm512_loadu_si512(p + 32)}; }
    static NarrowAcc load_narrow_acc(const uint16_t* p) { return _mm512_loadu_si512(p); }
};

}  // namespace pn
