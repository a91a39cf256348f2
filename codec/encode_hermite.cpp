// The encoder, Hermite chains: value + slope knots per curve, C1, with a jump at clip cuts
// where that pays (codec/encode_internal.h; spec §12.6).
#include "codec/encode_internal.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <Eigen/Dense>

namespace pdeanim::encoder {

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

Term makeTerm(TimeKind kind, int step_exp, const int32_t* q, float m) {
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

}  // namespace pdeanim::encoder
