// Tests of codec/baselines: least-squares cubic Bézier and uniform cubic B-spline.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "codec/paper/baselines.h"

namespace pdeanim {
namespace {

// de Casteljau: an evaluation independent of the Bernstein formulas.
double deCasteljau(const double p[4], double u) {
  double a[4] = {p[0], p[1], p[2], p[3]};
  for (int r = 3; r > 0; --r)
    for (int i = 0; i < r; ++i) a[i] = (1.0 - u) * a[i] + u * a[i + 1];
  return a[0];
}

std::vector<double> spreadU(int n) {
  std::vector<double> u(n);
  for (int i = 0; i < n; ++i) u[i] = std::pow(static_cast<double>(i) / (n - 1), 1.3);
  return u;
}

TEST(Baselines, BasisValuesAndPartitionOfUnity) {
  for (int i = 0; i <= 20; ++i) {
    const double u = i / 20.0;
    for (CurveBasis basis : {CurveBasis::Bezier, CurveBasis::BSpline}) {
      double b[4];
      curveBasis(basis, u, b);
      EXPECT_NEAR(b[0] + b[1] + b[2] + b[3], 1.0, 1e-15);
      for (double v : b) EXPECT_GE(v, -1e-15);
    }
  }
  double b[4];
  curveBasis(CurveBasis::BSpline, 0.0, b);  // the segment starts at (P0 + 4 P1 + P2) / 6
  EXPECT_NEAR(b[0], 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(b[1], 4.0 / 6.0, 1e-15);
  EXPECT_NEAR(b[2], 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(b[3], 0.0, 1e-15);
  curveBasis(CurveBasis::Bezier, 0.5, b);
  EXPECT_NEAR(b[0], 0.125, 1e-15);
  EXPECT_NEAR(b[1], 0.375, 1e-15);
}

TEST(Baselines, BezierEvaluationMatchesDeCasteljau) {
  const double p[4] = {0.3, -1.2, 2.5, 0.7};
  for (int i = 0; i <= 10; ++i) EXPECT_NEAR(evalCurve(CurveBasis::Bezier, p, i / 10.0), deCasteljau(p, i / 10.0), 1e-14);
}

TEST(Baselines, FitsRecoverKnownControlPoints) {
  const std::vector<double> u = spreadU(9);
  const double truth[4] = {1.0, -2.0, 0.5, 3.0};
  for (CurveBasis basis : {CurveBasis::Bezier, CurveBasis::BSpline}) {
    std::vector<double> w(u.size());
    for (size_t i = 0; i < u.size(); ++i) w[i] = evalCurve(basis, truth, u[i]);
    double ctrl[4];
    const double sse = fitCurveAxis(basis, u.data(), static_cast<int>(u.size()), w.data(), ctrl);
    EXPECT_LT(sse, 1e-24);
    for (int b = 0; b < 4; ++b) EXPECT_NEAR(ctrl[b], truth[b], 1e-10) << static_cast<int>(basis) << " " << b;
  }
}

TEST(Baselines, FourPointBSplineFitEqualsBezierFit) {
  // The paper's observation: both bases span the cubics, so the fitted curves coincide.
  std::mt19937 rng(21);
  std::normal_distribution<double> noise(0.0, 0.1);
  const std::vector<double> u = spreadU(70);
  std::vector<double> w(u.size());
  for (size_t i = 0; i < u.size(); ++i) w[i] = std::sin(5.0 * u[i]) + std::exp(u[i]) + noise(rng);
  double bez[4], bsp[4];
  const double sse_bez = fitCurveAxis(CurveBasis::Bezier, u.data(), 70, w.data(), bez);
  const double sse_bsp = fitCurveAxis(CurveBasis::BSpline, u.data(), 70, w.data(), bsp);
  EXPECT_NEAR(sse_bez, sse_bsp, 1e-9 * sse_bez);
  for (int i = 0; i <= 50; ++i) {
    const double x = i / 50.0;
    EXPECT_NEAR(evalCurve(CurveBasis::Bezier, bez, x), evalCurve(CurveBasis::BSpline, bsp, x), 1e-9);
  }
  // ... with different control points, related by the B-spline -> Bézier conversion.
  EXPECT_GT(std::fabs(bez[1] - bsp[1]), 1e-3);
  EXPECT_NEAR(bez[0], (bsp[0] + 4.0 * bsp[1] + bsp[2]) / 6.0, 1e-9);
  EXPECT_NEAR(bez[1], (2.0 * bsp[1] + bsp[2]) / 3.0, 1e-9);
  EXPECT_NEAR(bez[2], (bsp[1] + 2.0 * bsp[2]) / 3.0, 1e-9);
  EXPECT_NEAR(bez[3], (bsp[1] + 4.0 * bsp[2] + bsp[3]) / 6.0, 1e-9);
}

TEST(Baselines, FewerThanFourPointsAreFiniteAndInterpolate) {
  const double u[2] = {0.2, 0.9}, w[2] = {1.0, -3.0};
  for (CurveBasis basis : {CurveBasis::Bezier, CurveBasis::BSpline}) {
    double ctrl[4];
    const double sse = fitCurveAxis(basis, u, 2, w, ctrl);
    for (double c : ctrl) EXPECT_TRUE(std::isfinite(c));
    EXPECT_LT(sse, 1e-24);
    EXPECT_NEAR(evalCurve(basis, ctrl, 0.2), 1.0, 1e-12);
    EXPECT_NEAR(evalCurve(basis, ctrl, 0.9), -3.0, 1e-12);
  }
  double ctrl[4] = {9, 9, 9, 9};
  EXPECT_EQ(fitCurveAxis(CurveBasis::Bezier, nullptr, 0, nullptr, ctrl), 0.0);
  for (double c : ctrl) EXPECT_EQ(c, 0.0);
}

}  // namespace
}  // namespace pdeanim
