// nanobind bindings: WarpKernel (MinWarping), CompassKernel (Visual Compass), the Stack objects they
// build (one per pair, independent of each other), ISA selection.
// Validation of user input lives in vpr/holistic/backends/native.py; the checks here only keep the
// extension memory-safe (shapes, index ranges, finite values) and raise ValueError otherwise.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <numeric>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "float_kernels.hpp"
#include "hamming.hpp"
#include "kernels.hpp"
#include "relpose.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using pn::Geometry;
using pn::Isa;
using pn::Ops;
using pn::Covers;
using pn::ImageStats;
using pn::PairQuant;
using pn::SideImages;
using pn::Scratch;

template <class T, int N>
using In = nb::ndarray<const T, nb::ndim<N>, nb::c_contig, nb::device::cpu>;
template <class T>
using Out = nb::ndarray<nb::numpy, T>;

template <class T>
Out<T> new_array(std::initializer_list<std::size_t> shape, T** data) {
    std::size_t n = 1;
    for (auto s : shape) n *= s;
    T* d = new T[n > 0 ? n : 1]();
    nb::capsule owner(d, [](void* p) noexcept { delete[] static_cast<T*>(p); });
    *data = d;
    return Out<T>(d, shape, owner);
}

void check_image(const In<float, 3>& a, const Geometry& g, const char* what) {
    if (a.shape(0) != static_cast<std::size_t>(g.h) || a.shape(1) != static_cast<std::size_t>(g.w) ||
        a.shape(2) != static_cast<std::size_t>(g.c))
        throw std::invalid_argument(std::string(what) + ": expected shape (" + std::to_string(g.h) + ", " +
                                    std::to_string(g.w) + ", " + std::to_string(g.c) + "), got (" +
                                    std::to_string(a.shape(0)) + ", " + std::to_string(a.shape(1)) + ", " +
                                    std::to_string(a.shape(2)) + ")");
}

void check_maps(const In<float, 4>& a, const Geometry& g) {
    if (a.shape(1) != static_cast<std::size_t>(g.h) || a.shape(2) != static_cast<std::size_t>(g.w) ||
        a.shape(3) != static_cast<std::size_t>(g.c))
        throw std::invalid_argument("maps: expected shape (N, " + std::to_string(g.h) + ", " + std::to_string(g.w) +
                                    ", " + std::to_string(g.c) + ")");
}

Geometry geometry_from(int h, int w, int c, const In<int8_t, 1>& side, const In<int32_t, 2>& row0,
                       const In<float, 2>& frac, int distance, int sa, bool dup) {
    const std::size_t K = side.shape(0);
    if (row0.shape(0) != K || frac.shape(0) != K || row0.shape(1) != static_cast<std::size_t>(h) ||
        frac.shape(1) != static_cast<std::size_t>(h))
        throw std::invalid_argument("side [K], row0 [K, h] and frac [K, h] do not agree");
    return pn::make_geometry(h, w, c, side.data(), static_cast<int>(K), row0.data(), frac.data(), distance, sa, dup);
}

// What a kernel fixes once and every stack of it shares: geometry, ISA, template covers, and a pool
// of scratch buffers (a stack takes one; its destructor gives it back, so creating and dropping a
// stack per pair allocates nothing in steady state).
struct Config {
    Geometry g;
    Isa isa;
    const Ops* ops;
    Covers covers;    // empty for a compass kernel
    int n_psi = 0;    // 0 for a compass kernel (no search)
    std::mutex mu;
    std::vector<std::unique_ptr<Scratch>> pool;
    static constexpr std::size_t kPoolMax = 4;

    Config(Geometry geo, Isa i) : g(std::move(geo)), isa(i), ops(&pn::ops_for(i)) {}

    std::unique_ptr<Scratch> take() {
        {
            std::lock_guard<std::mutex> lock(mu);
            if (!pool.empty()) {
                auto s = std::move(pool.back());
                pool.pop_back();
                return s;
            }
        }
        auto s = std::make_unique<Scratch>();
        s->init(g);
        return s;
    }

    void give(std::unique_ptr<Scratch> s) noexcept {
        std::lock_guard<std::mutex> lock(mu);
        if (pool.size() < kPoolMax) pool.push_back(std::move(s));
    }
};

struct SearchResult {
    int a, p;  // columns
    uint32_t best;
};

// uint16 scores of one shift: the alpha lanes rounded up to 32
std::size_t search_buf_len(const Geometry& g) { return static_cast<std::size_t>((g.n_lanes + 31) / 32 * 32); }

// Coarse search over n_alpha x n_psi hypotheses (keep > 0: only the keep best psi by compass sum;
// have_csum: csum already holds this stack's compass sums).
SearchResult run_search(const Geometry& g, const Covers& cv, const Ops& ops, const uint8_t* P, int n_psi, int keep,
                        uint32_t* grid, std::vector<uint16_t>& buf, std::vector<uint32_t>& csum,
                        std::vector<int>& order, bool have_csum = false) {
    const int sp = g.w / n_psi;
    order.resize(n_psi);
    std::iota(order.begin(), order.end(), 0);
    int n_sel = n_psi;
    if (keep > 0 && keep < n_psi) {
        if (!have_csum) ops.compass(g, P, csum.data());
        std::stable_sort(order.begin(), order.end(),
                         [&](int u, int v) { return csum[static_cast<std::size_t>(u) * sp] < csum[static_cast<std::size_t>(v) * sp]; });
        n_sel = keep;
    }
    std::vector<int> shifts(static_cast<std::size_t>(n_sel));
    for (int si = 0; si < n_sel; ++si) shifts[si] = order[si] * sp;
    const std::size_t stride = search_buf_len(g);
    buf.resize(stride * n_sel);
    ops.search_shifts(g, cv, P, shifts.data(), n_sel, buf.data());
    uint32_t best = std::numeric_limits<uint32_t>::max();
    int ba = 0, bp = 0;
    for (int si = 0; si < n_sel; ++si) {
        const int pi = order[si];
        for (int a = 0; a < g.n_lanes; ++a) {
            const uint32_t v = buf[si * stride + a];
            if (grid) grid[static_cast<std::size_t>(a) * n_psi + pi] = v;
            if (v < best || (v == best && (a < ba || (a == ba && pi < bp)))) {
                best = v;
                ba = a;
                bp = pi;
            }
        }
    }
    return {ba * g.alpha_step, bp * sp, best};
}

// Everything of MinWarping's estimate after the stack (minwarping.py search_stacks, bit for bit):
// coarse search, the symmetric grid (the swapped pair's grid mapped through swap_index), and the
// fine search over given standard normal draws. Scores are in the wrapper's units (divided by the
// channel count), computed with the same float32 / float64 steps as the Python path.
struct EstimateSpec {
    int keep = 0;                    // compass acceleration: psi steps searched (0 = all)
    bool symmetric = false;
    const int32_t* swap_index = nullptr;  // [n_alpha * n_psi]: flat bwd grid index of each step
    const double* normals = nullptr;      // [2 * n_fine]: alpha draws, then psi draws
    int n_fine = 0;
    double fine_std = 0.0;           // columns
    double channels = 1.0;
};

struct EstimateResult {
    int a = 0, p = 0;  // columns
    double score = 0;  // sum of w column minima (both directions with the symmetric search)
};

