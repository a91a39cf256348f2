// The encoder (ARCHITECTURE.md "plan" + "quantize"): curves, parameterization, time
// knots, fitting and error-budgeted quantization.
//
// Auto mode, per curve and axis, piece [k_{i-1}, k_i] of its Hermite chain (s local):
//   w(u, s) = offset_n + sum_b S_b(u) (A_b h00 + B_b h10 + C_b h01 + D_b h11)
// with S = {1, u, u^2, u^3} (the c0 = 0 space block) and the cubic Hermite time
// functions, i.e. the c0 = 0 solution {1,t} x {1,u,u^2,u^3} extended by {t^2, t^3}.
// (A, B) of a piece are the previous piece's (C, D) (across segments: HermiteCont), so
// each knot stores 8 coefficients per axis and the motion is C1. Each curve places its
// own knots (the longest piece that meets the bound); segments of max_segment_frames
// cut the chains for streaming and seeking. Only the very first piece stores its start,
// and (format 2.2) the first piece after a clip cut (codec/cuts.h), where a curve whose
// chain is shorter that way gets a knot with a jump (HermiteJump).
#include "codec/encode.h"
#include "codec/parts.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <thread>

#include <Eigen/Dense>

#include "codec/basis.h"
#include "codec/cuts.h"
#include "codec/encode_util.h"
#include "codec/lsq.h"
#include "codec/parameterization.h"

