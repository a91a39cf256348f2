// pdeanim codec — dense least squares (see codec/lsq.h). The encoder's one use of Eigen.
#include "codec/lsq.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace pdeanim {

double solveLeastSquares(const double* A, int rows, int cols, const double* b, int nrhs, double* x) {
  if (nrhs <= 0) return 0.0;
  if (cols > 0) std::fill(x, x + static_cast<size_t>(cols) * nrhs, 0.0);
  double total = 0.0;
  if (rows <= 0) return 0.0;
  if (cols <= 0) {
    for (size_t i = 0; i < static_cast<size_t>(rows) * nrhs; ++i) total += b[i] * b[i];
    return total;
  }
  Eigen::Map<const Eigen::MatrixXd> a_map(A, rows, cols);
  Eigen::Map<const Eigen::MatrixXd> b_map(b, rows, nrhs);
  // Unit-norm columns: the rank decision then compares directions, not units (the
  // e^{+-Ku} columns differ by orders of magnitude in the un-normalized basis).
  Eigen::VectorXd scale(cols);
  Eigen::MatrixXd as = a_map;
  for (int c = 0; c < cols; ++c) {
    const double norm = as.col(c).norm();
    scale[c] = (norm > 0.0 && std::isfinite(norm)) ? 1.0 / norm : 0.0;
    as.col(c) *= scale[c];
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(as);
  qr.setThreshold(kRankThreshold);
  // Eigen's solve() uses its own (epsilon) pivot cut; the rank here follows kRankThreshold.
  const int rank = static_cast<int>(qr.rank());
  Eigen::Map<Eigen::MatrixXd> x_map(x, cols, nrhs);
  if (rank > 0) {
    Eigen::MatrixXd y = b_map;
    y.applyOnTheLeft(qr.householderQ().setLength(rank).adjoint());
    Eigen::MatrixXd z = qr.matrixQR().topLeftCorner(rank, rank).triangularView<Eigen::Upper>().solve(y.topRows(rank));
    const auto& perm = qr.colsPermutation().indices();
    for (int i = 0; i < rank; ++i) x_map.row(perm[i]) = z.row(i) * scale[perm[i]];
  }
  // The residual of the solution actually returned (not Eigen's estimate).
  total = (a_map * x_map - b_map).squaredNorm();
  return total;
}

bool choleskyBanded(int n, int bw, double* band) {
  const int w = bw + 1;
  for (int i = 0; i < n; ++i) {
    const int j0 = std::max(0, i - bw);
    for (int j = j0; j <= i; ++j) {
      double s = band[static_cast<size_t>(i) * w + (i - j)];
      for (int k = std::max(j0, j - bw); k < j; ++k)
        s -= band[static_cast<size_t>(i) * w + (i - k)] * band[static_cast<size_t>(j) * w + (j - k)];
      if (j == i) {
        if (!(s > 0.0) || !std::isfinite(s)) return false;
        band[static_cast<size_t>(i) * w] = std::sqrt(s);
      } else {
        band[static_cast<size_t>(i) * w + (i - j)] = s / band[static_cast<size_t>(j) * w];
      }
    }
  }
  return true;
}

void solveCholeskyBanded(int n, int bw, const double* band, double* b, int nrhs) {
  const int w = bw + 1;
  for (int i = 0; i < n; ++i) {  // L y = b
    double* bi = b + static_cast<size_t>(i) * nrhs;
    for (int k = std::max(0, i - bw); k < i; ++k) {
      const double l = band[static_cast<size_t>(i) * w + (i - k)];
      const double* bk = b + static_cast<size_t>(k) * nrhs;
      for (int r = 0; r < nrhs; ++r) bi[r] -= l * bk[r];
    }
    const double d = band[static_cast<size_t>(i) * w];
    for (int r = 0; r < nrhs; ++r) bi[r] /= d;
  }
  for (int i = n - 1; i >= 0; --i) {  // L^T x = y
    double* bi = b + static_cast<size_t>(i) * nrhs;
    for (int k = i + 1; k <= std::min(n - 1, i + bw); ++k) {
      const double l = band[static_cast<size_t>(k) * w + (k - i)];
      const double* bk = b + static_cast<size_t>(k) * nrhs;
      for (int r = 0; r < nrhs; ++r) bi[r] -= l * bk[r];
    }
    const double d = band[static_cast<size_t>(i) * w];
    for (int r = 0; r < nrhs; ++r) bi[r] /= d;
  }
}

}  // namespace pdeanim
