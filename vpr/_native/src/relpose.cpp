// Relative-pose RANSAC pieces on unit bearing vectors, the native path of vpr.features.ransac.
//
// - opengv_errors: OpenGV's CentralRelativePoseSacProblem error, the same arithmetic as the numpy
//   reference vpr.features.geometry.reprojection_errors (triangulate2: midpoint of the closest
//   points of the two rays; reproject into both cameras; sum of 1 - cos).
// - planar_two_point: poses with rotation R = Rz(theta) and translation t = (tx, ty, 0) from two
//   pairs. The epipolar constraint x2.[t]x R x1 = 0 of one pair is tx u + ty v = 0 with
//   u = c bz ay + s bz ax - by az and v = -c bz ax + s bz ay + bx az (a = x1, b = x2, c = cos theta,
//   s = sin theta); two pairs have a common (tx, ty) iff u1 v2 - u2 v1 = 0. Its quadratic terms are
//   bz1 bz2 (ax1 ay2 - ax2 ay1)(c^2 + s^2), a constant on the unit circle, so the condition is a line
//   D c + E s + G = 0 meeting the unit circle: up to two rotations, each with t along (v, -u); when
//   noise makes the line miss the circle, the circle's point closest to it.
//   poselib's relpose_upright_planar_2pt gives the same poses (the tests compare them).
// - ransac_two_point: the RANSAC loop of vpr.features.ransac over given samples, exactly as its
//   numpy path processes them (same order, same tie-break, same stopping rule).
#include "relpose.hpp"

#include <cmath>
#include <limits>