namespace pdeanim {
namespace {

constexpr double kTargetFraction = 0.99;   // internal target vs bound: room for float evaluation
constexpr double kSpatialFraction = 0.85;  // share of the bound a curve's shape fit may use (spec/rationale.md, "Encoder constants")
constexpr double kSlopeWeight = 0.05;      // slope-row weight per sqrt(frames of the piece) (spec/rationale.md, "Encoder constants")
constexpr int kQuantTries = 10;            // step exponents tried per fit, coarse to fine

struct CurveWork {
  Chain chain;
  ParamKind param = ParamKind::Chord;
  std::vector<uint32_t> uq;
  // Space bases per axis: Poly, optionally one ExpTrig(K) (the PDE's space functions).
  int nb = 1;
  float k = 0.0f;
  std::vector<double> s[3];     // per axis: S of basis beta at n*4*nb + 4*beta + b (dequantized u)
  int offset_exp = 0;
  std::vector<int32_t> offsets; // 3N (axis-major) quantized static offsets, or empty
  std::vector<double> off[3];   // their dequantized values per axis (zeros if none)
  // Encoder state along the Hermite chain: the last piece's end (value, s-slope)
  // coefficients and its duration in seconds.
  double end_c[3][16] = {};   // per axis: basis-major, 8 per basis
  double end_seconds = 0.0;
  bool started = false;
  // Output: per segment, per axis, the chain's terms.
  std::vector<std::array<std::vector<Term>, 3>> terms;
  double fit_error = 0.0;  // largest fitted error; < 0 if some piece missed the target
};

// Replaces every curve whose fit failed (error < 0) and has more than one point by the
// pieces `refit` makes of it (refit also fits them and returns their errors), until
// all fit or only single points fail. Deterministic: curves are visited in order.
template <class Refit>
void refitFailedCurves(std::vector<CurveWork>* work, std::vector<double>* errors, Refit&& refit) {
  for (size_t c = 0; c < work->size(); ++c) (*work)[c].fit_error = (*errors)[c];
  for (bool again = true; again;) {
    again = false;
    std::vector<CurveWork> next;
    for (CurveWork& cw : *work) {
      if (cw.fit_error >= 0 || cw.chain.size() <= 1) {
        next.push_back(std::move(cw));
        continue;
      }
      std::vector<CurveWork> pieces;
      const std::vector<double> piece_errors = refit(cw, &pieces);
      for (size_t k = 0; k < pieces.size(); ++k) {
        pieces[k].fit_error = piece_errors[k];
        again |= piece_errors[k] < 0 && pieces[k].chain.size() > 1;
        next.push_back(std::move(pieces[k]));
      }
    }
    *work = std::move(next);
  }
  errors->clear();
}

// One curve's fit of one piece.
struct PieceFit {
  bool ok = false;
  double max_error = 0.0;
  int step_exp = 0;
  int32_t q[3][32] = {};      // per axis: [start 8*nb (if free)] then end 8*nb
};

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
double velocity(const Animation& anim, uint32_t f, uint32_t v, uint32_t a, const uint8_t* cut) {
  if (anim.frame_count < 2) return 0.0;
  uint32_t lo = f > 0 ? f - 1 : 0, hi = f + 1 < anim.frame_count ? f + 1 : f;
  if (cut && f > 0 && cut[f - 1]) lo = f;
  if (cut && cut[f]) hi = f;
  if (hi == lo) return 0.0;
  return (anim.frame(hi)[3 * v + a] - static_cast<double>(anim.frame(lo)[3 * v + a])) / (hi - lo);
}

// Where one piece sits: frames [p0, p1] of the segment [f0, f1], knots [lo, hi] in tau,
// len_frames source frames long between its knots (a knot at a clip cut lies half-way
// between the frames either side of it); cut: per frame, a cut after it (or null).
struct PieceSpan {
  uint32_t f0, f1, p0, p1;
  double lo, hi;
  double fps;
  double len_frames = 0.0;
  const uint8_t* cut = nullptr;
  double tau(uint32_t f) const {  // exactly as the Evaluator computes it
    const double t0 = f0 / fps, t1 = f1 / fps, t = f / fps;
    return t1 > t0 ? (t - t0) / (t1 - t0) : 0.0;
  }
  double local(uint32_t f) const { return hi > lo ? (tau(f) - lo) / (hi - lo) : 0.0; }
};

// Fits one piece of a curve's chains (one per basis, shared knots). free_start: the
// start (value, slope) is fitted too (HermiteStart terms); otherwise it is `start`
// (per axis, basis-major: 4 values then 4 s-slopes per basis).
PieceFit fitPiece(const Animation& anim, const CurveWork& cw, const PieceSpan& span, bool free_start,
                  const double start[3][16], double target) {
  PieceFit out;
  const int n = static_cast<int>(cw.chain.size());
  const int nb = cw.nb, stride = 4 * nb;
  const int frames = static_cast<int>(span.p1 - span.p0) + 1;
  const double len = span.len_frames;  // frames: slope scale per frame
  const int half = 8 * nb;                                    // unknowns of one end
  const int cols = free_start ? 2 * half : half;

  // Least squares through the normal equations, assembled from the problem's Kronecker
  // structure: a row of frame j and point n is h(s_j) (x) S(u_n), so
  //   A^T A = sum_j h_j h_j^T (x) G  with  G = sum_n S_n S_n^T,
  // and the slope rows add w^2 e e^T (x) G. A tiny ridge resolves the directions short
  // curves leave free (3 points, 4 space functions). The normal equations, not a
  // pivoted QR of the full matrix, because these fits dominate an encode.
  const int ntime = free_start ? 4 : 2;  // time functions: [h00, h10,] h01, h11
  auto col = [half](int t, int m) { return (t / 2) * half + 8 * (m / 4) + 4 * (t % 2) + (m % 4); };
  double c[3][32] = {};
  for (uint32_t a = 0; a < 3; ++a) {
    const double* s = cw.s[a].data();
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(stride, stride);
    for (int i = 0; i < n; ++i)
      for (int m = 0; m < stride; ++m)
        for (int m2 = 0; m2 < stride; ++m2) G(m, m2) += s[stride * i + m] * s[stride * i + m2];
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(ntime, ntime);
    Eigen::MatrixXd P = Eigen::MatrixXd::Zero(ntime, stride);  // sum_j h_j (x) sum_n S_n b_jn
    std::vector<double> proj(stride);
    for (int j = 0; j < frames; ++j) {
      const double sl = span.local(span.p0 + j);
      double hs[2], he[2];
      timeFunctions(TimeKind::HermiteStart, 0, sl, hs);
      timeFunctions(TimeKind::HermiteEnd, 0, sl, he);
      const double h[4] = {free_start ? hs[0] : he[0], free_start ? hs[1] : he[1], he[0], he[1]};
      const float* p = anim.frame(span.p0 + j);
      std::fill(proj.begin(), proj.end(), 0.0);
      for (int i = 0; i < n; ++i) {
        const double* si = s + stride * i;
        double w = p[3 * cw.chain[i] + a] - cw.off[a][i];
        if (!free_start)
          for (int beta = 0; beta < nb; ++beta)
            for (int k = 0; k < 4; ++k)
              w -= (start[a][8 * beta + k] * hs[0] + start[a][8 * beta + 4 + k] * hs[1]) * si[4 * beta + k];
        for (int m = 0; m < stride; ++m) proj[m] += si[m] * w;
      }
      for (int t = 0; t < ntime; ++t) {
        for (int t2 = 0; t2 < ntime; ++t2) H(t, t2) += h[t] * h[t2];
        for (int m = 0; m < stride; ++m) P(t, m) += h[t] * proj[m];
      }
    }
    // Slope rows: the s-slope at the piece's end (and start, if free) follows the
    // finite-difference velocity, which fixes what the frames leave free (short pieces).
    // Weight grows with the piece: long pieces leave their end slope poorly determined
    // by the frames, short ones need the freedom (spec/rationale.md, "Encoder constants").
    const double w2 = kSlopeWeight * kSlopeWeight * frames;
    auto slopeRows = [&](int t, uint32_t frame) {
      H(t, t) += w2;
      for (int i = 0; i < n; ++i) {
        const double v = velocity(anim, frame, cw.chain[i], a, span.cut) * len;
        for (int m = 0; m < stride; ++m) P(t, m) += w2 * s[stride * i + m] * v;
      }
    };
    slopeRows(ntime - 1, span.p1);
    if (free_start) slopeRows(1, span.p0);
    // H (x) G needs the slope rows' G too: H(t,t) += w2 above multiplies G below. (The
    // slope rows are w e_t (x) S_n, so their contribution is w2 e_t e_t^T (x) G.)
    // Only the space functions a curve of n points can tell apart take part: the first
    // min(n, 4) of the Poly basis (the others stay exactly 0, which also stores cheaply).
    std::vector<int> active;
    for (int m = 0; m < stride; ++m)
      if (m >= 4 || m < n) active.push_back(m);
    const int na = static_cast<int>(active.size());
    Eigen::MatrixXd N(ntime * na, ntime * na);
    Eigen::VectorXd r(ntime * na);
    for (int t = 0; t < ntime; ++t)
      for (int i = 0; i < na; ++i) {
        r(t * na + i) = P(t, active[i]);
        for (int t2 = 0; t2 < ntime; ++t2)
          for (int i2 = 0; i2 < na; ++i2) N(t * na + i, t2 * na + i2) = H(t, t2) * G(active[i], active[i2]);
      }
    const double ridge = 1e-13 * std::max(1e-300, N.diagonal().maxCoeff());
    N.diagonal().array() += ridge;
    const Eigen::VectorXd x = N.ldlt().solve(r);
    for (int t = 0; t < ntime; ++t)
      for (int i = 0; i < na; ++i) c[a][col(t, active[i])] = std::isfinite(x(t * na + i)) ? x(t * na + i) : 0.0;
  }

  // Largest Euclidean error of a coefficient set on the piece's frames.
  auto maxError = [&](const double cc[3][32]) {
    double worst = 0;
    for (int j = 0; j < frames; ++j) {
      const double sl = span.local(span.p0 + j);
      double hs[2], he[2];
      timeFunctions(TimeKind::HermiteStart, 0, sl, hs);
      timeFunctions(TimeKind::HermiteEnd, 0, sl, he);
      double k[3][8];
      for (int a = 0; a < 3; ++a) {
        const double* st = free_start ? cc[a] : start[a];
        const double* e = free_start ? cc[a] + half : cc[a];
        for (int beta = 0; beta < nb; ++beta)
          for (int bb = 0; bb < 4; ++bb)
            k[a][4 * beta + bb] = st[8 * beta + bb] * hs[0] + st[8 * beta + 4 + bb] * hs[1] + e[8 * beta + bb] * he[0] +
                                  e[8 * beta + 4 + bb] * he[1];
      }
      const float* p = anim.frame(span.p0 + j);
      for (int i = 0; i < n; ++i) {
        double d2 = 0;
        for (int a = 0; a < 3; ++a) {
          const double* si = cw.s[a].data() + stride * i;
          double w = cw.off[a][i];
          for (int m = 0; m < stride; ++m) w += k[a][m] * si[m];
          const double d = w - p[3 * cw.chain[i] + a];
          d2 += d * d;
        }
        worst = std::max(worst, d2);
        if (worst > target * target * 4) return std::sqrt(worst);  // hopeless: stop early
      }
    }
    return std::sqrt(worst);
  };

  const double raw = maxError(c);
  out.max_error = raw;
  if (raw > target) return out;
  // Error-budgeted quantization: the coarsest power-of-two step that keeps the bound.
  const int e_hi = static_cast<int>(std::floor(std::log2(target))) - 1;
  for (int e = e_hi; e > e_hi - kQuantTries; --e) {
    double cq[3][32] = {};
    bool fits = true;
    for (int a = 0; a < 3 && fits; ++a)
      for (int k = 0; k < cols && fits; ++k) {
        // Within each 8 (a term): values at step 2^e, slopes at 2^(e + shift) (Term::stepExp).
        const int ek = (k % 8) >= 4 ? e + kHermiteSlopeStepShift : e;
        fits = quantize(c[a][k], ek, &out.q[a][k]);
        cq[a][k] = std::ldexp(static_cast<double>(out.q[a][k]), ek);
      }
    if (!fits) break;
    const double err = maxError(cq);
    if (err <= target) {
      out.ok = true;
      out.max_error = err;
      out.step_exp = e;
      return out;
    }
  }
  return out;
}

Term makeTerm(TimeKind kind, int step_exp, const int32_t* q, float m = 0.0f) {
  Term t;
  t.basis = 0;
  t.time = kind;
  t.m = m;
  t.step_exp = static_cast<int8_t>(q ? step_exp : 0);
  if (q)
    for (int k = 0; k < 8; ++k) t.q[k] = q[k];
  return t;
}

// Encodes one curve's whole Hermite chain over the segments (sequential in time,
// independent of every other curve). Returns the largest fitted error, or a negative
// value if some piece could not meet the target. cut (per frame, or empty): a clip cut
// after the frame. A piece never spans a cut: the piece before it ends at a knot half-way
// between the two frames, and the chain restarts there with a free start (a HermiteJump
// term; HermiteStart if the chain has not started) fitted to the frames after the cut.
double encodeCurveChain(const Animation& anim, const std::vector<std::pair<uint32_t, uint32_t>>& segments,
                        const std::vector<uint8_t>& cut, double target, CurveWork* cw) {
  double worst = 0.0;
  uint32_t last_len = 8;  // where the piece-length search starts: the previous piece's length
  const uint8_t* cut_at = cut.empty() ? nullptr : cut.data();
  cw->terms.assign(segments.size(), {});
  for (size_t g = 0; g < segments.size(); ++g) {
    const uint32_t f0 = segments[g].first, f1 = segments[g].second;
    const double d = f1 / anim.fps - f0 / anim.fps;  // as the Evaluator: t1 - t0
    uint32_t pos = f0;      // the frame at the piece's lower knot (after a jump: the frame before the cut)
    bool jump = false;      // the piece starts after a cut (at pos + 1/2)
    double lo = 0.0;
    bool chain_open = false;
    do {
      const uint32_t first = jump ? pos + 1 : pos;  // the piece's first frame
      uint32_t limit = f1;                          // its last possible frame: the segment's end or a cut
      if (cut_at)
        for (uint32_t f = first; f < f1; ++f)
          if (cut_at[f]) {
            limit = f;
            break;
          }
      PieceSpan span{f0, f1, first, f1, lo, 1.0, anim.fps};
      span.cut = cut_at;
      const bool free_start = !cw->started || jump;
      double start[3][16] = {};
      auto setup = [&](uint32_t end_frame) {
        span.p1 = end_frame;
        const bool at_cut = end_frame == limit && limit < f1;
        const double end_knot_frame = at_cut ? end_frame + 0.5 : end_frame;
        span.len_frames = end_knot_frame - (jump ? pos + 0.5 : pos);
        if (end_frame == f1) {
          span.hi = 1.0;
        } else {
          const double t = end_knot_frame / anim.fps, t0 = f0 / anim.fps, t1 = f1 / anim.fps;
          span.hi = static_cast<double>(static_cast<float>(at_cut ? (t - t0) / (t1 - t0) : span.tau(end_frame)));
        }
        if (free_start) return;
        const double ratio = cw->end_seconds > 0 ? (span.hi - span.lo) * d / cw->end_seconds : 0.0;
        for (int a = 0; a < 3; ++a)
          for (int beta = 0; beta < cw->nb; ++beta)
            for (int k = 0; k < 4; ++k) {
              start[a][8 * beta + k] = cw->end_c[a][8 * beta + k];
              start[a][8 * beta + 4 + k] = cw->end_c[a][8 * beta + 4 + k] * ratio;
            }
      };
      // Longest piece that meets the target: grow from the previous piece's length
      // (doubling) until a length fails or the limit is reached, then bisect. Lengths
      // count frames after `first`; a piece ends at least one frame after its lower knot
      // unless it is the only frame before a cut, the segment's end or the animation's.
      PieceFit best;
      const int64_t min_len = (jump || limit == first) ? 0 : 1, max_len = static_cast<int64_t>(limit - first);
      int64_t good = min_len - 1, bad = max_len + 1;
      int64_t trial_len = std::min<int64_t>(max_len, std::max<int64_t>(std::max<int64_t>(1, min_len), last_len));
      if (max_len == min_len) trial_len = min_len;
      while (bad - good > 1) {
        setup(first + static_cast<uint32_t>(trial_len));
        PieceFit fit = fitPiece(anim, *cw, span, free_start, start, target);
        if (fit.ok) {
          good = trial_len;
          best = fit;
        } else {
          bad = trial_len;
        }
        if (bad - good <= 1) break;
        // Still growing (no failure yet): double; else bisect.
        trial_len = bad == max_len + 1 ? std::min(max_len, std::max<int64_t>(1, 2 * good)) : good + (bad - good) / 2;
        if (trial_len <= good) trial_len = good + 1;
      }
      if (good < min_len) {  // not even the shortest piece: keep the best effort, report failure
        setup(first + static_cast<uint32_t>(min_len));
        best = fitPiece(anim, *cw, span, free_start, start, target);
        good = min_len;
        if (!best.ok) worst = -1.0;
      }
      const uint32_t end = first + static_cast<uint32_t>(good);
      if (good > 0) last_len = static_cast<uint32_t>(good);
      setup(end);
      if (worst >= 0) worst = std::max(worst, best.max_error);
      // Emit the terms: per axis, one chain per basis.
      const float knot = static_cast<float>(span.hi);
      const int half = 8 * cw->nb;
      for (int a = 0; a < 3; ++a) {
        std::vector<Term>& out = cw->terms[g][a];
        for (int beta = 0; beta < cw->nb; ++beta) {
          if (!chain_open) {
            if (free_start)
              out.push_back(makeTerm(TimeKind::HermiteStart, best.step_exp, best.q[a] + 8 * beta));
            else
              out.push_back(makeTerm(TimeKind::HermiteCont, 0, nullptr));
            out.back().basis = static_cast<uint8_t>(beta);
          } else if (free_start) {  // after a cut (chain_open: the chain has an end before it)
            out.push_back(makeTerm(TimeKind::HermiteJump, best.step_exp, best.q[a] + 8 * beta));
            out.back().basis = static_cast<uint8_t>(beta);
          }
          out.push_back(makeTerm(TimeKind::HermiteEnd, best.step_exp, best.q[a] + (free_start ? half : 0) + 8 * beta, knot));
          out.back().basis = static_cast<uint8_t>(beta);
        }
      }
      chain_open = true;
      // Advance the chain state.
      for (int a = 0; a < 3; ++a)
        for (int k = 0; k < half; ++k)
          cw->end_c[a][k] = std::ldexp(static_cast<double>(best.q[a][(free_start ? half : 0) + k]),
                                       (k % 8) >= 4 ? best.step_exp + kHermiteSlopeStepShift : best.step_exp);
      cw->end_seconds = (span.hi - span.lo) * d;
      cw->started = true;
      lo = span.hi;
      jump = end == limit && limit < f1;
      pos = end;
    } while (pos < f1);
  }
  return worst;
}

// An estimate of the bits a curve's chains take: per stored coefficient, after
// "Q_Prediction" (spec 8.7: from the previous Hermite term of the chain, moved to this
// term's step), about 2 log2|v| + 2 bits as the range coder's binarization spends them
// (1 for 0), and 8 bits per knot (Term_M). Only used to compare two chains of one curve.
double chainBits(const CurveWork& cw) {
  double bits = 0.0;
  for (const auto& seg : cw.terms)
    for (const std::vector<Term>& axis : seg) {
      const Term* prev[8] = {};
      for (const Term& t : axis) {
        if (t.time == TimeKind::HermiteCont) {
          prev[t.basis] = nullptr;
          continue;
        }
        if (t.time == TimeKind::HermiteEnd) bits += 8.0;
        const Term* p = prev[t.basis];
        for (int j = 0; j < 8; ++j) {
          double v = t.q[j];
          if (p) v -= std::ldexp(static_cast<double>(p->q[j]), p->step_exp - t.step_exp);
          const double a = std::fabs(std::nearbyint(v));
          bits += a < 1.0 ? 1.0 : 2.0 + 2.0 * std::floor(std::log2(a));
        }
        prev[t.basis] = &t;
      }
    }
  return bits;
}

// encodeCurveChain with the clip cuts and without, keeping the chain of fewer estimated
// bits (ties and failures: without). A jump costs a term (a HermiteJump, whose value
// is predicted across the jump) at every cut, whether or not this curve's input jumps
// there much; a C1 chain follows a small jump with no or one extra piece
// (spec/rationale.md, "Clip cuts").
double encodeCurveChainChoosingCuts(const Animation& anim, const std::vector<std::pair<uint32_t, uint32_t>>& segments,
                                    const std::vector<uint8_t>& cut, double target, CurveWork* cw) {
  if (cut.empty()) return encodeCurveChain(anim, segments, cut, target, cw);
  CurveWork with_cuts = *cw;
  const double e_plain = encodeCurveChain(anim, segments, {}, target, cw);
  const double e_cuts = encodeCurveChain(anim, segments, cut, target, &with_cuts);
  if (e_cuts >= 0 && (e_plain < 0 || chainBits(with_cuts) < chainBits(*cw))) {
    *cw = std::move(with_cuts);
    return e_cuts;
  }
  return e_plain;
}

// ---------------------------------------------------------------------------------
// Value-only (Catmull-Rom) chains (format 2.2, spec 12.6; EncodeOptions::value_knots).
// Ported from research/time_study.cpp ("CR"): per curve and segment, global least
// squares of the knot values on a knot set in frames (bisect the failing intervals, then
// remove knots greedily while the fit holds), one quantization step per curve and segment.

// One curve's per-frame space coefficients: coef[a][f * m + j], m = 4 nb, the least-squares
// fit of (position - offset) in the curve's space functions. The time fit of each
// coefficient trajectory is then the least-squares fit in positions (the same time design
// for every coefficient, so the space Gram matrix cancels).
void frameCoefficients(const Animation& anim, const CurveWork& cw, std::vector<double> coef[3]) {
  const int n = static_cast<int>(cw.chain.size());
  const int m = 4 * cw.nb;
  const int frames = static_cast<int>(anim.frame_count);
  for (int a = 0; a < 3; ++a) {
    std::vector<double> A(static_cast<size_t>(n) * m), y(static_cast<size_t>(n) * frames);
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < m; ++k) A[static_cast<size_t>(k) * n + i] = cw.s[a][m * i + k];
    for (int f = 0; f < frames; ++f) {
      const float* p = anim.frame(static_cast<uint32_t>(f));
      for (int i = 0; i < n; ++i) y[static_cast<size_t>(f) * n + i] = p[3 * cw.chain[i] + a] - cw.off[a][i];
    }
    coef[a].assign(static_cast<size_t>(m) * frames, 0.0);
    solveLeastSquares(A.data(), n, m, y.data(), frames, coef[a].data());
  }
}

struct ValueFit {
  bool ok = false;
  double max_error = 0.0;
  int step_exp = 0;
  std::vector<double> raw_interval;        // unquantized fit: largest error per interval
  std::vector<int32_t> q[3];               // per axis: [stored knot][4 nb] (ValueStart's values first if free)
  double end_v[3][16] = {}, end_e[3][16] = {};  // dequantized V_K, E_K (s-slope of the last piece)
};

// The value design's bandwidth: a frame of piece p weighs V_{p-2}..V_{p+1} (valueDesign).
constexpr int kValueBand = 3;

struct ValueFitter {
  const Animation* anim;
  const CurveWork* cw;
  const std::vector<double>* coef;  // [3], frameCoefficients
  double target;
  uint32_t f0, f1;
  std::vector<uint32_t> knots;  // frames, front() == f0, back() == f1
  bool free_start;              // ValueStart (else ValueCont with start value and s-slope below)
  double start_v[3][16] = {}, start_e[3][16] = {};
  // Search shortcuts: the coarsest step to try (a knot removal starts one step coarser
  // than the fit it modifies; kNoStep: from the bound), and whether the unquantized
  // fit's per-interval errors are needed (the bisection) or only pass/fail.
  static constexpr int kNoStep = 1000;
  int coarsest_step = kNoStep;
  bool intervals = true;
  // Solve the normal equations with a banded Cholesky (EncodeOptions::value_fast_refit)
  // instead of Eigen's dense pivoted LDLT: the same solution up to rounding, O(K) not O(K^3).
  bool banded = false;

