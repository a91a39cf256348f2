// Tests of codec/fit: the least-squares solver and the separable fit of the closed forms.
// Reference values come from independent computations (Eigen SVD / normal equations,
// brute-force grids built here from timeFunctions/spaceFunctions).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "runtime/basis.h"
#include "codec/lsq.h"
#include "codec/paper/fit.h"

namespace pdeanim {
namespace {

double sumSquares(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return s;
}

// 12 non-uniform u in [0,1] with both endpoints, and 10 frames tau = j/9.
std::vector<double> testU(int n = 12) {
  std::vector<double> u(n);
  for (int i = 0; i < n; ++i) {
    const double s = static_cast<double>(i) / (n - 1);
    u[i] = s * s * (3.0 - 2.0 * s) * 0.6 + 0.4 * s;  // monotone, uneven spacing
  }
  return u;
}
std::vector<double> testTau(int frames = 10) {
  std::vector<double> tau(frames);
  for (int j = 0; j < frames; ++j) tau[j] = frames > 1 ? static_cast<double>(j) / (frames - 1) : 0.0;
  return tau;
}

std::vector<double> sample(const AxisFit& truth, const std::vector<double>& u, const std::vector<double>& tau) {
  std::vector<double> b(u.size() * tau.size());
  for (size_t j = 0; j < tau.size(); ++j)
    for (size_t i = 0; i < u.size(); ++i) {
      double t[2], s[4], w = 0.0;
      timeFunctions(formTimeKind(truth.form), truth.m, tau[j], t);
      spaceFunctions(formSpaceKind(truth.form), truth.k, u[i], s);
      for (int a = 0; a < 2; ++a)
        for (int c = 0; c < 4; ++c) w += truth.c[4 * a + c] * t[a] * s[c];
      b[j * u.size() + i] = w;
    }
  return b;
}

// Independent SSE of a fit: evaluates the normalized basis directly.
double directSse(const AxisFit& fit, const std::vector<double>& u, const std::vector<double>& tau,
                 const std::vector<double>& b) {
  const std::vector<double> f = sample(fit, u, tau);
  double s = 0.0;
  for (size_t i = 0; i < f.size(); ++i) s += (f[i] - b[i]) * (f[i] - b[i]);
  return s;
}

TEST(SolveLeastSquares, FullRankMatchesNormalEquations) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> d(-1, 1);
  const int rows = 20, cols = 5, nrhs = 3;
  Eigen::MatrixXd a(rows, cols), b(rows, nrhs);
  for (int i = 0; i < rows; ++i) {
    for (int c = 0; c < cols; ++c) a(i, c) = d(rng);
    for (int c = 0; c < nrhs; ++c) b(i, c) = d(rng);
  }
  Eigen::MatrixXd expected = (a.transpose() * a).ldlt().solve(a.transpose() * b);
  std::vector<double> x(cols * nrhs);
  const double sse = solveLeastSquares(a.data(), rows, cols, b.data(), nrhs, x.data());
  Eigen::Map<Eigen::MatrixXd> xm(x.data(), cols, nrhs);
  EXPECT_LT((xm - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(sse, (a * expected - b).squaredNorm(), 1e-12);
}

TEST(SolveLeastSquares, RankDeficientIsFiniteAndMinimalResidual) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> d(-1, 1);
  const int rows = 15;
  Eigen::MatrixXd base(rows, 2);
  for (int i = 0; i < rows; ++i) base(i, 0) = d(rng), base(i, 1) = d(rng);
  // Columns: a1, a2, a1 + a2, 0, 2 a1, a2 + 1e-14 a1 (numerically dependent): rank 2.
  Eigen::MatrixXd a(rows, 6);
  a.col(0) = base.col(0);
  a.col(1) = base.col(1);
  a.col(2) = base.col(0) + base.col(1);
  a.col(3).setZero();
  a.col(4) = 2.0 * base.col(0);
  a.col(5) = base.col(1) + 1e-14 * base.col(0);
  Eigen::MatrixXd b(rows, 2);
  for (int i = 0; i < rows; ++i) b(i, 0) = d(rng), b(i, 1) = d(rng);
  std::vector<double> x(6 * 2);
  const double sse = solveLeastSquares(a.data(), rows, 6, b.data(), 2, x.data());
  for (double v : x) EXPECT_TRUE(std::isfinite(v));
  for (double v : x) EXPECT_LT(std::fabs(v), 1e3);  // no blow-up from the 1e-14 column
  // Minimal residual: that of the projection onto span(a1, a2), computed by SVD.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(base, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const double expected = (base * svd.solve(b) - b).squaredNorm();
  EXPECT_NEAR(sse, expected, 1e-12 * (1.0 + expected));
  Eigen::Map<Eigen::MatrixXd> xm(x.data(), 6, 2);
  EXPECT_NEAR((a * xm - b).squaredNorm(), sse, 1e-12);
  EXPECT_EQ(xm(3, 0), 0.0);  // the zero column gets coefficient 0
  int nonzero = 0;
  for (int r = 0; r < 6; ++r) nonzero += xm(r, 0) != 0.0;
  EXPECT_EQ(nonzero, 2);  // basic solution on the two independent directions
}

TEST(SolveLeastSquares, BadlyScaledColumns) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> d(-1, 1);
  const int rows = 12;
  Eigen::MatrixXd a(rows, 3);
  for (int i = 0; i < rows; ++i) a(i, 0) = 1e8 * d(rng), a(i, 1) = 1e-8 * d(rng), a(i, 2) = d(rng);
  // A consistent system whose columns contribute alike: an unscaled rank test would
  // call the 1e-8 column dependent (singular values 16 orders apart); scaling must not.
  const Eigen::Vector3d expected(3e-8, -2e8, 0.5);
  const Eigen::VectorXd b = a * expected;
  std::vector<double> x(3);
  const double sse = solveLeastSquares(a.data(), rows, 3, b.data(), 1, x.data());
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(x[c] / expected[c], 1.0, 1e-9) << c;
  EXPECT_LT(sse, 1e-20 * b.squaredNorm());
}

TEST(SolveLeastSquares, EmptyShapes) {
  double x[2] = {7, 7};
  const double b[3] = {1, 2, 2};
  EXPECT_DOUBLE_EQ(solveLeastSquares(nullptr, 3, 0, b, 1, x), 9.0);
  const double a[2] = {0, 0};
  EXPECT_DOUBLE_EQ(solveLeastSquares(a, 0, 2, nullptr, 1, x), 0.0);
  EXPECT_EQ(x[0], 0.0);
  EXPECT_EQ(x[1], 0.0);
  // An all-zero matrix: x = 0, residual = ||b||^2.
  const double z[6] = {0, 0, 0, 0, 0, 0};
  EXPECT_DOUBLE_EQ(solveLeastSquares(z, 3, 2, b, 1, x), 9.0);
  EXPECT_EQ(x[0], 0.0);
}

TEST(LogGrid, EndpointsAndSpacing) {
  EXPECT_DOUBLE_EQ(logGridValue(0.05, 12.0, 12, 0), 0.05);
  EXPECT_DOUBLE_EQ(logGridValue(0.05, 12.0, 12, 11), 12.0);
  const double r = logGridValue(0.05, 12.0, 12, 1) / 0.05;
  EXPECT_NEAR(logGridValue(0.05, 12.0, 12, 6) / logGridValue(0.05, 12.0, 12, 5), r, 1e-12);
  EXPECT_NEAR(std::pow(r, 11), 12.0 / 0.05, 1e-9);
  EXPECT_DOUBLE_EQ(logGridValue(1.0, 4.0, 1, 0), 2.0);
}

struct FormCase {
  int form;
  double m, k;
};

class FitEveryForm : public ::testing::TestWithParam<FormCase> {};

TEST_P(FitEveryForm, ReproducesNoiseFreeSamples) {
  const FormCase fc = GetParam();
  std::mt19937 rng(10 + fc.form);
  std::uniform_real_distribution<double> d(-1, 1);
  AxisFit truth;
  truth.form = fc.form;
  truth.m = fc.m;
  truth.k = fc.k;
  for (double& c : truth.c) c = d(rng);
  const std::vector<double> u = testU(), tau = testTau();
  const std::vector<double> b = sample(truth, u, tau);
  FitOptions options;
  const AxisFit fit = fitAxis(u.data(), 12, tau.data(), 10, b.data(), options);
  EXPECT_GE(fit.m, options.m_min);
  EXPECT_LE(fit.m, options.m_max);
  EXPECT_GE(fit.k, options.k_min);
  EXPECT_LE(fit.k, options.k_max);
  const double rel = std::sqrt(directSse(fit, u, tau, b) / sumSquares(b));
  EXPECT_LT(rel, 1e-8) << "form " << fit.form << " M " << fit.m << " K " << fit.k;
  EXPECT_NEAR(fit.sse, directSse(fit, u, tau, b), 1e-12 * sumSquares(b));

  // With only the true form allowed, (M, K) themselves are recovered.
  options.forms_mask = 1 << (fc.form - 1);
  const AxisFit own = fitAxis(u.data(), 12, tau.data(), 10, b.data(), options);
  EXPECT_EQ(own.form, fc.form);
  EXPECT_NEAR(own.m / fc.m, 1.0, 1e-5);
  EXPECT_NEAR(own.k / fc.k, 1.0, 1e-5);
  EXPECT_LT(std::sqrt(own.sse / sumSquares(b)), 1e-8);
}

INSTANTIATE_TEST_SUITE_P(Forms, FitEveryForm,
                         ::testing::Values(FormCase{1, 1.7, 4.3}, FormCase{2, 2.6, 5.9}, FormCase{3, 3.3, 2.2},
                                           FormCase{4, 0.9, 7.1}, FormCase{1, 0.3, 0.8}, FormCase{4, 5.5, 10.5}));

// Brute force over fitAxis's own coarse grid, with the design built here.
double bestGridSse(const std::vector<double>& u, const std::vector<double>& tau, const std::vector<double>& b,
                   const FitOptions& o) {
  const int n = static_cast<int>(u.size()), frames = static_cast<int>(tau.size());
  double best = INFINITY;
  std::vector<double> a(static_cast<size_t>(n) * frames * 8), x(8);
  for (int form = 1; form <= 4; ++form) {
    if (!(o.forms_mask & (1 << (form - 1)))) continue;
    for (int im = 0; im < o.grid; ++im)
      for (int ik = 0; ik < o.grid; ++ik) {
        const double m = o.m_min * std::pow(o.m_max / o.m_min, im / (o.grid - 1.0));
        const double k = o.k_min * std::pow(o.k_max / o.k_min, ik / (o.grid - 1.0));
        for (int j = 0; j < frames; ++j)
          for (int i = 0; i < n; ++i) {
            double t[2], s[4];
            timeFunctions(formTimeKind(form), m, tau[j], t);
            spaceFunctions(formSpaceKind(form), k, u[i], s);
            for (int c = 0; c < 8; ++c) a[static_cast<size_t>(c) * n * frames + j * n + i] = t[c / 4] * s[c % 4];
          }
        best = std::min(best, solveLeastSquares(a.data(), n * frames, 8, b.data(), 1, x.data()));
      }
  }
  return best;
}

TEST(FitAxis, NoisyDataNoWorseThanBestGridPoint) {
  const std::vector<double> u = testU(15), tau = testTau(8);
  for (int seed = 0; seed < 6; ++seed) {
    std::mt19937 rng(100 + seed);
    std::uniform_real_distribution<double> d(-1, 1);
    std::normal_distribution<double> noise(0.0, 0.05);
    AxisFit truth;
    truth.form = 1 + seed % 4;
    truth.m = 0.5 + 2.0 * (d(rng) + 1.0);
    truth.k = 1.0 + 3.0 * (d(rng) + 1.0);
    for (double& c : truth.c) c = d(rng);
    std::vector<double> b = sample(truth, u, tau);
    for (double& v : b) v += noise(rng);
    FitOptions options;
    const AxisFit fit = fitAxis(u.data(), 15, tau.data(), 8, b.data(), options);
    const double grid = bestGridSse(u, tau, b, options);
    EXPECT_LE(fit.sse, grid * (1.0 + 1e-9)) << "seed " << seed;
    EXPECT_NEAR(fit.sse, directSse(fit, u, tau, b), 1e-10 * sumSquares(b));
    // Restricting to one form on a coarser grid still must not lose to that grid.
    options.forms_mask = 0x9;
    options.grid = 5;
    const AxisFit coarse = fitAxis(u.data(), 15, tau.data(), 8, b.data(), options);
    EXPECT_LE(coarse.sse, bestGridSse(u, tau, b, options) * (1.0 + 1e-9)) << "seed " << seed;
    EXPECT_TRUE(coarse.form == 1 || coarse.form == 4);
  }
}

TEST(FitAxis, GridOnlyEqualsBestGridPoint) {
  const std::vector<double> u = testU(10), tau = testTau(6);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> d(-1, 1);
  std::vector<double> b(u.size() * tau.size());
  for (double& v : b) v = d(rng);
  FitOptions options;
  options.refine_iterations = 0;
  options.grid = 6;
  const AxisFit fit = fitAxis(u.data(), 10, tau.data(), 6, b.data(), options);
  EXPECT_NEAR(fit.sse, bestGridSse(u, tau, b, options), 1e-9 * sumSquares(b));
}

TEST(FitAxis, Deterministic) {
  const std::vector<double> u = testU(), tau = testTau();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> d(-1, 1);
  std::vector<double> b(u.size() * tau.size());
  for (double& v : b) v = d(rng);
  // The result must not depend on what was fitted before (scratch is reused per thread).
  std::vector<double> other(b.size()), other2(b.size());
  for (size_t i = 0; i < b.size(); ++i) other[i] = b[i] * 0.5 + 0.1, other2[i] = -b[i];
  fitAxis(u.data(), 12, tau.data(), 10, other.data(), FitOptions());
  const AxisFit a = fitAxis(u.data(), 12, tau.data(), 10, b.data(), FitOptions());
  fitAxis(u.data(), 12, tau.data(), 10, other2.data(), FitOptions());
  const AxisFit c = fitAxis(u.data(), 12, tau.data(), 10, b.data(), FitOptions());
  EXPECT_EQ(a.form, c.form);
  EXPECT_EQ(a.m, c.m);
  EXPECT_EQ(a.k, c.k);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(a.c[i], c.c[i]);
  EXPECT_EQ(a.sse, c.sse);
}

TEST(FitAxis, IndependentOfEarlierCalls) {
  // Scratch memory is reused per thread; results must not depend on the call history.
  // Curves of 1, 2 and 6 points on two keyframes (where the refinement often stops at
  // once, at K = k_min or with K frozen): fitted forwards, then backwards, the results
  // must be bit-identical.
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> d(-1, 1);
  const std::vector<double> tau = {0.0, 1.0};
  struct Case {
    std::vector<double> u, w;
  };
  std::vector<Case> cases(42);
  for (size_t q = 0; q < cases.size(); ++q) {
    const int n = q % 3 == 0 ? 1 : q % 3 == 1 ? 2 : 6;
    cases[q].u = testU(std::max(n, 2));
    cases[q].u.resize(n);
    cases[q].w.resize(2 * n);
    const double a = d(rng), b = d(rng), c = 0.05 * d(rng);
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < n; ++i) {
        const double x = cases[q].u[i];
        cases[q].w[j * n + i] = a * x * x + b * (j + 1) * x + c * std::sin(9.0 * x + j) + 0.1 * j;
      }
  }
  for (int mask : {0x1, 0xF}) {
    FitOptions o;
    o.forms_mask = mask;
    std::vector<AxisFit> forward;
    for (const Case& c : cases)
      forward.push_back(fitAxis(c.u.data(), static_cast<int>(c.u.size()), tau.data(), 2, c.w.data(), o));
    for (int q = static_cast<int>(cases.size()) - 1; q >= 0; --q) {
      const Case& c = cases[q];
      const AxisFit again = fitAxis(c.u.data(), static_cast<int>(c.u.size()), tau.data(), 2, c.w.data(), o);
      EXPECT_EQ(forward[q].form, again.form) << q;
      EXPECT_EQ(forward[q].m, again.m) << q;
      EXPECT_EQ(forward[q].k, again.k) << q;
      for (int i = 0; i < 8; ++i) EXPECT_EQ(forward[q].c[i], again.c[i]) << q << " " << i;
    }
  }
}

