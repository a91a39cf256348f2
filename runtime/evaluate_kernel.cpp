// The Evaluator's per-point kernel (spec §12.3, §12.6, §12.8): the factors of each knot
// group and chain at tau, the positions of every point, the motion frames applied, normals.
#include "runtime/evaluate_internal.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <string>
#include <thread>

#include "runtime/basis.h"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__linux__)
#define PDEANIM_EVAL_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define PDEANIM_EVAL_CLONES
#endif

namespace pdeanim {

using namespace evaluate_detail;

// What evaluate() needs of a knot group at one tau (spec 12.6, 12.6.1): the piece p
// (1..K) holding tau, its Hermite functions and the knot differences of its slopes.
struct EvaluatorCore::GroupPiece {
  uint32_t p = 1;
  double h[4] = {};  // h00(s), h10(s), h01(s), h11(s)
  double ratio = 1;  // p > 1: (k_p - k_{p-1}) / (k_{p-1} - k_{p-2})
  double dE = 1, mE = 1;  // Value chains: E_{4+b} = (V_hi - V_{p-1}) / dE * mE
  double dA = 1, mA = 1;  // p > 1: (V_p - V_{p-2}) / dA * mA (piece p-1's end slope); p = 1: k_1 - k_0
  double dC = 1;          // ValueCont, p = 1: 1 - k'_{K'-1}
  double start_ratio = 1; // the group's start_ratio (continued chains)
  uint32_t up = 1;        // p + 1, or K for the last piece (Value chains' next value)
  uint32_t r = 1, ru = 1; // p and up as row indices into the rows held (p - first, up - first)
};

namespace {

// Piece p of a group at tau. knots: the group's held knots (k_i at i - 1 - shift); first:
// the first row held (the rows' indices are relative to it).
template <typename Knots>
inline void groupPiece(const Knots& knots, uint32_t shift, uint32_t first, uint32_t K, uint32_t p, double tau,
                       float prev_lo, double start_ratio, EvaluatorCore::GroupPiece* g) {
  auto k = [&knots, shift](uint32_t i) { return knotAt(knots, i, shift); };
  g->p = p;
  g->start_ratio = start_ratio;
  const double hi = k(p), lo = k(p - 1);
  hermiteFunctions((tau - lo) / (hi - lo), g->h);  // spec 12.3
  const uint32_t up = p < K ? p + 1 : K;
  g->up = up;
  g->r = p - first;
  g->ru = up - first;
  g->dE = k(up) - k(p - 1);
  g->mE = k(p) - k(p - 1);
  if (p > 1) {
    const double lo_prev = k(p - 2);
    g->ratio = (hi - lo) / (lo - lo_prev);
    g->dA = k(p) - lo_prev;
    g->mA = k(p - 1) - lo_prev;
  } else {
    g->ratio = 1.0;
    g->dA = g->mA = k(1) - k(0);
  }
  g->dC = 1.0 - static_cast<double>(prev_lo);
}

}  // namespace

namespace {

// Value `col` of a chain's row at r, exactly: q 2^exp (scale = 2^exp; U8: (base + byte)
// 2^exp, the sum exact in int32; doubles: scale 1).
template <typename Q, bool kBase>
__attribute__((always_inline)) inline double rowValue(const Q* r, int col, const int32_t* base, double scale) {
  if constexpr (kBase)
    return static_cast<double>(base[col] + static_cast<int32_t>(r[col])) * scale;
  else
    return (void)base, r[col] * scale;
}

}  // namespace

// Spec 12.6.1 for a Value chain (knots k_0 = 0 < ... < k_K = 1, values V_0 .. V_K, the
// tau-slope D_i = (V_{i+1} - V_{i-1}) / (k_{i+1} - k_{i-1}) inside, one-sided at the ends;
// piece i ends with value V_i and s-slope D_i (k_i - k_{i-1}); the start of piece i > 1 is
// piece i-1's end, its slope rescaled; piece 1 starts with V_0 and s-slope D_0 (k_1 - k_0),
// or the continued previous end). Every expression is the one the resolved Hermite pieces
// of format 2.2's first evaluator used, so the results are bit-identical to resolving the
// chain first. The start slope is one expression (X - Y) / d * m * r with its operands
// selected, not branched on (tau is random): p > 1 (V_p - V_{p-2}) / dA * mA * ratio; p = 1
// and ValueStart (V_1 - V_0) / dA * mA * 1 (exact: the ratio is 1); ValueCont
// (V_0 - V'_{K'-1}) / dC * dC * start_ratio.
template <typename Q, bool kBase>
__attribute__((always_inline)) inline void EvaluatorCore::valuePiece(const ChainData& c, const GroupPiece& gp, const Q* q,
                                                                 const int32_t* base, double A[8], double E[8]) {
  const double scale = pow2(c.exp);  // 1 for doubles (exact either way)
  auto V = [scale, base](const Q* r, int col) { return rowValue<Q, kBase>(r, col, base, scale); };
  const uint32_t p = gp.p;
  const Q* v0 = q + 4 * static_cast<size_t>(gp.r - 1);  // V_{p-1}
  const Q* v1 = q + 4 * static_cast<size_t>(gp.r);      // V_p
  const Q* vu = q + 4 * static_cast<size_t>(gp.ru);     // V_{p+1}, or V_K
  const bool first = p == 1, cont_first = first && (c.flags & kCont);
  const Q* x = cont_first ? v0 : v1;
  const Q* y = first ? (cont_first ? q - 4 : v0) : v0 - 4;  // V_{p-2}, V_0 or V'_{K'-1}
  const double d = cont_first ? gp.dC : gp.dA;
  const double m = cont_first ? gp.dC : gp.mA;
  const double r = cont_first ? gp.start_ratio : gp.ratio;
  for (int b = 0; b < 4; ++b) {
    A[b] = V(v0, b);
    E[b] = V(v1, b);
    E[4 + b] = (V(vu, b) - A[b]) / gp.dE * gp.mE;
    A[4 + b] = (V(x, b) - V(y, b)) / d * m * r;
  }
}

template <typename Q, bool kBase>
__attribute__((always_inline)) inline void EvaluatorCore::valueFactors(const ChainData& c, const GroupPiece& gp, const Q* q,
                                                                   const int32_t* base, double k[4]) {
  double A[8], E[8];
  valuePiece<Q, kBase>(c, gp, q, base, A, E);
  for (int b = 0; b < 4; ++b) k[b] = 0.0 + (A[b] * gp.h[0] + A[4 + b] * gp.h[1] + E[b] * gp.h[2] + E[4 + b] * gp.h[3]);
}

// Spec 12.6 for a Hermite chain (its start, or piece p-1's end with its slopes rescaled,
// or a jump's stored start; its end), and valuePiece for a Value chain.
// (Inlined into evaluateCurves: a call per chain would pass A, E through memory.)
template <typename Q, bool kBase>
__attribute__((always_inline)) inline void EvaluatorCore::chainPiece(const SegmentData& seg, uint32_t ch,
                                                                 const GroupPiece& gp, const Q* q,
                                                                 const int32_t* base, double A[8], double E[8]) {
  const ChainData& c = seg.chains[ch];
  const double scale = pow2(c.exp);  // 1 for doubles (exact either way)
  auto V = [scale, base](const Q* r, int col) { return rowValue<Q, kBase>(r, col, base, scale); };
  if (c.flags & kValue) return valuePiece<Q, kBase>(c, gp, q, base, A, E);
  const uint32_t p = gp.p;
  const Q* e = q + 8 * static_cast<size_t>(gp.r);
  for (int j = 0; j < 8; ++j) E[j] = V(e, j);
  const double* js = (c.flags & kJumps) && p > 1 ? seg.jumpStart(ch, p) : nullptr;
  if (js) {  // 2.2: a jump at knot k_{p-1}: the stored start, as it is
    for (int j = 0; j < 8; ++j) A[j] = js[j];
  } else {
    const Q* s = e - 8;  // the start row (p = 1) or piece p-1's end
    const double ratio = p > 1 ? gp.ratio : seg.groups[c.group].start_ratio;
    const bool rescale = p > 1 || (c.flags & kCont);
    for (int b = 0; b < 4; ++b) {
      A[b] = V(s, b);
      A[4 + b] = rescale ? V(s, 4 + b) * ratio : V(s, 4 + b);
    }
  }
}

__attribute__((always_inline)) inline void EvaluatorCore::chainPiece(const SegmentData& seg, uint32_t ch,
                                                                 const GroupPiece& gp, double A[8], double E[8]) {
  const ChainData& c = seg.chains[ch];
  switch (c.width) {
    case Width::I16: return chainPiece<int16_t, false>(seg, ch, gp, seg.q16.data() + c.row, nullptr, A, E);
    case Width::I32: return chainPiece<int32_t, false>(seg, ch, gp, seg.q32.data() + c.row, nullptr, A, E);
    case Width::U8:
    case Width::U8S: {
      int32_t base[8];
      u8Bases(seg.q8, c, base);
      return chainPiece<uint8_t, true>(seg, ch, gp, seg.q8.data() + c.row, base, A, E);
    }
    case Width::F64: break;
  }
  chainPiece<double, false>(seg, ch, gp, seg.qd.data() + c.row, nullptr, A, E);
}

__attribute__((always_inline)) inline void EvaluatorCore::valueFactors(const SegmentData& seg, const ChainData& c,
                                                                   const GroupPiece& gp, double k[4]) {
  switch (c.width) {
    case Width::U8: {
      int32_t base[4];
      std::memcpy(base, seg.q8.data() + u8BasesAt(c), sizeof base);
      return valueFactors<uint8_t, true>(c, gp, seg.q8.data() + c.row, base, k);
    }
    case Width::U8S: {
      int16_t b16[4];
      std::memcpy(b16, seg.q8.data() + u8BasesAt(c), sizeof b16);
      const int32_t base[4] = {b16[0], b16[1], b16[2], b16[3]};
      return valueFactors<uint8_t, true>(c, gp, seg.q8.data() + c.row, base, k);
    }
    case Width::I16: return valueFactors<int16_t, false>(c, gp, seg.q16.data() + c.row, nullptr, k);
    case Width::I32: return valueFactors<int32_t, false>(c, gp, seg.q32.data() + c.row, nullptr, k);
    case Width::F64: break;
  }
  valueFactors<double, false>(c, gp, seg.qd.data() + c.row, nullptr, k);
}

// An upper bound on |kappa_b| over every b and every tau in [0, 1] (|T| <= 1, |h| <= 1),
// checked once per segment so that evaluate() needs no per-call test: the sum of the
// absolute coefficients of the extra terms plus, per chain, the largest such sum over
// its pieces (start, possibly rescaled, and end). False if above kMaxFactor or NaN.
bool EvaluatorCore::factorsBounded(const SegmentData& seg, uint32_t ca, uint32_t extra_begin, uint32_t extra_end) {
  double bound = 0.0;
  for (uint32_t i = extra_begin; i < extra_end; ++i)
    for (int j = 0; j < 8; ++j) bound += std::fabs(seg.extras[i].c[j]);
  for (uint32_t ch = seg.chainAt(ca); ch < seg.chains.size(); ++ch) {
    const ChainData& c = seg.chains[ch];
    const KnotGroup& g = seg.groups[c.group];
    const float* knots = seg.knots.data() + g.knot_begin;
    double worst = 0.0;
    for (uint32_t p = 1; p <= g.pieces; ++p) {
      GroupPiece gp;
      groupPiece(knots, 0, 0, g.pieces, p, knotAt(knots, p - 1), g.prev_lo, g.start_ratio, &gp);
      double A[8], E[8];
      chainPiece(seg, ch, gp, A, E);
      double piece = 0.0;
      for (int j = 0; j < 8; ++j) piece += std::fabs(E[j]);
      if (p > 1 && !((c.flags & kJumps) && seg.jumpStart(ch, p))) {
        for (int b = 0; b < 4; ++b) piece += std::fabs(A[b]) + std::fabs(A[4 + b]);
      } else {
        for (int j = 0; j < 8; ++j) piece += std::fabs(A[j]);
      }
      if (!(piece <= worst)) worst = piece;  // keeps NaN
    }
    bound += worst;
  }
  return bound <= kMaxFactor;  // false for NaN
}

namespace {

// Per-thread scratch of evaluate() (it is const and may run on many threads at once):
// allocated once per thread, not per call.
struct EvalScratch {
  std::vector<float> local;                       // 3 * max curve points: w per axis, axis-major
  std::vector<float> poly;                        // 9 * max curve points: S_1..S_3 of Poly blocks, per axis
  std::vector<float> offsets;                     // 3 * max curve points: a curve's narrow offsets as floats
  std::vector<PartTransform> transforms;          // motion parts at the current t
  std::vector<EvaluatorCore::GroupPiece> pieces;      // per knot group its piece at tau
};
EvalScratch& evalScratch() {
  thread_local EvalScratch scratch;
  return scratch;
}

}  // namespace

namespace {

// The positions of a curve's n points from their local positions (lx: x of every point,
// then y, then z): x = M l + o of each vertex's part (the same binary32 operations as
// applyMotion), or l itself without motion frames. One write per vertex.
// chain: the points' vertex indices; part: their motion parts (null without motion).
// ranged: only the vertices v in [v_lo, v_hi) are written (the same operations for them).
template <typename I>
__attribute__((always_inline)) inline void writePoints(uint32_t n, const I* chain, const float* lx, const uint16_t* part,
                                                       const PartTransform* transforms, float* positions, bool ranged,
                                                       uint32_t v_lo, uint32_t v_hi) {
  const float* ly = lx + n;
  const float* lz = ly + n;
  if (ranged) {
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t v = chain[i];
      if (v < v_lo || v >= v_hi) continue;
      float* p = positions + 3 * static_cast<size_t>(v);
      const float l0 = lx[i], l1 = ly[i], l2 = lz[i];
      if (part) {
        const PartTransform& x = transforms[part[i]];
        p[0] = x.m[0] * l0 + x.m[1] * l1 + x.m[2] * l2 + x.o[0];
        p[1] = x.m[3] * l0 + x.m[4] * l1 + x.m[5] * l2 + x.o[1];
        p[2] = x.m[6] * l0 + x.m[7] * l1 + x.m[8] * l2 + x.o[2];
      } else {
        p[0] = l0;
        p[1] = l1;
        p[2] = l2;
      }
    }
    return;
  }
  if (part) {
    for (uint32_t i = 0; i < n; ++i) {
      const PartTransform& x = transforms[part[i]];
      float* p = positions + 3 * static_cast<size_t>(chain[i]);
      const float l0 = lx[i], l1 = ly[i], l2 = lz[i];
      p[0] = x.m[0] * l0 + x.m[1] * l1 + x.m[2] * l2 + x.o[0];
      p[1] = x.m[3] * l0 + x.m[4] * l1 + x.m[5] * l2 + x.o[1];
      p[2] = x.m[6] * l0 + x.m[7] * l1 + x.m[8] * l2 + x.o[2];
    }
  } else {
    for (uint32_t i = 0; i < n; ++i) {
      float* p = positions + 3 * static_cast<size_t>(chain[i]);
      p[0] = lx[i];
      p[1] = ly[i];
      p[2] = lz[i];
    }
  }
}

}  // namespace