struct EstimateWork {
    std::vector<uint32_t> grid, grid2, sums, sums2;
    std::vector<int32_t> pairs, pairs2;
    std::vector<double> total;
    std::vector<uint16_t> buf;
    std::vector<uint32_t> csum, csum2;
    std::vector<int> order;
};

inline double wrapper_value(uint32_t sum, const Geometry& g, double channels) {
    return static_cast<double>(static_cast<float>(sum) / g.qscale) / channels;
}

inline int mod(long long v, int w) { return static_cast<int>(((v % w) + w) % w); }

EstimateResult run_estimate(const Config& cf, const uint8_t* P, Scratch* bwd, const EstimateSpec& sp, EstimateWork& wk);


EstimateResult run_estimate(const Config& cf, const uint8_t* P, Scratch* bwd, const EstimateSpec& sp, EstimateWork& wk) {
    const Geometry& g = cf.g;
    const int w = g.w, n_psi = cf.n_psi, n_alpha = g.n_lanes, psi_step = w / n_psi;
    const uint32_t none = std::numeric_limits<uint32_t>::max();
    const std::size_t cells = static_cast<std::size_t>(n_alpha) * n_psi;
    wk.buf.assign(search_buf_len(g), 0);
    wk.csum.assign(g.w, 0);
    EstimateResult res;
    if (!sp.symmetric) {
        const SearchResult r = run_search(g, cf.covers, *cf.ops, P, n_psi, sp.keep, nullptr, wk.buf, wk.csum, wk.order);
        res = {r.a, r.p, wrapper_value(r.best, g, sp.channels)};
    } else {
        wk.grid.assign(cells, none);
        wk.grid2.assign(cells, none);
        run_search(g, cf.covers, *cf.ops, P, n_psi, sp.keep, wk.grid.data(), wk.buf, wk.csum, wk.order);
        cf.ops->swapped(g, P, *bwd);
        // the swapped pair's compass sums are this pair's reversed, c'(psi) = c(-psi) (exact integer
        // sums: its planes are these transposed), so the compass runs once
        const bool shared = sp.keep > 0 && sp.keep < n_psi;
        if (shared) {
            wk.csum2.resize(g.w);
            for (int psi = 0; psi < g.w; ++psi) wk.csum2[psi] = wk.csum[(g.w - psi) % g.w];
            std::swap(wk.csum, wk.csum2);
        }
        run_search(g, cf.covers, *cf.ops, bwd->P(), n_psi, sp.keep, wk.grid2.data(), wk.buf, wk.csum, wk.order, shared);
        const double inf = std::numeric_limits<double>::infinity();
        auto value = [&](uint32_t u) { return u == none ? inf : wrapper_value(u, g, sp.channels); };
        wk.total.resize(cells);
        bool any = false;
        for (std::size_t i = 0; i < cells; ++i) {
            wk.total[i] = value(wk.grid[i]) + value(wk.grid2[static_cast<std::size_t>(sp.swap_index[i])]);
            any |= wk.total[i] != inf;
        }
        if (!any)  // compass-pruned sets may not overlap: twice the forward grid
            for (std::size_t i = 0; i < cells; ++i) wk.total[i] = 2 * value(wk.grid[i]);
        const std::size_t best = static_cast<std::size_t>(std::min_element(wk.total.begin(), wk.total.end()) - wk.total.begin());
        res = {static_cast<int>(best / n_psi) * g.alpha_step, static_cast<int>(best % n_psi) * psi_step, wk.total[best]};
    }
    if (sp.n_fine > 0) {
        const std::size_t n = static_cast<std::size_t>(sp.n_fine);
        wk.pairs.resize(2 * n);
        for (std::size_t i = 0; i < n; ++i) {
            wk.pairs[2 * i] = mod(static_cast<long long>(std::nearbyint(res.a + sp.fine_std * sp.normals[i])), w);
            wk.pairs[2 * i + 1] = mod(static_cast<long long>(std::nearbyint(res.p + sp.fine_std * sp.normals[n + i])), w);
        }
        wk.sums.assign(n, 0);
        pn::fine_scores(g, cf.covers, *cf.ops, P, wk.pairs.data(), n, wk.sums.data());
        if (sp.symmetric) {
            wk.pairs2.resize(2 * n);
            for (std::size_t i = 0; i < n; ++i) {
                const int ea = wk.pairs[2 * i], ep = wk.pairs[2 * i + 1];
                wk.pairs2[2 * i] = mod(static_cast<long long>(ea) + w / 2 - ep, w);
                wk.pairs2[2 * i + 1] = mod(-static_cast<long long>(ep), w);
            }
            wk.sums2.assign(n, 0);
            pn::fine_scores(g, cf.covers, *cf.ops, bwd->P(), wk.pairs2.data(), n, wk.sums2.data());
        }
        double best = std::numeric_limits<double>::infinity();
        std::size_t bi = 0;
        for (std::size_t i = 0; i < n; ++i) {
            double v = wrapper_value(wk.sums[i], g, sp.channels);
            if (sp.symmetric) v = v + wrapper_value(wk.sums2[i], g, sp.channels);
            if (v < best) {
                best = v;
                bi = i;
            }
        }
        if (best < res.score) res = {wk.pairs[2 * bi], wk.pairs[2 * bi + 1], best};
    }
    return res;
}

// The spec of run_estimate from the binding's arguments (checked: shapes and index ranges).
EstimateSpec estimate_spec(const Config& cf, int keep_psi, bool symmetric, const In<int32_t, 1>& swap_index,
                           const In<double, 1>& normals, double fine_std) {
    const Geometry& g = cf.g;
    if (cf.n_psi == 0) throw std::runtime_error("estimate needs a WarpKernel");
    if (keep_psi < 0 || keep_psi > cf.n_psi) throw std::invalid_argument("keep_psi must lie in [0, n_psi]");
    const std::size_t cells = static_cast<std::size_t>(g.n_lanes) * cf.n_psi;
    EstimateSpec sp;
    sp.keep = keep_psi;
    sp.symmetric = symmetric;
    if (symmetric) {
        if (!g.mirrored) throw std::invalid_argument("symmetric estimate needs inversion-symmetric scale planes");
        if (swap_index.shape(0) != cells) throw std::invalid_argument("swap_index must have n_alpha * n_psi entries");
        for (std::size_t i = 0; i < cells; ++i)
            if (swap_index.data()[i] < 0 || static_cast<std::size_t>(swap_index.data()[i]) >= cells)
                throw std::invalid_argument("swap_index values must lie in [0, n_alpha * n_psi)");
        sp.swap_index = swap_index.data();
    }
    if (normals.shape(0) % 2 != 0) throw std::invalid_argument("normals must hold 2 * n_fine draws");
    sp.n_fine = static_cast<int>(normals.shape(0) / 2);
    sp.normals = normals.data();
    for (std::size_t i = 0; i < normals.shape(0); ++i)
        if (!std::isfinite(normals.data()[i])) throw std::invalid_argument("normals must be finite");
    if (!(std::isfinite(fine_std) && fine_std >= 0)) throw std::invalid_argument("fine_std must be finite and >= 0");
    sp.fine_std = fine_std;
    sp.channels = static_cast<double>(g.c);
    return sp;
}

