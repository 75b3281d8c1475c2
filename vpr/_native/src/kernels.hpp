// Shared declarations of the panonav native kernels (Visual Compass / MinWarping).
//
// Data layout (all sizes in bytes unless noted):
//  * Quantised images ("qimg"): one per (value set, image variant). Byte index
//      (((ch * G + g) * sa + ph) * T + t) * 8 + (r % 8),   g = r / 8,
//    holds row r, channel ch of column j = ph + sa * t (mod w). G = ceil(h / 8) row groups per
//    channel, rows past h hold the offset value (contribute nothing). T = napad for the snapshot,
//    tc = napad + na for the current view (wrapped columns so no modulo is needed).
//  * Scale planes ("P"), sheared and decimated: byte index ((k * w + delta) * sa + ph) * LP + t holds
//    the quantised D_k(i, (i + delta) mod w) with i = ph + sa * (t mod na); positions t >= na repeat
//    position t mod na (when dup), so a search over alpha reads na contiguous lanes.
//  * With dup, min levels follow the planes: level l row delta holds the minimum of rows delta ..
//    delta + width[l] - 1 (mod w), so the search covers a run of L consecutive template shifts on one
//    plane with ceil(L / width) reads of the widest level with width <= L.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pn {

enum class Isa : int { scalar = 0, avx2 = 1, avx512 = 2 };
enum Distance : int { kNsad = 0, kNsada = 1, kMean = 2 };

// Immutable geometry of a stack (shared by all threads of a batch).
struct Geometry {
    int h = 0, w = 0, c = 0, K = 0;
    std::vector<int8_t> side;    // [K]: 0 none, 1 magnify snapshot, 2 magnify current
    std::vector<int32_t> row0;   // [K * h]
    std::vector<float> frac;     // [K * h]
    int distance = kNsad;
    int nsets = 1;               // 2 for the mean distance (signed set + absolute set)
    int sa = 1;                  // column decimation of the alpha lanes (w / n_alpha)
    int na = 0;                  // number of alpha lanes (w / sa)
    int napad = 0;               // na rounded up to a multiple of 16
    int tc = 0;                  // blocks per current-view row: napad + na
    int G = 0;                   // row groups of 8 rows per channel
    int LP = 0;                  // plane row length in bytes
    bool dup = false;            // search kernel: repeat lanes t >= na and build the pair-min level
    int qmax = 255;              // largest quantised plane value: min(255, 65535 / w)
    float qscale = 255.f;        // q = trunc(D * qscale + 0.5), qscale = qmax / c
    std::size_t img_bytes_s = 0, img_bytes_c = 0;  // bytes of one quantised snapshot / current
    std::size_t plane_bytes = 0;                   // bytes of all K planes (one level)
    int levels = 1;              // search kernels: level l row r = min of level-0 rows r .. r + width[l] - 1
    int level_width[4] = {1, 1, 1, 1};
};

Geometry make_geometry(int h, int w, int c, const int8_t* side, int K, const int32_t* row0,
                       const float* frac, int distance, int sa, bool dup);

// Per-thread scratch: magnified floats, quantised images, denominators and the planes.
struct Scratch {
    std::vector<uint8_t> tq;                // [G * 8][w * c rounded up to 8] one quantised image
    std::vector<float> rowbuf;              // [w * c] one row of scaled values
    std::vector<uint32_t> colden;           // [c * w] column denominators
    std::vector<uint8_t> qs, qc;            // [nsets][K][img bytes]; planes without their own
                                            // magnified variant point at variant 0
    std::vector<float> ds, dc;              // denominators [nsets][K][c][sa][T]
    std::vector<uint8_t> planes;            // [levels * plane_bytes], 64-byte aligned start (see off)
    std::size_t planes_off = 0, qs_off = 0, qc_off = 0;
    uint8_t* P() { return planes.data() + planes_off; }
    const uint8_t* P() const { return planes.data() + planes_off; }
    uint8_t* QS() { return qs.data() + qs_off; }
    const uint8_t* QS() const { return qs.data() + qs_off; }
    uint8_t* QC() { return qc.data() + qc_off; }
    const uint8_t* QC() const { return qc.data() + qc_off; }
    void init(const Geometry& g);
};

// Template entries in CSR form (fine search) and the search's cover list: runs of consecutive shifts
// on one plane are covered by rows of the min levels, single entries by level-0 rows.
struct Runs {
    int w = 0;
    std::vector<int32_t> e_off, e_y, e_k;  // entries: [w + 1] offsets per column offset x; shift mod w; plane
    std::vector<int32_t> c_off;            // covers: [w + 1] offsets per column offset x
    std::vector<int32_t> c_idx;            // (level * K + k) * 2w + (first row mod w)
    // [levels * K * 2w]: byte offset of (level, plane k, row r mod w) for r in [0, 2w); the search for
    // shift p reads row_off[c_idx[e] + w - p], i.e. row (first - p) mod w without a branch.
    std::vector<std::ptrdiff_t> row_off;
};

Runs make_runs(const Geometry& g, const int32_t* offsets, const int32_t* shift, const int32_t* plane,
               int n_entries);

// Operations implemented once per ISA (same source, compiled with different flags).
struct Ops {
    const char* name;
    // quantise one pair into s.qs/s.qc and denominators; false if an input is not finite
    bool (*prepare)(const Geometry& g, const float* snap, const float* cur, Scratch& s);
    // fill s.planes from the quantised images
    void (*planes)(const Geometry& g, Scratch& s);
    // uint16 scores of all alpha lanes for shift p (columns): out[na rounded up to 32]
    void (*search_p)(const Geometry& g, const Runs& r, const uint8_t* P, int p, uint16_t* out);
    // compass sums for all w shifts: out[psi] = sum_i min_k D_k(i, i - psi)
    void (*compass)(const Geometry& g, const uint8_t* P, uint32_t* out);
};

const Ops& ops_scalar();
const Ops& ops_avx2();
const Ops& ops_avx512();

bool cpu_has(Isa isa);
Isa best_isa();
const Ops& ops_for(Isa isa);
const char* isa_name(Isa isa);
Isa parse_isa(const char* name);  // throws std::invalid_argument

// Fine search score of one (alpha column, psi column) pair at full resolution, uint32 sum of quantised
// minima (reads the cover list like the search, one lane).
uint32_t score_pair(const Geometry& g, const Runs& r, const uint8_t* P, int a, int p);

}  // namespace pn