namespace {

// fusedPoints serves curves of fewer points than this: S_0 of a Poly block (1) and a
// missing offset (0) as arrays of that many.
constexpr uint32_t kFusedPoints = 8;
alignas(32) constexpr float kOnes[kFusedPoints] = {1, 1, 1, 1, 1, 1, 1, 1};
alignas(32) constexpr float kZeros[kFusedPoints] = {};

// The positions of a curve's n < kFusedPoints points in one pass: per point and axis
// l = o + (k_0 S_0 + k_1 S_1 + k_2 S_2 + k_3 S_3), then x = M l + o of its part (or l).
// The same binary32 operations as the per-axis passes and writePoints: a Poly block's
// S_0 is 1 there and k_0 * 1 = k_0 exactly; no offset is 0 there, and 0 + w is the sum
// the passes compute.
template <typename I>
__attribute__((always_inline)) inline void fusedPoints(uint32_t n, const I* chain, const float* const s[3][4],
                                                       const float* const o[3], const float k[3][4],
                                                       const uint16_t* part, const PartTransform* transforms,
                                                       float* positions) {
  for (uint32_t i = 0; i < n; ++i) {
    float l[3];
    for (int a = 0; a < 3; ++a)
      l[a] = o[a][i] + (k[a][0] * s[a][0][i] + k[a][1] * s[a][1][i] + k[a][2] * s[a][2][i] + k[a][3] * s[a][3][i]);
    float* p = positions + 3 * static_cast<size_t>(chain[i]);
    if (part) {
      const PartTransform& x = transforms[part[i]];
      p[0] = x.m[0] * l[0] + x.m[1] * l[1] + x.m[2] * l[2] + x.o[0];
      p[1] = x.m[3] * l[0] + x.m[4] * l[1] + x.m[5] * l[2] + x.o[1];
      p[2] = x.m[6] * l[0] + x.m[7] * l[1] + x.m[8] * l[2] + x.o[2];
    } else {
      p[0] = l[0];
      p[1] = l[1];
      p[2] = l[2];
    }
  }
}

template <typename U>
__attribute__((always_inline)) inline void polyFunctions(const U* __restrict uq, uint32_t n, double u_scale,
                                                         float* __restrict s) {
  for (uint32_t i = 0; i < n; ++i) {
    const double u = static_cast<double>(uq[i]) * u_scale;
    s[i] = static_cast<float>(u);
    s[n + i] = static_cast<float>(u * u);
    s[2 * static_cast<size_t>(n) + i] = static_cast<float>(u * u * u);
  }
}

}  // namespace