TEST(FitAxis, TwoFramesKeepSmallestM) {
  // Two keyframes: any full-rank time basis interpolates both, so M is unidentifiable and
  // stays at m_min; the space part must then fit each frame as well as its best K does.
  const std::vector<double> u = testU(20), tau = {0.0, 1.0};
  std::vector<double> b(40);
  for (int i = 0; i < 20; ++i) {
    b[i] = std::sin(3.0 * u[i]) + u[i] * u[i];
    b[20 + i] = std::cos(2.0 * u[i]) - 0.5 * u[i];
  }
  FitOptions options;
  const AxisFit fit = fitAxis(u.data(), 20, tau.data(), 2, b.data(), options);
  EXPECT_EQ(fit.m, options.m_min);
  EXPECT_TRUE(fit.form == 1 || fit.form == 2);  // ties prefer the earlier form
  // Independent: best per-frame space fit with the chosen K gives the same SSE.
  std::vector<double> s(20 * 4), x(4 * 2);
  for (int i = 0; i < 20; ++i) {
    double out[4];
    spaceFunctions(formSpaceKind(fit.form), fit.k, u[i], out);
    for (int c = 0; c < 4; ++c) s[c * 20 + i] = out[c];
  }
  const double per_frame = solveLeastSquares(s.data(), 20, 4, b.data(), 2, x.data());
  EXPECT_NEAR(fit.sse, per_frame, 1e-10 * sumSquares(b));

  // Long, nearly cubic curves off the origin: the best K is k_min, where the space basis
  // is nearly dependent, and rounding must not make M drift (regression: M went to
  // m_max in ~5% of such cases, which bends the in-between motion away from linear).
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> d(-1, 1);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 70;
    std::vector<double> ul(n), bl(2 * n);
    for (int i = 0; i < n; ++i) ul[i] = std::clamp((i + 0.3 * d(rng)) / (n - 1.0), 0.0, 1.0);
    const double off = 10 * d(rng), a1 = d(rng), a2 = d(rng), a3 = d(rng);
    const double noise = std::pow(10.0, -1.0 - 1.5 * (d(rng) + 1.0));
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < n; ++i) {
        const double x = ul[i];
        bl[j * n + i] = off + (a1 + 0.2 * j) * x + a2 * x * x + (a3 - 0.3 * j) * x * x * x + noise * d(rng);
      }
    const AxisFit f = fitAxis(ul.data(), n, tau.data(), 2, bl.data(), options);
    ASSERT_EQ(f.m, options.m_min) << "trial " << trial;
  }
}

