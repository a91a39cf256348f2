// pdeanim study (issue #8 item 4, "Time"): value-only knots and knots shared within a
// motion-frame part, against today's per-curve value + slope (C1 Hermite) knots.
// A measurement program, not part of the codec. See research/README.md ("Time-model
// study") for the method, the estimator and the results.
//
//   pdeanim_time_study [--bounds 1e-3,1e-4] [--variants H,CR,Hg,CRg] [--threads 2] SCENE_DIR...
//
// Per scene and bound: encode() (the real encoder, motion frames with the default part
// count) gives the curves (chains, u, offsets, space functions) and the residual in the
// parts' frames; that stays fixed, and only the time model of each curve is refit:
//   H    value + slope per knot (C1 cubic Hermite, today's model), per-curve knots
//   CR   value-only knots: slopes from the neighbouring knots (Catmull-Rom on the
//        non-uniform knots: D_k = (V_{k+1} - V_{k-1}) / (t_{k+1} - t_{k-1}); one-sided at
//        a segment's last knot), per-curve knots
//   Hg, CRg   the same, with one knot set shared by all curves of a part
// with one fitter for all (global least squares per segment; knots by bisection of the
// failing intervals, then greedy knot removal; one quantization step per curve and
// segment, the coarsest that meets the bound on every frame). "base" is the real
// encoder's own output (greedy longest pieces, a step per piece), measured with the same
// estimator. One tab-separated row per scene x bound x variant x prediction on stdout.
#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <algorithm>
#include <atomic>
#include <thread>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "runtime/basis.h"
#include "codec/encode.h"
#include "codec/parts.h"
#include "codec/animation.h"
#include "format/pdeanim_format.h"
#include "format/q_coding.h"
#include "format/range_coder.h"
#include "tools/io/animation_io.h"

namespace {

using namespace pdeanim;

int g_threads = 2;  // --threads: groups of one segment fit in parallel (results do not depend on it)

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// ---------------------------------------------------------------------------------
// Estimators. Coefficients: the format's own range coder and "Q_Context" rule (spec
// 8.7), for J values per term, fresh contexts per segment. Everything else (knot
// positions, knot counts, steps): order-0 entropy of each stream over the whole scene.
double streamBits(const std::vector<int64_t>& s) {
  if (s.empty()) return 0;
  std::unordered_map<int64_t, uint64_t> h;
  for (int64_t x : s) ++h[x];
  const double n = static_cast<double>(s.size());
  double bits = 0;
  for (const auto& kv : h) bits -= kv.second * std::log2(kv.second / n);
  return bits;
}

struct CodedTerm {
  int64_t neighbour = -1;  // the term whose classes give context B (-1: none)
  int step = 0;
  std::vector<int32_t> r;  // J residuals
};

// Bytes of the range-coded residuals of one segment: coefficient-major, context
// (j * 8 + A) * 8 + B as the format (A: this term's value j-1, B: the neighbour's value j
// moved to this term's step; capped at 6, 7 = none).
size_t codedBytes(const std::vector<CodedTerm>& terms, int J) {
  if (terms.empty()) return 0;
  std::vector<IntContext> ctx(static_cast<size_t>(J) * 64);
  RangeEncoder rc;
  for (int j = 0; j < J; ++j)
    for (size_t k = 0; k < terms.size(); ++k) {
      const CodedTerm& t = terms[k];
      const int a = j > 0 ? magnitudeClass(t.r[j - 1]) : -1;
      int b = -1;
      if (t.neighbour >= 0) {
        const CodedTerm& nb = terms[static_cast<size_t>(t.neighbour)];
        const int c = magnitudeClass(nb.r[j]);
        b = c == 0 ? 0 : std::max(1, c + nb.step - t.step);
      }
      const int qa = a < 0 ? 7 : std::min(a, 6), qb = b < 0 ? 7 : std::min(b, 6);
      encodeInt(&rc, &ctx[static_cast<size_t>((j * 8 + qa) * 8 + qb)], t.r[j]);
    }
  std::vector<uint8_t> out;
  rc.finish(&out);
  return out.size();
}

// q at step s_prev moved to step s (the format's predictQ, without the wrap-around).
int64_t moveStep(int64_t q, int s_prev, int s) {
  if (s_prev >= s) return q * (int64_t{1} << std::min(s_prev - s, 30));
  const int sh = std::min(s - s_prev, 62);
  return q >= 0 ? (q >> sh) : -((-q) >> sh) - (((-q) & ((int64_t{1} << sh) - 1)) ? 1 : 0);  // floor
}

// ---------------------------------------------------------------------------------
// One curve's data: space functions per axis and its target (local position - offset).
struct CurveData {
  int n = 0, na = 0;
  std::vector<double> S[3];  // n * 4 per axis
  std::vector<double> P[3];  // frames * n per axis
  std::vector<double> C[3];  // frames * 4 per axis: the per-frame least-squares cubic in u
  uint32_t group = 0;
};

enum class Model { Hermite, CatmullRom };

struct StartState {
  bool has = false;
  double v[3][4] = {}, d[3][4] = {};  // value and slope (per frame) at the segment's first frame
};

// The result of fitting one curve on one segment with a given knot set.
struct SegFit {
  bool ok = false;
  int step = 0;
  double max_error = 0;
  std::vector<double> raw_interval;      // unquantized fit: max error per interval
  std::vector<int32_t> q[3][4];          // per axis and space function: stored values per stored knot (H: V, D)
  StartState end;                        // state at the segment's last frame (dequantized)
};

struct Fitter {
  const CurveData* cd;
  Model model;
  double target;
  uint32_t f0, f1;
  const std::vector<uint32_t>* knots;  // frames, knots->front() == f0, back() == f1
  StartState start;