__attribute__((always_inline)) inline void EvaluatorCore::polyBlock(uint32_t block, uint32_t n, float* s) const {
  const uint32_t at = block_start_[block];
  if (!u16_.empty()) polyFunctions(u16_.data() + at, n, u_scale_, s);
  else polyFunctions(u32_.data() + at, n, u_scale_, s);
}

__attribute__((always_inline)) inline const float* EvaluatorCore::curveOffsets(const CurveData& cd, float* scratch) const {
  if (cd.offset_start == kNoOffsets) return nullptr;
  if (!(cd.offset_scale > 0.0f)) return offsets_.data() + cd.offset_start;
  const int16_t* q = off16_.data() + cd.offset_start;
  for (uint32_t i = 0; i < 3 * cd.count; ++i) scratch[i] = static_cast<float>(q[i]) * cd.offset_scale;
  return scratch;
}

// Compiled twice on x86-64: for AVX2 (the four factors' double arithmetic 4 lanes wide)
// and for the baseline, chosen at load time. The same IEEE operations either way (no FMA:
// the runtime is built with -ffp-contract=off), so the same bits.
PDEANIM_EVAL_CLONES
void EvaluatorCore::evaluateCurves(const SegmentData& seg, double tau, uint32_t curve_begin, uint32_t curve_end,
                               const PartTransform* transforms, float* positions, uint32_t v_lo,
                               uint32_t v_hi) const {
  const bool ranged = v_lo > 0 || v_hi < vertex_count_;
  const bool skip = ranged && !curve_span_.empty();  // curves without a vertex in the range
  EvalScratch& scratch = evalScratch();
  std::vector<float>& local = scratch.local;
  if (local.size() < 3 * static_cast<size_t>(max_curve_points_)) local.resize(3 * static_cast<size_t>(max_curve_points_));
  if (scratch.poly.size() < 9 * static_cast<size_t>(max_curve_points_)) scratch.poly.resize(9 * static_cast<size_t>(max_curve_points_));
  float* const poly = scratch.poly.data();
  if (scratch.offsets.size() < 3 * static_cast<size_t>(max_curve_points_)) scratch.offsets.resize(3 * static_cast<size_t>(max_curve_points_));
  float* const offs = scratch.offsets.data();
  const uint16_t* point_part = transforms ? point_part_.data() : nullptr;
  // First every knot group's piece and Hermite functions (once for all the chains of a
  // curve that share their knots), each chain's rows prefetched; then the curves.
  // The piece loads at scattered addresses are the largest cost of an evaluation
  // whose segment exceeds the caches, hence the prefetch.
  const uint32_t group_begin = seg.groupAt(curve_begin), group_end = seg.groupAt(curve_end);
  std::vector<GroupPiece>& pieces = scratch.pieces;
  if (pieces.size() < group_end - group_begin) pieces.resize(group_end - group_begin);
  // A range skips the curves without a vertex in it; in a regular segment (group c and
  // chains 3c..3c+2 are curve c's) their pieces and prefetches too.
  auto outside = [&](uint32_t c) { return curve_span_[2 * c + 1] < v_lo || curve_span_[2 * c] >= v_hi; };
  const bool skip_groups = skip && seg.regular;
  // Chain ch's rows at its group's piece, for the cache (two lines: a Value piece reads up
  // to 4 rows, a Hermite piece 2).
  auto prefetchRows = [&seg](const ChainData& c, const GroupPiece& gp) {
    const uint32_t n = (c.flags & kValue) ? 4 : 8;
    const size_t first = c.row + static_cast<size_t>(n) * (gp.r - 1) - ((c.flags & kValue) && gp.p > 1 ? 4 : 0);
    const char* at = c.width == Width::I16   ? reinterpret_cast<const char*>(seg.q16.data() + first)
                     : c.width == Width::I32 ? reinterpret_cast<const char*>(seg.q32.data() + first)
                     : c.width >= Width::U8  ? reinterpret_cast<const char*>(seg.q8.data() + first)
                                             : reinterpret_cast<const char*>(seg.qd.data() + first);
    __builtin_prefetch(at);
    __builtin_prefetch(at + (c.width >= Width::U8 ? 15 : c.width == Width::I16 ? 31 : 63));
  };
  const bool packed = seg.knotsPacked();
  // Packed knots: the number of the segment's knot values <= tau, once (none for a NaN
  // tau, as findPiece's compares).
  const uint32_t below =
      packed ? static_cast<uint32_t>(std::partition_point(seg.knot_values.begin(), seg.knot_values.end(),
                                                          [tau](float k) { return static_cast<double>(k) <= tau; }) -
                                     seg.knot_values.begin())
             : 0u;
  for (uint32_t g = group_begin; g < group_end; ++g) {
    if (skip_groups && outside(g)) continue;
    const KnotGroup& kg = seg.groups[g];
    const uint32_t shift = kg.shift();  // a window searches its pieces lo..hi (all unless windowed)
    GroupPiece& gp = pieces[g - group_begin];
    if (packed) {
      const PackedKnotRef knots{seg.knot_idx.data() + kg.knot_begin, seg.knot_values.data()};
      const uint32_t p = (kg.lo - 1u) + findPiecePacked(knots.idx + (kg.lo - 1u - shift), kg.hi - kg.lo + 1u, below);
      groupPiece(knots, shift, kg.first, kg.pieces, p, tau, kg.prev_lo, kg.start_ratio, &gp);
    } else {
      const float* knots = seg.knots.data() + kg.knot_begin;
      const uint32_t p = (kg.lo - 1u) + findPiece(knots + (kg.lo - 1u - shift), kg.hi - kg.lo + 1u, tau);
      groupPiece(knots, shift, kg.first, kg.pieces, p, tau, kg.prev_lo, kg.start_ratio, &gp);
    }
    if (seg.regular)  // group g is curve g's, its chains 3g .. 3g+2: prefetched while the next groups are found
      for (uint32_t ch = 3 * g; ch < 3 * g + 3; ++ch) prefetchRows(seg.chains[ch], gp);
  }
  const GroupPiece* gps = pieces.data() - group_begin;
  if (!seg.regular)
    for (uint32_t ch = seg.chainAt(3 * curve_begin); ch < seg.chainAt(3 * curve_end); ++ch)
      prefetchRows(seg.chains[ch], gps[seg.chains[ch].group]);
  const bool any_extras = !seg.extra_off.empty();
  for (uint32_t c = curve_begin; c < curve_end; ++c) {
    if (skip && outside(c)) continue;
    const CurveData& cd = curves_[c];
    const uint32_t n = cd.count;
    const uint16_t* part = point_part ? point_part + cd.first_point : nullptr;
    // Most curves (every curve of the reference encoder's files): one basis and one Value
    // chain per axis, no other terms. Their factors come from valueFactors (no branch on
    // the piece); the same float operations as the general path below (w = offset +
    // (k_0 S_0 + k_1 S_1 + k_2 S_2 + k_3 S_3), or k_0 + ... for Poly), without its loops
    // over bases and chains.
    const uint32_t ch0 = seg.chainAt(3 * c);
    if (cd.basis_offset[3] - cd.basis_offset[0] == 3 && seg.chainAt(3 * c + 3) - ch0 == 3 &&
        seg.chainAt(3 * c + 1) == ch0 + 1 && seg.chainAt(3 * c + 2) == ch0 + 2 &&
        (seg.chains[ch0].flags & seg.chains[ch0 + 1].flags & seg.chains[ch0 + 2].flags & kValue) &&
        (!any_extras || seg.extra_off[3 * c] == seg.extra_off[3 * c + 3])) {
      float k[3][4];
      const float* s[3][4];
      for (uint32_t a = 0; a < 3; ++a) {
        const ChainData& chain_data = seg.chains[ch0 + a];
        double kd[4];
        valueFactors(seg, chain_data, gps[chain_data.group], kd);
        for (int b = 0; b < 4; ++b) k[a][b] = static_cast<float>(kd[b]);
        const uint32_t block = cd.basis_offset[a];
        if (block_s0_[block]) {
          s[a][0] = s_.data() + block_start_[block];
        } else {  // Poly: S_1..S_3 from u, once for the axes that share the block
          s[a][0] = nullptr;
          uint32_t same = a;
          for (uint32_t a2 = 0; a2 < a && same == a; ++a2)
            if (!block_s0_[cd.basis_offset[a2]] && block_start_[cd.basis_offset[a2]] == block_start_[block]) same = a2;
          if (same == a) polyBlock(block, n, poly + 3 * static_cast<size_t>(a) * n);
          s[a][1] = same == a ? poly + 3 * static_cast<size_t>(a) * n : s[same][1];
        }
        if (s[a][0]) s[a][1] = s[a][0] + n;
        s[a][2] = s[a][1] + n;
        s[a][3] = s[a][2] + n;
      }
      const float* off = curveOffsets(cd, offs);
      // Curves too short for the per-axis passes below to vectorise: the three axes and
      // the write in one pass (fusedPoints).
      if (n < kFusedPoints && !ranged) {
        const float* o[3];
        for (uint32_t a = 0; a < 3; ++a) {
          o[a] = off ? off + static_cast<size_t>(a) * n : kZeros;
          if (!s[a][0]) s[a][0] = kOnes;
        }
        if (!chain16_.empty()) fusedPoints(n, chain16_.data() + cd.first_point, s, o, k, part, transforms, positions);
        else fusedPoints(n, chain32_.data() + cd.first_point, s, o, k, part, transforms, positions);
        continue;
      }
      // Per axis l = offset (or 0) + w over the curve's contiguous arrays (vectorised),
      // then one write per vertex, rather than one pass over the points that does both
      // (research/README.md, "Evaluator speed").
      float* lx = local.data();
      for (uint32_t a = 0; a < 3; ++a) {
        float* __restrict out = lx + static_cast<size_t>(a) * n;
        const float* __restrict o = off ? off + static_cast<size_t>(a) * n : nullptr;
        const float* __restrict s0 = s[a][0];
        const float* __restrict s1 = s[a][1];
        const float* __restrict s2 = s[a][2];
        const float* __restrict s3 = s[a][3];
        const float k0 = k[a][0], k1 = k[a][1], k2 = k[a][2], k3 = k[a][3];
        if (o && s0) {
          for (uint32_t i = 0; i < n; ++i) out[i] = o[i] + (k0 * s0[i] + k1 * s1[i] + k2 * s2[i] + k3 * s3[i]);
        } else if (o) {
          for (uint32_t i = 0; i < n; ++i) out[i] = o[i] + (k0 + k1 * s1[i] + k2 * s2[i] + k3 * s3[i]);
        } else if (s0) {
          for (uint32_t i = 0; i < n; ++i) out[i] = 0.0f + (k0 * s0[i] + k1 * s1[i] + k2 * s2[i] + k3 * s3[i]);
        } else {
          for (uint32_t i = 0; i < n; ++i) out[i] = 0.0f + (k0 + k1 * s1[i] + k2 * s2[i] + k3 * s3[i]);
        }
      }
      if (!chain16_.empty()) writePoints(n, chain16_.data() + cd.first_point, lx, part, transforms, positions, ranged, v_lo, v_hi);
      else writePoints(n, chain32_.data() + cd.first_point, lx, part, transforms, positions, ranged, v_lo, v_hi);
      continue;
    }
    const float* curve_off = curveOffsets(cd, offs);
    for (uint32_t a = 0; a < 3; ++a) {
      const uint32_t ca = 3 * c + a;
      const uint32_t nb = cd.basis_offset[a + 1] - cd.basis_offset[a];
      double kd[kMaxBasesPerAxis][4];
      for (uint32_t beta = 0; beta < nb; ++beta) kd[beta][0] = kd[beta][1] = kd[beta][2] = kd[beta][3] = 0.0;
      for (uint32_t ch = seg.chainAt(ca); ch < seg.chainAt(ca + 1); ++ch) {
        const ChainData& chain_data = seg.chains[ch];
        const GroupPiece& gp = gps[chain_data.group];
        double A[8], E[8];
        chainPiece(seg, ch, gp, A, E);
        for (int b = 0; b < 4; ++b)
          kd[chain_data.basis][b] += A[b] * gp.h[0] + A[4 + b] * gp.h[1] + E[b] * gp.h[2] + E[4 + b] * gp.h[3];
      }
      if (any_extras)
        for (uint32_t i = seg.extra_off[ca]; i < seg.extra_off[ca + 1]; ++i) {
          const Resolved& r = seg.extras[i];
          double T[2];
          timeFunctions(r.time, r.m, tau, T);
          for (int b = 0; b < 4; ++b) kd[r.basis][b] += r.c[b] * T[0] + r.c[4 + b] * T[1];
        }
      float* __restrict out = local.data() + static_cast<size_t>(a) * n;
      if (curve_off) {
        const float* off = curve_off + static_cast<size_t>(a) * n;
        for (uint32_t i = 0; i < n; ++i) out[i] = off[i];
      } else {
        for (uint32_t i = 0; i < n; ++i) out[i] = 0.0f;
      }
      for (uint32_t beta = 0; beta < nb; ++beta) {
        const uint32_t block = cd.basis_offset[a] + beta;
        const float k0 = static_cast<float>(kd[beta][0]), k1 = static_cast<float>(kd[beta][1]);
        const float k2 = static_cast<float>(kd[beta][2]), k3 = static_cast<float>(kd[beta][3]);
        if (block_s0_[block]) {
          const float* __restrict s = s_.data() + block_start_[block];
          const float* __restrict s0 = s;
          const float* __restrict s1 = s + n;
          const float* __restrict s2 = s + 2 * n;
          const float* __restrict s3 = s + 3 * n;
          for (uint32_t i = 0; i < n; ++i) out[i] += k0 * s0[i] + k1 * s1[i] + k2 * s2[i] + k3 * s3[i];
        } else {  // Poly: S_0 = 1, and k0 * 1 = k0 exactly
          polyBlock(block, n, poly);
          const float* __restrict s1 = poly;
          const float* __restrict s2 = poly + n;
          const float* __restrict s3 = poly + 2 * n;
          for (uint32_t i = 0; i < n; ++i) out[i] += k0 + k1 * s1[i] + k2 * s2[i] + k3 * s3[i];
        }
      }
    }
    if (!chain16_.empty()) writePoints(n, chain16_.data() + cd.first_point, local.data(), part, transforms, positions, ranged, v_lo, v_hi);
    else writePoints(n, chain32_.data() + cd.first_point, local.data(), part, transforms, positions, ranged, v_lo, v_hi);
  }
}

