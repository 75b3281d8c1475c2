// Brute-force Hamming nearest neighbours of binary descriptors (see hamming.cpp).
#pragma once

#include <cstdint>
#include <vector>

namespace pn {

struct HammingResult {
    std::vector<int32_t> j1;        // [n] nearest column of every row
    std::vector<int32_t> d1, d2;    // [n] its distance and the second smallest distance of the row
    std::vector<int32_t> col_arg;   // [m] nearest row of every column
    std::vector<int32_t> col_best;  // [m] its distance
};

// a: [n, bytes], b: [m, bytes] row-major uint8 bit strings.
HammingResult hamming_nearest(const uint8_t* a, int n, const uint8_t* b, int m, int bytes);

}  // namespace pn
