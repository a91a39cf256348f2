// pdeanim codec — dense least squares, shared by the encoder and the paper's fitter.
#pragma once

namespace pdeanim {

// Relative rank threshold of solveLeastSquares: after scaling the columns to unit norm,
// a pivot |R_ii| <= kRankThreshold * |R_00| of the column-pivoted QR counts as zero.
constexpr double kRankThreshold = 1e-10;

// Dense least squares min ||A x - b||_2 for a column-major rows x cols matrix A,
// solved on unit-norm scaled columns with a rank-revealing QR (Eigen
// ColPivHouseholderQR). Columns that are numerically dependent get coefficient 0.
// b may hold several right-hand sides (nrhs columns, column-major); x gets cols*nrhs.
// Returns the sum of squared residuals over all right-hand sides.
// All-zero columns get coefficient 0. rows or cols == 0 is allowed (x = 0).
double solveLeastSquares(const double* A, int rows, int cols, const double* b, int nrhs, double* x);

// Banded symmetric positive definite systems, stored by rows: band[i * (bw + 1) + d] is
// A(i, i - d), 0 <= d <= bw (entries with i - d < 0 are ignored). Cholesky A = L L^T in
// place (L in the same layout), no pivoting; O(n bw^2). False if a pivot is not
// positive and finite (A not numerically positive definite): band is then unusable.
bool choleskyBanded(int n, int bw, double* band);

// Solves L L^T x = b in place for nrhs right-hand sides (b row-major: b[i * nrhs + r])
// with the factor of choleskyBanded. O(n bw nrhs).
void solveCholeskyBanded(int n, int bw, const double* band, double* b, int nrhs);

}  // namespace pdeanim
