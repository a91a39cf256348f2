// Tests of codec/basis: every closed form satisfies its separated ODEs and, for the
// physical forms 1 and 4, the PDE m w_tt = D w_uuuu itself (spec §12.3-12.5), checked by
// finite differences on the paper's un-normalized functions and the normalized ones.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "runtime/basis.h"

namespace pdeanim {
namespace {

// Central second derivative, O(h^2).
double d2(const std::function<double(double)>& f, double x, double h) {
  return (f(x + h) - 2.0 * f(x) + f(x - h)) / (h * h);
}

// Central fourth derivative, O(h^4): stencil (-1, 12, -39, 56, -39, 12, -1) / (6 h^4).
double d4(const std::function<double(double)>& f, double x, double h) {
  const double c[7] = {-1, 12, -39, 56, -39, 12, -1};
  double s = 0.0;
  for (int i = 0; i < 7; ++i) s += c[i] * f(x + (i - 3) * h);
  return s / (6.0 * h * h * h * h);
}

// max |f| over the stencil: the scale the finite-difference error is relative to.
double stencilScale(const std::function<double(double)>& f, double x, double h) {
  double s = 0.0;
  for (int i = -3; i <= 3; ++i) s = std::max(s, std::fabs(f(x + i * h)));
  return s;
}

const double kUs[] = {0.1, 0.37, 0.8};
const double kTs[] = {0.2, 0.55, 0.9};
const double kMs[] = {0.4, 2.2, 5.0};
const double kKs[] = {0.7, 3.1, 7.5};

// Sign of T'' = sign M^2 T per time kind and of S'''' = sign K^4 S per space kind.
double timeSign(TimeKind k) { return k == TimeKind::Exp ? 1.0 : -1.0; }
double spaceSign(SpaceKind k) { return k == SpaceKind::ExpTrig ? 1.0 : -1.0; }

TEST(Basis, PaperFunctionsSatisfySeparatedOdes) {
  for (int form = 1; form <= 4; ++form)
    for (double m : kMs)
      for (double k : kKs)
        for (double u : kUs)
          for (double t : kTs)
            for (int i = 0; i < 8; ++i) {
              auto of_t = [&](double tt) { double o[8]; paperFunctions(form, m, k, u, tt, o); return o[i]; };
              auto of_u = [&](double uu) { double o[8]; paperFunctions(form, m, k, uu, t, o); return o[i]; };
              const double h2 = 1e-3, h4 = 0.02;
              const double tsign = timeSign(formTimeKind(form)), ssign = spaceSign(formSpaceKind(form));
              EXPECT_NEAR(d2(of_t, t, h2), tsign * m * m * of_t(t), 1e-5 * m * m * stencilScale(of_t, t, h2) + 1e-9)
                  << "form " << form << " phi_" << i + 1 << " M " << m << " t " << t;
              EXPECT_NEAR(d4(of_u, u, h4), ssign * std::pow(k, 4) * of_u(u),
                          1e-4 * std::pow(k, 4) * stencilScale(of_u, u, h4) + 1e-7)
                  << "form " << form << " phi_" << i + 1 << " K " << k << " u " << u;
            }
}

TEST(Basis, NormalizedFunctionsSatisfySeparatedOdes) {
  for (TimeKind tk : {TimeKind::Exp, TimeKind::Trig, TimeKind::Poly01, TimeKind::Poly23})
    for (double m : kMs)
      for (double t : kTs)
        for (int a = 0; a < 2; ++a) {
          auto f = [&](double tt) { double o[2]; timeFunctions(tk, m, tt, o); return o[a]; };
          const double h = 1e-3;
          double expected = 0.0;
          if (tk == TimeKind::Exp || tk == TimeKind::Trig) expected = timeSign(tk) * m * m * f(t);
          if (tk == TimeKind::Poly23) expected = a == 0 ? 2.0 : 6.0 * t;  // (tau^2)'' = 2, (tau^3)'' = 6 tau
          EXPECT_NEAR(d2(f, t, h), expected, 1e-5 * (1.0 + m * m) * stencilScale(f, t, h) + 1e-6)
              << static_cast<int>(tk) << " T_" << a;
        }
  for (SpaceKind sk : {SpaceKind::ExpTrig, SpaceKind::Damped, SpaceKind::Poly})
    for (double k : kKs)
      for (double u : kUs)
        for (int b = 0; b < 4; ++b) {
          auto f = [&](double uu) { double o[4]; spaceFunctions(sk, k, uu, o); return o[b]; };
          const double h = 0.02;
          const double expected = sk == SpaceKind::Poly ? 0.0 : spaceSign(sk) * std::pow(k, 4) * f(u);
          EXPECT_NEAR(d4(f, u, h), expected, 1e-4 * std::pow(k, 4) * stencilScale(f, u, h) + 1e-6)
              << static_cast<int>(sk) << " S_" << b;
        }
}

// w(u,t) = sum c_i phi_i with M = sqrt(|c0|/m), K = (|c0|/D)^{1/4} (spec §12.10).
double pdeResidual(int form, double mass, double stiff, double c0_abs, const double c[8], double u, double t,
                   bool normalized, double* scale) {
  const double m = std::sqrt(c0_abs / mass), k = std::pow(c0_abs / stiff, 0.25);
  auto w = [&](double uu, double tt) {
    double s = 0.0;
    if (normalized) {
      double T[2], S[4];
      timeFunctions(formTimeKind(form), m, tt, T);
      spaceFunctions(formSpaceKind(form), k, uu, S);
      for (int i = 0; i < 8; ++i) s += c[i] * T[i / 4] * S[i % 4];
    } else {
      double o[8];
      paperFunctions(form, m, k, uu, tt, o);
      for (int i = 0; i < 8; ++i) s += c[i] * o[i];
    }
    return s;
  };
  const double wtt = d2([&](double tt) { return w(u, tt); }, t, 1e-3);
  const double wuuuu = d4([&](double uu) { return w(uu, t); }, u, 0.02);
  *scale = mass * std::fabs(wtt) + stiff * std::fabs(wuuuu) + c0_abs * std::fabs(w(u, t));
  return mass * wtt - stiff * wuuuu;
}

TEST(Basis, Forms1And4SolveTheBeamPde) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> d(-1, 1);
  const double mass = 1.7, stiff = 0.35;
  for (double c0_abs : {0.8, 6.0, 40.0})
    for (bool normalized : {false, true})
      for (int form = 1; form <= 4; ++form) {
        double c[8];
        for (double& x : c) x = d(rng);
        double worst = 0.0, scale_sum = 0.0;
        for (double u : kUs)
          for (double t : kTs) {
            double scale = 0.0;
            const double r = pdeResidual(form, mass, stiff, c0_abs, c, u, t, normalized, &scale);
            worst = std::max(worst, std::fabs(r) / scale);
            scale_sum += scale;
          }
        if (form == 1 || form == 4) {
          EXPECT_LT(worst, 1e-4) << "form " << form << " c0 " << c0_abs << " normalized " << normalized;
        } else {
          // Forms 2 and 3 pair time and space parts of opposite c0 signs: m w_tt = c0 w but
          // D w_uuuu = -c0 w, so the residual is of the order of the terms themselves.
          EXPECT_GT(worst, 0.1) << "form " << form;
        }
      }
}

TEST(Basis, NormalizedFunctionsAreBoundedByOne) {
  for (double mk : {0.05, 1.0, 6.0, 12.0})
    for (int i = 0; i <= 100; ++i) {
      const double x = i / 100.0;
      double t[2], s[4];
      for (TimeKind tk : {TimeKind::Poly01, TimeKind::Exp, TimeKind::Trig, TimeKind::Poly23}) {
        timeFunctions(tk, mk, x, t);
        for (double v : t) EXPECT_LE(std::fabs(v), 1.0 + 1e-15);
      }
      for (SpaceKind sk : {SpaceKind::Poly, SpaceKind::ExpTrig, SpaceKind::Damped}) {
        spaceFunctions(sk, mk, x, s);
        for (double v : s) EXPECT_LE(std::fabs(v), 1.0 + 1e-15);
      }
    }
}

TEST(Basis, NormalizedToPaperScaleMapsCoefficients) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> d(-1, 1);
  for (int form = 1; form <= 4; ++form) {
    const double m = 2.7, k = 5.3;
    double c[8], scale[8];
    for (double& x : c) x = d(rng);
    normalizedToPaperScale(form, m, k, scale);
    for (double u : kUs)
      for (double t : kTs) {
        double T[2], S[4], phi[8], norm = 0.0, paper = 0.0;
        timeFunctions(formTimeKind(form), m, t, T);
        spaceFunctions(formSpaceKind(form), k, u, S);
        paperFunctions(form, m, k, u, t, phi);
        for (int i = 0; i < 8; ++i) {
          norm += c[i] * T[i / 4] * S[i % 4];
          paper += c[i] * scale[i] * phi[i];
        }
        EXPECT_NEAR(norm, paper, 1e-12 * (1.0 + std::fabs(norm))) << "form " << form;
      }
  }
}

TEST(Basis, FormKinds) {
  EXPECT_EQ(formTimeKind(1), TimeKind::Exp);
  EXPECT_EQ(formSpaceKind(1), SpaceKind::ExpTrig);
  EXPECT_EQ(formTimeKind(2), TimeKind::Exp);
  EXPECT_EQ(formSpaceKind(2), SpaceKind::Damped);
  EXPECT_EQ(formTimeKind(3), TimeKind::Trig);
  EXPECT_EQ(formSpaceKind(3), SpaceKind::ExpTrig);
  EXPECT_EQ(formTimeKind(4), TimeKind::Trig);
  EXPECT_EQ(formSpaceKind(4), SpaceKind::Damped);
  for (int form = 1; form <= 4; ++form) EXPECT_EQ(paperForm(formTimeKind(form), formSpaceKind(form)), form);
}

}  // namespace
}  // namespace pdeanim
