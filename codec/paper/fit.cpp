// pdeanim paper — separable least squares for the closed forms (see codec/paper/fit.h).
//
// Layout conventions used throughout: the samples of one axis form the n x F matrix
// B(i, j) = samples[j*n + i] (column-major, point i, frame j); the space matrix S is
// n x 4, S(i, b) = S_b(u_i); the time matrix T is F x 2, T(j, a) = T_a(tau_j). The
// design matrix of one block is then kron(T, S): row j*n + i, column 4a + b (paper order).
#include "codec/paper/fit.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "runtime/basis.h"
#include "codec/lsq.h"

namespace pdeanim {

namespace {

// A column whose norm drops below kDropTolerance times its original norm when the
// earlier columns are projected out is treated as dependent (same scale as
// kRankThreshold, so the projections and the coefficient solves agree on the rank).
constexpr double kDropTolerance = kRankThreshold;
// Forward-difference step of the Jacobian, in log(M) / log(K) units.
constexpr double kJacobianStep = 1e-6;
// A refinement step is accepted only if it lowers the SSE by more than this fraction:
// smaller "gains" are rounding noise and would let a flat parameter drift.
constexpr double kMinRelativeGain = 1e-12;
// Two grid values closer than this fraction of ||B||^2 count as equal (tie rules).
constexpr double kTieTolerance = 1e-12;

// Modified Gram-Schmidt with a second pass ("twice is enough", Giraud et al.) on columns
// [first, cols) of the column-major rows x cols matrix a, against the already
// orthonormal columns [0, first) and each other. Dependent columns are dropped and the
// survivors compacted, so on return columns [0, rank) are orthonormal. Returns rank.
int orthonormalize(double* a, int rows, int first, int cols) {
  int rank = first;
  for (int c = first; c < cols; ++c) {
    double* v = a + static_cast<size_t>(c) * rows;
    double norm0 = 0.0;
    for (int i = 0; i < rows; ++i) norm0 += v[i] * v[i];
    norm0 = std::sqrt(norm0);
    if (!(norm0 > 0.0)) continue;
    for (int pass = 0; pass < 2; ++pass) {
      for (int q = 0; q < rank; ++q) {
        const double* w = a + static_cast<size_t>(q) * rows;
        double d = 0.0;
        for (int i = 0; i < rows; ++i) d += w[i] * v[i];
        for (int i = 0; i < rows; ++i) v[i] -= d * w[i];
      }
    }
    double norm = 0.0;
    for (int i = 0; i < rows; ++i) norm += v[i] * v[i];
    norm = std::sqrt(norm);
    if (!(norm > kDropTolerance * norm0)) continue;
    const double inv = 1.0 / norm;
    double* dst = a + static_cast<size_t>(rank) * rows;
    for (int i = 0; i < rows; ++i) dst[i] = v[i] * inv;
    ++rank;
  }
  return rank;
}

void fillSpace(SpaceKind kind, double k, const double* u, int n, double* s) {
  double out[4];
  for (int i = 0; i < n; ++i) {
    spaceFunctions(kind, k, u[i], out);
    for (int b = 0; b < 4; ++b) s[static_cast<size_t>(b) * n + i] = out[b];
  }
}

void fillTime(TimeKind kind, double m, const double* tau, int frames, double* t) {
  double out[2];
  for (int j = 0; j < frames; ++j) {
    timeFunctions(kind, m, tau[j], out);
    t[j] = out[0];
    t[frames + j] = out[1];
  }
}

// The space half of one (kind, K): orthonormal basis Q_s of span S, P = Q_s^T B and the
// part of ||B||^2 that no time basis can remove, E_s = ||B - Q_s P||^2.
struct SpaceState {
  SpaceKind kind = SpaceKind::Poly;
  double k = -1.0;
  int rank = 0;
  std::vector<double> q;  // n x 4 (first `rank` columns valid)
  std::vector<double> p;  // rank x F, row a at p[a*F]
  double e_s = 0.0;
  double p_norm2 = 0.0;   // ||P||_F^2
};

// The time half of one (kind, M): orthonormal basis Q_t of span T.
struct TimeState {
  TimeKind kind = TimeKind::Poly01;
  double m = -1.0;
  int rank = 0;
  std::vector<double> q;  // F x 2
};

// The samples of one fitAxis call and the scratch of its evaluations. Lives in a
// thread_local so that repeated calls reuse the buffers (no allocation once warm).
struct Problem {
  const double* u = nullptr;
  const double* tau = nullptr;
  const double* b = nullptr;  // n x F
  int n = 0, frames = 0;
  double b_norm2 = 0.0;
  std::vector<double> scratch;  // max(n, 4F)