  int K() const { return static_cast<int>(knots->size()) - 1; }
  double t(int k) const { return (*knots)[k]; }
  // Length of the piece ending at knot k (k = 0: the first piece): the unit of H's stored slope.
  double slopeUnit(int k) const { return k == 0 ? t(1) - t(0) : t(k) - t(k - 1); }

  // Quantities V_k, D_k of one trajectory from the stored (or fitted) values `x`
  // (H: [V_k0, D_k0, V_k0+1, ...] in per-frame slope units; CR: [V_k0, ...]).
  void quantities(const double* x, double sv, double sd, std::vector<double>* V, std::vector<double>* D) const {
    const int Kn = K();
    const int k0 = start.has ? 1 : 0;
    V->assign(Kn + 1, 0.0);
    D->assign(Kn + 1, 0.0);
    if (start.has) {
      (*V)[0] = sv;
      (*D)[0] = sd;
    }
    if (model == Model::Hermite) {
      for (int k = k0; k <= Kn; ++k) {
        (*V)[k] = x[2 * (k - k0)];
        (*D)[k] = x[2 * (k - k0) + 1];
      }
    } else {
      for (int k = k0; k <= Kn; ++k) (*V)[k] = x[k - k0];
      for (int k = k0; k <= Kn; ++k) {
        if (k == 0)
          (*D)[k] = ((*V)[1] - (*V)[0]) / (t(1) - t(0));
        else if (k == Kn)
          (*D)[k] = ((*V)[k] - (*V)[k - 1]) / (t(k) - t(k - 1));
        else
          (*D)[k] = ((*V)[k + 1] - (*V)[k - 1]) / (t(k + 1) - t(k - 1));
      }
    }
  }

  int freeCount() const {
    const int stored = K() + 1 - (start.has ? 1 : 0);
    return model == Model::Hermite ? 2 * stored : stored;
  }

  // Trajectory values at every frame of the segment from V, D.
  void evaluate(const std::vector<double>& V, const std::vector<double>& D, std::vector<double>* out) const {
    out->resize(f1 - f0 + 1);
    int k = 0;
    for (uint32_t f = f0; f <= f1; ++f) {
      while (k + 1 < K() && f >= t(k + 1)) ++k;
      const double h = t(k + 1) - t(k), s = (f - t(k)) / h;
      const double s2 = s * s, s3 = s2 * s;
      const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
      (*out)[f - f0] = h00 * V[k] + h * h10 * D[k] + h01 * V[k + 1] + h * h11 * D[k + 1];
    }
  }

  // Max Euclidean error per interval of trajectories traj[a][m][frame].
  double errors(const std::vector<double> traj[3][4], std::vector<double>* per_interval) const {
    per_interval->assign(K(), 0.0);
    const int n = cd->n;
    int k = 0;
    double worst = 0;
    for (uint32_t f = f0; f <= f1; ++f) {
      while (k + 1 < K() && f >= t(k + 1)) ++k;
      double fw = 0;
      for (int i = 0; i < n; ++i) {
        double d2 = 0;
        for (int a = 0; a < 3; ++a) {
          double w = 0;
          for (int m = 0; m < cd->na; ++m) w += cd->S[a][4 * i + m] * traj[a][m][f - f0];
          const double d = w - cd->P[a][static_cast<size_t>(f) * n + i];
          d2 += d * d;
        }
        fw = std::max(fw, d2);
      }
      fw = std::sqrt(fw);
      (*per_interval)[k] = std::max((*per_interval)[k], fw);
      // a knot frame belongs to both intervals
      if (k > 0 && f == t(k)) (*per_interval)[k - 1] = std::max((*per_interval)[k - 1], fw);
      worst = std::max(worst, fw);
    }
    return worst;
  }

