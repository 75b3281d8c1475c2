// Portable vector traits of the native kernels: the reference every ISA's traits must reproduce
// bit for bit. A traits struct provides exactly these members (kernels_impl.hpp uses nothing else):
//
// Scale planes (blocks of kCols columns, each column 8 bytes = 8 rows of one row group):
//   kCols                 columns per block (= float lanes of F)
//   Block  load_block(p)  kCols * 8 bytes at p (column l = bytes 8l .. 8l+7)
//   Sums   sad(a, b)      per column: sum over its 8 bytes of |a - b| (exact integers)
//   Sums   add(x, y)      per column sums added (exact; at most 8 * 255 per row group)
//   F      to_float(x)    per column sum as float32
//   F      load_f(p), set1_f(v), add_f, div_f, mul_f, max_f   float32 lanes, IEEE, one rounding each
//   void   store_q(out, x)  out[l] = uint8(trunc(x[l])) for x[l] in [0, 255.5]
// Search (bytes = the quantised plane values of consecutive alpha lanes):
//   kWide                 bytes of the widest vector; Narrow vectors hold 32 bytes
//   Wide/Narrow           byte vectors; WideAcc/NarrowAcc: their bytes widened to uint16 lanes
//   load_wide/load_narrow(p), fill_wide/fill_narrow(v), min_wide/min_narrow(a, b) (unsigned)
//   zero_wide_acc(), zero_narrow_acc(), widen_add_wide(acc, v), widen_add_narrow(acc, v):
//                         acc[l] += v[l] (uint16, wrapping; the kernel keeps sums below 65536)
//   store_wide_acc(out, acc), store_narrow_acc(out, acc): kWide resp. 32 uint16 to out
//   load_wide_acc(p), load_narrow_acc(p): kWide resp. 32 uint16 from p
// The scalar traits below are plain loops over small arrays (the compiler may vectorise them with
// the baseline ISA); they define the results.
#pragma once

#include <cstdint>
#include <cstring>

namespace pn {

struct SimdScalar {
    static constexpr const char* kName = "scalar";

    static constexpr int kCols = 8;
    struct Block {
        uint8_t b[8 * kCols];
    };
    struct Sums {
        uint32_t s[kCols];
    };
    struct F {
        float v[kCols];
    };

    static Block load_block(const uint8_t* p) {
        Block x;
        std::memcpy(x.b, p, sizeof(x.b));
        return x;
    }
    static Sums sad(const Block& a, const Block& b) {
        Sums r;
        for (int l = 0; l < kCols; ++l) {
            uint32_t s = 0;
            for (int i = 0; i < 8; ++i) {
                const int d = static_cast<int>(a.b[8 * l + i]) - static_cast<int>(b.b[8 * l + i]);
                s += static_cast<uint32_t>(d < 0 ? -d : d);
            }
            r.s[l] = s;
        }
        return r;
    }
    static Sums add(const Sums& x, const Sums& y) {
        Sums r;
        for (int l = 0; l < kCols; ++l) r.s[l] = x.s[l] + y.s[l];
        return r;
    }
    static F to_float(const Sums& x) {
        F r;
        for (int l = 0; l < kCols; ++l) r.v[l] = static_cast<float>(static_cast<int32_t>(x.s[l]));
        return r;
    }
    static F load_f(const float* p) {
        F r;
        std::memcpy(r.v, p, sizeof(r.v));
        return r;
    }
    static F set1_f(float v) {
        F r;
        for (float& x : r.v) x = v;
        return r;
    }
    static F add_f(const F& a, const F& b) {
        F r;
        for (int l = 0; l < kCols; ++l) r.v[l] = a.v[l] + b.v[l];
        return r;
    }
    static F mul_f(const F& a, const F& b) {
        F r;
        for (int l = 0; l < kCols; ++l) r.v[l] = a.v[l] * b.v[l];
        return r;
    }
    static F div_f(const F& a, const F& b) {
        F r;
        for (int l = 0; l < kCols; ++l) r.v[l] = a.v[l] / b.v[l];
        return r;
    }
    static F max_f(const F& a, const F& b) {
        F r;
        for (int l = 0; l < kCols; ++l) r.v[l] = a.v[l] < b.v[l] ? b.v[l] : a.v[l];
        return r;
    }
    static void store_q(uint8_t* out, const F& x) {
        for (int l = 0; l < kCols; ++l) out[l] = static_cast<uint8_t>(static_cast<int32_t>(x.v[l]));
    }

    static constexpr int kWide = 32;
    struct Wide {
        uint8_t b[32];
    };
    using Narrow = Wide;
    struct WideAcc {
        uint16_t v[32];
    };
    using NarrowAcc = WideAcc;

    static Wide load_wide(const uint8_t* p) {
        Wide x;
        std::memcpy(x.b, p, 32);
        return x;
    }
    static Narrow load_narrow(const uint8_t* p) { return load_wide(p); }
    static Wide fill_wide(uint8_t v) {
        Wide x;
        std::memset(x.b, v, 32);
        return x;
    }
    static Narrow fill_narrow(uint8_t v) { return fill_wide(v); }
    static Wide min_wide(const Wide& a, const Wide& b) {
        Wide r;
        for (int l = 0; l < 32; ++l) r.b[l] = b.b[l] < a.b[l] ? b.b[l] : a.b[l];
        return r;
    }
    static Narrow min_narrow(const Narrow& a, const Narrow& b) { return min_wide(a, b); }
    static WideAcc zero_wide_acc() { return WideAcc{}; }
    static NarrowAcc zero_narrow_acc() { return WideAcc{}; }
    static void widen_add_wide(WideAcc& acc, const Wide& v) {
        for (int l = 0; l < 32; ++l) acc.v[l] = static_cast<uint16_t>(acc.v[l] + v.b[l]);
    }
    static void widen_add_narrow(NarrowAcc& acc, const Narrow& v) { widen_add_wide(acc, v); }
    static void store_wide_acc(uint16_t* out, const WideAcc& acc) { std::memcpy(out, acc.v, sizeof(acc.v)); }
    static void store_narrow_acc(uint16_t* out, const NarrowAcc& acc) { store_wide_acc(out, acc); }
    static WideAcc load_wide_acc(const uint16_t* p) {
        WideAcc a;
        std::memcpy(a.v, p, sizeof(a.v));
        return a;
    }
    static NarrowAcc load_narrow_acc(const uint16_t* p) { return load_wide_acc(p); }
};

}  // namespace pn