void EvaluatorCore::evaluateAllCurves(const SegmentData& seg, double tau, const PartTransform* transforms,
                                  float* positions) const {
  // Threads are started per call (no pool): worth it only for large meshes.
  const uint32_t threads = std::min<uint32_t>(options_.threads, std::max<uint32_t>(1, curve_count_ / 4096));
  if (threads <= 1) {
    evaluateCurves(seg, tau, 0, curve_count_, transforms, positions);
    return;
  }
  std::vector<std::thread> pool;
  for (uint32_t k = 0; k < threads; ++k) {
    const uint32_t b = static_cast<uint32_t>(static_cast<uint64_t>(curve_count_) * k / threads);
    const uint32_t e = static_cast<uint32_t>(static_cast<uint64_t>(curve_count_) * (k + 1) / threads);
    pool.emplace_back([this, &seg, tau, b, e, transforms, positions] { evaluateCurves(seg, tau, b, e, transforms, positions); });
  }
  for (std::thread& t : pool) t.join();
}

Status EvaluatorCore::evaluateSegment(uint32_t segment, double tau, float* positions) const {
  if (segment >= segment_count_ || !segments_[segment].loaded)
    return Status(ErrorCode::NotAvailable, "segment " + std::to_string(segment) + " is not loaded");
  if (!positions) return Status(ErrorCode::InvalidArgument, "null output buffer");
  const SegmentData& seg = segments_[segment];
  if (seg.grid) {
    const double t = seg.t0 + tau * (seg.t1 - seg.t0);
    if (!gridFramesHeld(seg, t)) return Status(ErrorCode::NotAvailable, "the grid frames at tau are not decoded (prepareGrid)");
    evaluateGrid(seg, t, positions);
    return Status();
  }
  if (!seg.holdsTau(tau))
    return Status(ErrorCode::NotAvailable, "tau is outside the segment's window (windowSegment)");
  evaluateAllCurves(seg, tau, nullptr, positions);
  return Status();
}