// The scale-plane stack of one pair: owns its planes, immutable once built (every method is const
// and keeps its working memory local), so any number of stacks of one kernel can live at once and
// be read from several threads.
class Stack {
public:
    Stack(std::shared_ptr<Config> cfg, std::unique_ptr<Scratch> s) : cfg_(std::move(cfg)), s_(std::move(s)) {}
    Stack(Stack&&) noexcept = default;
    Stack& operator=(Stack&&) = delete;
    Stack(const Stack&) = delete;
    ~Stack() {
        if (s_) cfg_->give(std::move(s_));
    }

    Out<float> planes() const {
        const Geometry& g = cfg_->g;
        const int w = g.w, K = g.n_planes;
        float* d;
        auto out = new_array<float>({static_cast<std::size_t>(K), static_cast<std::size_t>(w),
                                     static_cast<std::size_t>(w)},
                                    &d);
        const uint8_t* P = s_->P();
        for (int k = 0; k < K; ++k)
            for (int i = 0; i < w; ++i)
                for (int j = 0; j < w; ++j) {
                    const int delta = ((j - i) % w + w) % w;
                    const uint8_t q =
                        P[((static_cast<std::size_t>(k) * w + delta) * g.alpha_step + i % g.alpha_step) * g.plane_row_bytes +
                          i / g.alpha_step];
                    d[(static_cast<std::size_t>(k) * w + i) * w + j] = static_cast<float>(q) / g.qscale;
                }
        return out;
    }

    // MinWarping's estimate from this stack (coarse, symmetric and fine search as in run_estimate).
    // With return_grid (symmetric only) also the float64 [n_alpha, n_psi] symmetric coarse grid the
    // search took its minimum from (wrapper units; inf: not searched), else None.
    nb::tuple estimate(int keep_psi, bool symmetric, const In<int32_t, 1>& swap_index, const In<double, 1>& normals,
                       double fine_std, bool return_grid) const {
        const Config& cf = *cfg_;
        if (return_grid && !symmetric) throw std::invalid_argument("estimate: return_grid needs the symmetric search");
        const EstimateSpec sp = estimate_spec(cf, keep_psi, symmetric, swap_index, normals, fine_std);
        std::unique_ptr<Scratch> bwd = symmetric ? cfg_->take() : nullptr;
        EstimateResult r;
        EstimateWork wk;
        {
            nb::gil_scoped_release rel;
            r = run_estimate(cf, s_->P(), bwd.get(), sp, wk);
        }
        if (bwd) cfg_->give(std::move(bwd));
        if (!return_grid) return nb::make_tuple(r.a, r.p, r.score, nb::none());
        double* d;
        auto out = new_array<double>({static_cast<std::size_t>(cf.g.n_lanes), static_cast<std::size_t>(cf.n_psi)}, &d);
        std::copy(wk.total.begin(), wk.total.end(), d);
        return nb::make_tuple(r.a, r.p, r.score, out);
    }

    // The stack of the swapped pair (current, snapshot), from these planes (no second quantisation).
    Stack swapped() const {
        const Geometry& g = cfg_->g;
        if (!g.mirrored)
            throw std::invalid_argument(
                "swapped: needs inversion-symmetric scale planes (plane K-1-k magnifying the other image with "
                "plane k's tables)");
        std::unique_ptr<Scratch> s = cfg_->take();
        {
            nb::gil_scoped_release rel;
            cfg_->ops->swapped(g, s_->P(), *s);
        }
        return Stack(cfg_, std::move(s));
    }

    Out<float> compass_sums() const {
        const Geometry& g = cfg_->g;
        std::vector<uint32_t> csum(g.w, 0);
        {
            nb::gil_scoped_release rel;
            cfg_->ops->compass(g, s_->P(), csum.data());
        }
        float* d;
        auto out = new_array<float>({static_cast<std::size_t>(g.w)}, &d);
        for (int i = 0; i < g.w; ++i) d[i] = static_cast<float>(csum[i]) / g.qscale;
        return out;
    }

    nb::tuple search(int keep_psi, bool return_grid) const {
        require_search();
        const Config& cf = *cfg_;
        const Geometry& g = cf.g;
        if (keep_psi < 0 || keep_psi > cf.n_psi) throw std::invalid_argument("keep_psi must lie in [0, n_psi]");
        std::vector<uint32_t> grid;
        if (return_grid) grid.assign(static_cast<std::size_t>(g.n_lanes) * cf.n_psi, std::numeric_limits<uint32_t>::max());
        std::vector<uint16_t> buf(search_buf_len(g), 0);
        std::vector<uint32_t> csum(g.w, 0);
        std::vector<int> order;
        SearchResult res;
        {
            nb::gil_scoped_release rel;
            res = run_search(g, cf.covers, *cf.ops, s_->P(), cf.n_psi, keep_psi, return_grid ? grid.data() : nullptr,
                             buf, csum, order);
        }
        const float score = static_cast<float>(res.best) / g.qscale;
        if (!return_grid) return nb::make_tuple(res.a, res.p, score, nb::none());
        float* d;
        auto out = new_array<float>({static_cast<std::size_t>(g.n_lanes), static_cast<std::size_t>(cf.n_psi)}, &d);
        for (std::size_t i = 0; i < grid.size(); ++i)
            d[i] = grid[i] == std::numeric_limits<uint32_t>::max() ? std::numeric_limits<float>::infinity()
                                                                   : static_cast<float>(grid[i]) / g.qscale;
        return nb::make_tuple(res.a, res.p, score, out);
    }

    Out<float> scores(In<int32_t, 2> pairs) const {
        require_search();
        if (pairs.shape(1) != 2) throw std::invalid_argument("pairs must have shape (n, 2)");
        const Config& cf = *cfg_;
        const std::size_t n = pairs.shape(0);
        float* d;
        auto out = new_array<float>({n}, &d);
        const int32_t* pr = pairs.data();
        {
            nb::gil_scoped_release rel;
            std::vector<uint32_t> sums(n, 0);
            pn::fine_scores(cf.g, cf.covers, *cf.ops, s_->P(), pr, n, sums.data());
            for (std::size_t i = 0; i < n; ++i) d[i] = static_cast<float>(sums[i]) / cf.g.qscale;
        }
        return out;
    }

private:
    void require_search() const {
        if (cfg_->n_psi == 0)
            throw std::runtime_error("search and scores need a stack of a WarpKernel (this one is a CompassKernel's)");
    }

    std::shared_ptr<Config> cfg_;
    std::unique_ptr<Scratch> s_;
};

int resolve_threads(int threads, std::size_t n) {
    if (threads < 0) throw std::invalid_argument("threads must be >= 0 (0 = hardware concurrency)");
    int t = threads == 0 ? static_cast<int>(std::thread::hardware_concurrency()) : threads;
    t = std::max(1, t);
    return static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(t), std::max<std::size_t>(n, 1)));
}