TEST(FitAxis, EmptyAndTinyInputs) {
  const AxisFit empty = fitAxis(nullptr, 0, nullptr, 0, nullptr, FitOptions());
  EXPECT_EQ(empty.sse, 0.0);
  for (double c : empty.c) EXPECT_EQ(c, 0.0);
  // One point, three frames: exactly reproducible, finite coefficients.
  const double u[1] = {0.5}, tau[3] = {0.0, 0.5, 1.0}, b[3] = {1.0, 2.0, 1.5};
  const AxisFit one = fitAxis(u, 1, tau, 3, b, FitOptions());
  for (double c : one.c) EXPECT_TRUE(std::isfinite(c));
  EXPECT_LT(one.sse, 1e-20);
  // Constant u (all points at the same parameter), constant data.
  const double uc[4] = {0.3, 0.3, 0.3, 0.3}, bc[8] = {2, 2, 2, 2, 2, 2, 2, 2}, tc[2] = {0, 1};
  const AxisFit flat = fitAxis(uc, 4, tc, 2, bc, FitOptions());
  for (double c : flat.c) EXPECT_TRUE(std::isfinite(c));
  EXPECT_LT(flat.sse, 1e-20);
}

// sum over blocks of c[8q + 4a + b] T_a(tau) S_b(u): the model fitTerms fits.
double evalTerms(const TermSpec* terms, int term_count, const double* c, double u, double tau) {
  double w = 0.0, t[2], s[4];
  for (int q = 0; q < term_count; ++q) {
    timeFunctions(terms[q].time, terms[q].m, tau, t);
    spaceFunctions(terms[q].space, terms[q].k, u, s);
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 4; ++b) w += c[8 * q + 4 * a + b] * t[a] * s[b];
  }
  return w;
}

