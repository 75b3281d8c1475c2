// Shared declarations of the panonav native kernels (Visual Compass / MinWarping).
//
// Data layout (all sizes in bytes unless noted):
//  * Quantised images (SideImages): one per (value set, image variant). Byte index
//      (((ch * row_groups + grp) * alpha_step + phase) * blocks + t) * 8 + (r % 8),   grp = r / 8,
//    holds row r, channel ch of column j = phase + alpha_step * t (mod w). Rows past h hold the
//    offset value (they contribute nothing). blocks = snap_blocks for the snapshot, cur_blocks =
//    snap_blocks + n_lanes for the current view (wrapped columns, so no modulo is needed).
//  * Scale planes, sheared and decimated: byte index ((k * w + delta) * alpha_step + phase) *
//    plane_row_bytes + t holds the quantised D_k(i, (i + delta) mod w), i = phase + alpha_step *
//    (t mod n_lanes); with the search layout positions t >= n_lanes repeat t mod n_lanes, so a search
//    over alpha reads contiguous lanes from any start.
//  * With the search layout, min levels follow the planes: level l row delta holds the minimum of
//    rows delta .. delta + level_width[l] - 1 (mod w), so the search covers a run of L consecutive
//    template shifts on one plane with ceil(L / width) reads of the widest level with width <= L.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pn {

enum class Isa : int { scalar = 0, avx2 = 1, avx512 = 2 };
enum Distance : int { kNsad = 0, kNsada = 1, kMean = 2 };
enum Side : int8_t { kNoSide = 0, kSnapshotSide = 1, kCurrentSide = 2 };

// Immutable geometry of a stack (shared by all threads of a batch).
struct Geometry {
    int h = 0, w = 0, c = 0;     // rows, columns, channels of one image
    int n_planes = 0;            // K scale planes
    std::vector<int8_t> side;    // [K]: which image plane k magnifies (Side)
    std::vector<int32_t> row0;   // [K * h] magnification: source row of row r of plane k's variant
    std::vector<float> frac;     // [K * h] and its interpolation weight
    int distance = kNsad;
    int n_sets = 1;              // value sets: 2 for the mean distance (signed set + absolute set)
    int alpha_step = 1;          // column decimation of the alpha lanes (w / n_alpha)
    int n_lanes = 0;             // alpha lanes per phase (w / alpha_step)
    int snap_blocks = 0;         // column blocks per snapshot row: n_lanes rounded up to 16
    int cur_blocks = 0;          // column blocks per current-view row: snap_blocks + n_lanes
    int row_groups = 0;          // groups of 8 rows per channel
    int plane_row_bytes = 0;     // bytes of one plane row (one delta and phase)
    bool search_layout = false;  // repeat lanes t >= n_lanes and build the min levels
    int qmax = 255;              // largest quantised plane value: min(255, 65535 / w)
    float qscale = 255.f;        // q = trunc(D * qscale + 0.5), qscale = qmax / c
    std::size_t snap_image_bytes = 0, cur_image_bytes = 0;  // bytes of one quantised variant
    std::size_t snap_den_floats = 0, cur_den_floats = 0;    // floats of one variant's denominators
    std::size_t plane_bytes = 0;                            // bytes of all K planes (one level)
    int levels = 1;              // min levels (search layout): 1 + the levels of minima
    bool mirrored = false;       // plane K-1-k magnifies the other image with plane k's tables, so the
                                 // swapped pair's planes are transposed planes (Ops::swapped)
    int level_width[4] = {1, 1, 1, 1};
    // lanes one fine-search window scores; the highest window start keeping its reads in a row
    static constexpr int kWindowLanes = 32;
    int max_window_start() const { return plane_row_bytes - kWindowLanes - n_lanes; }
};

Geometry make_geometry(int h, int w, int c, const int8_t* side, int n_planes, const int32_t* row0,
                       const float* frac, int distance, int alpha_step, bool search_layout);

// Statistics of one float image that decide the quantisation of a pair it belongs to (so a shared
// image's statistics are computed once; combining two gives exactly the pair's).
struct ImageStats {
    bool finite = true;
    float max_abs = 0.0f, min = 0.0f;
    bool off_int = false, off_255 = false;  // some value is off the grid of integers / of 1/255
    // values beyond 127.5 / 255.5 grid steps, for the integer grid [0] and the 1/255 grid [1]
    std::size_t over127[2] = {0, 0}, over255[2] = {0, 0};
};

// Quantisation of one value set: q = trunc((v or |v|) * scale + offset + 0.5) clamped to [0, 255].
struct SetQuant {
    double scale = 0.0;
    int offset = 0;
    bool absval = false;
    bool operator==(const SetQuant& o) const { return scale == o.scale && offset == o.offset && absval == o.absval; }
};
struct PairQuant {
    SetQuant set[2];
    int n_sets = 1;
    bool operator==(const PairQuant& o) const {
        return n_sets == o.n_sets && set[0] == o.set[0] && (n_sets < 2 || set[1] == o.set[1]);
    }
};

PairQuant pair_quant(const Geometry& g, const ImageStats& snap, const ImageStats& cur);

