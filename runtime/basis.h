// pdeanim — the closed-form separated solutions of m w_tt = D w_uuuu (spec §12.3-12.5).
//
// One evaluation of each function, used by the fitter, the encoder's verification and
// the runtime Evaluator alike (spec/pdeanim-format.md, "Evaluation"). Computed in double.
#pragma once

#include "format/encoded.h"

namespace pdeanim {

// The four cubic Hermite functions at local s (spec 12.3): h[0] = h00 and h[1] = h10
// (a piece's start value and slope; HermiteStart's T_0, T_1), h[2] = h01 and h[3] = h11
// (its end; HermiteEnd's T_0, T_1). Every Hermite and Catmull-Rom evaluation uses these
// expressions, so the encoder's checks and the runtime get the same doubles.
inline void hermiteFunctions(double s, double h[4]) {
  const double r = 1.0 - s;
  h[0] = (1.0 + 2.0 * s) * r * r;
  h[1] = s * r * r;
  h[2] = s * s * (3.0 - 2.0 * s);
  h[3] = s * s * (s - 1.0);
}

// T_0(tau), T_1(tau) for a term's time kind and M.
void timeFunctions(TimeKind kind, double m, double tau, double out[2]);

// S_0..S_3(u) for a space basis kind and K.
void spaceFunctions(SpaceKind kind, double k, double u, double out[4]);

// Paper forms 1..4 -> (time, space) kinds. form must be 1..4.
TimeKind formTimeKind(int form);
SpaceKind formSpaceKind(int form);

// The paper's un-normalized eight functions phi_1..phi_8 (Eqs. 5-8) at (u, t):
// phi_{4a+b+1} = T_a(t) S_b(u) with T = {e^{Mt}, e^{-Mt}} or {cos Mt, sin Mt} and
// S = {e^{Ku}, e^{-Ku}, cos Ku, sin Ku} or e^{±Lu}(cos Lu, sin Lu).
void paperFunctions(int form, double m, double k, double u, double t, double out[8]);

// Converts coefficients of the normalized basis (format/encoded.h) to the paper's:
// c_paper[j] = c_norm[j] * scale[j], where scale folds the e^{-M}, e^{-K}, e^{-L} factors.
void normalizedToPaperScale(int form, double m, double k, double scale[8]);

}  // namespace pdeanim