  // Layout: Q_s columns contiguous (q[a*n + i]); P and G rows contiguous (p[a*F + j]),
  // so every inner loop below is a unit-stride dot product or axpy.
  void computeSpace(SpaceKind kind, double k, SpaceState* st) {
    st->kind = kind;
    st->k = k;
    st->q.resize(static_cast<size_t>(n) * 4);
    fillSpace(kind, k, u, n, st->q.data());
    st->rank = orthonormalize(st->q.data(), n, 0, 4);
    const int r = st->rank;
    st->p.resize(static_cast<size_t>(4) * frames);
    st->e_s = 0.0;
    st->p_norm2 = 0.0;
    scratch.resize(static_cast<size_t>(n));
    double* v = scratch.data();
    for (int j = 0; j < frames; ++j) {
      const double* bj = b + static_cast<size_t>(j) * n;
      std::copy(bj, bj + n, v);
      for (int a = 0; a < r; ++a) {
        const double* qa = st->q.data() + static_cast<size_t>(a) * n;
        double d = 0.0;
        for (int i = 0; i < n; ++i) d += qa[i] * bj[i];
        st->p[static_cast<size_t>(a) * frames + j] = d;
        st->p_norm2 += d * d;
        for (int i = 0; i < n; ++i) v[i] -= d * qa[i];
      }
      for (int i = 0; i < n; ++i) st->e_s += v[i] * v[i];
    }
  }

  void computeTime(TimeKind kind, double m, TimeState* st) const {
    st->kind = kind;
    st->m = m;
    st->q.resize(static_cast<size_t>(frames) * 2);
    fillTime(kind, m, tau, frames, st->q.data());
    st->rank = orthonormalize(st->q.data(), frames, 0, 2);
  }

  // Coarse-grid value E_s + ||P||^2 - ||P Q_t||^2: cheap (rank_s x F x rank_t), accurate
  // to about 1e-16 ||B||^2, which is all a grid needs. A time basis that spans all
  // frames keeps all of P: the value is E_s, whatever M.
  double gridValue(const SpaceState& s, const TimeState& t) const {
    if (t.rank == frames) return s.e_s;
    double kept = 0.0;
    for (int a = 0; a < s.rank; ++a) {
      const double* pa = s.p.data() + static_cast<size_t>(a) * frames;
      for (int c = 0; c < t.rank; ++c) {
        const double* qc = t.q.data() + static_cast<size_t>(c) * frames;
        double d = 0.0;
        for (int j = 0; j < frames; ++j) d += pa[j] * qc[j];
        kept += d * d;
      }
    }
    return s.e_s + std::max(0.0, s.p_norm2 - kept);
  }

  // The residual vector B - Q_s Q_s^T B Q_t Q_t^T (n*F values, into r) and its squared
  // norm, computed without cancellation: used by the refinement.
  double residual(const SpaceState& s, const TimeState& t, double* r) {
    const int rs = s.rank, rt = t.rank;
    // g = P Q_t Q_t^T (rs x F, rows contiguous), held in scratch.
    scratch.resize(static_cast<size_t>(4) * frames);
    double* g = scratch.data();
    for (int a = 0; a < rs; ++a) {
      const double* pa = s.p.data() + static_cast<size_t>(a) * frames;
      double* ga = g + static_cast<size_t>(a) * frames;
      if (rt == frames) {  // Q_t Q_t^T = I: exactly independent of M (e.g. two keyframes)
        std::copy(pa, pa + frames, ga);
        continue;
      }
      std::fill(ga, ga + frames, 0.0);
      for (int c = 0; c < rt; ++c) {
        const double* qc = t.q.data() + static_cast<size_t>(c) * frames;
        double d = 0.0;
        for (int j = 0; j < frames; ++j) d += pa[j] * qc[j];
        for (int j = 0; j < frames; ++j) ga[j] += d * qc[j];
      }
    }
    double sse = 0.0;
    for (int j = 0; j < frames; ++j) {
      const double* bj = b + static_cast<size_t>(j) * n;
      double* rj = r + static_cast<size_t>(j) * n;
      std::copy(bj, bj + n, rj);
      for (int a = 0; a < rs; ++a) {
        const double ga = g[static_cast<size_t>(a) * frames + j];
        const double* qa = s.q.data() + static_cast<size_t>(a) * n;
        for (int i = 0; i < n; ++i) rj[i] -= ga * qa[i];
      }
      for (int i = 0; i < n; ++i) sse += rj[i] * rj[i];
    }
    return sse;
  }
};

// Two-slot caches of space/time states, so that the Levenberg-Marquardt pattern
// (current point, K + h, M + h, trial) recomputes each half only when it changes.
template <typename State>
struct Cache2 {
  State slot[2];
  int last = 1;  // index of the most recently used slot
};

// Objective of the refinement: the projected residual for one form.
class KronResidual {
 public:
  KronResidual(Problem* problem, TimeKind tk, SpaceKind sk, Cache2<SpaceState>* sc, Cache2<TimeState>* tc)
      : problem_(problem), tk_(tk), sk_(sk), sc_(sc), tc_(tc) {}

