// Exact brute-force Hamming nearest neighbours between two sets of binary descriptors (ORB, BRISK,
// AKAZE), the search behind vpr.features.matching's mutual-check and ratio matching.
//
// Descriptors are rows of bytes; each row is copied once into zero-padded 64-bit words, so a
// distance is a few XOR + popcount instructions (the hardware popcnt when the CPU has it, chosen
// at run time). Ties go to the lowest index, as in OpenCV's BFMatcher.
#include "hamming.hpp"

#include <cstring>
#include <limits>
#include <vector>

namespace pn {
namespace {

std::vector<uint64_t> pad_rows(const uint8_t* x, int n, int bytes, int words) {
    std::vector<uint64_t> out(static_cast<std::size_t>(n) * words, 0);
    for (int i = 0; i < n; ++i)
        std::memcpy(out.data() + static_cast<std::size_t>(i) * words, x + static_cast<std::size_t>(i) * bytes,
                    static_cast<std::size_t>(bytes));
    return out;
}

// Everything below the dispatch is forced inline, so that the popcnt-targeted entry compiles the
// whole search with the hardware instruction (a target attribute does not reach called functions).
#define PN_INLINE inline __attribute__((always_inline))

template <int W>
PN_INLINE int32_t dist_fixed(const uint64_t* a, const uint64_t* b, int) {
    int32_t d = 0;
    for (int k = 0; k < W; ++k) d += __builtin_popcountll(a[k] ^ b[k]);
    return d;
}

PN_INLINE int32_t dist_any(const uint64_t* a, const uint64_t* b, int words) {
    int32_t d = 0;
    for (int k = 0; k < words; ++k) d += __builtin_popcountll(a[k] ^ b[k]);
    return d;
}

template <int32_t (*Dist)(const uint64_t*, const uint64_t*, int)>
PN_INLINE void search(const uint64_t* a, int n, const uint64_t* b, int m, int words, HammingResult& r) {
    constexpr int32_t kInf = std::numeric_limits<int32_t>::max();
    for (int i = 0; i < n; ++i) {
        const uint64_t* ai = a + static_cast<std::size_t>(i) * words;
        int32_t best = kInf, second = kInf, arg = 0;
        for (int j = 0; j < m; ++j) {
            const int32_t d = Dist(ai, b + static_cast<std::size_t>(j) * words, words);
            if (d < best) {
                second = best;
                best = d;
                arg = j;
            } else if (d < second) {
                second = d;
            }
            if (d < r.col_best[j]) {  // strict: ties keep the lower row
                r.col_best[j] = d;
                r.col_arg[j] = i;
            }
        }
        r.j1[i] = arg;
        r.d1[i] = best;
        r.d2[i] = second;
    }
}

template <int32_t (*Dist)(const uint64_t*, const uint64_t*, int)>
__attribute__((target("popcnt"))) void search_popcnt(const uint64_t* a, int n, const uint64_t* b, int m,
                                                      int words, HammingResult& r) {
    search<Dist>(a, n, b, m, words, r);
}

template <int32_t (*Dist)(const uint64_t*, const uint64_t*, int)>
void search_generic(const uint64_t* a, int n, const uint64_t* b, int m, int words, HammingResult& r) {
    search<Dist>(a, n, b, m, words, r);
}

template <int32_t (*Dist)(const uint64_t*, const uint64_t*, int)>
void run(const uint64_t* a, int n, const uint64_t* b, int m, int words, HammingResult& r) {
    if (__builtin_cpu_supports("popcnt"))
        search_popcnt<Dist>(a, n, b, m, words, r);
    else
        search_generic<Dist>(a, n, b, m, words, r);
}

}  // namespace

HammingResult hamming_nearest(const uint8_t* a, int n, const uint8_t* b, int m, int bytes) {
    HammingResult r;
    r.j1.assign(n, 0);
    r.d1.assign(n, std::numeric_limits<int32_t>::max());
    r.d2.assign(n, std::numeric_limits<int32_t>::max());
    r.col_arg.assign(m, 0);
    r.col_best.assign(m, std::numeric_limits<int32_t>::max());
    if (n == 0 || m == 0 || bytes <= 0) return r;
    const int words = (bytes + 7) / 8;
    const std::vector<uint64_t> pa = pad_rows(a, n, bytes, words), pb = pad_rows(b, m, bytes, words);
    switch (words) {  // the common descriptor sizes with fixed-length inner loops
        case 4: run<dist_fixed<4>>(pa.data(), n, pb.data(), m, words, r); break;   // ORB: 32 bytes
        case 8: run<dist_fixed<8>>(pa.data(), n, pb.data(), m, words, r); break;   // BRISK: 64, AKAZE: 61
        default: run<dist_any>(pa.data(), n, pb.data(), m, words, r); break;
    }
    return r;
}

}  // namespace pn
