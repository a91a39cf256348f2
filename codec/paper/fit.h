// pdeanim paper — the paper's fit of the closed forms to one curve (paper Eqs. 11-16):
// variable projection over the form, M and K, used by paper mode and `compare`. The
// codec's encoder does not use it (it fits coefficients for fixed bases, codec/lsq.h).
//
// All functions here are pure math: no I/O, no exceptions, deterministic (same input,
// same output bits on the same build), and thread-safe (scratch memory is thread_local).
#pragma once

#include <cstdint>
#include <vector>

#include "format/encoded.h"

namespace pdeanim {

struct FitOptions {
  int forms_mask = 0xF;     // bit (form-1) set: form 1..4 allowed
  double m_min = 0.05, m_max = 12.0;  // search range of M (segment-local time tau in [0,1])
  double k_min = 0.05, k_max = 12.0;  // search range of K (u in [0,1])
  int grid = 12;            // coarse log-spaced grid points per parameter (1 -> sqrt(min*max))
  int refine_iterations = 30;  // Levenberg-Marquardt iterations per refined start (0 = grid only)
  int refine_starts = 2;    // how many forms' best grid cells are refined (best first)
};

// The i-th of `count` log-spaced values from lo to hi (both included): the coarse grid
// of fitAxis. count == 1 (or lo == hi) gives sqrt(lo*hi).
double logGridValue(double lo, double hi, int count, int i);

// One axis of one curve: the chosen form, M, K and eight normalized coefficients
// (format/encoded.h basis, paper order), with its sum of squared errors.
struct AxisFit {
  int form = 1;
  double m = 1.0, k = 1.0;
  double c[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  double sse = 0.0;        // sum over samples of (evalAxisFit - sample)^2, recomputed from c
};

// Fits w(u_n, tau_j) ~ samples[j*n + i] for points i < n (parameters u[i]) and frames
// j < frames (times tau[j] in [0,1]). Separable least squares: for each allowed form a
// coarse log grid over (M, K), then refinement of the best; linear solve inside.
// Deterministic.
//
// Method (variable projection). The design matrix of one form is the Kronecker product
// T(M) (x) S(K) of the frames x 2 time matrix and the n x 4 space matrix, so with
// orthonormal bases Q_t, Q_s of their column spaces the residual is
//   sse(M, K) = ||B - Q_s Q_s^T B||^2 + ||Q_s^T B (I - Q_t Q_t^T)||^2   (B = n x frames),
// and each grid K / grid M is factored once (modified Gram-Schmidt, two passes), so a
// whole grid costs about one small product per cell. The best grid cell of each allowed
// form (the refine_starts best of them) is refined by Levenberg-Marquardt on
// (log M, log K) inside the bounds, with a forward-difference Jacobian of the projected
// residual (computed without cancellation); steps are accepted only on a relative SSE
// decrease > 1e-12, so the result is never worse than the best grid cell. Ties prefer
// the earlier form, then the smaller M: when the time part is unidentifiable
// (frames <= 2: any full-rank T interpolates both frames) M stays exactly at m_min,
// which makes the in-between motion closest to linear interpolation (the Exp pair then
// interpolates with weights sinh(M(1-tau))/sinh(M), sinh(M tau)/sinh(M)).
// The coefficients are the minimum-residual solution for the chosen (form, M, K)
// (two small solveLeastSquares: S^+ B, then T^+), and sse is recomputed from them.
// Cost (CPU time, one core of a loaded 2-core machine): ~80-100 us per call for
// 12 points x 10 frames with the defaults (the grid alone ~45 us); on real curves
// (bar_twist, armadillo_pinned, bunny_drop) grid = 6 with refine_starts = 1 took ~55%
// of that for at most +0.06% SSE, grid = 24 with 4 starts found nothing better.
// n == 0 or frames == 0 returns a zero fit (form 1, sse 0). Samples must be finite.
AxisFit fitAxis(const double* u, int n, const double* tau, int frames, const double* samples,
                const FitOptions& options);

// Evaluates an AxisFit at (u, tau) with the normalized basis.
double evalAxisFit(const AxisFit& fit, double u, double tau);

// One separated block of eight terms, T_a(tau) S_b(u) (format/encoded.h normalized basis).
struct TermSpec {
  TimeKind time = TimeKind::Poly01;
  SpaceKind space = SpaceKind::Poly;
  double m = 0.0;  // M (ignored for Poly01/Poly23)
  double k = 0.0;  // K (ignored for Poly)
};

// Joint linear least squares of a fixed list of blocks (superposition of closed-form terms, spec §12.7):
// w(u, tau) = sum_t sum_{a,b} c[8t + 4a + b] T_a(tau) S_b(u). Same sample layout as
// fitAxis; c receives 8 * term_count coefficients (block-major, paper order inside a
// block). Dependent columns (e.g. two blocks sharing a basis) get 0. Returns the SSE.
double fitTerms(const double* u, int n, const double* tau, int frames, const double* samples,
                const TermSpec* terms, int term_count, double* c);

}  // namespace pdeanim