  double operator()(double m, double k, double* r) {
    const SpaceState& s = space(k);
    const TimeState& t = time(m);
    return problem_->residual(s, t, r);
  }

 private:
  const SpaceState& space(double k) {
    for (int i = 0; i < 2; ++i)
      if (sc_->slot[i].kind == sk_ && sc_->slot[i].k == k) {
        sc_->last = i;
        return sc_->slot[i];
      }
    const int victim = 1 - sc_->last;
    problem_->computeSpace(sk_, k, &sc_->slot[victim]);
    sc_->last = victim;
    return sc_->slot[victim];
  }
  const TimeState& time(double m) {
    for (int i = 0; i < 2; ++i)
      if (tc_->slot[i].kind == tk_ && tc_->slot[i].m == m) {
        tc_->last = i;
        return tc_->slot[i];
      }
    const int victim = 1 - tc_->last;
    problem_->computeTime(tk_, m, &tc_->slot[victim]);
    tc_->last = victim;
    return tc_->slot[victim];
  }

  Problem* problem_;
  TimeKind tk_;
  SpaceKind sk_;
  Cache2<SpaceState>* sc_;
  Cache2<TimeState>* tc_;
};

struct Bounds2 {
  double lo[2], hi[2];              // log M, log K
  double lo_value[2], hi_value[2];  // M, K themselves
};

// Levenberg-Marquardt on x = (log M, log K) inside the box, starting at (m, k) whose
// objective is f0. Only strict decreases are accepted, so the result is never worse
// than the start. A parameter whose Jacobian column is negligible (|J_i| below 1e-8
// ||B||) is frozen: e.g. M when the time basis interpolates every frame.
template <typename Residual>
double refineLm(Residual& residual, int count, double b_norm2, const Bounds2& box, int iterations,
                std::vector<double>* work, double* m, double* k) {
  work->resize(static_cast<size_t>(count) * 4);
  double* r0 = work->data();
  double* rt = r0 + count;
  double* j0 = rt + count;
  double* j1 = j0 + count;
  const double x_start[2] = {std::log(*m), std::log(*k)};
  double x[2] = {x_start[0], x_start[1]};
  // Every evaluation goes through exp(x), so that an unchanged coordinate gives bitwise
  // the same M or K (and the same cached state) in all of them: a 1-ulp change of K in a
  // near-dependent basis would otherwise show up as a spurious derivative along M.
  double f = residual(std::exp(x[0]), std::exp(x[1]), r0);
  const double tiny = 1e-30 * b_norm2;
  // (1e-8 ||B||)^2: well above the rounding noise of a forward difference (~1e-10 ||B||).
  const double freeze2 = 1e-16 * b_norm2;
  double lambda = 1e-3;
  bool need_jacobian = true;
  double h[2][2] = {{0, 0}, {0, 0}}, g[2] = {0, 0};
  bool is_free[2] = {box.hi[0] > box.lo[0], box.hi[1] > box.lo[1]};
  for (int it = 0; it < iterations && f > tiny; ++it) {
    if (need_jacobian) {
      double* jc[2] = {j0, j1};
      for (int p = 0; p < 2; ++p) {
        if (!(box.hi[p] > box.lo[p])) {
          is_free[p] = false;
          std::fill(jc[p], jc[p] + count, 0.0);
          continue;
        }
        double step = kJacobianStep;
        if (x[p] + step > box.hi[p]) step = -step;
        double xp[2] = {x[0], x[1]};
        xp[p] += step;
        residual(std::exp(xp[0]), std::exp(xp[1]), rt);
        double norm2 = 0.0;
        for (int i = 0; i < count; ++i) {
          jc[p][i] = (rt[i] - r0[i]) / step;
          norm2 += jc[p][i] * jc[p][i];
        }
        is_free[p] = norm2 > freeze2;
      }
      for (int p = 0; p < 2; ++p) {
        g[p] = 0.0;
        for (int q = 0; q < 2; ++q) h[p][q] = 0.0;
      }
      for (int i = 0; i < count; ++i) {
        g[0] += j0[i] * r0[i];
        g[1] += j1[i] * r0[i];
        h[0][0] += j0[i] * j0[i];
        h[0][1] += j0[i] * j1[i];
        h[1][1] += j1[i] * j1[i];
      }
      h[1][0] = h[0][1];
      need_jacobian = false;
    }
    if (!is_free[0] && !is_free[1]) break;
    // (H + lambda diag H) delta = -g on the free parameters.
    double a00 = h[0][0] * (1.0 + lambda), a11 = h[1][1] * (1.0 + lambda), a01 = h[0][1];
    double delta[2] = {0.0, 0.0};
    if (is_free[0] && is_free[1]) {
      const double det = a00 * a11 - a01 * a01;
      if (!(det > 0.0)) { lambda *= 10.0; continue; }
      delta[0] = (-g[0] * a11 + g[1] * a01) / det;
      delta[1] = (-g[1] * a00 + g[0] * a01) / det;
    } else if (is_free[0]) {
      delta[0] = -g[0] / a00;
    } else {
      delta[1] = -g[1] / a11;
    }
    double xn[2];
    for (int p = 0; p < 2; ++p) xn[p] = std::clamp(x[p] + delta[p], box.lo[p], box.hi[p]);
    if (xn[0] == x[0] && xn[1] == x[1]) break;  // pinned at the bounds
    const double fn = residual(std::exp(xn[0]), std::exp(xn[1]), rt);
    if (fn < f * (1.0 - kMinRelativeGain)) {
      const double gain = f - fn;
      std::copy(rt, rt + count, r0);
      const double moved = std::max(std::fabs(xn[0] - x[0]), std::fabs(xn[1] - x[1]));
      x[0] = xn[0];
      x[1] = xn[1];
      f = fn;
      lambda = std::max(lambda * 0.1, 1e-12);
      need_jacobian = true;
      if (gain <= 1e-9 * fn || moved < 1e-11) break;  // converged: relative gain below 1e-9
    } else {
      lambda *= 10.0;
      if (lambda > 1e12) break;
    }
  }
  // Report bound values exactly (exp(log(v)) may differ from v in the last bit), and
  // the start unchanged if no step was taken.
  for (int p = 0; p < 2; ++p) {
    double* v = p == 0 ? m : k;
    if (x[p] == x_start[p]) continue;
    *v = x[p] == box.lo[p] ? box.lo_value[p] : x[p] == box.hi[p] ? box.hi_value[p] : std::exp(x[p]);
  }
  return f;
}

struct Candidate {
  int form = 0;
  double m = 0.0, k = 0.0, value = std::numeric_limits<double>::infinity();
};

// Orders candidates best first; one moves ahead of another only if better by more than
// tie, so near-equal forms keep their order 1..4 (deterministic tie rule).
void orderCandidates(Candidate* c, int count, double tie) {
  for (int i = 1; i < count; ++i)
    for (int j = i; j > 0 && c[j].value < c[j - 1].value - tie; --j) std::swap(c[j], c[j - 1]);
}

struct Workspace {
  Problem problem;
  std::vector<SpaceState> space_grid[kSpaceKindCount];
  std::vector<TimeState> time_grid[kTimeKindCount];
  Cache2<SpaceState> space_cache;
  Cache2<TimeState> time_cache;
  std::vector<double> lm_work;
};

Workspace& workspace() {
  thread_local Workspace ws;
  return ws;
}

Bounds2 logBounds(const FitOptions& o) {
  Bounds2 box;
  const double m_lo = std::max(o.m_min, 1e-12), m_hi = std::max(o.m_max, m_lo);
  const double k_lo = std::max(o.k_min, 1e-12), k_hi = std::max(o.k_max, k_lo);
  box.lo_value[0] = m_lo;
  box.hi_value[0] = m_hi;
  box.lo_value[1] = k_lo;
  box.hi_value[1] = k_hi;
  box.lo[0] = std::log(m_lo);
  box.hi[0] = std::log(m_hi);
  box.lo[1] = std::log(k_lo);
  box.hi[1] = std::log(k_hi);
  return box;
}

int gridCount(const FitOptions& o) { return std::max(1, o.grid); }

// Coefficients of one block for fixed (form, M, K) by the Kronecker pseudo-inverse:
// X = S^+ B (4 x F), then C^T = T^+ X^T; valid also when S or T are rank deficient
// (S X = P_S B, and any least-squares C of T C^T = X^T minimises ||S C T^T - B||).
// Returns the SSE of the returned coefficients.
double kronCoefficients(const Problem& pr, int form, double m, double k, double c[8]) {
  const int n = pr.n, frames = pr.frames;
  std::vector<double> s(static_cast<size_t>(n) * 4), t(static_cast<size_t>(frames) * 2);
  fillSpace(formSpaceKind(form), k, pr.u, n, s.data());
  fillTime(formTimeKind(form), m, pr.tau, frames, t.data());
  std::vector<double> x(static_cast<size_t>(4) * frames), xt(static_cast<size_t>(frames) * 4);
  solveLeastSquares(s.data(), n, 4, pr.b, frames, x.data());
  for (int j = 0; j < frames; ++j)
    for (int b = 0; b < 4; ++b) xt[static_cast<size_t>(b) * frames + j] = x[static_cast<size_t>(j) * 4 + b];
  double y[8];  // 2 x 4 column-major: y[2b + a] = C(b, a) = c[4a + b]
  solveLeastSquares(t.data(), frames, 2, xt.data(), 4, y);
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 4; ++b) c[4 * a + b] = y[2 * b + a];
  // The SSE of exactly these coefficients: fitted(i, j) = sum_b kb(j) S(i, b),
  // kb(j) = sum_a c[4a+b] T(j, a) (the decoder's evaluation order, spec §12.8).
  double sse = 0.0;
  for (int j = 0; j < frames; ++j) {
    double kb[4];
    for (int b = 0; b < 4; ++b) kb[b] = c[b] * t[j] + c[4 + b] * t[static_cast<size_t>(frames) + j];
    for (int i = 0; i < n; ++i) {
      double w = 0.0;
      for (int b = 0; b < 4; ++b) w += kb[b] * s[static_cast<size_t>(b) * n + i];
      const double d = w - pr.b[static_cast<size_t>(j) * n + i];
      sse += d * d;
    }
  }
  return sse;
}

void setProblem(Problem* pr, const double* u, int n, const double* tau, int frames, const double* samples) {
  pr->u = u;
  pr->tau = tau;
  pr->b = samples;
  pr->n = n;
  pr->frames = frames;
  pr->b_norm2 = 0.0;
  for (size_t i = 0; i < static_cast<size_t>(n) * frames; ++i) pr->b_norm2 += samples[i] * samples[i];
}

// Fills the design matrix of blocks (rows n*F, 8 columns per block) into out.
void fillDesign(const double* u, int n, const double* tau, int frames, const TermSpec* terms, int count,
                double* out) {
  const size_t rows = static_cast<size_t>(n) * frames;
  std::vector<double> s(static_cast<size_t>(n) * 4), t(static_cast<size_t>(frames) * 2);
  for (int q = 0; q < count; ++q) {
    fillSpace(terms[q].space, terms[q].k, u, n, s.data());
    fillTime(terms[q].time, terms[q].m, tau, frames, t.data());
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 4; ++b) {
        double* col = out + (static_cast<size_t>(8) * q + 4 * a + b) * rows;
        for (int j = 0; j < frames; ++j)
          for (int i = 0; i < n; ++i)
            col[static_cast<size_t>(j) * n + i] = t[static_cast<size_t>(a) * frames + j] * s[static_cast<size_t>(b) * n + i];
      }
  }
}

}  // namespace