// The parts' transforms at t (spec §12.11), in this thread's scratch.
Status EvaluatorCore::partTransformsAt(double t, const PartTransform** out) const {
  if (!motionKnotsCover(t))
    return Status(ErrorCode::NotAvailable, "the motion knots around t = " + std::to_string(t) + " are not held (setMotionKnots)");
  std::vector<PartTransform>& transforms = evalScratch().transforms;
  if (!rot_.empty())
    motionAt(motion_, rot_, trans_, t_start_, fps_, t, &transforms);
  else
    motionAt(motion_, t_start_, fps_, t, &transforms);
  *out = transforms.data();
  return Status();
}

Status EvaluatorCore::evaluate(double t, float* positions, float* normals) const {
  if (std::isfinite(t)) t = policyTime(t);
  const int s = segmentForPolicyTime(t);
  if (s < 0) return Status(ErrorCode::NotAvailable, "no loaded segment holds t = " + std::to_string(t));
  if (!positions) return Status(ErrorCode::InvalidArgument, "null output buffer");
  if (normals && !has_triangles_)
    return Status(ErrorCode::NotAvailable, "normals need the triangles, which this Evaluator was built without (setTriangles)");
  const SegmentData& seg = segments_[s];
  const double tau = segmentTau(seg, t);
  if (!seg.holdsTau(tau))
    return Status(ErrorCode::NotAvailable, "t = " + std::to_string(t) + " is outside the segment's window (windowSegment)");
  if (seg.grid) {
    const double tg = seg.t0 + tau * (seg.t1 - seg.t0);
    if (!gridFramesHeld(seg, tg))
      return Status(ErrorCode::NotAvailable, "the grid frames around t = " + std::to_string(t) + " are not decoded (prepareGrid)");
    evaluateGrid(seg, tg, positions);
  } else if (!motion_.empty()) {
    const PartTransform* transforms = nullptr;
    PDEANIM_RETURN_IF_ERROR(partTransformsAt(t, &transforms));
    evaluateAllCurves(seg, tau, transforms, positions);
  } else {
    evaluateAllCurves(seg, tau, nullptr, positions);
  }
  if (normals) computeNormals(positions, normals);
  return Status();
}