// Runs body(scratch, index) for index in [0, n) on `threads` threads, one scratch each (two with
// second: body(scratch, second scratch, index)). Memory: one or two scratches per thread, whatever n.
template <bool kTwo = false, class F>
void parallel_pairs(Config& cf, std::size_t n, int threads, F&& body) {
    std::atomic<std::size_t> next{0};
    std::atomic<bool> bad{false};
    std::exception_ptr err;
    std::atomic<bool> has_err{false};
    auto worker = [&]() {
        try {
            std::unique_ptr<Scratch> s = cf.take();
            std::unique_ptr<Scratch> s2 = kTwo ? cf.take() : nullptr;
            for (std::size_t i = next++; i < n; i = next++) {
                bool ok;
                if constexpr (kTwo) ok = body(*s, *s2, i);
                else ok = body(*s, i);
                if (!ok) bad = true;
            }
            cf.give(std::move(s));
            if (s2) cf.give(std::move(s2));
        } catch (...) {
            bool expected = false;
            if (has_err.compare_exchange_strong(expected, true)) err = std::current_exception();
        }
    };
    {
        nb::gil_scoped_release rel;
        if (threads <= 1) {
            worker();
        } else {
            std::vector<std::thread> pool;
            pool.reserve(threads);
            for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
            for (auto& th : pool) th.join();
        }
    }
    if (has_err) std::rethrow_exception(err);
    if (bad) throw std::invalid_argument("query/maps contain NaN or infinite values");
}

// The query of a batch, prepared once: its statistics and its quantised variants. A pair whose
// quantisation (which depends on both images) equals the shared one reads these variants; any other
// pair quantises the query itself. Either way the pair's stack is the one stack() would build.
struct SharedQuery {
    const float* data = nullptr;
    bool is_snapshot = true;
    ImageStats stats;
    SideImages images;

    SharedQuery(Config& cf, const float* query, bool query_is_snapshot, const float* first_map)
        : data(query), is_snapshot(query_is_snapshot) {
        const Geometry& g = cf.g;
        stats = cf.ops->stats(g, query);
        if (!stats.finite) throw std::invalid_argument("query contains NaN or infinite values");
        images.init(g, query_is_snapshot ? pn::kSnapshotSide : pn::kCurrentSide);
        const ImageStats first = first_map ? cf.ops->stats(g, first_map) : stats;
        if (!first.finite) return;  // the pair loop reports the bad map
        std::unique_ptr<Scratch> work = cf.take();
        cf.ops->quantise(g, query, quant_with(g, first), *work, images);
        cf.give(std::move(work));
    }

    PairQuant quant_with(const Geometry& g, const ImageStats& map) const {
        return is_snapshot ? pn::pair_quant(g, stats, map) : pn::pair_quant(g, map, stats);
    }

    // the stack of (query, map) in s (the query in the snapshot role if is_snapshot); false if the
    // map is not finite
    bool build(const Geometry& g, const Ops& ops, const float* map, Scratch& s) const {
        const ImageStats ms = ops.stats(g, map);
        if (!ms.finite) return false;
        const PairQuant q = quant_with(g, ms);
        SideImages& map_side = is_snapshot ? s.cur : s.snap;
        SideImages& own_query = is_snapshot ? s.snap : s.cur;
        ops.quantise(g, map, q, s, map_side);
        const SideImages* query_side = &images;
        if (!(q == images.quant)) {
            ops.quantise(g, data, q, s, own_query);
            query_side = &own_query;
        }
        ops.planes(g, is_snapshot ? *query_side : s.snap, is_snapshot ? s.cur : *query_side, s);
        return true;
    }
};

// What both kernels share: building stacks, the batched compass, ISA and quantisation scale.
class KernelBase {
public:
    explicit KernelBase(std::shared_ptr<Config> cfg) : cfg_(std::move(cfg)) {}

    Stack stack(const In<float, 3>& snap, const In<float, 3>& cur) {
        const Geometry& g = cfg_->g;
        check_image(snap, g, "snapshot");
        check_image(cur, g, "current");
        std::unique_ptr<Scratch> s = cfg_->take();
        bool ok;
        {
            nb::gil_scoped_release rel;
            ok = pn::build_stack(g, *cfg_->ops, snap.data(), cur.data(), *s);
        }
        if (!ok) {
            cfg_->give(std::move(s));
            throw std::invalid_argument("snapshot/current contain NaN or infinite values");
        }
        return Stack(cfg_, std::move(s));
    }

    nb::tuple compass_batch(const In<float, 3>& query, const In<float, 4>& maps, bool query_is_snapshot, int threads) {
        const Geometry& g = cfg_->g;
        check_image(query, g, "query");
        check_maps(maps, g);
        const std::size_t n = maps.shape(0), npx = static_cast<std::size_t>(g.h) * g.w * g.c;
        int32_t* pp;
        float* pd;
        auto op = new_array<int32_t>({n}, &pp);
        auto od = new_array<float>({n}, &pd);
        const float* m = maps.data();
        const Ops& ops = *cfg_->ops;
        std::unique_ptr<SharedQuery> shared;
        {
            nb::gil_scoped_release rel;
            shared = std::make_unique<SharedQuery>(*cfg_, query.data(), query_is_snapshot, n > 0 ? m : nullptr);
        }
        parallel_pairs(*cfg_, n, resolve_threads(threads, n), [&](Scratch& s, std::size_t i) {
            thread_local std::vector<uint32_t> csum;
            csum.assign(g.w, 0);
            if (!shared->build(g, ops, m + i * npx, s)) return false;
            ops.compass(g, s.P(), csum.data());
            const auto it = std::min_element(csum.begin(), csum.end());
            pp[i] = static_cast<int32_t>(it - csum.begin());
            pd[i] = static_cast<float>(*it) / g.qscale / static_cast<float>(g.w);
            return true;
        });
        return nb::make_tuple(op, od);
    }

    std::string isa() const { return pn::isa_name(cfg_->isa); }
    float qscale() const { return cfg_->g.qscale; }
    int qmax() const { return cfg_->g.qmax; }
    bool mirrored() const { return cfg_->g.mirrored; }

protected:
    std::shared_ptr<Config> cfg_;
};

class WarpKernel : public KernelBase {
public:
    WarpKernel(int h, int w, int c, In<int8_t, 1> side, In<int32_t, 2> row0, In<float, 2> frac,
               In<int32_t, 1> offsets, In<int32_t, 1> shift, In<int32_t, 1> plane, int n_alpha, int n_psi,
               int distance, const std::string& isa)
        : KernelBase(std::make_shared<Config>(make_geo(h, w, c, side, row0, frac, n_alpha, n_psi, distance),
                                              pn::parse_isa(isa.c_str()))) {
        if (offsets.shape(0) != static_cast<std::size_t>(w) + 1 || shift.shape(0) != plane.shape(0))
            throw std::invalid_argument("template: offsets must be [w + 1], shift and plane [E]");
        cfg_->covers = pn::make_covers(cfg_->g, offsets.data(), shift.data(), plane.data(),
                                   static_cast<int>(shift.shape(0)));
        cfg_->n_psi = n_psi;
    }