namespace pn {
namespace {

inline double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// f = M^T v (M row-major 3x3)
inline void mul_t(const double* M, const double* v, double* f) {
    for (int i = 0; i < 3; ++i) f[i] = M[i] * v[0] + M[3 + i] * v[1] + M[6 + i] * v[2];
}

// OpenGV error of one pair for a pose given by R^T's action and t12 = -R^T t.
inline double pair_error(const double* R, const double* t12, const double* a, const double* b) {
    double f2u[3];
    mul_t(R, b, f2u);
    const double c = dot3(a, f2u);
    const double b0 = dot3(a, t12);
    const double b1 = dot3(t12, f2u);
    const double det = c * c - 1.0;
    const double l0 = (c * b1 - b0) / det;
    const double l1 = (b1 - c * b0) / det;
    double p[3], q[3];
    for (int i = 0; i < 3; ++i) {
        p[i] = 0.5 * (l0 * a[i] + t12[i] + l1 * f2u[i]);
        q[i] = p[i] - t12[i];
    }
    const double e1 = 1.0 - dot3(a, p) / std::sqrt(dot3(p, p));
    const double e2 = 1.0 - dot3(f2u, q) / std::sqrt(dot3(q, q));
    const double e = e1 + e2;
    return std::isfinite(e) ? e : std::numeric_limits<double>::infinity();
}

inline void t12_of(const double* R, const double* t, double* t12) {
    mul_t(R, t, t12);
    for (int i = 0; i < 3; ++i) t12[i] = -t12[i];
}

// Both depths of l2 x2 = l1 R x1 + t positive (least squares; vpr.features.solvers.cheirality).
inline bool in_front(const double* R, const double* t, const double* x1, const double* x2) {
    double a[3];
    for (int i = 0; i < 3; ++i) a[i] = R[3 * i] * x1[0] + R[3 * i + 1] * x1[1] + R[3 * i + 2] * x1[2];
    const double c = dot3(a, x2);
    const double at = dot3(a, t), bt = dot3(x2, t);
    const double det = std::fmax(1.0 - c * c, 1e-12);
    return (-at + c * bt) / det > 0.0 && (bt - c * at) / det > 0.0;
}

// The constraint coefficients (u, v) of pair (a, b) at rotation (c, s).
inline void uv(const double* a, const double* b, double c, double s, double& u, double& v) {
    u = c * b[2] * a[1] + s * b[2] * a[0] - b[1] * a[2];
    v = -c * b[2] * a[0] + s * b[2] * a[1] + b[0] * a[2];
}

inline double det_at(const double* x1, const double* x2, double c, double s) {
    double u1, v1, u2, v2;
    uv(x1, x2, c, s, u1, v1);
    uv(x1 + 3, x2 + 3, c, s, u2, v2);
    return u1 * v2 - u2 * v1;
}

// log(1 - confidence) / log(1 - ratio^2), rounded up and capped (vpr.features.ransac._needed).
inline int needed(int count, int n, double log_fail, int cap) {
    const double ratio = static_cast<double>(count) / n;
    if (ratio >= 1.0) return 1;
    const double good = ratio * ratio;
    if (good <= 0.0) return cap;
    const double k = std::ceil(log_fail / std::log1p(-good));
    return k < cap ? static_cast<int>(k) : cap;
}

}  // namespace

void opengv_errors(const double* R, const double* t, int k, const double* x1, const double* x2, int n, double* err) {
    for (int h = 0; h < k; ++h) {
        double t12[3];
        t12_of(R + 9 * h, t + 3 * h, t12);
        double* e = err + static_cast<std::size_t>(h) * n;
        for (int i = 0; i < n; ++i) e[i] = pair_error(R + 9 * h, t12, x1 + 3 * i, x2 + 3 * i);
    }
}

int planar_two_point(const double* x1, const double* x2, double* R, double* t) {
    const double dp = det_at(x1, x2, 1.0, 0.0), dm = det_at(x1, x2, -1.0, 0.0), ds = det_at(x1, x2, 0.0, 1.0);
    const double D = 0.5 * (dp - dm), G = 0.5 * (dp + dm), E = ds - G;
    const double rho = std::hypot(D, E);
    if (!(rho > 1e-15)) return 0;
    const double r = -G / rho;
    if (!std::isfinite(r)) return 0;
    // |r| > 1 (noisy pairs: the line misses the circle): the closest point, as poselib does
    const double beta = std::atan2(E, D), delta = std::acos(std::fmax(-1.0, std::fmin(1.0, r)));
    const int roots = std::fabs(r) < 1.0 ? 2 : 1;
    int out = 0;
    for (int j = 0; j < roots; ++j) {
        const double th = j == 0 ? beta + delta : beta - delta;
        const double c = std::cos(th), s = std::sin(th);
        double u1, v1, u2, v2;
        uv(x1, x2, c, s, u1, v1);
        uv(x1 + 3, x2 + 3, c, s, u2, v2);
        double tx = v1, ty = -u1;  // from the better-conditioned pair
        if (u2 * u2 + v2 * v2 > u1 * u1 + v1 * v1) tx = v2, ty = -u2;
        const double nt = std::hypot(tx, ty);
        if (!(nt > 1e-12)) continue;
        double* Ro = R + 9 * out;
        double* to = t + 3 * out;
        const double rot[9] = {c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0};
        for (int i = 0; i < 9; ++i) Ro[i] = rot[i];
        for (int sign = 0; sign < 2; ++sign) {
            const double g = sign == 0 ? 1.0 / nt : -1.0 / nt;
            to[0] = g * tx, to[1] = g * ty, to[2] = 0.0;
            if (in_front(Ro, to, x1, x2) && in_front(Ro, to, x1 + 3, x2 + 3)) {
                ++out;
                break;
            }
        }
    }
    return out;
}

RansacResult ransac_two_point(const double* x1, const double* x2, int n, const int32_t* samples, int m,
                              double epsilon, double log_fail, int every) {
    RansacResult res;
    res.inliers.assign(static_cast<std::size_t>(n), 0);
    std::vector<double> err(static_cast<std::size_t>(n)), best_err(static_cast<std::size_t>(n));
    int need = m;
    double a[6], b[6], R[18], t[6];
    for (int s = 0; s < m; ++s) {
        for (int p = 0; p < 2; ++p) {
            const int idx = samples[2 * s + p];
            for (int i = 0; i < 3; ++i) a[3 * p + i] = x1[3 * idx + i], b[3 * p + i] = x2[3 * idx + i];
        }
        const int k = planar_two_point(a, b, R, t);
        for (int h = 0; h < k; ++h) {
            double t12[3];
            t12_of(R + 9 * h, t + 3 * h, t12);
            int count = 0;
            double cost = 0.0;
            for (int i = 0; i < n; ++i) {
                const double e = pair_error(R + 9 * h, t12, x1 + 3 * i, x2 + 3 * i);
                err[static_cast<std::size_t>(i)] = e;
                if (e < epsilon) ++count, cost += e;
            }
            if (count > res.count || (count == res.count && cost < res.cost)) {
                res.found = true;
                res.count = count;
                res.cost = cost;
                for (int i = 0; i < 9; ++i) res.R[i] = R[9 * h + i];
                for (int i = 0; i < 3; ++i) res.t[i] = t[3 * h + i];
                best_err.swap(err);
                need = needed(count, n, log_fail, m);
            }
        }
        res.iterations = s + 1;
        if (res.iterations >= need && res.iterations % every == 0) break;
    }
    if (res.found)
        for (int i = 0; i < n; ++i) res.inliers[static_cast<std::size_t>(i)] = best_err[static_cast<std::size_t>(i)] < epsilon;
    return res;
}

}  // namespace pn