// The quantised variants of one image of a pair (one side): per value set, every plane's own
// magnified variant of this side plus the unmagnified one (slot K), with column denominators.
struct SideImages {
    int side = kSnapshotSide;
    PairQuant quant;                       // what the bytes were quantised with
    std::vector<uint8_t> bytes;            // [n_sets][K + 1][image bytes], 64-byte aligned start
    std::vector<float> den;                // [n_sets][K + 1][c][alpha_step][blocks]
    std::size_t bytes_off = 0;
    void init(const Geometry& g, int which_side);
    // variant of plane k (its own magnified one if plane k magnifies this side, else slot K)
    const uint8_t* image(const Geometry& g, int set, int k) const;
    const float* denominators(const Geometry& g, int set, int k) const;
    uint8_t* slot_image(const Geometry& g, int set, int slot);
    float* slot_den(const Geometry& g, int set, int slot);
};

// Per-thread scratch: the pair's quantised images, working rows and the planes.
struct Scratch {
    std::vector<uint8_t> rows_q;            // [row_groups * 8][w * c rounded up to 8] one quantised image
    std::vector<float> row_f;               // [w * c] one magnified row
    std::vector<uint32_t> col_den;          // [c * w] column denominators
    SideImages snap, cur;
    std::vector<uint8_t> planes;            // [levels * plane_bytes], 64-byte aligned start
    std::size_t planes_off = 0;
    uint8_t* P() { return planes.data() + planes_off; }
    const uint8_t* P() const { return planes.data() + planes_off; }
    void init(const Geometry& g);
};

// The template as the search reads it: for each column offset x the cover list (runs of consecutive
// shifts on one plane covered by rows of the min levels, single entries by level-0 rows), sorted by
// first shift. The search for shift p reads cover e at plane row (first - p) mod w: byte offset
// offset[e] - p * RS for the covers with first >= p and offset[e] + (w - p) * RS for the
// wrap[p * w + x] covers of x with first < p (RS = bytes of one plane row of all phases): one
// load per cover and no branch.
struct Covers {
    int w = 0;
    std::vector<int32_t> begin;    // [w + 1] first cover of column offset x
    std::vector<int32_t> offset;   // per cover: byte offset of (level, plane k, row first)
    std::vector<uint16_t> wrap;    // [w * w]: covers of x (the first ones) whose row wraps for shift p
    bool empty_column(int x) const { return begin[x] == begin[x + 1]; }
};

// The row bases of shift p: covers of column x read rows first - p + w (byte offset ahead) for
// their first wrap[x] covers, rows first - p (byte offset back) after them (see Covers).
struct ShiftRows {
    const uint16_t* wrap;  // [w]: wrapping covers per column x
    std::ptrdiff_t back, ahead;
    ShiftRows(const Geometry& g, const Covers& cv, int p)
        : wrap(cv.wrap.data() + static_cast<std::size_t>(p) * g.w),
          back(-static_cast<std::ptrdiff_t>(p) * g.alpha_step * g.plane_row_bytes),
          ahead(static_cast<std::ptrdiff_t>(g.w - p) * g.alpha_step * g.plane_row_bytes) {}
};

Covers make_covers(const Geometry& g, const int32_t* offsets, const int32_t* shift, const int32_t* plane,
                   int n_entries);

// Operations implemented once per ISA (kernels_impl.hpp templated on the vector traits).
struct Ops {
    const char* name;
    ImageStats (*stats)(const Geometry& g, const float* img);
    // quantise all variants of one image [h, w, c] of a pair into out (out.side says which side)
    void (*quantise)(const Geometry& g, const float* img, const PairQuant& q, Scratch& work, SideImages& out);
    // fill s.planes from the snapshot's and the current view's quantised images
    void (*planes)(const Geometry& g, const SideImages& snap, const SideImages& cur, Scratch& s);
    // fill s.planes with the planes of the swapped pair from the planes P of a pair (needs g.mirrored)
    void (*swapped)(const Geometry& g, const uint8_t* P, Scratch& s);
    // coarse search: uint16 scores of all alpha lanes for each of n shifts (columns):
    // out[s * stride + lane], stride = n_lanes rounded up to 32
    void (*search_shifts)(const Geometry& g, const Covers& cv, const uint8_t* P, const int* shifts, int n,
                          uint16_t* out);
    // fine search: n windows of 32 lanes for shift p, window j = lanes lane0[j] .. + 31 of alpha residue
    // residue[j]: out[32 * j + l]
    void (*search_windows)(const Geometry& g, const Covers& cv, const uint8_t* P, int p, int n, const int* residue,
                           const int* lane0, uint16_t* out);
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
Isa parse_isa(const char* name);  // "" = best; throws std::invalid_argument

// Stats, quantisation and planes of one pair into s; false if an input is not finite.
bool build_stack(const Geometry& g, const Ops& ops, const float* snap, const float* cur, Scratch& s);

// Scores of n (alpha column, psi column) pairs at full resolution (any integers, taken mod w), uint32
// sums of quantised minima (the coarse search's sums where both score a hypothesis). Hypotheses
// sharing psi and the alpha residue (alpha mod alpha_step) are scored together in windows of 32
// consecutive alpha lanes, and all windows of one psi in one pass over the template.
void fine_scores(const Geometry& g, const Covers& cv, const Ops& ops, const uint8_t* P, const int32_t* pairs,
                 std::size_t n, uint32_t* out);

}  // namespace pn