    nb::tuple search_batch(const In<float, 3>& query, const In<float, 4>& maps, bool query_is_snapshot, int keep_psi,
                           int threads) {
        const Config& cf = *cfg_;
        const Geometry& g = cf.g;
        check_image(query, g, "query");
        check_maps(maps, g);
        if (keep_psi < 0 || keep_psi > cf.n_psi) throw std::invalid_argument("keep_psi must lie in [0, n_psi]");
        const std::size_t n = maps.shape(0), npx = static_cast<std::size_t>(g.h) * g.w * g.c;
        int32_t *pa, *pp;
        float* pd;
        auto oa = new_array<int32_t>({n}, &pa);
        auto op = new_array<int32_t>({n}, &pp);
        auto od = new_array<float>({n}, &pd);
        const float* m = maps.data();
        const Ops& ops = *cf.ops;
        const int n_psi = cf.n_psi;
        std::unique_ptr<SharedQuery> shared;
        {
            nb::gil_scoped_release rel;
            shared = std::make_unique<SharedQuery>(*cfg_, query.data(), query_is_snapshot, n > 0 ? m : nullptr);
        }
        parallel_pairs(*cfg_, n, resolve_threads(threads, n), [&](Scratch& s, std::size_t i) {
            thread_local std::vector<uint16_t> buf;
            thread_local std::vector<uint32_t> csum;
            thread_local std::vector<int> order;
            buf.assign(search_buf_len(g), 0);
            csum.assign(g.w, 0);
            if (!shared->build(g, ops, m + i * npx, s)) return false;
            SearchResult r = run_search(g, cf.covers, ops, s.P(), n_psi, keep_psi, nullptr, buf, csum, order);
            pa[i] = r.a;
            pp[i] = r.p;
            pd[i] = static_cast<float>(r.best) / g.qscale / static_cast<float>(g.w);
            return true;
        });
        return nb::make_tuple(oa, op, od);
    }

    nb::tuple estimate_batch(const In<float, 3>& query, const In<float, 4>& maps, bool query_is_snapshot, int keep_psi,
                             bool symmetric, const In<int32_t, 1>& swap_index, const In<double, 1>& normals,
                             double fine_std, int threads) {
        const Config& cf = *cfg_;
        const Geometry& g = cf.g;
        check_image(query, g, "query");
        check_maps(maps, g);
        const EstimateSpec sp = estimate_spec(cf, keep_psi, symmetric, swap_index, normals, fine_std);
        const std::size_t n = maps.shape(0), npx = static_cast<std::size_t>(g.h) * g.w * g.c;
        int32_t *pa, *pp;
        double* pd;
        auto oa = new_array<int32_t>({n}, &pa);
        auto op = new_array<int32_t>({n}, &pp);
        auto od = new_array<double>({n}, &pd);
        const float* m = maps.data();
        const Ops& ops = *cf.ops;
        std::unique_ptr<SharedQuery> shared;
        {
            nb::gil_scoped_release rel;
            shared = std::make_unique<SharedQuery>(*cfg_, query.data(), query_is_snapshot, n > 0 ? m : nullptr);
        }
        parallel_pairs<true>(*cfg_, n, resolve_threads(threads, n), [&](Scratch& s, Scratch& bwd, std::size_t i) {
            thread_local EstimateWork wk;
            if (!shared->build(g, ops, m + i * npx, s)) return false;
            const EstimateResult r = run_estimate(cf, s.P(), &bwd, sp, wk);
            pa[i] = r.a;
            pp[i] = r.p;
            pd[i] = r.score;
            return true;
        });
        return nb::make_tuple(oa, op, od);
    }

private:
    static Geometry make_geo(int h, int w, int c, const In<int8_t, 1>& side, const In<int32_t, 2>& row0,
                             const In<float, 2>& frac, int n_alpha, int n_psi, int distance) {
        if (n_alpha < 1 || n_psi < 1 || w % n_alpha != 0 || w % n_psi != 0)
            throw std::invalid_argument("w must be a multiple of n_alpha and n_psi");
        return geometry_from(h, w, c, side, row0, frac, distance, w / n_alpha, true);
    }
};

class CompassKernel : public KernelBase {
public:
    CompassKernel(int h, int w, int c, In<int8_t, 1> side, In<int32_t, 2> row0, In<float, 2> frac, int distance,
                  const std::string& isa)
        : KernelBase(std::make_shared<Config>(geometry_from(h, w, c, side, row0, frac, distance, 1, false),
                                              pn::parse_isa(isa.c_str()))) {}
};

// Binds the members every kernel class has (nanobind sees each class on its own).
template <class K, class C>
void bind_common(C& cls) {
    cls.def("stack", [](K& k, const In<float, 3>& s, const In<float, 3>& c) { return k.stack(s, c); },
            "snapshot"_a.noconvert(), "current"_a.noconvert(),
            "A new, independent scale-plane stack of one pair (float32 [h, w, c] each).")
        .def("compass_batch",
             [](K& k, const In<float, 3>& q, const In<float, 4>& m, bool qs, int t) {
                 return k.compass_batch(q, m, qs, t);
             },
             "query"_a.noconvert(), "maps"_a.noconvert(), "query_is_snapshot"_a, "threads"_a = 0,
             "int32 [N] psi columns and float32 [N] d_min of one query against N maps.")
        .def_prop_ro("isa", [](const K& k) { return k.isa(); })
        .def_prop_ro("qscale", [](const K& k) { return k.qscale(); })
        .def_prop_ro("qmax", [](const K& k) { return k.qmax(); })
        .def_prop_ro("mirrored", [](const K& k) { return k.mirrored(); },
                     "Whether plane K-1-k magnifies the other image with plane k's tables (Stack.swapped works).");
}

nb::tuple hamming_match(const In<uint8_t, 2>& a, const In<uint8_t, 2>& b) {
    if (a.shape(1) != b.shape(1))
        throw std::invalid_argument("hamming_match: descriptor sizes differ: " + std::to_string(a.shape(1)) +
                                    " and " + std::to_string(b.shape(1)) + " bytes");
    if (a.shape(0) > static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
        b.shape(0) > static_cast<std::size_t>(std::numeric_limits<int>::max()) || a.shape(1) > 4096)
        throw std::invalid_argument("hamming_match: too many descriptors or bytes per descriptor");
    const int n = static_cast<int>(a.shape(0)), m = static_cast<int>(b.shape(0)), bytes = static_cast<int>(a.shape(1));
    pn::HammingResult r;
    {
        nb::gil_scoped_release rel;
        r = pn::hamming_nearest(a.data(), n, b.data(), m, bytes);
    }
    auto out = [](const std::vector<int32_t>& v) {
        int32_t* d = nullptr;
        auto arr = new_array<int32_t>({v.size()}, &d);
        std::copy(v.begin(), v.end(), d);
        return arr;
    };
    return nb::make_tuple(out(r.j1), out(r.d1), out(r.d2), out(r.col_arg));
}

Out<float> nsad_planes(const In<float, 3>& a, const In<float, 3>& b, int channels, float eps, int threads) {
    if (a.shape(0) != b.shape(0) || a.shape(1) != b.shape(1) || a.shape(2) != b.shape(2))
        throw std::invalid_argument("nsad_planes: a and b must have the same shape [N, w, h]");
    const std::size_t n = a.shape(0), w = a.shape(1), h = a.shape(2);
    if (channels < 1 || n < 1 || n % static_cast<std::size_t>(channels) != 0 || w < 1 || h < 1 ||
        n > static_cast<std::size_t>(std::numeric_limits<int>::max()) || w > (1u << 15) || h > (1u << 15))
        throw std::invalid_argument("nsad_planes: expected float32 [N, w, h] with N a positive multiple of channels (" +
                                    std::to_string(channels) + "), 1 <= w, h <= 32768");
    float* d = nullptr;
    auto out = new_array<float>({n / channels, w, w}, &d);
    {
        nb::gil_scoped_release rel;
        pn::nsad_planes(a.data(), b.data(), static_cast<int>(n), static_cast<int>(w), static_cast<int>(h), channels, eps,
                        d, std::max(1, threads));
    }
    return out;
}