TEST(FitTerms, RecoversSumOfBlocks) {
  const std::vector<double> u = testU(14), tau = testTau(7);
  const TermSpec terms[2] = {{TimeKind::Poly01, SpaceKind::Poly, 0.0, 0.0},
                             {TimeKind::Exp, SpaceKind::ExpTrig, 1.3, 3.7}};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> d(-1, 1);
  double truth[16];
  for (double& c : truth) c = d(rng);
  std::vector<double> b(u.size() * tau.size());
  for (size_t j = 0; j < tau.size(); ++j)
    for (size_t i = 0; i < u.size(); ++i) b[j * u.size() + i] = evalTerms(terms, 2, truth, u[i], tau[j]);
  double c[16];
  const double sse = fitTerms(u.data(), 14, tau.data(), 7, b.data(), terms, 2, c);
  EXPECT_LT(sse, 1e-20 * sumSquares(b));
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(c[i], truth[i], 1e-5) << i;
  // evalTerms against a hand expansion of the first (polynomial) block at one point.
  const double uu = 0.3, tt = 0.6;
  double poly = 0.0;
  for (int a = 0; a < 2; ++a)
    for (int q = 0; q < 4; ++q) poly += truth[4 * a + q] * (a == 0 ? 1.0 : tt) * std::pow(uu, q);
  EXPECT_NEAR(evalTerms(terms, 1, truth, uu, tt), poly, 1e-14);
}

}  // namespace
}  // namespace pdeanim
