#include "runtime/basis.h"

#include <cassert>
#include <cmath>

namespace pdeanim {

void timeFunctions(TimeKind kind, double m, double tau, double out[2]) {
  switch (kind) {
    case TimeKind::Poly01: out[0] = 1.0; out[1] = tau; return;
    case TimeKind::Exp: out[0] = std::exp(m * (tau - 1.0)); out[1] = std::exp(-m * tau); return;
    case TimeKind::Trig: out[0] = std::cos(m * tau); out[1] = std::sin(m * tau); return;
    case TimeKind::Poly23: out[0] = tau * tau; out[1] = tau * tau * tau; return;
    case TimeKind::HermiteStart:
    case TimeKind::HermiteCont:
    case TimeKind::HermiteJump: {
      double h[4];
      hermiteFunctions(tau, h);
      out[0] = h[0]; out[1] = h[1];
      return;
    }
    case TimeKind::HermiteEnd: {
      double h[4];
      hermiteFunctions(tau, h);
      out[0] = h[2]; out[1] = h[3];
      return;
    }
    case TimeKind::ValueStart:  // Value chains have no per-term time functions: the
    case TimeKind::ValueKnot:   // Evaluator evaluates them as Hermite pieces (spec 12.6.1)
    case TimeKind::ValueCont:
      break;
  }
  out[0] = out[1] = 0.0;
}

void spaceFunctions(SpaceKind kind, double k, double u, double out[4]) {
  switch (kind) {
    case SpaceKind::Poly:
      out[0] = 1.0; out[1] = u; out[2] = u * u; out[3] = u * u * u;
      return;
    case SpaceKind::ExpTrig:
      out[0] = std::exp(k * (u - 1.0)); out[1] = std::exp(-k * u);
      out[2] = std::cos(k * u); out[3] = std::sin(k * u);
      return;
    case SpaceKind::Damped: {
      const double l = k * 0.70710678118654752440;  // L = K / sqrt(2)
      const double c = std::cos(l * u), s = std::sin(l * u);
      const double ep = std::exp(l * (u - 1.0)), em = std::exp(-l * u);
      out[0] = ep * c; out[1] = ep * s; out[2] = em * c; out[3] = em * s;
      return;
    }
  }
  out[0] = out[1] = out[2] = out[3] = 0.0;
}

TimeKind formTimeKind(int form) {
  assert(form >= 1 && form <= 4);
  return form <= 2 ? TimeKind::Exp : TimeKind::Trig;
}

SpaceKind formSpaceKind(int form) {
  assert(form >= 1 && form <= 4);
  return (form % 2 == 1) ? SpaceKind::ExpTrig : SpaceKind::Damped;
}

void paperFunctions(int form, double m, double k, double u, double t, double out[8]) {
  double T[2], S[4];
  if (formTimeKind(form) == TimeKind::Exp) {
    T[0] = std::exp(m * t); T[1] = std::exp(-m * t);
  } else {
    T[0] = std::cos(m * t); T[1] = std::sin(m * t);
  }
  if (formSpaceKind(form) == SpaceKind::ExpTrig) {
    S[0] = std::exp(k * u); S[1] = std::exp(-k * u); S[2] = std::cos(k * u); S[3] = std::sin(k * u);
  } else {
    const double l = k * 0.70710678118654752440;
    const double c = std::cos(l * u), s = std::sin(l * u);
    S[0] = std::exp(l * u) * c; S[1] = std::exp(l * u) * s;
    S[2] = std::exp(-l * u) * c; S[3] = std::exp(-l * u) * s;
  }
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 4; ++b) out[4 * a + b] = T[a] * S[b];
}

void normalizedToPaperScale(int form, double m, double k, double scale[8]) {
  // normalized T_0 = e^{-M} e^{Mt}; normalized S_0 = e^{-K} e^{Ku} (or e^{-L} for Damped,
  // where S_0, S_1 both carry e^{L(u-1)}). c_norm * T_norm * S_norm = c_paper * T * S.
  double ts[2] = {1.0, 1.0}, ss[4] = {1.0, 1.0, 1.0, 1.0};
  if (formTimeKind(form) == TimeKind::Exp) ts[0] = std::exp(-m);
  if (formSpaceKind(form) == SpaceKind::ExpTrig) {
    ss[0] = std::exp(-k);
  } else {
    const double l = k * 0.70710678118654752440;
    ss[0] = ss[1] = std::exp(-l);
  }
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 4; ++b) scale[4 * a + b] = ts[a] * ss[b];
}

}  // namespace pdeanim