Out<int64_t> nonzero_positions(const In<float, 1>& x) {
    std::vector<int64_t> pos;
    {
        nb::gil_scoped_release rel;
        pn::nonzero_positions(x.data(), x.shape(0), pos);
    }
    int64_t* d = nullptr;
    auto out = new_array<int64_t>({pos.size()}, &d);
    std::copy(pos.begin(), pos.end(), d);
    return out;
}

// level == nullptr: raw entries (level 0 everywhere, as grid_winners reads them).
pn::FloatTemplate float_template(const In<float, 4>& stack, const In<int32_t, 1>& offsets, const int32_t* level,
                                 std::size_t n_level, const In<int32_t, 1>& plane, const In<int32_t, 1>& shift,
                                 const char* what) {
    const std::size_t w = stack.shape(3);
    if (stack.shape(2) != w || w < 1 || w > (1u << 15) || stack.shape(1) < 1 ||
        stack.shape(1) > static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
        stack.shape(0) > static_cast<std::size_t>(std::numeric_limits<int>::max()))
        throw std::invalid_argument(std::string(what) + ": stack must be float32 [B, K, w, w] with 1 <= w <= 32768");
    if (offsets.shape(0) != w + 1)
        throw std::invalid_argument(std::string(what) + ": offsets must be int32 [w + 1] = [" + std::to_string(w + 1) +
                                    "], got [" + std::to_string(offsets.shape(0)) + "]");
    const std::size_t e = shift.shape(0);
    if ((level != nullptr && n_level != e) || plane.shape(0) != e || offsets.data()[w] != static_cast<int32_t>(e) ||
        e > static_cast<std::size_t>(std::numeric_limits<int32_t>::max()))
        throw std::invalid_argument(std::string(what) + ": level, plane and shift must be int32 [E] with E = offsets[w]");
    for (std::size_t x = 0; x < w; ++x)
        if (offsets.data()[x] < 0 || offsets.data()[x] > offsets.data()[x + 1])
            throw std::invalid_argument(std::string(what) + ": offsets must be non-decreasing from 0");
    pn::FloatTemplate t;
    t.w = static_cast<int>(w);
    t.offsets = offsets.data();
    t.level = level;
    t.plane = plane.data();
    t.shift = shift.data();
    return t;
}

Out<float> grid_min_scores(const In<float, 4>& stack, const In<int32_t, 1>& offsets, const In<int32_t, 1>& level,
                           const In<int32_t, 1>& plane, const In<int32_t, 1>& shift, int n_alpha, int n_psi,
                           int threads) {
    const pn::FloatTemplate t = float_template(stack, offsets, level.data(), level.shape(0), plane, shift,
                                                 "grid_min_scores");
    if (n_alpha < 1 || n_psi < 1 || t.w % n_alpha != 0 || t.w % n_psi != 0)
        throw std::invalid_argument("grid_min_scores: n_alpha and n_psi must divide the width " + std::to_string(t.w));
    float* d = nullptr;
    const std::size_t b = stack.shape(0);
    auto out = new_array<float>({b, static_cast<std::size_t>(n_alpha), static_cast<std::size_t>(n_psi)}, &d);
    {
        nb::gil_scoped_release rel;
        pn::grid_min_scores(stack.data(), static_cast<int>(b), static_cast<int>(stack.shape(1)), t, n_alpha, n_psi, d,
                            std::max(1, threads));
    }
    return out;
}

Out<float> pair_min_scores(const In<float, 4>& stack, const In<int32_t, 1>& offsets, const In<int32_t, 1>& level,
                           const In<int32_t, 1>& plane, const In<int32_t, 1>& shift, const In<int64_t, 2>& alpha_col,
                           const In<int64_t, 2>& psi_col, int threads) {
    const pn::FloatTemplate t = float_template(stack, offsets, level.data(), level.shape(0), plane, shift,
                                                 "pair_min_scores");
    const std::size_t b = stack.shape(0), h = alpha_col.shape(1), rows = alpha_col.shape(0);
    if ((rows != b && rows != 1) || psi_col.shape(0) != rows || psi_col.shape(1) != h ||
        h > static_cast<std::size_t>(std::numeric_limits<int>::max()))
        throw std::invalid_argument("pair_min_scores: alpha_col and psi_col must be int64 [B, H] or [1, H] (shared), "
                                    "with B = the stack's batch");
    float* d = nullptr;
    auto out = new_array<float>({b, h}, &d);
    {
        nb::gil_scoped_release rel;
        pn::pair_min_scores(stack.data(), static_cast<int>(b), static_cast<int>(stack.shape(1)), t, alpha_col.data(),
                            psi_col.data(), static_cast<int>(h), rows == 1 && b != 1, d, std::max(1, threads));
    }
    return out;
}

Out<float> grid_softmin_scores(const In<float, 4>& stack, const In<int32_t, 1>& offsets, const In<int32_t, 1>& level,
                               const In<int32_t, 1>& plane, const In<int32_t, 1>& shift, int n_alpha, int n_psi,
                               float temperature, int threads) {
    const pn::FloatTemplate t = float_template(stack, offsets, level.data(), level.shape(0), plane, shift,
                                                 "grid_softmin_scores");
    float* d = nullptr;
    const std::size_t b = stack.shape(0);
    auto out = new_array<float>({b, static_cast<std::size_t>(std::max(n_alpha, 0)),
                                 static_cast<std::size_t>(std::max(n_psi, 0))}, &d);
    {
        nb::gil_scoped_release rel;
        pn::grid_softmin_scores(stack.data(), static_cast<int>(b), static_cast<int>(stack.shape(1)), t, n_alpha, n_psi,
                                temperature, d, std::max(1, threads));
    }
    return out;
}

Out<float> grid_softmin_grad(const In<float, 4>& stack, const In<int32_t, 1>& offsets, const In<int32_t, 1>& level,
                             const In<int32_t, 1>& plane, const In<int32_t, 1>& shift, int n_alpha, int n_psi,
                             float temperature, const In<float, 3>& grad, int threads) {
    const pn::FloatTemplate t = float_template(stack, offsets, level.data(), level.shape(0), plane, shift,
                                                 "grid_softmin_grad");
    const std::size_t b = stack.shape(0);
    if (grad.shape(0) != b || n_alpha < 1 || n_psi < 1 || grad.shape(1) != static_cast<std::size_t>(n_alpha) ||
        grad.shape(2) != static_cast<std::size_t>(n_psi))
        throw std::invalid_argument("grid_softmin_grad: grad must be float32 [B, n_alpha, n_psi] with B = the stack's "
                                    "batch");
    float* d = nullptr;
    auto out = new_array<float>({b, stack.shape(1), stack.shape(2), stack.shape(3)}, &d);
    std::fill(d, d + b * stack.shape(1) * stack.shape(2) * stack.shape(3), 0.0f);
    {
        nb::gil_scoped_release rel;
        pn::grid_softmin_grad(stack.data(), static_cast<int>(b), static_cast<int>(stack.shape(1)), t, n_alpha, n_psi,
                              temperature, grad.data(), d, std::max(1, threads));
    }
    return out;
}

