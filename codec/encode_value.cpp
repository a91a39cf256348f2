// The encoder, value chains (codec/encode_internal.h; spec §12.6.1).
#include "codec/encode_internal.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <Eigen/Dense>

namespace pdeanim::encoder {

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
  // Source frame of anim's frame 0 and of coef's first row (a window of the source: the
  // streaming encoder); frames f0, f1 and the knots are source frames.
  uint32_t frame_base = 0;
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
      const float* pos = anim->frame(f - frame_base);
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
        const double* y = &coef[a][static_cast<size_t>(f0 - frame_base + j) * m];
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

double encodeCurveValueSegment(const Animation& anim, uint32_t frame_base, const std::vector<double> coef[3],
                               uint32_t f0, uint32_t f1, double target, bool fast_refit, ValueChainState* state,
                               CurveWork* cw, std::array<std::vector<Term>, 3>* out_terms) {
  const int m = 4 * cw->nb;
  const double d = f1 / anim.fps - f0 / anim.fps;  // as the Evaluator: t1 - t0
  ValueFitter base{&anim, cw, coef, target, f0, f1, {f0, f1}, !state->can_continue};
  base.frame_base = frame_base;
  base.banded = fast_refit;
  auto fitWith = [&](const std::vector<uint32_t>& kn, int coarsest, bool intervals) {
    ValueFitter F = base;
    F.knots = kn;
    F.coarsest_step = coarsest;
    F.intervals = intervals;
    if (!F.free_start) {
      const double k1 = F.kt(1);
      const double ratio = state->end_seconds > 0 ? k1 * d / state->end_seconds : 0.0;
      for (int a = 0; a < 3; ++a)
        for (int jj = 0; jj < m; ++jj) {
          F.start_v[a][jj] = state->end_v[a][jj];
          F.start_e[a][jj] = state->end_e[a][jj] * ratio;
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
  // Emit: per axis, one chain per basis.
  ValueFitter F = base;
  F.knots = knots;
  const int Kn = F.K();
  for (int a = 0; a < 3; ++a)  // a failed fit may hold no values: zeros (the curve is refit)
    if (best.q[a].size() != static_cast<size_t>(F.freeCount()) * m) best.q[a].assign(static_cast<size_t>(F.freeCount()) * m, 0);
  for (int a = 0; a < 3; ++a) {
    std::vector<Term>& out = (*out_terms)[a];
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
      state->end_v[a][jj] = best.end_v[a][jj];
      state->end_e[a][jj] = best.end_e[a][jj];
    }
  state->end_seconds = (F.kt(Kn) - F.kt(Kn - 1)) * d;
  // ValueCont needs the last piece's two values stored in this segment (spec 12.6).
  state->can_continue = best.ok && (Kn >= 2 || F.free_start);
  return best.ok ? best.max_error : -1.0;
}

// Encodes one curve's Value chains over the segments. Returns the largest fitted error,
// or a negative value if some segment could not meet the target.
double encodeCurveValueChain(const Animation& anim, const std::vector<std::pair<uint32_t, uint32_t>>& segments,
                             double target, bool fast_refit, CurveWork* cw) {
  std::vector<double> coef[3];
  frameCoefficients(anim, *cw, coef);
  double worst = 0.0;
  cw->terms.assign(segments.size(), {});
  ValueChainState state;
  for (size_t g = 0; g < segments.size(); ++g) {
    const double e = encodeCurveValueSegment(anim, 0, coef, segments[g].first, segments[g].second, target, fast_refit,
                                             &state, cw, &cw->terms[g]);
    if (e < 0) worst = -1.0;
    if (worst >= 0) worst = std::max(worst, e);
  }
  return worst;
}

}  // namespace pdeanim::encoder