double logGridValue(double lo, double hi, int count, int i) {
  if (count <= 1 || !(hi > lo)) return std::sqrt(lo * hi);
  if (i <= 0) return lo;
  if (i >= count - 1) return hi;
  return lo * std::pow(hi / lo, static_cast<double>(i) / (count - 1));
}

AxisFit fitAxis(const double* u, int n, const double* tau, int frames, const double* samples,
                const FitOptions& options) {
  AxisFit best;
  if (n <= 0 || frames <= 0) return best;
  Workspace& ws = workspace();
  Problem& pr = ws.problem;
  setProblem(&pr, u, n, tau, frames, samples);
  // The caches are keyed by (kind, K) / (kind, M) only: states of an earlier call hold
  // other data (P) and must never be reused.
  for (int i = 0; i < 2; ++i) {
    ws.space_cache.slot[i].k = -1.0;
    ws.time_cache.slot[i].m = -1.0;
  }
  const Bounds2 box = logBounds(options);
  const int grid = gridCount(options);
  const double m_lo = box.lo_value[0], m_hi = box.hi_value[0];
  const double k_lo = box.lo_value[1], k_hi = box.hi_value[1];

  int mask = options.forms_mask & 0xF;
  if (mask == 0) mask = 0xF;
  bool need_space[kSpaceKindCount] = {false, false, false};
  bool need_time[kTimeKindCount] = {false, false, false, false};
  for (int form = 1; form <= 4; ++form)
    if (mask & (1 << (form - 1))) {
      need_space[static_cast<int>(formSpaceKind(form))] = true;
      need_time[static_cast<int>(formTimeKind(form))] = true;
    }
  for (int s = 0; s < kSpaceKindCount; ++s) {
    if (!need_space[s]) continue;
    ws.space_grid[s].resize(grid);
    for (int g = 0; g < grid; ++g)
      pr.computeSpace(static_cast<SpaceKind>(s), logGridValue(k_lo, k_hi, grid, g), &ws.space_grid[s][g]);
  }
  for (int t = 0; t < kTimeKindCount; ++t) {
    if (!need_time[t]) continue;
    ws.time_grid[t].resize(grid);
    for (int g = 0; g < grid; ++g)
      pr.computeTime(static_cast<TimeKind>(t), logGridValue(m_lo, m_hi, grid, g), &ws.time_grid[t][g]);
  }

  // Coarse grid: the best cell of each allowed form. Scan order (M outer, ascending)
  // plus strict improvement by more than the tie tolerance implements "prefer smaller M".
  const double tie = kTieTolerance * pr.b_norm2;
  Candidate per_form[4];
  int candidate_count = 0;
  for (int form = 1; form <= 4; ++form) {
    if (!(mask & (1 << (form - 1)))) continue;
    const auto& sg = ws.space_grid[static_cast<int>(formSpaceKind(form))];
    const auto& tg = ws.time_grid[static_cast<int>(formTimeKind(form))];
    Candidate c;
    c.form = form;
    for (int im = 0; im < grid; ++im)
      for (int ik = 0; ik < grid; ++ik) {
        const double v = pr.gridValue(sg[ik], tg[im]);
        if (v < c.value - tie) {
          c.value = v;
          c.m = tg[im].m;
          c.k = sg[ik].k;
        }
      }
    per_form[candidate_count++] = c;
  }
  orderCandidates(per_form, candidate_count, tie);

  Candidate chosen = per_form[0];
  const int starts = std::min(std::max(options.refine_starts, 0), candidate_count);
  if (options.refine_iterations > 0 && starts > 0) {
    // Refined values are exact residual norms; compare them among themselves.
    chosen.value = std::numeric_limits<double>::infinity();
    for (int s = 0; s < starts; ++s) {
      Candidate c = per_form[s];
      KronResidual residual(&pr, formTimeKind(c.form), formSpaceKind(c.form), &ws.space_cache, &ws.time_cache);
      c.value = refineLm(residual, n * frames, pr.b_norm2, box, options.refine_iterations, &ws.lm_work, &c.m, &c.k);
      if (c.value < chosen.value - tie) chosen = c;
    }
  }

  best.form = chosen.form;
  best.m = chosen.m;
  best.k = chosen.k;
  best.sse = kronCoefficients(pr, best.form, best.m, best.k, best.c);
  return best;
}

double evalAxisFit(const AxisFit& fit, double u, double tau) {
  double t[2], s[4];
  timeFunctions(formTimeKind(fit.form), fit.m, tau, t);
  spaceFunctions(formSpaceKind(fit.form), fit.k, u, s);
  double w = 0.0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 4; ++b) w += fit.c[4 * a + b] * t[a] * s[b];
  return w;
}

double fitTerms(const double* u, int n, const double* tau, int frames, const double* samples,
                const TermSpec* terms, int term_count, double* c) {
  const int rows = std::max(n, 0) * std::max(frames, 0);
  const int cols = 8 * std::max(term_count, 0);
  std::vector<double> design(static_cast<size_t>(rows) * cols);
  if (rows > 0 && cols > 0) fillDesign(u, n, tau, frames, terms, term_count, design.data());
  return solveLeastSquares(design.data(), rows, cols, samples, 1, c);
}

}  // namespace pdeanim