Out<int64_t> grid_winners(const In<float, 4>& stack, const In<int32_t, 1>& offsets, const In<int32_t, 1>& plane,
                          const In<int32_t, 1>& shift, const In<int64_t, 2>& alpha_col, const In<int64_t, 2>& psi_col) {
    const std::size_t b = stack.shape(0), h = alpha_col.shape(1);
    if (alpha_col.shape(0) != b || psi_col.shape(0) != b || psi_col.shape(1) != h ||
        h > static_cast<std::size_t>(std::numeric_limits<int>::max()))
        throw std::invalid_argument("grid_winners: alpha_col and psi_col must be int64 [B, H] with B = the stack's batch");
    const pn::FloatTemplate t = float_template(stack, offsets, nullptr, 0, plane, shift, "grid_winners");
    int64_t* d = nullptr;
    auto out = new_array<int64_t>({b, h, stack.shape(3)}, &d);
    {
        nb::gil_scoped_release rel;
        pn::grid_winners(stack.data(), static_cast<int>(b), static_cast<int>(stack.shape(1)), t, alpha_col.data(),
                         psi_col.data(), static_cast<int>(h), d);
    }
    return out;
}

void check_bearings(const In<double, 2>& x1, const In<double, 2>& x2, const char* what) {
    if (x1.shape(1) != 3 || x2.shape(1) != 3 || x1.shape(0) != x2.shape(0))
        throw std::invalid_argument(std::string(what) + ": x1 and x2 must be float64 [n, 3] of the same shape");
    if (x1.shape(0) > static_cast<std::size_t>(std::numeric_limits<int>::max()))
        throw std::invalid_argument(std::string(what) + ": too many bearing pairs");
}

Out<double> opengv_errors(const In<double, 3>& R, const In<double, 2>& t, const In<double, 2>& x1,
                          const In<double, 2>& x2) {
    check_bearings(x1, x2, "opengv_errors");
    if (R.shape(1) != 3 || R.shape(2) != 3 || t.shape(1) != 3 || R.shape(0) != t.shape(0) ||
        R.shape(0) > static_cast<std::size_t>(std::numeric_limits<int>::max()))
        throw std::invalid_argument("opengv_errors: R must be float64 [k, 3, 3] and t float64 [k, 3]");
    const int k = static_cast<int>(R.shape(0)), n = static_cast<int>(x1.shape(0));
    double* d = nullptr;
    auto out = new_array<double>({R.shape(0), x1.shape(0)}, &d);
    {
        nb::gil_scoped_release rel;
        pn::opengv_errors(R.data(), t.data(), k, x1.data(), x2.data(), n, d);
    }
    return out;
}

nb::tuple planar_two_point(const In<double, 2>& x1, const In<double, 2>& x2) {
    check_bearings(x1, x2, "planar_two_point");
    if (x1.shape(0) != 2) throw std::invalid_argument("planar_two_point: needs exactly 2 bearing pairs");
    double R[18], t[6];
    const int k = pn::planar_two_point(x1.data(), x2.data(), R, t);
    double *rd = nullptr, *td = nullptr;
    auto Ro = new_array<double>({static_cast<std::size_t>(k), 3, 3}, &rd);
    auto to = new_array<double>({static_cast<std::size_t>(k), 3}, &td);
    std::copy(R, R + 9 * k, rd);
    std::copy(t, t + 3 * k, td);
    return nb::make_tuple(Ro, to);
}

nb::tuple ransac_two_point(const In<double, 2>& x1, const In<double, 2>& x2, const In<int32_t, 2>& samples,
                           double epsilon, double log_fail, int every) {
    check_bearings(x1, x2, "ransac_two_point");
    const int n = static_cast<int>(x1.shape(0));
    if (samples.shape(1) != 2 || samples.shape(0) > static_cast<std::size_t>(std::numeric_limits<int>::max()))
        throw std::invalid_argument("ransac_two_point: samples must be int32 [m, 2]");
    const int m = static_cast<int>(samples.shape(0));
    for (std::size_t i = 0; i < 2 * samples.shape(0); ++i)
        if (samples.data()[i] < 0 || samples.data()[i] >= n)
            throw std::invalid_argument("ransac_two_point: sample index out of range [0, " + std::to_string(n) + ")");
    if (!(epsilon > 0.0) || !(log_fail < 0.0) || every < 1)
        throw std::invalid_argument("ransac_two_point: epsilon must be > 0, log_fail < 0 and every >= 1");
    pn::RansacResult r;
    {
        nb::gil_scoped_release rel;
        r = pn::ransac_two_point(x1.data(), x2.data(), n, samples.data(), m, epsilon, log_fail, every);
    }
    double *rd = nullptr, *td = nullptr;
    bool* id = nullptr;
    auto Ro = new_array<double>({3, 3}, &rd);
    auto to = new_array<double>({3}, &td);
    auto io = new_array<bool>({static_cast<std::size_t>(n)}, &id);
    std::copy(r.R, r.R + 9, rd);
    std::copy(r.t, r.t + 3, td);
    for (int i = 0; i < n; ++i) id[i] = r.inliers[static_cast<std::size_t>(i)] != 0;
    return nb::make_tuple(r.found, Ro, to, io, r.iterations, r.count, r.cost);
}

std::string cpu_features() {
    std::string s;
    for (Isa i : {Isa::avx512, Isa::avx2, Isa::scalar})
        if (pn::cpu_has(i)) s += std::string(s.empty() ? "" : " ") + pn::isa_name(i);
    return s;
}

}  // namespace