  int K() const { return static_cast<int>(knots.size()) - 1; }
  double tau(uint32_t f) const {  // exactly as the Evaluator
    const double t0 = f0 / anim->fps, t1 = f1 / anim->fps, t = f / anim->fps;
    return t1 > t0 ? (t - t0) / (t1 - t0) : 0.0;
  }
  // Knot i in tau as the file stores it (a float; the last is 1).
  double kt(int i) const {
    if (i == 0) return 0.0;
    if (i == K()) return 1.0;
    return static_cast<double>(static_cast<float>(tau(knots[i])));
  }
  int freeCount() const { return K() + (free_start ? 1 : 0); }

  // Largest Euclidean error over the segment's frames of the trajectories traj(j, t)
  // writes for frame j (t[a * m + jj]: axis a, space coefficient jj); per interval into
  // `per` (a knot frame counts for both of its intervals). Without `per` it may stop
  // once the error is over `stop` (the result is then only known to be > stop), and it
  // starts at frame *hot (the frame that failed last, updated): the maximum when it does
  // not stop is the same in any order.
  template <class Traj>
  double errors(Traj&& traj, std::vector<double>* per, double stop, uint32_t* hot) const {
    const int n = static_cast<int>(cw->chain.size());
    const int m = 4 * cw->nb;
    if (per) per->assign(K(), 0.0);
    double worst = 0.0;
    int p = 0;
    const uint32_t frames = f1 - f0 + 1;
    const uint32_t first = per || !hot || *hot >= frames ? 0 : *hot;
    double t[48];  // 3 m <= 24
    assert(3 * m <= 48);
    for (uint32_t step = 0; step < frames; ++step) {
      const uint32_t j = first + step < frames ? first + step : first + step - frames;
      const uint32_t f = f0 + j;
      if (per)
        while (p + 1 < K() && f >= knots[p + 1]) ++p;
      traj(j, t);
      const float* pos = anim->frame(f);
      double fw = 0.0;
      for (int i = 0; i < n; ++i) {
        double d2 = 0.0;
        for (int a = 0; a < 3; ++a) {
          const double* si = cw->s[a].data() + m * i;
          double w = cw->off[a][i];
          for (int jj = 0; jj < m; ++jj) w += t[a * m + jj] * si[jj];
          const double d = w - pos[3 * cw->chain[i] + a];
          d2 += d * d;
        }
        fw = std::max(fw, d2);
      }
      fw = std::sqrt(fw);
      if (per) {
        (*per)[p] = std::max((*per)[p], fw);
        if (p > 0 && f == knots[p]) (*per)[p - 1] = std::max((*per)[p - 1], fw);
      }
      worst = std::max(worst, fw);
      if (!per && worst > stop) {
        if (hot) *hot = j;
        return worst;
      }
    }
    return worst;
  }