  SegFit fit() const {
    SegFit out;
    const int Kn = K();
    const int nf = freeCount();
    const int frames = static_cast<int>(f1 - f0) + 1;
    // Design matrix: frames x (free + 2 fixed: start V, start D), from unit vectors.
    Eigen::MatrixXd B = Eigen::MatrixXd::Zero(frames, nf + 2);
    {
      std::vector<double> V, D, col;
      std::vector<double> x(nf, 0.0);
      for (int c = 0; c < nf + 2; ++c) {
        if (c < nf) x[c] = 1.0;
        if (c >= nf && !start.has) continue;
        quantities(x.data(), c == nf ? 1.0 : 0.0, c == nf + 1 ? 1.0 : 0.0, &V, &D);
        evaluate(V, D, &col);
        for (int j = 0; j < frames; ++j) B(j, c) = col[j];
        if (c < nf) x[c] = 0.0;
      }
    }
    // B is banded (a frame touches the quantities of its piece's two knots and, for CR,
    // their neighbours): the normal equations are assembled from each row's nonzeros.
    std::vector<std::vector<std::pair<int, double>>> nz(frames);
    for (int j = 0; j < frames; ++j)
      for (int c = 0; c < nf; ++c)
        if (B(j, c) != 0.0) nz[j].push_back({c, B(j, c)});
    std::vector<Eigen::Triplet<double>> trip;
    for (int j = 0; j < frames; ++j)
      for (const auto& x : nz[j])
        for (const auto& y : nz[j]) trip.push_back({x.first, y.first, x.second * y.second});
    // H: slope rows pull each D_k towards the finite-difference velocity (as the real
    // encoder's fitPiece: weight 0.05^2 x frames of the piece, on the piece's s-slope).
    std::vector<double> wslope(nf, 0.0);
    if (model == Model::Hermite)
      for (int k = start.has ? 1 : 0; k <= Kn; ++k) {
        const double h = slopeUnit(k);
        const int c = 2 * (k - (start.has ? 1 : 0)) + 1;
        wslope[c] = 0.0025 * (h + 1) * h * h;
      }
    double maxdiag = 0;
    {
      Eigen::SparseMatrix<double> tmp(nf, nf);
      tmp.setFromTriplets(trip.begin(), trip.end());
      for (int c = 0; c < nf; ++c) maxdiag = std::max(maxdiag, tmp.coeff(c, c) + wslope[c]);
    }
    for (int c = 0; c < nf; ++c) trip.push_back({c, c, wslope[c] + 1e-12 * std::max(1e-300, maxdiag)});
    Eigen::SparseMatrix<double> A(nf, nf);
    A.setFromTriplets(trip.begin(), trip.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(A);
    // Unquantized per-trajectory solutions.
    std::vector<double> sol[3][4];
    std::vector<double> traj[3][4];
    for (int a = 0; a < 3; ++a)
      for (int m = 0; m < 4; ++m) {
        sol[a][m].assign(nf, 0.0);
        traj[a][m].assign(frames, 0.0);
        if (m >= cd->na) continue;
        Eigen::VectorXd y(frames);
        for (int j = 0; j < frames; ++j) y(j) = cd->C[a][(f0 + j) * 4 + m];
        if (start.has) y -= B.col(nf) * start.v[a][m] + B.col(nf + 1) * start.d[a][m];
        Eigen::VectorXd r = Eigen::VectorXd::Zero(nf);
        for (int j = 0; j < frames; ++j)
          for (const auto& x : nz[j]) r(x.first) += x.second * y(j);
        if (model == Model::Hermite)
          for (int k = start.has ? 1 : 0; k <= Kn; ++k) {
            const int c = 2 * (k - (start.has ? 1 : 0)) + 1;
            const uint32_t f = (*knots)[k];
            const uint32_t lo = f > 0 ? f - 1 : 0, hi = std::min<uint32_t>(f + 1, static_cast<uint32_t>(cd->C[a].size() / 4) - 1);
            const double v = (cd->C[a][hi * 4 + m] - cd->C[a][lo * 4 + m]) / std::max<uint32_t>(1, hi - lo);
            r(c) += wslope[c] * v;
          }
        const Eigen::VectorXd xs = ldlt.solve(r);
        for (int c = 0; c < nf; ++c) sol[a][m][c] = std::isfinite(xs(c)) ? xs(c) : 0.0;
        std::vector<double> V, D;
        quantities(sol[a][m].data(), start.v[a][m], start.d[a][m], &V, &D);
        evaluate(V, D, &traj[a][m]);
      }
    const double raw = errors(traj, &out.raw_interval);
    out.max_error = raw;
    if (raw > target) return out;
    const int e_hi = static_cast<int>(std::floor(std::log2(target))) - 1;
    const int k0 = start.has ? 1 : 0;
    for (int e = e_hi; e > e_hi - 12; --e) {
      std::vector<double> qtraj[3][4];
      std::vector<double> lastV[3][4], lastD[3][4];
      for (int a = 0; a < 3; ++a)
        for (int m = 0; m < 4; ++m) {
          out.q[a][m].assign(nf, 0);
          std::vector<double> x(nf, 0.0);
          if (m < cd->na)
            for (int c = 0; c < nf; ++c) {
              const bool slope = model == Model::Hermite && (c % 2 == 1);
              const double unit = slope ? slopeUnit(c / 2 + k0) : 1.0;
              const int ec = slope ? e + 2 : e;
              const double q = std::nearbyint(std::ldexp(sol[a][m][c] * unit, -ec));
              out.q[a][m][c] = static_cast<int32_t>(std::max(-1e9, std::min(1e9, q)));
              x[c] = std::ldexp(static_cast<double>(out.q[a][m][c]), ec) / unit;
            }
          quantities(x.data(), start.v[a][m], start.d[a][m], &lastV[a][m], &lastD[a][m]);
          evaluate(lastV[a][m], lastD[a][m], &qtraj[a][m]);
        }
      std::vector<double> dummy;
      const double err = errors(qtraj, &dummy);
      if (err <= target) {
        out.ok = true;
        out.step = e;
        out.max_error = err;
        out.end.has = true;
        for (int a = 0; a < 3; ++a)
          for (int m = 0; m < 4; ++m) {
            out.end.v[a][m] = lastV[a][m][Kn];
            out.end.d[a][m] = lastD[a][m][Kn];
          }
        return out;
      }
    }
    return out;
  }
};

// ---------------------------------------------------------------------------------
struct CurveSegResult {
  std::vector<uint32_t> knots;
  SegFit fit;
};

struct VariantResult {
  // [segment][curve]
  std::vector<std::vector<CurveSegResult>> seg;
  bool shared = false;
  double max_error = 0;
  uint32_t failures = 0;
};

// Knots of one group of curves on one segment: bisect failing intervals, then remove
// knots greedily while every curve still meets the target.
void placeKnots(const std::vector<CurveData>& curves, const std::vector<uint32_t>& members, Model model,
                double target, uint32_t f0, uint32_t f1, std::vector<StartState>* states,
                std::vector<CurveSegResult>* results, uint32_t* failures) {
  std::vector<uint32_t> knots = {f0, f1};
  auto fitAll = [&](const std::vector<uint32_t>& kn, std::vector<SegFit>* fits, bool stop_early) {
    fits->assign(members.size(), SegFit());
    bool all = true;
    for (size_t i = 0; i < members.size(); ++i) {
      Fitter F{&curves[members[i]], model, target, f0, f1, &kn, (*states)[members[i]]};
      (*fits)[i] = F.fit();
      all &= (*fits)[i].ok;
      if (!all && stop_early) return false;
    }
    return all;
  };
  std::vector<SegFit> fits;
  bool ok = false;
  for (int round = 0; round < 64; ++round) {
    if (fitAll(knots, &fits, false)) {
      ok = true;
      break;
    }
    std::vector<char> split(knots.size() - 1, 0);
    for (const SegFit& sf : fits) {
      if (sf.ok) continue;
      bool any = false;
      for (size_t k = 0; k < sf.raw_interval.size(); ++k)
        if (sf.raw_interval[k] > 0.9 * target) split[k] = any = true;
      if (!any) {
        const size_t w = std::max_element(sf.raw_interval.begin(), sf.raw_interval.end()) - sf.raw_interval.begin();
        split[w] = 1;
      }
    }
    std::vector<uint32_t> next = {knots[0]};
    bool changed = false;
    for (size_t k = 0; k + 1 < knots.size(); ++k) {
      if (split[k] && knots[k + 1] - knots[k] >= 2) {
        next.push_back((knots[k] + knots[k + 1]) / 2);
        changed = true;
      }
      next.push_back(knots[k + 1]);
    }
    if (!changed) break;
    knots = std::move(next);
  }
  if (ok) {
    std::vector<SegFit> trial;
    for (size_t k = 1; k + 1 < knots.size();) {
      std::vector<uint32_t> fewer = knots;
      fewer.erase(fewer.begin() + static_cast<long>(k));
      if (fitAll(fewer, &trial, true)) {
        knots = std::move(fewer);
        fits = trial;
      } else {
        ++k;
      }
    }
  }
  for (size_t i = 0; i < members.size(); ++i) {
    CurveSegResult& r = (*results)[members[i]];
    r.knots = knots;
    r.fit = fits[i];
    if (!fits[i].ok) {
      ++*failures;
      // continue the chain from an unquantized start (the failure is reported)
      (*states)[members[i]] = StartState();
    } else {
      (*states)[members[i]] = fits[i].end;
    }
  }
}

VariantResult runVariant(const std::vector<CurveData>& curves, const std::vector<std::pair<uint32_t, uint32_t>>& spans,
                         Model model, bool shared, double target) {
  VariantResult vr;
  vr.shared = shared;
  std::vector<std::vector<uint32_t>> groups;
  if (shared) {
    std::map<uint32_t, std::vector<uint32_t>> by;
    for (uint32_t c = 0; c < curves.size(); ++c) by[curves[c].group].push_back(c);
    for (auto& kv : by) groups.push_back(kv.second);
  } else {
    for (uint32_t c = 0; c < curves.size(); ++c) groups.push_back({c});
  }
  std::vector<StartState> states(curves.size());
  for (const auto& sp : spans) {
    std::vector<CurveSegResult> res(curves.size());
    std::vector<uint32_t> fails(groups.size(), 0);
    std::atomic<size_t> next{0};
    auto worker = [&]() {
      for (size_t g; (g = next++) < groups.size();)
        placeKnots(curves, groups[g], model, target, sp.first, sp.second, &states, &res, &fails[g]);
    };
    std::vector<std::thread> pool;
    for (int i = 1; i < g_threads; ++i) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
    for (uint32_t f : fails) vr.failures += f;
    for (const CurveSegResult& r : res) vr.max_error = std::max(vr.max_error, r.fit.max_error);
    vr.seg.push_back(std::move(res));
  }
  return vr;
}

// ---------------------------------------------------------------------------------
enum class Pred { Delta, Extrap, HalfExtrap, Spatial, SpatioTemporal };
const char* predName(Pred p) {
  switch (p) {
    case Pred::Delta: return "delta";
    case Pred::Extrap: return "extrap";
    case Pred::HalfExtrap: return "halfextrap";
    case Pred::Spatial: return "spatial";
    case Pred::SpatioTemporal: return "spatiotemporal";
  }
  return "?";
}

struct Estimate {
  double coef_bytes = 0, knot_bytes = 0, step_bytes = 0;
  uint64_t stored_knots = 0, pieces = 0;  // per curve (one knot serves the 3 axes)
  uint64_t knot_records = 0;              // knot times stored (per curve, or per group when shared)
  double total() const { return coef_bytes + knot_bytes + step_bytes; }
};

// An independent re-evaluation of what a decoder of each variant would compute: from
// the stored integers, the knots and the chain carried across segments only, at every
// source frame and point of every curve, against the curve's target. Returns the largest
// Euclidean error (scene units); the fitter's own estimate must agree.
double verifyVariant(const std::vector<CurveData>& curves, const VariantResult& vr, Model model) {
  double worst = 0;
  for (size_t c = 0; c < curves.size(); ++c) {
    const CurveData& cd = curves[c];
    double carry_v[3][4] = {}, carry_d[3][4] = {};  // per frame
    bool carried = false;
    for (size_t g = 0; g < vr.seg.size(); ++g) {
      const CurveSegResult& r = vr.seg[g][c];
      const std::vector<uint32_t>& kn = r.knots;
      const int Kn = static_cast<int>(kn.size()) - 1;
      if (!r.fit.ok) return std::numeric_limits<double>::infinity();
      double V[3][4][256], D[3][4][256];
      if (Kn + 1 > 256) return std::numeric_limits<double>::infinity();
      for (int a = 0; a < 3; ++a)
        for (int m = 0; m < 4; ++m) {
          const std::vector<int32_t>& q = r.fit.q[a][m];
          int slot = 0;
          for (int k = 0; k <= Kn; ++k) {
            if (k == 0 && carried) {
              V[a][m][0] = carry_v[a][m];
              D[a][m][0] = carry_d[a][m];
              continue;
            }
            V[a][m][k] = std::ldexp(static_cast<double>(q[slot++]), r.fit.step);
            if (model == Model::Hermite) {
              const double unit = k == 0 ? kn[1] - kn[0] : kn[k] - kn[k - 1];
              D[a][m][k] = std::ldexp(static_cast<double>(q[slot++]), r.fit.step + 2) / unit;
            }
          }
          if (model == Model::CatmullRom)
            for (int k = carried ? 1 : 0; k <= Kn; ++k) {
              const int lo = std::max(0, k - 1), hi = std::min(Kn, k + 1);
              D[a][m][k] = (V[a][m][hi] - V[a][m][lo]) / static_cast<double>(kn[hi] - kn[lo]);
            }
        }
      int i = 0;
      for (uint32_t f = kn.front(); f <= kn.back(); ++f) {
        while (i + 1 < Kn && f >= kn[i + 1]) ++i;
        const double h = kn[i + 1] - kn[i], s = (f - kn[i]) / h;
        const double b[4] = {(1 + 2 * s) * (1 - s) * (1 - s), s * (1 - s) * (1 - s) * h, s * s * (3 - 2 * s),
                             s * s * (s - 1) * h};
        for (int p = 0; p < cd.n; ++p) {
          double d2 = 0;
          for (int a = 0; a < 3; ++a) {
            double w = 0;
            for (int m = 0; m < cd.na; ++m)
              w += cd.S[a][4 * p + m] *
                   (b[0] * V[a][m][i] + b[1] * D[a][m][i] + b[2] * V[a][m][i + 1] + b[3] * D[a][m][i + 1]);
            const double e = w - cd.P[a][static_cast<size_t>(f) * cd.n + p];
            d2 += e * e;
          }
          worst = std::max(worst, std::sqrt(d2));
        }
      }
      for (int a = 0; a < 3; ++a)
        for (int m = 0; m < 4; ++m) {
          carry_v[a][m] = V[a][m][Kn];
          carry_d[a][m] = D[a][m][Kn];
        }
      carried = true;
    }
  }
  return worst;
}

Estimate estimateVariant(const std::vector<CurveData>& curves, const VariantResult& vr, Model model, Pred pred,
                         double target) {
  Estimate est;
  const int J = model == Model::Hermite ? 8 : 4;
  const int e_hi = static_cast<int>(std::floor(std::log2(target))) - 1;
  std::vector<int64_t> intervals, counts, steps;
  for (size_t g = 0; g < vr.seg.size(); ++g) {
    const std::vector<CurveSegResult>& res = vr.seg[g];
    std::vector<CodedTerm> terms;
    // term index of (curve, axis, stored knot i)
    std::vector<std::array<int64_t, 3>> first_term(curves.size(), {{-1, -1, -1}});
    std::vector<uint32_t> prev_in_group(curves.size(), UINT32_MAX);
    std::map<uint32_t, uint32_t> last_of_group;
    for (uint32_t c = 0; c < curves.size(); ++c) {
      auto it = last_of_group.find(curves[c].group);
      if (it != last_of_group.end()) prev_in_group[c] = it->second;
      last_of_group[curves[c].group] = c;
    }
    std::map<uint32_t, bool> group_knots_counted;
    for (uint32_t c = 0; c < curves.size(); ++c) {
      const CurveSegResult& r = res[c];
      const int stored = static_cast<int>(r.fit.q[0][0].size()) / (model == Model::Hermite ? 2 : 1);
      const int k0 = static_cast<int>(r.knots.size()) - stored;  // 1 if the start is carried
      est.stored_knots += stored;
      est.pieces += r.knots.size() - 1;
      if (!vr.shared || !group_knots_counted[curves[c].group]) {
        group_knots_counted[curves[c].group] = true;
        ++est.knot_records;
        counts.push_back(static_cast<int64_t>(r.knots.size()) - 1);
        for (size_t k = 1; k + 1 < r.knots.size(); ++k) intervals.push_back(r.knots[k] - r.knots[k - 1]);
      }
      steps.push_back(e_hi - r.fit.step);
      const uint32_t pc = prev_in_group[c];
      for (int a = 0; a < 3; ++a) {
        first_term[c][a] = static_cast<int64_t>(terms.size());
        for (int i = 0; i < stored; ++i) {
          CodedTerm t;
          t.step = r.fit.step;
          t.r.assign(J, 0);
          t.neighbour = i > 0 ? static_cast<int64_t>(terms.size()) - 1 : -1;
          const bool spatial_ok = (pred == Pred::Spatial || pred == Pred::SpatioTemporal) && pc != UINT32_MAX &&
                                  res[pc].fit.q[0][0].size() == r.fit.q[0][0].size();
          for (int j = 0; j < J; ++j) {
            const int m = j % 4;
            const int slot = model == Model::Hermite ? 2 * i + (j / 4) : i;
            const int64_t q = r.fit.q[a][m][slot];
            auto temporal = [&](const CurveSegResult& rr, int ii) -> int64_t {  // prediction of slot ii
              const int s = model == Model::Hermite ? 2 * ii + (j / 4) : ii;
              const int s1 = model == Model::Hermite ? 2 * (ii - 1) + (j / 4) : ii - 1;
              if (ii == 0) return 0;
              if (pred == Pred::Extrap || pred == Pred::HalfExtrap) {
                // linear extrapolation of the last two knots (CR) or along the last
                // stored slope (H); HalfExtrap: half of that step
                const double g = pred == Pred::HalfExtrap ? 0.5 : 1.0;
                const int kk = ii + k0;  // knot index of slot ii
                if (model == Model::CatmullRom && ii >= 2) {
                  const double h1 = rr.knots[kk] - rr.knots[kk - 1], h0 = rr.knots[kk - 1] - rr.knots[kk - 2];
                  const double a1 = rr.fit.q[a][m][s1], a0 = rr.fit.q[a][m][s1 - 1];
                  return static_cast<int64_t>(std::nearbyint(a1 + g * (a1 - a0) * h1 / h0));
                }
                if (model == Model::Hermite && j < 4) {
                  const double h1 = rr.knots[kk] - rr.knots[kk - 1];
                  const double hs = kk - 1 == 0 ? h1 : rr.knots[kk - 1] - rr.knots[kk - 2];
                  const double slope = rr.fit.q[a][m][s1 + 1];  // its slope slot
                  return static_cast<int64_t>(std::nearbyint(rr.fit.q[a][m][s1] + g * 4.0 * slope * h1 / hs));
                }
              }
              (void)s;
              return rr.fit.q[a][m][s1];
            };
            int64_t p = 0;
            if (pred == Pred::Delta || pred == Pred::Extrap || !spatial_ok) {
              p = temporal(r, i);
            } else if (pred == Pred::Spatial) {
              p = moveStep(res[pc].fit.q[a][m][slot], res[pc].fit.step, r.fit.step);
            } else {
              const int64_t own = temporal(r, i);
              const int64_t other = res[pc].fit.q[a][m][slot] - temporal(res[pc], i);
              p = own + moveStep(other, res[pc].fit.step, r.fit.step);
            }
            const int64_t d = q - p;
            t.r[j] = static_cast<int32_t>(std::max<int64_t>(INT32_MIN + 1, std::min<int64_t>(INT32_MAX, d)));
          }
          if ((pred == Pred::Spatial || pred == Pred::SpatioTemporal) && spatial_ok)
            t.neighbour = first_term[pc][a] + i;
          terms.push_back(std::move(t));
        }
      }
    }
    est.coef_bytes += codedBytes(terms, J);
  }
  est.knot_bytes = (streamBits(intervals) + streamBits(counts)) / 8;
  est.step_bytes = streamBits(steps) / 8;
  return est;
}

// The real encoder's output under the same estimator: its terms with the format's own
// prediction (previous Hermite term of the curve, axis, basis in the segment), its knots
// (frames) once per curve, its step once per piece.
Estimate estimateBaseline(const Encoded& enc, double target, size_t* real_q_bytes) {
  Estimate est;
  const int e_hi = static_cast<int>(std::floor(std::log2(target))) - 1;
  std::vector<int64_t> intervals, counts, steps;
  *real_q_bytes = 0;
  for (const Segment& seg : enc.segments) {
    if (seg.grid) continue;
    std::vector<CodedTerm> terms;
    std::vector<int32_t> planar;
    std::vector<QTermInfo> info;
    const size_t C = enc.curves.size();
    for (size_t c = 0; c < C; ++c)
      for (int a = 0; a < 3; ++a) {
        const uint32_t b = seg.term_offsets[3 * c + a], e = seg.term_offsets[3 * c + a + 1];
        int64_t prev = -1;       // coded index of the predictor
        int64_t prev_any = -1;   // coded index of the previous coded term (context neighbour)
        const Term* prev_t = nullptr;
        uint32_t last_frame = seg.frame_begin;
        int64_t count = 0;
        for (uint32_t i = b; i < e; ++i) {
          const Term& t = seg.terms[i];
          if (t.time == TimeKind::HermiteCont) {
            prev = -1;
            prev_t = nullptr;
            continue;
          }
          CodedTerm ct;
          ct.step = t.step_exp;
          ct.neighbour = prev_any;
          ct.r.resize(8);
          for (int j = 0; j < 8; ++j)
            ct.r[j] = static_cast<int32_t>(t.q[j] - (prev_t ? moveStep(prev_t->q[j], prev_t->step_exp, t.step_exp) : 0));
          (void)prev;
          prev_t = &t;
          prev_any = static_cast<int64_t>(terms.size());
          terms.push_back(std::move(ct));
          QTermInfo qi;
          qi.neighbour = terms.back().neighbour;
          qi.step = t.step_exp;
          info.push_back(qi);
          if (a == 0) {
            if (t.time == TimeKind::HermiteEnd) {
              const uint32_t f = seg.frame_begin + static_cast<uint32_t>(std::lround(
                                                       static_cast<double>(t.m) * (seg.frame_end - seg.frame_begin)));
              if (f != seg.frame_end) intervals.push_back(static_cast<int64_t>(f) - last_frame);
              last_frame = f;
              ++count;
            }
            steps.push_back(e_hi - t.step_exp);
          }
        }
        if (a == 0) {
          counts.push_back(count);
          est.pieces += count;
          est.stored_knots += count + (seg.frame_begin == 0 ? 1 : 0);
          ++est.knot_records;
        }
      }
    est.coef_bytes += codedBytes(terms, 8);
    planar.assign(8 * terms.size(), 0);
    for (size_t k = 0; k < terms.size(); ++k)
      for (int j = 0; j < 8; ++j) planar[j * terms.size() + k] = terms[k].r[j];
    std::vector<uint8_t> out;
    encodeQStream(planar, info, &out);
    *real_q_bytes += out.size();
  }
  est.knot_bytes = (streamBits(intervals) + streamBits(counts)) / 8;
  est.step_bytes = streamBits(steps) / 8;
  return est;
}

std::vector<double> parseList(const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::atof(item.c_str()));
  return v;
}
std::vector<std::string> parseNames(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(item);
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> bounds = {1e-3, 1e-4};
  std::vector<std::string> variants = {"H", "CR", "Hg", "CRg"};
  std::vector<std::string> dirs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--bounds" && i + 1 < argc) {
      bounds = parseList(argv[++i]);
    } else if (a == "--threads" && i + 1 < argc) {
      g_threads = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--variants" && i + 1 < argc) {
      variants = parseNames(argv[++i]);
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "usage: pdeanim_time_study [--bounds 1e-3,1e-4] [--variants H,CR,Hg,CRg] [--threads 2] SCENE_DIR...\n");
      return 2;
    } else {
      dirs.push_back(a);
    }
  }
  if (dirs.empty()) {
    std::fprintf(stderr, "usage: pdeanim_time_study [--bounds 1e-3,1e-4] [--variants H,CR,Hg,CRg] [--threads 2] SCENE_DIR...\n");
    return 2;
  }
  std::printf(
      "scene\tbound\tvariant\tpred\tcurves\tstored_knots\tpieces\tknot_records\tcoef_bytes\tknot_bytes\tstep_bytes\t"
      "time_bytes\tvs_base\tmax_err_rel\tfailures\tfile_bytes\tsegm_bytes\test_bpvf\tseconds\n");
  for (const std::string& dir : dirs) {
    Animation anim;
    std::string warning;
    Status st = io::loadAnimation(dir + "/mesh.obj", dir + "/anim.pc2", 60.0, &anim, &warning);
    if (!st.ok()) {
      std::fprintf(stderr, "%s: %s\n", dir.c_str(), st.message().c_str());
      return 1;
    }
    std::string name = dir;
    while (!name.empty() && name.back() == '/') name.pop_back();
    name = name.substr(name.find_last_of('/') + 1);
    for (double bound_rel : bounds) {
      const auto t0 = std::chrono::steady_clock::now();
      EncodeOptions eo;
      eo.max_error = bound_rel;
      Encoded enc;
      EncodeStats es;
      st = encode(anim, eo, &enc, &es);
      if (!st.ok()) {
        std::fprintf(stderr, "%s %g: encode: %s\n", name.c_str(), bound_rel, st.message().c_str());
        return 1;
      }
      std::vector<uint8_t> bytes;
      st = writeEncoded(enc, WriteOptions(), &bytes);
      FileBytes fb;
      if (st.ok()) st = measureFile(bytes.data(), bytes.size(), &fb);
      if (!st.ok()) {
        std::fprintf(stderr, "%s: write: %s\n", name.c_str(), st.message().c_str());
        return 1;
      }
      const double bound = es.bound_abs;
      // The encoder's internal target (encodeVerifiedAuto tightens by 0.8 per attempt).
      const double target = bound * 0.99 * std::pow(0.8, es.attempts - 1);
      // The residual the curves carry, as encodeVerifiedAuto computes it.
      Animation local;
      {
        MotionFitOptions mo;
        mo.parts = static_cast<uint32_t>(partCandidates(anim)[1]);
        mo.bound = bound;
        mo.step_fraction = eo.motion_step;
        mo.knot_step = eo.motion_knot_step;
        mo.knot_tolerance = eo.motion_knot_tolerance;
        const std::vector<uint32_t> part = partitionVertices(anim, mo);
        Motion motion;
        st = fitMotion(anim, part, mo, &motion, &local);
        if (!st.ok() || motion.vertex_part != enc.motion.vertex_part) {
          std::fprintf(stderr, "%s: the motion fit does not reproduce the encoder's\n", name.c_str());
          return 1;
        }
      }
      const uint32_t F = anim.frame_count;
      const double u_scale = 1.0 / static_cast<double>((1u << enc.header.u_bits) - 1u);
      std::vector<CurveData> curves(enc.curves.size());
      for (size_t c = 0; c < enc.curves.size(); ++c) {
        const Curve& cv = enc.curves[c];
        CurveData& cd = curves[c];
        cd.n = static_cast<int>(cv.vertices.size());
        cd.na = std::min(cd.n, 4);
        cd.group = enc.motion.empty() ? static_cast<uint32_t>(c / 4) : enc.motion.vertex_part[cv.vertices[0]];
        for (int a = 0; a < 3; ++a) {
          if (cv.bases[a].size() != 1 || cv.bases[a][0].kind != SpaceKind::Poly) {
            std::fprintf(stderr, "%s: a curve with a non-Poly basis (not studied)\n", name.c_str());
            return 1;
          }
          cd.S[a].resize(4 * cd.n);
          for (int i = 0; i < cd.n; ++i) spaceFunctions(SpaceKind::Poly, 0.0, cv.uq[cv.uIndex(a, i)] * u_scale, &cd.S[a][4 * i]);
          cd.P[a].resize(static_cast<size_t>(F) * cd.n);
          for (uint32_t f = 0; f < F; ++f)
            for (int i = 0; i < cd.n; ++i) {
              const double off = cv.offsets.empty() ? 0.0 : std::ldexp(static_cast<double>(cv.offsets[a * cd.n + i]), cv.offset_exp);
              cd.P[a][static_cast<size_t>(f) * cd.n + i] = local.frame(f)[3 * cv.vertices[i] + a] - off;
            }
          // Per-frame least-squares cubic: with the metric G = sum S S^T the same on every
          // frame, the time fit of the point residuals equals the time fit of these.
          Eigen::MatrixXd G = Eigen::MatrixXd::Zero(cd.na, cd.na);
          for (int i = 0; i < cd.n; ++i)
            for (int m = 0; m < cd.na; ++m)
              for (int m2 = 0; m2 < cd.na; ++m2) G(m, m2) += cd.S[a][4 * i + m] * cd.S[a][4 * i + m2];
          G.diagonal().array() += 1e-13 * std::max(1e-300, G.diagonal().maxCoeff());
          const Eigen::LDLT<Eigen::MatrixXd> gl(G);
          cd.C[a].assign(static_cast<size_t>(F) * 4, 0.0);
          for (uint32_t f = 0; f < F; ++f) {
            Eigen::VectorXd r = Eigen::VectorXd::Zero(cd.na);
            for (int i = 0; i < cd.n; ++i)
              for (int m = 0; m < cd.na; ++m) r(m) += cd.S[a][4 * i + m] * cd.P[a][static_cast<size_t>(f) * cd.n + i];
            const Eigen::VectorXd x = gl.solve(r);
            for (int m = 0; m < cd.na; ++m) cd.C[a][f * 4 + m] = x(m);
          }
        }
      }
      std::vector<std::pair<uint32_t, uint32_t>> spans;
      for (const Segment& s : enc.segments) spans.push_back({s.frame_begin, s.frame_end});
      const double total_bits_den = static_cast<double>(anim.vertex_count) * F;
      size_t real_q = 0;
      const Estimate base = estimateBaseline(enc, target, &real_q);
      auto row = [&](const char* variant, const char* pred, const Estimate& e, double max_err, uint32_t failures,
                     double secs) {
        const double est_file = static_cast<double>(fb.total()) - base.total() + e.total();
        std::printf("%s\t%g\t%s\t%s\t%zu\t%llu\t%llu\t%llu\t%.0f\t%.0f\t%.0f\t%.0f\t%.4f\t%.4f\t%u\t%llu\t%llu\t%.4f\t%.1f\n",
                    name.c_str(), bound_rel, variant, pred, curves.size(), (unsigned long long)e.stored_knots,
                    (unsigned long long)e.pieces, (unsigned long long)e.knot_records, e.coef_bytes, e.knot_bytes,
                    e.step_bytes, e.total(), e.total() / base.total(), max_err / bound, failures,
                    (unsigned long long)fb.total(), (unsigned long long)fb.coefficients, est_file * 8 / total_bits_den,
                    secs);
        std::fflush(stdout);
      };
      row("base", "format", base, es.errors.max, 0, seconds(t0));
      std::fprintf(stderr, "%s %g: base coded Q %zu B (encodeQStream %zu B), SEGM %llu B, file %llu B, %zu curves\n",
                   name.c_str(), bound_rel, static_cast<size_t>(base.coef_bytes), real_q,
                   (unsigned long long)fb.coefficients, (unsigned long long)fb.total(), curves.size());
      for (const std::string& v : variants) {
        const bool shared = v.size() > 1 && v.back() == 'g';
        const Model model = v[0] == 'H' ? Model::Hermite : Model::CatmullRom;
        const auto t1 = std::chrono::steady_clock::now();
        const VariantResult vr = runVariant(curves, spans, model, shared, target);
        const double secs = seconds(t1);
        const double checked = verifyVariant(curves, vr, model);
        if (std::fabs(checked - vr.max_error) > 1e-9 * bound)
          std::fprintf(stderr, "%s %g %s: verification %.6g differs from the fit's %.6g\n", name.c_str(), bound_rel,
                       v.c_str(), checked, vr.max_error);
        std::vector<Pred> preds = {Pred::Delta, Pred::Extrap, Pred::HalfExtrap};
        if (shared) preds.insert(preds.end(), {Pred::Spatial, Pred::SpatioTemporal});
        for (Pred p : preds) row(v.c_str(), predName(p), estimateVariant(curves, vr, model, p, target), checked,
                                 vr.failures, secs);
      }
    }
  }
  return 0;
}
