// The encoder, space: a curve's u, space bases, static offsets and shape error
// (codec/encode_internal.h).
#include "codec/encode_internal.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <Eigen/Dense>

namespace pdeanim::encoder {

// u only places a point on its curve's space functions: the fit uses the quantized u,
// so a coarse u costs no error, only a slightly less cubic-like spacing. A step of
// half the bound over the animation's extent keeps 'PARM' small at no cost in error
// (spec/rationale.md, "u step").
uint32_t chooseUBits(double bound, double extent) {
  if (!(bound > 0) || !(extent > 0)) return 16;
  const double bits = std::ceil(std::log2(extent / (0.5 * bound)));
  return static_cast<uint32_t>(std::min(20.0, std::max(6.0, bits)));
}

void buildBasisValues(CurveWork* cw, uint32_t u_bits) {
  const double u_scale = 1.0 / static_cast<double>((1u << u_bits) - 1u);  // as the Evaluator
  const size_t n = cw->chain.size();
  const int stride = 4 * cw->nb;
  for (uint32_t a = 0; a < 3; ++a) {
    cw->s[a].resize(stride * n);
    cw->off[a].assign(n, 0.0);
    for (size_t i = 0; i < n; ++i) {
      const uint32_t idx = cw->param == ParamKind::Chord ? static_cast<uint32_t>(i) : a * static_cast<uint32_t>(n) + static_cast<uint32_t>(i);
      const double u = cw->uq[idx] * u_scale;
      spaceFunctions(SpaceKind::Poly, 0.0, u, &cw->s[a][stride * i]);
      if (cw->nb > 1) spaceFunctions(SpaceKind::ExpTrig, static_cast<double>(cw->k), u, &cw->s[a][stride * i + 4]);
    }
  }
}

// Cubic-in-u least-squares fit of samples[f*n + i] (all frames at once) for one axis;
// returns the residuals in place.
void cubicResiduals(const CurveWork& cw, int a, int frames, std::vector<double>* samples) {
  const int n = static_cast<int>(cw.chain.size());
  const int m = 4 * cw.nb;
  std::vector<double> A(static_cast<size_t>(n) * m), x(static_cast<size_t>(m) * frames);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < m; ++k) A[static_cast<size_t>(k) * n + i] = cw.s[a][m * i + k];
  solveLeastSquares(A.data(), n, m, samples->data(), frames, x.data());
  for (int f = 0; f < frames; ++f)
    for (int i = 0; i < n; ++i) {
      double w = 0;
      for (int k = 0; k < m; ++k) w += x[static_cast<size_t>(m) * f + k] * cw.s[a][m * i + k];
      (*samples)[static_cast<size_t>(f) * n + i] -= w;
    }
}

// Static offsets: frame 0's residual after a cubic fit, quantized with step 2^e.
void makeOffsets(const Animation& anim, CurveWork* cw, double target) {
  const int n = static_cast<int>(cw->chain.size());
  cw->offset_exp = static_cast<int>(std::floor(std::log2(target))) - 2;
  cw->offsets.assign(3 * static_cast<size_t>(n), 0);
  for (int a = 0; a < 3; ++a) {
    std::vector<double> r(n);
    for (int i = 0; i < n; ++i) r[i] = anim.frame(0)[3 * cw->chain[i] + a];
    cubicResiduals(*cw, a, 1, &r);
    for (int i = 0; i < n; ++i) {
      int32_t q = 0;
      quantize(r[i], cw->offset_exp, &q);
      cw->offsets[static_cast<size_t>(a) * n + i] = q;
      cw->off[a][i] = std::ldexp(static_cast<double>(q), cw->offset_exp);
    }
  }
}

// Largest Euclidean error of the best cubic-in-u fit of (positions - offsets) over all frames.
double spatialError(const Animation& anim, const CurveWork& cw) {
  const int n = static_cast<int>(cw.chain.size());
  const int frames = static_cast<int>(anim.frame_count);
  std::vector<double> d2(static_cast<size_t>(frames) * n, 0.0), b(static_cast<size_t>(n) * frames);
  for (int a = 0; a < 3; ++a) {
    for (int f = 0; f < frames; ++f) {
      const float* p = anim.frame(f);
      for (int i = 0; i < n; ++i) b[static_cast<size_t>(f) * n + i] = p[3 * cw.chain[i] + a] - cw.off[a][i];
    }
    cubicResiduals(cw, a, frames, &b);
    for (size_t i = 0; i < d2.size(); ++i) d2[i] += b[i] * b[i];
  }
  double worst = 0;
  for (double v : d2) worst = std::max(worst, v);
  return std::sqrt(worst);
}

// Finite-difference velocity of vertex v, axis a at frame f, per frame; one-sided next to
// a clip cut (cut[f] != 0: a jump between f and f + 1), so it never differences across one.

Curve curveOf(CurveWork&& cw) {
  Curve curve;
  curve.vertices = std::move(cw.chain);
  curve.param = cw.param;
  curve.uq = std::move(cw.uq);
  curve.offset_exp = static_cast<int8_t>(cw.offsets.empty() ? 0 : cw.offset_exp);
  curve.offsets = std::move(cw.offsets);
  for (int a = 0; a < 3; ++a) {
    curve.bases[a] = {SpaceBasis{SpaceKind::Poly, 0.0f}};
    if (cw.nb > 1) curve.bases[a].push_back(SpaceBasis{SpaceKind::ExpTrig, cw.k});
  }
  return curve;
}

CurveWork curveWork(const Curve& c, uint32_t u_bits) {
  CurveWork cw;
  cw.chain = c.vertices;
  cw.param = c.param;
  cw.uq = c.uq;
  cw.nb = static_cast<int>(c.bases[0].size());
  cw.k = cw.nb > 1 ? c.bases[0][1].k : 0.0f;
  buildBasisValues(&cw, u_bits);
  cw.offset_exp = c.offset_exp;
  cw.offsets = c.offsets;
  const size_t n = c.vertices.size();
  if (!c.offsets.empty())
    for (int a = 0; a < 3; ++a)
      for (size_t i = 0; i < n; ++i) cw.off[a][i] = std::ldexp(static_cast<double>(c.offsets[a * n + i]), c.offset_exp);
  return cw;
}

}  // namespace pdeanim::encoder