  ValueFit fit() const {
    ValueFit out;
    const int Kn = K(), nf = freeCount(), m = 4 * cw->nb;
    const int frames = static_cast<int>(f1 - f0) + 1;
    std::vector<double> k(Kn + 1), tau_f(frames);
    for (int i = 0; i <= Kn; ++i) k[i] = kt(i);
    for (int j = 0; j < frames; ++j) tau_f[j] = tau(f0 + static_cast<uint32_t>(j));
    ValueTable table;
    makeValueTable(k, free_start, tau_f, &table);
    // Design: per frame the weights of its (at most 4) free values and of the fixed start
    // value and s-slope (valueDesign; the same numbers as the trajectories of unit vectors).
    // The design is banded: the normal equations from each row's nonzeros.
    std::vector<ValueRow> rows;
    valueDesign(table, &rows);
    // Right-hand sides per axis: the rows' weights times the frame coefficients less the
    // fixed start's part.
    auto rhs = [&](int a, auto&& add) {
      for (int j = 0; j < frames; ++j) {
        const ValueRow& row = rows[j];
        const double* y = &coef[a][static_cast<size_t>(f0 + j) * m];
        double yr[16];
        for (int jj = 0; jj < m; ++jj)
          yr[jj] = free_start ? y[jj] : y[jj] - (row.sv * start_v[a][jj] + row.se * start_e[a][jj]);
        for (int x = 0; x < row.count; ++x)
          for (int jj = 0; jj < m; ++jj) add(row.col[x], jj, row.w[x] * yr[jj]);
      }
    };
    std::vector<double> sol[3];
    for (int a = 0; a < 3; ++a) sol[a].assign(static_cast<size_t>(nf) * m, 0.0);
    bool solved = false;
    if (banded) {
      // The normal equations are banded (a row's columns are at most kValueBand apart):
      // Cholesky on the band, all axes at once. Same ridge as below.
      constexpr int bw = kValueBand, w = bw + 1;
      std::vector<double> band(static_cast<size_t>(nf) * w, 0.0);
      for (int j = 0; j < frames; ++j) {
        const ValueRow& row = rows[j];
        for (int x = 0; x < row.count; ++x)
          for (int y = 0; y <= x; ++y) band[static_cast<size_t>(row.col[x]) * w + (row.col[x] - row.col[y])] += row.w[x] * row.w[y];
      }
      double diag = 1e-300;
      for (int c = 0; c < nf; ++c) diag = std::max(diag, band[static_cast<size_t>(c) * w]);
      for (int c = 0; c < nf; ++c) band[static_cast<size_t>(c) * w] += 1e-12 * diag;
      if (choleskyBanded(nf, bw, band.data())) {
        const int nr = 3 * m;
        std::vector<double> X(static_cast<size_t>(nf) * nr, 0.0);
        for (int a = 0; a < 3; ++a)
          rhs(a, [&](int c, int jj, double v) { X[static_cast<size_t>(c) * nr + a * m + jj] += v; });
        solveCholeskyBanded(nf, bw, band.data(), X.data(), nr);
        for (int a = 0; a < 3; ++a)
          for (int c = 0; c < nf; ++c)
            for (int jj = 0; jj < m; ++jj) {
              const double v = X[static_cast<size_t>(c) * nr + a * m + jj];
              sol[a][static_cast<size_t>(c) * m + jj] = std::isfinite(v) ? v : 0.0;
            }
        solved = true;
      }
    }
    if (!solved) {
      Eigen::MatrixXd N = Eigen::MatrixXd::Zero(nf, nf);
      for (int j = 0; j < frames; ++j) {
        const ValueRow& row = rows[j];
        for (int x = 0; x < row.count; ++x)
          for (int y = 0; y < row.count; ++y) N(row.col[x], row.col[y]) += row.w[x] * row.w[y];
      }
      const double ridge = 1e-12 * std::max(1e-300, N.diagonal().maxCoeff());
      N.diagonal().array() += ridge;
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(N);
      Eigen::MatrixXd R(nf, m);
      for (int a = 0; a < 3; ++a) {
        R.setZero();
        rhs(a, [&](int c, int jj, double v) { R(c, jj) += v; });
        const Eigen::MatrixXd X = ldlt.solve(R);
        for (int c = 0; c < nf; ++c)
          for (int jj = 0; jj < m; ++jj) sol[a][static_cast<size_t>(c) * m + jj] = std::isfinite(X(c, jj)) ? X(c, jj) : 0.0;
      }
    }
    // The trajectories frame by frame (a stopped error check evaluates only the frames it
    // reached): per (axis, coefficient) the knot values, slopes and start slope.
    const size_t kw = static_cast<size_t>(Kn) + 1;
    std::vector<double> x(nf), VE(static_cast<size_t>(3 * m) * 2 * kw), e0(3 * m);
    auto prepare = [&](const std::vector<double> values[3]) {
      for (int a = 0; a < 3; ++a)
        for (int jj = 0; jj < m; ++jj) {
          for (int c = 0; c < nf; ++c) x[c] = values[a][static_cast<size_t>(c) * m + jj];
          double* V = &VE[static_cast<size_t>(a * m + jj) * 2 * kw];
          valueKnotSlopes(table, x.data(), start_v[a][jj], start_e[a][jj], V, V + kw, &e0[a * m + jj]);
        }
    };
    auto traj = [&](uint32_t j, double* t) {
      for (int q = 0; q < 3 * m; ++q) {
        const double* V = &VE[static_cast<size_t>(q) * 2 * kw];
        t[q] = valueAt(table, j, V, V + kw, e0[q]);
      }
    };
    uint32_t hot = 0;
    prepare(sol);
    const double raw = errors(traj, intervals ? &out.raw_interval : nullptr, target, &hot);
    out.max_error = raw;
    if (raw > target) return out;
    const int e_hi = std::min(static_cast<int>(std::floor(std::log2(target))) - 1, coarsest_step);
    std::vector<double> deq[3];
    for (int e = e_hi; e > e_hi - kQuantTries; --e) {
      bool fits = true;
      for (int a = 0; a < 3 && fits; ++a) {
        out.q[a].assign(sol[a].size(), 0);
        deq[a].assign(sol[a].size(), 0.0);
        for (size_t c = 0; c < sol[a].size() && fits; ++c) {
          fits = quantize(sol[a][c], e, &out.q[a][c]);
          deq[a][c] = timesPow2(static_cast<double>(out.q[a][c]), e);
        }
      }
      if (!fits) break;
      prepare(deq);
      const double err = errors(traj, nullptr, target, &hot);
      if (err <= target) {
        out.ok = true;
        out.max_error = err;
        out.step_exp = e;
        // The chain's end as the Evaluator resolves it: V_K and E_K.
        for (int a = 0; a < 3; ++a)
          for (int jj = 0; jj < m; ++jj) {
            std::vector<double> V(Kn + 1);
            V[0] = free_start ? deq[a][jj] : start_v[a][jj];
            for (int i = free_start ? 0 : 1; i <= Kn; ++i) V[i] = deq[a][static_cast<size_t>(i - (free_start ? 0 : 1)) * m + jj];
            out.end_v[a][jj] = V[Kn];
            out.end_e[a][jj] = (V[Kn] - V[Kn - 1]) / (k[Kn] - k[Kn - 1]) * (k[Kn] - k[Kn - 1]);
          }
        return out;
      }
    }
    return out;
  }
};

// Knot removal trials as pass/fail only, quantized from one step coarser than the current
// fit. Off: it made files bigger and saved no time (research/README.md, "Value knots
// built").
constexpr bool kCheapSearch = false;

// Encodes one curve's Value chains over the segments. Returns the largest fitted error,
// or a negative value if some segment could not meet the target.
double encodeCurveValueChain(const Animation& anim, const std::vector<std::pair<uint32_t, uint32_t>>& segments,
                             double target, bool fast_refit, CurveWork* cw) {
  std::vector<double> coef[3];
  frameCoefficients(anim, *cw, coef);
  const int m = 4 * cw->nb;
  double worst = 0.0;
  cw->terms.assign(segments.size(), {});
  bool can_continue = false;  // the previous segment's chain may be continued (ValueCont)
  double end_v[3][16] = {}, end_e[3][16] = {}, end_seconds = 0.0;
  for (size_t g = 0; g < segments.size(); ++g) {
    const uint32_t f0 = segments[g].first, f1 = segments[g].second;
    const double d = f1 / anim.fps - f0 / anim.fps;  // as the Evaluator: t1 - t0
    ValueFitter base{&anim, cw, coef, target, f0, f1, {f0, f1}, !can_continue};
    base.banded = fast_refit;
    auto fitWith = [&](const std::vector<uint32_t>& kn, int coarsest, bool intervals) {
      ValueFitter F = base;
      F.knots = kn;
      F.coarsest_step = coarsest;
      F.intervals = intervals;
      if (!F.free_start) {
        const double k1 = F.kt(1);
        const double ratio = end_seconds > 0 ? k1 * d / end_seconds : 0.0;
        for (int a = 0; a < 3; ++a)
          for (int jj = 0; jj < m; ++jj) {
            F.start_v[a][jj] = end_v[a][jj];
            F.start_e[a][jj] = end_e[a][jj] * ratio;
          }
      }
      return F.fit();
    };
    std::vector<uint32_t> knots = {f0, f1};
    ValueFit best = fitWith(knots, ValueFitter::kNoStep, true);
    for (int round = 0; round < 64 && !best.ok; ++round) {  // bisect the failing intervals
      std::vector<uint32_t> next = {knots[0]};
      bool changed = false;
      const double worst_interval = best.raw_interval.empty() ? 0.0
                                        : *std::max_element(best.raw_interval.begin(), best.raw_interval.end());
      for (size_t i = 0; i + 1 < knots.size(); ++i) {
        const double e = i < best.raw_interval.size() ? best.raw_interval[i] : 0.0;
        const bool split = e > 0.9 * target || e == worst_interval;
        if (split && knots[i + 1] - knots[i] >= 2) {
          next.push_back((knots[i] + knots[i + 1]) / 2);
          changed = true;
        }
        next.push_back(knots[i + 1]);
      }
      if (!changed) break;
      knots = std::move(next);
      best = fitWith(knots, ValueFitter::kNoStep, true);
    }
    if (best.ok)  // remove knots greedily while the fit holds
      for (size_t i = 1; i + 1 < knots.size();) {
        std::vector<uint32_t> fewer = knots;
        fewer.erase(fewer.begin() + static_cast<long>(i));
        // Pass/fail is all a removal needs of the unquantized fit (its per-interval errors
        // only guide the bisection above), so it may stop at the first frame over the target.
        ValueFit trial = fitWith(fewer, kCheapSearch ? best.step_exp + 1 : ValueFitter::kNoStep, false);
        if (trial.ok) {
          knots = std::move(fewer);
          best = std::move(trial);
        } else {
          ++i;
        }
      }
    if (!best.ok) worst = -1.0;
    if (worst >= 0) worst = std::max(worst, best.max_error);
    // Emit: per axis, one chain per basis.
    ValueFitter F = base;
    F.knots = knots;
    const int Kn = F.K();
    for (int a = 0; a < 3; ++a)  // a failed fit may hold no values: zeros (the curve is refit)
      if (best.q[a].size() != static_cast<size_t>(F.freeCount()) * m) best.q[a].assign(static_cast<size_t>(F.freeCount()) * m, 0);
    for (int a = 0; a < 3; ++a) {
      std::vector<Term>& out = cw->terms[g][a];
      for (int beta = 0; beta < cw->nb; ++beta) {
        int32_t q[8] = {};
        size_t c = 0;
        auto values = [&](size_t row) {
          for (int b = 0; b < 4; ++b) q[b] = best.q[a][row * m + 4 * beta + b];
        };
        if (F.free_start) {
          values(c++);
          out.push_back(makeTerm(TimeKind::ValueStart, best.step_exp, q));
        } else {
          out.push_back(makeTerm(TimeKind::ValueCont, 0, nullptr));
        }
        out.back().basis = static_cast<uint8_t>(beta);
        for (int i = 1; i <= Kn; ++i) {
          values(c++);
          out.push_back(makeTerm(TimeKind::ValueKnot, best.step_exp, q, static_cast<float>(F.kt(i))));
          out.back().basis = static_cast<uint8_t>(beta);
        }
      }
    }
    for (int a = 0; a < 3; ++a)
      for (int jj = 0; jj < m; ++jj) {
        end_v[a][jj] = best.end_v[a][jj];
        end_e[a][jj] = best.end_e[a][jj];
      }
    end_seconds = (F.kt(Kn) - F.kt(Kn - 1)) * d;
    // ValueCont needs the last piece's two values stored in this segment (spec 12.6).
    can_continue = best.ok && (Kn >= 2 || F.free_start);
  }
  return worst;
}

double allFramesDiagonal(const Animation& anim) {
  Bounds b = frameBounds(anim, 0);
  for (uint32_t f = 1; f < anim.frame_count; ++f) {
    const Bounds g = frameBounds(anim, f);
    for (int a = 0; a < 3; ++a) {
      b.min[a] = std::min(b.min[a], g.min[a]);
      b.max[a] = std::max(b.max[a], g.max[a]);
    }
  }
  return b.diagonal();
}

// ---------------------------------------------------------------------------------
// cut: per frame of anim, a clip cut after it (or empty: none).
Status encodeAuto(const Animation& anim, const EncodeOptions& options, double bound_abs, const Bounds& bounds,
                  const std::vector<uint8_t>& cut, Encoded* out, EncodeStats* stats) {
  const double target = bound_abs * kTargetFraction;
  std::vector<Chain> chains;
  PDEANIM_RETURN_IF_ERROR(prepareCurves(anim, options.curves, options.curve_length, 24, &chains));
  const double extent = std::max(allFramesDiagonal(anim), 1e-30);
  const uint32_t u_bits = chooseUBits(bound_abs, extent);
  const uint32_t threads = std::max<uint32_t>(1, options.threads);
  auto report = [&](double x) {
    if (options.progress) options.progress(x);
  };

  // 1. Curves: per curve the cheapest description whose shape a cubic in u follows on
  //    every frame within a share of the bound: chord u, chord u + static offsets,
  //    per-axis u, per-axis u + offsets. A curve none of them fits is split in two.
  std::vector<uint32_t> all_frames(anim.frame_count);
  for (uint32_t f = 0; f < anim.frame_count; ++f) all_frames[f] = f;
  const double spatial_target = kSpatialFraction * target;
  // The cheapest description of one chain that meets the shape target, if any.
  auto describe = [&](const Chain& chain, CurveWork* result) {
    static const float kGridK[] = {2.0f, 3.0f, 4.5f, 6.5f, 9.0f, 12.0f};
    for (int variant = 0; variant < 6; ++variant) {
      const bool offsets = (variant % 2 == 1);
      const bool pde = (variant == 2 || variant == 3);
      if (pde && !options.pde_space_basis) continue;
      CurveWork cw;
      cw.chain = chain;
      cw.param = variant < 4 ? ParamKind::Chord : ParamKind::PerAxis;
      quantizeU(cw.param == ParamKind::Chord ? chordParam(cw.chain, anim.frame(0)) : paperParam(cw.chain, anim, all_frames),
                u_bits, &cw.uq);
      if (pde) {
        double best_err = std::numeric_limits<double>::infinity();
        for (float k : kGridK) {
          CurveWork trial = cw;
          trial.nb = 2;
          trial.k = k;
          buildBasisValues(&trial, u_bits);
          if (offsets) makeOffsets(anim, &trial, target);
          const double e = spatialError(anim, trial);
          if (e < best_err) {
            best_err = e;
            cw.nb = 2;
            cw.k = k;
          }
        }
      }
      buildBasisValues(&cw, u_bits);
      if (offsets) makeOffsets(anim, &cw, target);
      if (cw.chain.size() <= 4 || spatialError(anim, cw) <= spatial_target) {
        *result = std::move(cw);
        return true;  // <= 4 points: a cubic in u fits every frame exactly
      }
    }
    return false;
  };
  // Each extracted chain whole if it can be described, else split in halves,
  // recursively: halving, not the greedy longest-prefix split, because pieces that
  // barely pass the shape test leave little of the bound for time, so their time
  // pieces get short.
  auto describeOrSplit = [&](const Chain& whole, std::vector<CurveWork>* out_parts) {
    std::vector<Chain> todo = {whole};
    while (!todo.empty()) {
      Chain chain = std::move(todo.back());
      todo.pop_back();
      CurveWork cw;
      if (describe(chain, &cw)) {
        out_parts->push_back(std::move(cw));
        continue;
      }
      std::vector<Chain> halves = splitChain(chain, 2);
      todo.push_back(std::move(halves[1]));
      todo.push_back(std::move(halves[0]));
    }
  };
  std::vector<std::vector<CurveWork>> parts(chains.size());
  parallelFor(static_cast<uint32_t>(chains.size()), threads, [&](uint32_t i) { describeOrSplit(chains[i], &parts[i]); });
  std::vector<CurveWork> work;
  for (auto& p : parts)
    for (CurveWork& cw : p) work.push_back(std::move(cw));
  // Deterministic curve order whatever the split history: by first vertex of the chain.
  std::sort(work.begin(), work.end(), [](const CurveWork& a, const CurveWork& b) { return a.chain[0] < b.chain[0]; });
  report(0.1);

  // 2. Time: fixed segments of max_segment_frames (the unit of streaming and seeking);
  //    inside them every curve places its own knots (longest pieces that meet the target).
  const uint32_t last_frame = anim.frame_count - 1;
  std::vector<std::pair<uint32_t, uint32_t>> spans;
  const uint32_t seg_len = std::max<uint32_t>(1, options.max_segment_frames);
  if (last_frame == 0) spans.push_back({0, 0});
  for (uint32_t f = 0; f < last_frame; f += seg_len) spans.push_back({f, std::min(last_frame, f + seg_len)});
  std::vector<double> curve_error(work.size(), 0.0);
  auto encodeChain = [&](CurveWork* cw) {
    // Value chains have no jump knots: clip cuts apply to Hermite chains only.
    return options.value_knots ? encodeCurveValueChain(anim, spans, target, options.value_fast_refit, cw)
                               : encodeCurveChainChoosingCuts(anim, spans, cut, target, cw);
  };
  parallelFor(static_cast<uint32_t>(work.size()), threads,
              [&](uint32_t c) { curve_error[c] = encodeChain(&work[c]); });
  // Every valid mesh encodes: a curve whose time fit cannot meet the target
  // -- typically 2..4 points whose u values nearly coincide (a degenerate or sliver
  // triangle, an edge spanning the mesh), so the cubic in u is ill-conditioned -- is
  // split again and refit, down to single points if need be. A one-point curve has one
  // active space function (S_0 = 1): its fit is the point's own trajectory, which
  // meets any bound above the float32 precision that encode() checks up front.
  refitFailedCurves(&work, &curve_error, [&](const CurveWork& failed, std::vector<CurveWork>* pieces) {
    for (Chain& half : splitChain(failed.chain, 2)) describeOrSplit(half, pieces);
    std::vector<double> errors(pieces->size());
    parallelFor(static_cast<uint32_t>(pieces->size()), threads,
                [&](uint32_t k) { errors[k] = encodeChain(&(*pieces)[k]); });
    return errors;
  });
  std::sort(work.begin(), work.end(), [](const CurveWork& a, const CurveWork& b) { return a.chain[0] < b.chain[0]; });
  const uint32_t curve_count = static_cast<uint32_t>(work.size());
  report(0.95);
  double fit_error = 0.0;
  for (uint32_t c = 0; c < work.size(); ++c) fit_error = std::max(fit_error, work[c].fit_error);
  for (uint32_t c = 0; c < work.size(); ++c)
    if (work[c].fit_error < 0)
      return Status(ErrorCode::Internal, "curve " + std::to_string(c) + " (first vertex " +
                                             std::to_string(work[c].chain[0]) + ", " +
                                             std::to_string(work[c].chain.size()) + " points) cannot meet the bound");

  // 3. The Encoded. (A retry of encodeVerifiedAuto reuses *out: start the segments afresh.)
  out->segments.clear();
  for (size_t g = 0; g < spans.size(); ++g) {
    Segment seg;
    seg.frame_begin = spans[g].first;
    seg.frame_end = spans[g].second;
    seg.t0 = spans[g].first / anim.fps;
    seg.t1 = spans[g].second / anim.fps;
    seg.term_offsets.push_back(0);
    for (uint32_t c = 0; c < curve_count; ++c)
      for (int a = 0; a < 3; ++a) {
        const std::vector<Term>& t = work[c].terms[g][a];
        seg.terms.insert(seg.terms.end(), t.begin(), t.end());
        seg.term_offsets.push_back(static_cast<uint32_t>(seg.terms.size()));
      }
    out->segments.push_back(std::move(seg));
  }
  out->header.u_bits = static_cast<uint8_t>(u_bits);
  out->curves.resize(curve_count);
  for (uint32_t c = 0; c < curve_count; ++c) {
    Curve& curve = out->curves[c];
    curve.vertices = std::move(work[c].chain);
    curve.param = work[c].param;
    curve.uq = std::move(work[c].uq);
    curve.offset_exp = static_cast<int8_t>(work[c].offsets.empty() ? 0 : work[c].offset_exp);
    curve.offsets = std::move(work[c].offsets);
    if (!curve.offsets.empty()) ++stats->offset_curves;
    for (int a = 0; a < 3; ++a) {
      curve.bases[a] = {SpaceBasis{SpaceKind::Poly, 0.0f}};
      if (work[c].nb > 1) curve.bases[a].push_back(SpaceBasis{SpaceKind::ExpTrig, work[c].k});
    }
    if (work[c].nb > 1) ++stats->pde_curves;
    (curve.param == ParamKind::Chord ? stats->chord_curves : stats->per_axis_curves)++;
  }
  out->header.t_start = 0.0;
  out->header.t_end = last_frame / anim.fps;
  stats->split_curves = static_cast<uint32_t>(work.size() - chains.size());  // including refit splits
  stats->cut_curves = 0;
  for (const CurveWork& cw : work) {
    bool jumps = false;
    for (const auto& seg : cw.terms)
      for (const std::vector<Term>& axis : seg)
        for (const Term& t : axis) jumps = jumps || t.time == TimeKind::HermiteJump;
    stats->cut_curves += jumps;
  }
  stats->fit_max_error = fit_error;
  return finishHeader(anim, bounds, bound_abs, fit_error, out);
}


// Auto mode with the bound verified by the runtime path: motion frames (if any), curves
// on the local residual, then every source frame evaluated exactly as a decoder will.
Status encodeVerifiedAuto(const Animation& anim, const EncodeOptions& options, double bound, const Bounds& bounds,
                          Encoded* out, EncodeStats* stats) {
  Motion motion;
  Animation local_storage;
  const Animation* curves_input = &anim;
  if (options.parts != 0) {
    MotionFitOptions mo;
    mo.parts = options.parts < 0 ? static_cast<uint32_t>(partCandidates(anim)[1]) : static_cast<uint32_t>(options.parts);
    mo.bound = bound;
    mo.step_fraction = options.motion_step;
    mo.knot_step = options.motion_knot_step;
    mo.knot_tolerance = options.motion_knot_tolerance;
    const std::vector<uint32_t> part = partitionVertices(anim, mo);
    PDEANIM_RETURN_IF_ERROR(fitMotion(anim, part, mo, &motion, &local_storage));
    curves_input = &local_storage;
  }
  // Clip cuts. The curves' chains get a jump where their input jumps: the source's cuts
  // (stats->source_cuts) less those the motion frames follow (rigid jumps with knots on
  // both sides of the cut leave a residual without a jump), so they are detected on the
  // curves' input, with the source's reference length (detected on the source, cuts
  // made files larger than none: spec/rationale.md, "Clip cuts").
  std::vector<uint8_t> cut;
  stats->cuts.clear();
  stats->source_cuts = 0;
  if (options.clip_cuts) {
    std::vector<CutInfo> found = detectCuts(anim, stats->reference_length);
    stats->source_cuts = static_cast<uint32_t>(found.size());
    if (curves_input != &anim) found = detectCuts(*curves_input, stats->reference_length);
    if (!found.empty()) cut.assign(anim.frame_count, 0);
    for (const CutInfo& c : found) {
      cut[c.frame] = 1;
      stats->cuts.push_back(c.frame);
    }
  }
  double inner = bound;
  for (uint32_t attempt = 1; attempt <= 4; ++attempt) {
    stats->attempts = attempt;
    // Value-only knots: after two misses fall back to Hermite knots, whose fit has a ridge
    // (near-coincident u of sliver curves give large space coefficients that cancel in
    // float32; tightening the target does not cure that).
    EncodeOptions o = options;
    if (attempt > 2) o.value_knots = false;
    PDEANIM_RETURN_IF_ERROR(encodeAuto(*curves_input, o, inner, bounds, cut, out, stats));
    out->motion = motion;
    if (!motion.empty()) out->header.flags |= kHeaderFlagMotion;
    Evaluator ev;
    PDEANIM_RETURN_IF_ERROR(ev.init(*out));
    PDEANIM_RETURN_IF_ERROR(measureError(ev, anim, &stats->errors));
    if (stats->errors.max <= bound) {
      out->header.max_error = static_cast<float>(stats->errors.max);
      out->header.error_bound = static_cast<float>(bound);
      stats->parts = motion.part_count;
      return Status();
    }
    inner *= 0.8;  // float evaluation missed what the double-precision fit met: tighten
  }
  return Status(ErrorCode::BadInput, "the bound " + std::to_string(bound) +
                                         " cannot be met in float32 evaluation after 4 attempts (is it below the "
                                         "float32 precision of the coordinates?); no file written");
}

// The reference length of a relative bound (spec "Reference length"): a degenerate
// first frame must not change the bound silently, so the choice is recorded in the
// stats and printed by the CLI.
void chooseReferenceLength(const Animation& anim, const Bounds& first, EncodeStats* stats) {
  const double d0 = first.diagonal();
  if (d0 > 0) {
    stats->reference = ReferenceLength::FirstFrame;
    stats->reference_length = d0;
  } else {
    const double all = allFramesDiagonal(anim);
    stats->reference = all > 0 ? ReferenceLength::AllFrames : ReferenceLength::Unit;
    stats->reference_length = all > 0 ? all : 1.0;
  }
}

// A bound below kMinBoundUlps float32 spacings at the largest coordinate cannot be met
// by any float32 decoder: InvalidArgument that says so and what the smallest bound is.
Status checkBoundAboveFloatPrecision(const Animation& anim, double bound, double reference_length) {
  float largest = 0.0f;
  for (float v : anim.positions) largest = std::max(largest, std::fabs(v));
  const double ulp = static_cast<double>(std::nextafter(largest, INFINITY)) - largest;
  const double smallest = kMinBoundUlps * ulp;
  if (bound >= smallest) return Status();
  char text[320];
  std::snprintf(text, sizeof text,
                "the bound %.3g (%.3g of the reference length) cannot be met: positions are float32, and at the "
                "largest coordinate magnitude %.6g their spacing is %.3g; the smallest bound this animation can "
                "be encoded to is %.3g (%.3g relative)",
                bound, bound / reference_length, static_cast<double>(largest), ulp, smallest, smallest / reference_length);
  return Status(ErrorCode::InvalidArgument, text);
}

}  // namespace

