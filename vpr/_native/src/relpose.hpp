// Relative-pose RANSAC pieces on unit bearing vectors (see relpose.cpp): OpenGV's reprojection
// error, the planar two-point minimal solver and the two-point RANSAC loop around them.
#pragma once

#include <cstdint>
#include <vector>

namespace pn {

// err[h * n + i]: OpenGV's error (1 - f1.r1) + (1 - f2.r2) of pair i under hypothesis h, +inf where
// the rays do not triangulate. R: [k, 3, 3] row-major, t: [k, 3], x1, x2: [n, 3] unit bearings,
// poses x_C = R x_S + t.
void opengv_errors(const double* R, const double* t, int k, const double* x1, const double* x2, int n, double* err);

// Planar poses (rotation about z, translation in the xy plane, |t| = 1) of two bearing pairs
// x1[2, 3], x2[2, 3], each kept with the translation sign that puts both points in front of both
// cameras (a pose without such a sign is dropped). Writes up to 2 poses to R[2, 9], t[2, 3];
// returns their number.
int planar_two_point(const double* x1, const double* x2, double* R, double* t);

struct RansacResult {
    bool found = false;   // a hypothesis was scored
    int iterations = 0;   // samples processed
    int count = -1;       // inliers of the best hypothesis
    double cost = 0.0;    // sum of its inliers' errors
    double R[9] = {};
    double t[3] = {};
    std::vector<uint8_t> inliers;
};

// The planar two-point RANSAC loop over the given samples (int32 [m, 2] indices into the n pairs),
// in order: solve, score every pose (inliers: error < epsilon), keep the best (more inliers, then
// lower summed inlier error), stop after the sample at which the number of samples drawn reaches
// the number needed for `confidence` (given log(1 - confidence)) at the best inlier ratio; the rule
// is checked after every `every`-th sample (1: after each one, as OpenGV).
RansacResult ransac_two_point(const double* x1, const double* x2, int n, const int32_t* samples, int m,
                              double epsilon, double log_fail, int every);

}  // namespace pn
