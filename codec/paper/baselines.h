// pdeanim codec — the paper's static baselines (spec/rationale.md, "The paper's experiments"): a least-squares cubic
// Bézier curve (paper Eq. 17, k = 3) and a uniform cubic B-spline with four control
// points (Eqs. 19-21), each fitted to one frame at given parameter values u.
//
// Both bases span the cubic polynomials, so with four control points the two fitted
// curves are the same curve (the paper's observation); only the control points differ.
#pragma once

#include <cstdint>

namespace pdeanim {

enum class CurveBasis : uint8_t {
  Bezier = 0,   // Bernstein B_{i,3}(u) = C(3,i) u^i (1-u)^{3-i}, i = 0..3
  BSpline = 1,  // uniform cubic B-spline blending functions of one segment, u in [0,1]:
                // (1-u)^3/6, (3u^3-6u^2+4)/6, (-3u^3+3u^2+3u+1)/6, u^3/6
};

// The four basis functions of `basis` at u (they sum to 1 for every u).
void curveBasis(CurveBasis basis, double u, double out[4]);

// Least-squares control values of one axis: minimises sum_i (sum_b ctrl[b] N_b(u[i]) - w[i])^2
// (solveLeastSquares: fewer than four distinct u give a rank-deficient fit with finite
// control values). Returns that sum of squares. n == 0 gives ctrl = 0.
double fitCurveAxis(CurveBasis basis, const double* u, int n, const double* w, double ctrl[4]);

// sum_b ctrl[b] N_b(u).
double evalCurve(CurveBasis basis, const double ctrl[4], double u);

}  // namespace pdeanim