Status encode(const Animation& anim, const EncodeOptions& options, Encoded* out, EncodeStats* stats) {
  EncodeStats local;
  if (!stats) stats = &local;
  Bounds bounds;
  PDEANIM_RETURN_IF_ERROR(startEncode(anim, out, stats, &bounds));
  chooseReferenceLength(anim, bounds, stats);
  const double bound = options.max_error_abs > 0 ? options.max_error_abs : options.max_error * stats->reference_length;
  if (!(bound > 0) || !std::isfinite(bound))
    return Status(ErrorCode::InvalidArgument, "the error bound must be a positive finite number");
  PDEANIM_RETURN_IF_ERROR(checkBoundAboveFloatPrecision(anim, bound, stats->reference_length));
  stats->bound_abs = bound;
  PDEANIM_RETURN_IF_ERROR(encodeVerifiedAuto(anim, options, bound, bounds, out, stats));
  countResult(*out, stats);
  return Status();
}

void ErrorAccumulator::addFrame(const float* src, const float* dec, uint32_t vertex_count) {
  double mean_src[3] = {0, 0, 0};
  for (uint32_t v = 0; v < vertex_count; ++v)
    for (int a = 0; a < 3; ++a) mean_src[a] += src[3 * v + a];
  for (double& m : mean_src) m /= vertex_count;
  double fmax = 0, fsum = 0;
  for (uint32_t v = 0; v < vertex_count; ++v) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const double d = static_cast<double>(dec[3 * v + a]) - src[3 * v + a];
      const double m = src[3 * v + a] - mean_src[a];
      d2 += d * d;
      dev2_ += m * m;
    }
    const double d = std::sqrt(d2);
    fmax = std::max(fmax, d);
    fsum += d;
    sum2_ += d2;
  }
  sum_ += fsum;
  count_ += vertex_count;
  stats_.frame_max.push_back(fmax);
  stats_.frame_mean.push_back(fsum / vertex_count);
  stats_.max = std::max(stats_.max, fmax);
}

ErrorStats ErrorAccumulator::finish() const {
  ErrorStats s = stats_;
  s.mean = count_ > 0 ? sum_ / count_ : 0.0;
  s.rms = count_ > 0 ? std::sqrt(sum2_ / count_) : 0.0;
  s.karni_gotsman = dev2_ > 0 ? 100.0 * std::sqrt(sum2_) / std::sqrt(dev2_) : 0.0;
  return s;
}

Status measureError(const Evaluator& evaluator, const Animation& anim, ErrorStats* stats, double t_offset) {
  if (evaluator.vertexCount() != anim.vertex_count)
    return Status(ErrorCode::InvalidArgument, "vertex count of the decoded file and the source differ");
  std::vector<float> pos(static_cast<size_t>(anim.vertex_count) * 3);
  ErrorAccumulator acc;
  for (uint32_t f = 0; f < anim.frame_count; ++f) {
    PDEANIM_RETURN_IF_ERROR(evaluator.evaluate(t_offset + f / anim.fps, pos.data()));
    acc.addFrame(anim.frame(f), pos.data(), anim.vertex_count);
  }
  *stats = acc.finish();
  return Status();
}

}  // namespace pdeanim