NB_MODULE(_kernels, m) {
    m.doc() = "panonav private native kernels (Visual Compass / MinWarping), runtime ISA dispatch";
    m.def("cpu_features", &cpu_features, "Kernel ISAs this CPU supports, best first (e.g. 'avx512 avx2 scalar').");
    m.def("opengv_errors", &opengv_errors, "R"_a.noconvert(), "t"_a.noconvert(), "x1"_a.noconvert(), "x2"_a.noconvert(),
          "float64 [k, n] OpenGV reprojection errors (1 - f1.r1) + (1 - f2.r2) of n unit bearing pairs x1, x2 "
          "(float64 [n, 3]) under k poses x2 = R x1 + t (R float64 [k, 3, 3], t float64 [k, 3]); inf where the rays "
          "do not triangulate.");
    m.def("planar_two_point", &planar_two_point, "x1"_a.noconvert(), "x2"_a.noconvert(),
          "(R float64 [k, 3, 3], t float64 [k, 3]), k <= 2: planar poses (rotation about z, |t| = 1, t_z = 0) of "
          "2 bearing pairs float64 [2, 3], each with both points in front of both cameras.");
    m.def("ransac_two_point", &ransac_two_point, "x1"_a.noconvert(), "x2"_a.noconvert(), "samples"_a.noconvert(),
          "epsilon"_a, "log_fail"_a, "every"_a,
          "Planar two-point RANSAC over int32 [m, 2] samples in order, stopping at the confidence given by "
          "log_fail = log(1 - confidence), checked after every `every`-th sample: (found, R float64 [3, 3], t float64 [3], inliers bool [n], iterations, "
          "inlier count, summed inlier error).");
    m.def("hamming_match", &hamming_match, "a"_a.noconvert(), "b"_a.noconvert(),
          "Exact Hamming nearest neighbours of uint8 [n, B] and [m, B] bit strings: int32 [n] nearest column, "
          "int32 [n] its distance, int32 [n] second smallest distance (INT32_MAX if none), int32 [m] nearest row "
          "of every column (ties: lowest index).");

    m.def("nsad_planes", &nsad_planes, "a"_a.noconvert(), "b"_a.noconvert(), "channels"_a, "eps"_a, "threads"_a = 1,
          "float32 [N / channels, w, w] NSAD between every column i of a and j of b (float32 [N, w, h], planes in "
          "groups of `channels` whose NSADs are averaged): sum_r |a - b| / (sum_r |a| + sum_r |b| + eps) (the torch "
          "backend's CPU stack).");
    m.def("nonzero_positions", &nonzero_positions, "x"_a.noconvert(),
          "int64 [n] ascending positions of the nonzero entries of float32 [N] (NaN counts; +-0 do not), one "
          "vector pass (the torch backend's sparse stack backward).");
    m.def("grid_min_scores", &grid_min_scores, "stack"_a.noconvert(), "offsets"_a.noconvert(), "level"_a.noconvert(),
          "plane"_a.noconvert(), "shift"_a.noconvert(), "n_alpha"_a, "n_psi"_a, "threads"_a = 1,
          "float32 [B, n_alpha, n_psi] hard-min MinWarping grid scores of a float32 [B, K, w, w] stack for a "
          "template of sliding-min windows (int32 CSR offsets [w + 1]; level, plane, first shift [E]); grid "
          "steps w / n_alpha and w / n_psi; batch items on `threads` threads (the torch backend's CPU forward).");
    m.def("pair_min_scores", &pair_min_scores, "stack"_a.noconvert(), "offsets"_a.noconvert(), "level"_a.noconvert(),
          "plane"_a.noconvert(), "shift"_a.noconvert(), "alpha_col"_a.noconvert(), "psi_col"_a.noconvert(),
          "threads"_a = 1,
          "float32 [B, H] hard-min MinWarping scores of H (alpha_col, psi_col) hypotheses (int64 [B, H], or [1, H] "
          "shared by the batch; taken mod w) of a float32 [B, K, w, w] stack, template as for grid_min_scores "
          "(the torch backend's CPU fine search).");
    m.def("grid_softmin_scores", &grid_softmin_scores, "stack"_a.noconvert(), "offsets"_a.noconvert(),
          "level"_a.noconvert(), "plane"_a.noconvert(), "shift"_a.noconvert(), "n_alpha"_a, "n_psi"_a,
          "temperature"_a, "threads"_a = 1,
          "float32 [B, n_alpha, n_psi] soft-min MinWarping grid scores (sum over column offsets of "
          "-T log sum exp(-v / T) over their raw entries) of a float32 [B, K, w, w] stack, for a template of "
          "disjoint sliding-sum windows (int32 CSR offsets [w + 1]; level, plane, first shift [E]) that hold every "
          "raw entry once (the torch backend's CPU soft-min forward).");
    m.def("grid_softmin_grad", &grid_softmin_grad, "stack"_a.noconvert(), "offsets"_a.noconvert(),
          "level"_a.noconvert(), "plane"_a.noconvert(), "shift"_a.noconvert(), "n_alpha"_a, "n_psi"_a,
          "temperature"_a, "grad"_a.noconvert(), "threads"_a = 1,
          "float32 [B, K, w, w]: the gradient of sum(grad * grid_softmin_scores(...)) with respect to the stack, "
          "for grad float32 [B, n_alpha, n_psi] (the torch backend's CPU soft-min backward).");
    m.def("grid_winners", &grid_winners, "stack"_a.noconvert(), "offsets"_a.noconvert(), "plane"_a.noconvert(),
          "shift"_a.noconvert(), "alpha_col"_a.noconvert(), "psi_col"_a.noconvert(),
          "int64 [B, H, w] flat index k*w*w + i*w + j into each float32 [K, w, w] stack of the first smallest raw "
          "template entry (int32 CSR offsets [w + 1]; plane, shift [E]) of every column offset for the hypotheses "
          "int64 [B, H] (alpha_col, psi_col); -1 where an offset has no entries (the torch backend's backward).");

    nb::class_<Stack>(m, "Stack", "Immutable scale-plane stack of one pair (made by a kernel's stack()).")
        .def("planes", &Stack::planes, "float32 [K, w, w] dequantised D_k(i, j) (channel sums).")
        .def("swapped", &Stack::swapped,
             "The stack of the swapped pair (current, snapshot), bit-identical to stack(current, snapshot), "
             "built by transposing these planes.")
        .def("estimate", &Stack::estimate, "keep_psi"_a, "symmetric"_a, "swap_index"_a.noconvert(),
             "normals"_a.noconvert(), "fine_std"_a, "return_grid"_a = false,
             "(alpha_col, psi_col, score, grid or None) of MinWarping's coarse, symmetric and fine search on "
             "this stack (WarpKernel stacks; score in channel-mean units, summed over both directions if "
             "symmetric; return_grid, symmetric only: the float64 [n_alpha, n_psi] symmetric coarse grid).")
        .def("compass_sums", &Stack::compass_sums, "float32 [w] compass sums (channel sums).")
        .def("search", &Stack::search, "keep_psi"_a = 0, "return_grid"_a = false,
             "(alpha_col, psi_col, score, grid or None) of the coarse search (WarpKernel stacks).")
        .def("scores", &Stack::scores, "pairs"_a.noconvert(),
             "float32 [n] scores of int32 [n, 2] (alpha_col, psi_col) pairs (WarpKernel stacks).");

    auto warp = nb::class_<WarpKernel>(m, "WarpKernel", "MinWarping kernel: tables, template, search steps.")
        .def(nb::init<int, int, int, In<int8_t, 1>, In<int32_t, 2>, In<float, 2>, In<int32_t, 1>, In<int32_t, 1>,
                      In<int32_t, 1>, int, int, int, const std::string&>(),
             "h"_a, "w"_a, "c"_a, "side"_a.noconvert(), "row0"_a.noconvert(), "frac"_a.noconvert(), "tmpl_offsets"_a.noconvert(), "tmpl_shift"_a.noconvert(), "tmpl_plane"_a.noconvert(),
             "n_alpha"_a, "n_psi"_a, "distance"_a, "isa"_a = "")
        .def("search_batch", &WarpKernel::search_batch, "query"_a.noconvert(), "maps"_a.noconvert(), "query_is_snapshot"_a, "keep_psi"_a = 0,
             "threads"_a = 0, "int32 [N] alpha columns, int32 [N] psi columns, float32 [N] d_min of one query against N maps.")
        .def("estimate_batch", &WarpKernel::estimate_batch, "query"_a.noconvert(), "maps"_a.noconvert(),
             "query_is_snapshot"_a, "keep_psi"_a, "symmetric"_a, "swap_index"_a.noconvert(), "normals"_a.noconvert(),
             "fine_std"_a, "threads"_a = 0,
             "int32 [N] alpha columns, int32 [N] psi columns, float64 [N] scores of Stack.estimate for one query "
             "against N maps on all threads (one or two scratch buffers per thread).");
    bind_common<WarpKernel>(warp);

    auto comp = nb::class_<CompassKernel>(m, "CompassKernel", "Visual Compass kernel: tables only.")
        .def(nb::init<int, int, int, In<int8_t, 1>, In<int32_t, 2>, In<float, 2>, int, const std::string&>(), "h"_a,
             "w"_a, "c"_a, "side"_a.noconvert(), "row0"_a.noconvert(), "frac"_a.noconvert(), "distance"_a, "isa"_a = "");
    bind_common<CompassKernel>(comp);
}