Status EvaluatorCore::evaluateRange(double t, uint32_t first, uint32_t count, float* positions) const {
  if (std::isfinite(t)) t = policyTime(t);
  const int s = segmentForPolicyTime(t);
  if (s < 0) return Status(ErrorCode::NotAvailable, "no loaded segment holds t = " + std::to_string(t));
  if (!positions) return Status(ErrorCode::InvalidArgument, "null output buffer");
  if (first > vertex_count_ || count > vertex_count_ - first)
    return Status(ErrorCode::InvalidArgument, "vertex range [" + std::to_string(first) + ", " + std::to_string(first) +
                                                  " + " + std::to_string(count) + ") is beyond the " +
                                                  std::to_string(vertex_count_) + " vertices");
  const SegmentData& seg = segments_[s];
  const double tau = segmentTau(seg, t);
  if (!seg.holdsTau(tau))
    return Status(ErrorCode::NotAvailable, "t = " + std::to_string(t) + " is outside the segment's window (windowSegment)");
  const uint32_t end = first + count;
  if (seg.grid) {
    const double tg = seg.t0 + tau * (seg.t1 - seg.t0);
    if (!gridFramesHeld(seg, tg))
      return Status(ErrorCode::NotAvailable, "the grid frames around t = " + std::to_string(t) + " are not decoded (prepareGrid)");
    if (count > 0) evaluateGrid(seg, tg, positions, 3 * static_cast<size_t>(first), 3 * static_cast<size_t>(end));
  } else if (!motion_.empty()) {
    const PartTransform* transforms = nullptr;
    PDEANIM_RETURN_IF_ERROR(partTransformsAt(t, &transforms));
    if (count > 0) evaluateCurves(seg, tau, 0, curve_count_, transforms, positions, first, end);
  } else if (count > 0) {
    evaluateCurves(seg, tau, 0, curve_count_, nullptr, positions, first, end);
  }
  return Status();
}

