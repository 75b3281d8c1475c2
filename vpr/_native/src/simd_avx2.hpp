// AVX2 vector traits of the native kernels (the contract: simd_scalar.hpp). Compile with -mavx2.
#pragma once

#include <immintrin.h>

#include <cstdint>

namespace pn {

struct SimdAvx2 {
    static constexpr const char* kName = "avx2";

    static constexpr int kCols = 8;
    struct Block {
        __m256i lo, hi;  // columns 0-3, 4-7
    };
    using Sums = Block;  // one uint64 sum per column
    using F = __m256;

    static __m256i load(const uint8_t* p) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)); }
    static Block load_block(const uint8_t* p) { return {load(p), load(p + 32)}; }
    static Sums sad(const Block& a, const Block& b) { return {_mm256_sad_epu8(a.lo, b.lo), _mm256_sad_epu8(a.hi, b.hi)}; }
    static Sums add(const Sums& x, const Sums& y) { return {_mm256_add_epi64(x.lo, y.lo), _mm256_add_epi64(x.hi, y.hi)}; }
    static F to_float(const Sums& x) {
        const __m256i pick = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
        const __m128i l0 = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(x.lo, pick));
        const __m128i l1 = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(x.hi, pick));
        return _mm256_cvtepi32_ps(_mm256_inserti128_si256(_mm256_castsi128_si256(l0), l1, 1));
    }
    static F load_f(const float* p) { return _mm256_loadu_ps(p); }
    static F set1_f(float v) { return _mm256_set1_ps(v); }
    static F add_f(F a, F b) { return _mm256_add_ps(a, b); }
    static F mul_f(F a, F b) { return _mm256_mul_ps(a, b); }
    static F div_f(F a, F b) { return _mm256_div_ps(a, b); }
    static F max_f(F a, F b) { return _mm256_max_ps(a, b); }
    static void store_q(uint8_t* out, F x) {
        const __m256i q = _mm256_cvttps_epi32(x);
        const __m128i p16 = _mm_packus_epi32(_mm256_castsi256_si128(q), _mm256_extracti128_si256(q, 1));
        _mm_storel_epi64(reinterpret_cast<__m128i*>(out), _mm_packus_epi16(p16, p16));
    }

    static constexpr int kWide = 32;
    using Wide = __m256i;
    using Narrow = __m256i;
    struct WideAcc {
        __m256i lo, hi;  // uint16 lanes 0-15, 16-31
    };
    using NarrowAcc = WideAcc;

    static Wide load_wide(const uint8_t* p) { return load(p); }
    static Narrow load_narrow(const uint8_t* p) { return load(p); }
    static Wide fill_wide(uint8_t v) { return _mm256_set1_epi8(static_cast<char>(v)); }
    static Narrow fill_narrow(uint8_t v) { return fill_wide(v); }
    static Wide min_wide(Wide a, Wide b) { return _mm256_min_epu8(a, b); }
    static Narrow min_narrow(Narrow a, Narrow b) { return _mm256_min_epu8(a, b); }
    static WideAcc zero_wide_acc() { return {_mm256_setzero_si256(), _mm256_setzero_si256()}; }
    static NarrowAcc zero_narrow_acc() { return zero_wide_acc(); }
    static void widen_add_wide(WideAcc& acc, Wide v) {
        acc.lo = _mm256_add_epi16(acc.lo, _mm256_cvtepu8_epi16(_mm256_castsi256_si128(v)));
        acc.hi = _mm256_add_epi16(acc.hi, _mm256_cvtepu8_epi16(_mm256_extracti128_si256(v, 1)));
    }
    static void widen_add_narrow(NarrowAcc& acc, Narrow v) { widen_add_wide(acc, v); }
    static void store_wide_acc(uint16_t* out, const WideAcc& acc) {
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(out), acc.lo);
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + 16), acc.hi);
    }
    static void store_narrow_acc(uint16_t* out, const NarrowAcc& acc) { store_wide_acc(out, acc); }
    static WideAcc load_wide_acc(const uint16_t* p) {
        return {_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)),
                _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 16))};
    }
    static NarrowAcc load_narrow_acc(const uint16_t* p) { return load_wide_acc(p); }
};

}  // namespace pn
