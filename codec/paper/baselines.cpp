#include "codec/paper/baselines.h"

#include <cstddef>
#include <vector>

#include "codec/lsq.h"

namespace pdeanim {

void curveBasis(CurveBasis basis, double u, double out[4]) {
  const double v = 1.0 - u, u2 = u * u, u3 = u2 * u;
  switch (basis) {
    case CurveBasis::Bezier:  // paper Eq. 17 with k = 3
      out[0] = v * v * v;
      out[1] = 3.0 * u * v * v;
      out[2] = 3.0 * u2 * v;
      out[3] = u3;
      return;
    case CurveBasis::BSpline:  // paper Eqs. 19-21, one uniform segment
      out[0] = v * v * v / 6.0;
      out[1] = (3.0 * u3 - 6.0 * u2 + 4.0) / 6.0;
      out[2] = (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) / 6.0;
      out[3] = u3 / 6.0;
      return;
  }
  out[0] = out[1] = out[2] = out[3] = 0.0;
}

double fitCurveAxis(CurveBasis basis, const double* u, int n, const double* w, double ctrl[4]) {
  for (int b = 0; b < 4; ++b) ctrl[b] = 0.0;
  if (n <= 0) return 0.0;
  std::vector<double> a(static_cast<size_t>(n) * 4);  // column-major n x 4
  double row[4];
  for (int i = 0; i < n; ++i) {
    curveBasis(basis, u[i], row);
    for (int b = 0; b < 4; ++b) a[static_cast<size_t>(b) * n + i] = row[b];
  }
  return solveLeastSquares(a.data(), n, 4, w, 1, ctrl);
}

double evalCurve(CurveBasis basis, const double ctrl[4], double u) {
  double row[4];
  curveBasis(basis, u, row);
  return ctrl[0] * row[0] + ctrl[1] * row[1] + ctrl[2] * row[2] + ctrl[3] * row[3];
}

}  // namespace pdeanim