namespace {

template <typename I>
void addTriangleNormals(const I* tri, size_t count, const float* p, float* normals) {
  for (size_t i = 0; i + 2 < count; i += 3) {
    const uint32_t a = tri[i], b = tri[i + 1], c = tri[i + 2];
    const float e1[3] = {p[3 * b] - p[3 * a], p[3 * b + 1] - p[3 * a + 1], p[3 * b + 2] - p[3 * a + 2]};
    const float e2[3] = {p[3 * c] - p[3 * a], p[3 * c + 1] - p[3 * a + 1], p[3 * c + 2] - p[3 * a + 2]};
    const float n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    for (uint32_t v : {a, b, c})
      for (int k = 0; k < 3; ++k) normals[3 * v + k] += n[k];  // |n| = 2 area: area weighting
  }
}

}  // namespace

Status EvaluatorCore::normalsOf(const float* positions, float* normals) const {
  if (!has_triangles_)
    return Status(ErrorCode::NotAvailable, "normals need the triangles, which this Evaluator was built without (setTriangles)");
  computeNormals(positions, normals);
  return Status();
}

void EvaluatorCore::computeNormals(const float* p, float* normals) const {
  std::fill(normals, normals + 3 * static_cast<size_t>(vertex_count_), 0.0f);
  addTriangleNormals(tri16_.data(), tri16_.size(), p, normals);
  addTriangleNormals(tri32_.data(), tri32_.size(), p, normals);
  for (uint32_t v = 0; v < vertex_count_; ++v) {
    float* n = normals + 3 * static_cast<size_t>(v);
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (len > 0) {
      n[0] /= len; n[1] /= len; n[2] /= len;
    }
  }
}

}  // namespace pdeanim
