#include "codec/evaluate.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <thread>

#include "codec/basis.h"

namespace pdeanim {

namespace {

constexpr uint32_t kMaxBasesPerAxis = 8;  // note: also a decoder limit in the spec
constexpr uint32_t kMaxTermsPerAxis = 1024;  // as format Limits::max_terms_per_curve_axis

Status corrupt(const std::string& what) { return Status(ErrorCode::Corrupt, what); }

// Never a non-finite position (issue 9). |w| <= |offset| + sum over <= 8 bases of
// sum_b |kappa_b| |S_b| with |S_b| <= 1, so positions are finite in binary32 if every
// factor kappa is at most 2^100 for every tau (offsets are at most 2^64, the spec's
// value bound). Files within the spec's value bounds (|c| <= 2^64) stay far below that;
// only a hostile file gets there (Hermite slopes rescaled across extreme knot spacings,
// or values beyond the bounds handed to the Evaluator without the reader's checks).
constexpr double kMaxFactor = 1.2676506002282294e30;  // 2^100
constexpr double kMaxOffset = 1.8446744073709552e19;  // 2^64

}  // namespace

Status Evaluator::initCurves(const Header& header, const std::vector<Curve>& curves,
                             const std::vector<uint32_t>& triangles, const EvaluatorOptions& options) {
  *this = Evaluator();
  options_ = options;
  if (options_.threads == 0) options_.threads = 1;
  vertex_count_ = header.vertex_count;
  curve_count_ = static_cast<uint32_t>(curves.size());
  segment_count_ = header.segment_count;
  t_start_ = header.t_start;
  fps_ = header.fps;
  motion_ = Motion();
  t_end_ = header.t_end;
  if (curve_count_ != header.curve_count) return corrupt("curve count does not match the header");
  if (!(header.u_bits >= 1 && header.u_bits <= 24)) return corrupt("u_bits out of range");
  if (!std::isfinite(t_start_) || !std::isfinite(t_end_) || t_end_ < t_start_)
    return corrupt("bad time range");
  for (uint32_t v : triangles)
    if (v >= vertex_count_) return corrupt("triangle index out of range");
  triangles_ = triangles;

  const double u_scale = 1.0 / static_cast<double>((1u << header.u_bits) - 1u);
  std::vector<uint8_t> seen(vertex_count_, 0);
  curves_.resize(curve_count_);
  size_t total_floats = 0;
  uint32_t blocks = 0;
  for (uint32_t c = 0; c < curve_count_; ++c) {
    const Curve& curve = curves[c];
    const size_t n = curve.vertices.size();
    if (n == 0) return corrupt("curve " + std::to_string(c) + " is empty");
    const size_t expect_u = curve.param == ParamKind::Chord ? n : 3 * n;
    if (curve.uq.size() != expect_u) return corrupt("curve " + std::to_string(c) + " has a wrong u count");
    for (int a = 0; a < 3; ++a) {
      if (curve.bases[a].empty() || curve.bases[a].size() > kMaxBasesPerAxis)
        return corrupt("curve " + std::to_string(c) + " has a bad basis count");
      total_floats += 4 * n * curve.bases[a].size();
      blocks += static_cast<uint32_t>(curve.bases[a].size());
    }
  }
  chain_.reserve(vertex_count_);
  s_.resize(total_floats);
  block_start_.reserve(blocks + 1);
  size_t cursor = 0;
  uint32_t block = 0;
  for (uint32_t c = 0; c < curve_count_; ++c) {
    const Curve& curve = curves[c];
    const uint32_t n = static_cast<uint32_t>(curve.vertices.size());
    CurveData& cd = curves_[c];
    cd.first_point = static_cast<uint32_t>(chain_.size());
    cd.count = n;
    max_curve_points_ = std::max(max_curve_points_, n);
    for (uint32_t v : curve.vertices) {
      if (v >= vertex_count_ || seen[v]) return corrupt("curve " + std::to_string(c) + " repeats or exceeds a vertex");
      seen[v] = 1;
      chain_.push_back(v);
    }
    for (uint32_t a = 0; a < 3; ++a) {
      cd.basis_offset[a] = block;
      for (size_t beta = 0; beta < curve.bases[a].size(); ++beta) {
        const SpaceBasis& basis = curve.bases[a][beta];
        if (static_cast<uint8_t>(basis.kind) >= kSpaceKindCount || !std::isfinite(basis.k) || basis.k < 0)
          return corrupt("curve " + std::to_string(c) + " has a bad space basis");
        // With one u per point (Chord) an axis whose basis equals an earlier axis's has
        // the same S_b(u_n): the block is shared (about a third of the memory).
        bool shared = false;
        for (uint32_t a2 = 0; a2 < a && curve.param == ParamKind::Chord && !shared; ++a2)
          if (beta < curve.bases[a2].size() && curve.bases[a2][beta].kind == basis.kind &&
              std::memcmp(&curve.bases[a2][beta].k, &basis.k, sizeof basis.k) == 0) {
            block_start_.push_back(block_start_[cd.basis_offset[a2] + beta]);
            shared = true;
          }
        if (shared) {
          ++block;
          continue;
        }
        block_start_.push_back(static_cast<uint32_t>(cursor));
        for (uint32_t i = 0; i < n; ++i) {
          const uint32_t uq = curve.uq[curve.uIndex(a, i)];
          if (uq > (1u << header.u_bits) - 1u) return corrupt("u value out of range");
          double s[4];
          spaceFunctions(basis.kind, basis.k, uq * u_scale, s);
          for (int b = 0; b < 4; ++b) s_[cursor + b * n + i] = static_cast<float>(s[b]);
        }
        cursor += 4 * static_cast<size_t>(n);
        ++block;
      }
    }
    cd.basis_offset[3] = block;
    cd.offset_start = kNoOffsets;
    if (!curve.offsets.empty()) {
      if (curve.offsets.size() != 3 * static_cast<size_t>(n)) return corrupt("curve " + std::to_string(c) + " has a wrong offset count");
      cd.offset_start = static_cast<uint32_t>(offsets_.size());
      for (int32_t q : curve.offsets) {
        const double v = std::ldexp(static_cast<double>(q), curve.offset_exp);
        if (!(std::fabs(v) <= kMaxOffset))
          return corrupt("curve " + std::to_string(c) + " has an offset beyond the spec's value bound");
        offsets_.push_back(static_cast<float>(v));
      }
    }
  }
  block_start_.push_back(static_cast<uint32_t>(cursor));
  s_.resize(cursor);
  s_.shrink_to_fit();
  if (chain_.size() != vertex_count_) return corrupt("curves do not cover every vertex");
  segments_.resize(segment_count_);
  return Status();
}

Status Evaluator::setMotion(const Motion& motion) {
  if (!motion.empty()) {
    if (motion.vertex_part.size() != vertex_count_ || motion.pivot.size() != motion.part_count ||
        motion.rot_exp.size() != motion.part_count ||
        motion.rot.size() != 3ull * motion.part_count * motion.knot_count ||
        motion.trans.size() != motion.rot.size() || motion.knot_count == 0 || motion.knot_step == 0)
      return corrupt("motion frames do not match the vertices");
    for (uint32_t p : motion.vertex_part)
      if (p >= motion.part_count) return corrupt("a vertex's part is out of range");
  }
  motion_ = motion;
  return Status();
}

Status Evaluator::initStatic(const Encoded& e, const EvaluatorOptions& options) {
  PDEANIM_RETURN_IF_ERROR(initCurves(e.header, e.curves, e.triangles, options));
  return setMotion(e.motion);
}

Status Evaluator::init(const Encoded& encoded, const EvaluatorOptions& options) {
  PDEANIM_RETURN_IF_ERROR(initStatic(encoded, options));
  if (encoded.segments.size() != segment_count_) return corrupt("segment count does not match the header");
  for (const Segment& s : encoded.segments) PDEANIM_RETURN_IF_ERROR(addSegment(s));
  return Status();
}

Status Evaluator::resolveSegment(const Segment& segment, const SegmentData* previous, SegmentData* out) const {
  if (segment.grid) {
    const uint64_t frames = uint64_t(segment.frame_end) - segment.frame_begin + 1;
    if (segment.frame_end < segment.frame_begin || segment.grid_q.size() != frames * 3 * vertex_count_ ||
        !(segment.grid_step >= kGridMinStep && segment.grid_step <= kGridMaxStep))
      return corrupt("grid segment does not match the vertices");
    if (!std::isfinite(segment.t0) || !std::isfinite(segment.t1) || segment.t1 < segment.t0)
      return corrupt("segment has a bad time range");
    for (int32_t q : segment.grid_q)
      if (q > kGridMaxQ || q < -kGridMaxQ) return corrupt("a grid value exceeds 2^30 in magnitude");
    *out = SegmentData();
    out->t0 = segment.t0;
    out->t1 = segment.t1;
    out->grid = true;
    out->frame_begin = segment.frame_begin;
    out->frames = static_cast<uint32_t>(frames);
    out->grid_step = segment.grid_step;
    out->grid_q = segment.grid_q;
    out->loaded = true;
    return Status();
  }
  if (previous && previous->grid)
    for (const Term& t : segment.terms)
      if (t.time == TimeKind::HermiteCont || t.time == TimeKind::ValueCont) return corrupt("Cont term after a grid segment");
  if (segment.term_offsets.size() != 3 * static_cast<size_t>(curve_count_) + 1 || segment.term_offsets[0] != 0 ||
      segment.term_offsets.back() != segment.terms.size())
    return corrupt("segment term offsets do not match the curves");
  if (!std::isfinite(segment.t0) || !std::isfinite(segment.t1) || segment.t1 < segment.t0)
    return corrupt("segment has a bad time range");
  *out = SegmentData();
  out->t0 = segment.t0;
  out->t1 = segment.t1;
  out->axes.resize(3 * static_cast<size_t>(curve_count_));
  const double d = segment.t1 - segment.t0;
  const double d_prev = previous ? previous->t1 - previous->t0 : 0.0;
  for (uint32_t c = 0; c < curve_count_; ++c) {
    for (uint32_t a = 0; a < 3; ++a) {
      const uint32_t ca = 3 * c + a;
      const uint32_t begin = segment.term_offsets[ca], end = segment.term_offsets[ca + 1];
      if (end < begin || end - begin > kMaxTermsPerAxis) return corrupt("bad term count");
      const uint32_t nb = curves_[c].basis_offset[a + 1] - curves_[c].basis_offset[a];
      AxisData& ad = out->axes[ca];
      ad.chain_begin = static_cast<uint32_t>(out->chains.size());
      ad.extra_begin = static_cast<uint32_t>(out->extras.size());
      // Hermite terms form one chain per basis, in order: a start, then its ends.
      const Term* starts[kMaxBasesPerAxis] = {};
      std::vector<const Term*> ends[kMaxBasesPerAxis];  // knot = Term::m
      std::vector<const Term*> jumps[kMaxBasesPerAxis];  // per end: the HermiteJump before it, or null
      const Term* pending_jump[kMaxBasesPerAxis] = {};
      for (uint32_t i = begin; i < end; ++i) {
        const Term& t = segment.terms[i];
        if (t.basis >= nb) return corrupt("term basis index out of range");
        if (!timeKindDefined(static_cast<uint8_t>(t.time)) || !std::isfinite(t.m) || t.m < 0)
          return corrupt("bad term time kind or M");
        switch (t.time) {
          case TimeKind::HermiteStart:
          case TimeKind::HermiteCont:
          case TimeKind::ValueStart:
          case TimeKind::ValueCont:
            if (starts[t.basis]) return corrupt("two chain starts for one curve, axis and basis");
            starts[t.basis] = &t;
            break;
          case TimeKind::HermiteEnd:
          case TimeKind::ValueKnot: {
            if (!starts[t.basis]) return corrupt("chain knot term before its chain start");
            if (timeKindIsValue(starts[t.basis]->time) != timeKindIsValue(t.time))
              return corrupt("a chain mixes Hermite and Value terms");
            const float knot = ends[t.basis].empty() ? 0.0f : ends[t.basis].back()->m;
            if (!(t.m > knot) || t.m > 1.0f) return corrupt("Hermite knots not increasing in (0, 1]");
            ends[t.basis].push_back(&t);
            jumps[t.basis].push_back(pending_jump[t.basis]);
            pending_jump[t.basis] = nullptr;
            break;
          }
          case TimeKind::HermiteJump:
            if (ends[t.basis].empty() || pending_jump[t.basis])
              return corrupt("HermiteJump term not between two HermiteEnd terms of its chain");
            pending_jump[t.basis] = &t;
            break;
          default: {
            Resolved r;
            r.basis = t.basis;
            r.time = t.time;
            r.m = t.m;
            for (int j = 0; j < 8; ++j) r.c[j] = t.coef(j);
            out->extras.push_back(r);
            break;
          }
        }
      }
      ad.extra_end = static_cast<uint32_t>(out->extras.size());
      for (uint32_t basis = 0; basis < nb; ++basis) {
        if (!starts[basis]) continue;
        const std::vector<const Term*>& chain_ends = ends[basis];
        if (chain_ends.empty() || chain_ends.back()->m != 1.0f) return corrupt("Hermite chain does not end at knot 1");
        if (pending_jump[basis]) return corrupt("HermiteJump term not between two HermiteEnd terms of its chain");
        ChainData cd;
        cd.basis = static_cast<uint16_t>(basis);
        // The chain's first start: stored, or continued from the previous segment.
        const TimeKind start_kind = starts[basis]->time;
        cd.value = timeKindIsValue(start_kind);
        if (start_kind == TimeKind::HermiteStart) {
          for (int j = 0; j < 8; ++j) cd.start[j] = starts[basis]->coef(j);
        } else if (start_kind == TimeKind::ValueStart) {
          // cd.start is set by resolveValueChain
        } else {
          if (!previous) return Status(ErrorCode::NotAvailable, "HermiteCont term needs the previous segment");
          const AxisData& pa = previous->axes[ca];
          const ChainData* pc = nullptr;
          for (uint32_t k = pa.chain_begin; k < pa.chain_end; ++k)
            if (previous->chains[k].basis == basis) pc = &previous->chains[k];
          if (!pc || pc->value != cd.value) return corrupt("a Cont term without a chain of its kind in the previous segment");
          if (cd.value && !pc->last_stored)
            return corrupt("ValueCont after a chain whose last piece is not stored in its segment");
          const uint32_t last = pc->piece_end - 1;
          const double prev_len = (previous->knots[last] - previous->knotLo(*pc, last)) * d_prev;
          const double ratio = prev_len > 0 ? static_cast<double>(chain_ends[0]->m) * d / prev_len : 0.0;
          for (int b = 0; b < 4; ++b) {
            cd.start[b] = previous->endCoef(last, b);
            cd.start[4 + b] = previous->endCoef(last, 4 + b) * ratio;
          }
        }
        cd.piece_begin = static_cast<uint32_t>(out->knots.size());
        if (cd.value) {
          resolveValueChain(starts[basis], chain_ends, &cd, out);
        } else {
          for (size_t e = 0; e < chain_ends.size(); ++e) {
            const Term* t = chain_ends[e];
            if (const Term* jump = jumps[basis][e]) {  // this piece starts from the jump's coefficients
              out->jump_slot.resize(out->knots.size() + 1, 0);
              out->jump_slot.back() = static_cast<uint32_t>(out->jump_start.size() / 8 + 1);
              for (int j = 0; j < 8; ++j) out->jump_start.push_back(jump->coef(j));
            }
            out->knots.push_back(t->m);
            for (int j = 0; j < 8; ++j) out->coef.push_back(t->coef(j));
          }
        }
        cd.piece_end = static_cast<uint32_t>(out->knots.size());
        out->chains.push_back(cd);
        if (!out->jump_slot.empty()) out->jump_slot.resize(out->knots.size(), 0);
      }
      ad.chain_end = static_cast<uint32_t>(out->chains.size());
      if (!factorsBounded(*out, ad))
        return corrupt("curve " + std::to_string(c) + " axis " + std::to_string(a) +
                       ": the coefficients could give a position outside float32 range (not a valid file)");
    }
  }
  out->loaded = true;
  return Status();
}

// Spec 12.6: knots k_0 = 0 < k_1 < ... < k_K = 1 (binary64 of the float M), values
// V_0 (stored, or the continued start) .. V_K; the tau-slope D_i = (V_{i+1} - V_{i-1}) /
// (k_{i+1} - k_{i-1}) inside, one-sided at the ends (D_0 only after ValueStart). Piece i
// (on [k_{i-1}, k_i]) ends with value V_i and s-slope E_i = D_i * (k_i - k_{i-1}); the
// chain starts with V_0 and s-slope D_0 * (k_1 - k_0). From there the pieces are the
// Hermite chain's (the start of piece i > 1 is E_{i-1} rescaled, as evaluateCurves).
void Evaluator::resolveValueChain(const Term* start, const std::vector<const Term*>& knots, ChainData* cd,
                                  SegmentData* out) {
  const size_t K = knots.size();  // >= 1, checked by the caller
  std::vector<double> k(K + 1), v(4 * (K + 1));
  k[0] = 0.0;
  for (int b = 0; b < 4; ++b) v[b] = start->time == TimeKind::ValueStart ? start->coef(b) : cd->start[b];
  for (size_t i = 1; i <= K; ++i) {
    k[i] = static_cast<double>(knots[i - 1]->m);
    for (int b = 0; b < 4; ++b) v[4 * i + b] = knots[i - 1]->coef(b);
  }
  if (start->time == TimeKind::ValueStart)
    for (int b = 0; b < 4; ++b) {
      cd->start[b] = v[b];
      cd->start[4 + b] = (v[4 + b] - v[b]) / (k[1] - k[0]) * (k[1] - k[0]);
    }
  for (size_t i = 1; i <= K; ++i) {
    out->knots.push_back(knots[i - 1]->m);
    const size_t lo = i - 1, hi = i < K ? i + 1 : K;
    for (int b = 0; b < 4; ++b) out->coef.push_back(v[4 * i + b]);
    for (int b = 0; b < 4; ++b)
      out->coef.push_back((v[4 * hi + b] - v[4 * lo + b]) / (k[hi] - k[lo]) * (k[i] - k[i - 1]));
  }
  cd->last_stored = K >= 2 || start->time == TimeKind::ValueStart;
}

// An upper bound on |kappa_b| over every b and every tau in [0, 1] (|T| <= 1, |h| <= 1),
// checked once per segment so that evaluate() needs no per-call test: the sum of the
// absolute coefficients of the extra terms plus, per chain, the largest such sum over
// its pieces (start, possibly rescaled, and end). False if above kMaxFactor or NaN.
bool Evaluator::factorsBounded(const SegmentData& seg, const AxisData& ad) {
  double bound = 0.0;
  for (uint32_t i = ad.extra_begin; i < ad.extra_end; ++i)
    for (int j = 0; j < 8; ++j) bound += std::fabs(seg.extras[i].c[j]);
  for (uint32_t ch = ad.chain_begin; ch < ad.chain_end; ++ch) {
    const ChainData& c = seg.chains[ch];
    double worst = 0.0;
    for (uint32_t k = c.piece_begin; k < c.piece_end; ++k) {
      double piece = 0.0;
      for (int j = 0; j < 8; ++j) piece += std::fabs(seg.endCoef(k, j));
      if (k == c.piece_begin) {
        for (int j = 0; j < 8; ++j) piece += std::fabs(c.start[j]);
      } else if (const double* js = seg.jumpStart(k)) {
        for (int j = 0; j < 8; ++j) piece += std::fabs(js[j]);
      } else {
        const double hi = seg.knots[k], lo = seg.knotLo(c, k);
        const double ratio = (hi - lo) / (lo - seg.knotLo(c, k - 1));  // as evaluateCurves
        for (int b = 0; b < 4; ++b) piece += std::fabs(seg.endCoef(k - 1, b)) + std::fabs(seg.endCoef(k - 1, 4 + b) * ratio);
      }
      if (!(piece <= worst)) worst = piece;  // keeps NaN
    }
    bound += worst;
  }
  return bound <= kMaxFactor;  // false for NaN
}

Status Evaluator::addSegment(const Segment& segment) {
  if (added_ >= segment_count_) return corrupt("more segments than the header declares");
  const SegmentData* previous = added_ > 0 ? &segments_[added_ - 1] : nullptr;
  if (previous && segment.t0 != previous->t1) return corrupt("segments are not contiguous in time");
  PDEANIM_RETURN_IF_ERROR(resolveSegment(segment, previous, &segments_[added_]));
  ++added_;
  return Status();
}

Status Evaluator::setSegment(uint32_t index, const Segment& segment, const Segment* previous) {
  if (index >= segment_count_) return Status(ErrorCode::InvalidArgument, "segment index out of range");
  SegmentData prev;
  if (previous) {
    if (index == 0) return Status(ErrorCode::InvalidArgument, "segment 0 has no previous segment");
    // Only the previous segment's stored HermiteEnd terms are read (their values and
    // the last knot interval), so resolve it without its own predecessor.
    Segment stripped = *previous;
    for (Term& t : stripped.terms)
      if (t.time == TimeKind::HermiteCont) t.time = TimeKind::HermiteStart;  // q = 0: start unused
      else if (t.time == TimeKind::ValueCont) t.time = TimeKind::ValueStart;  // only read if its chain has 2+ knots
    PDEANIM_RETURN_IF_ERROR(resolveSegment(stripped, nullptr, &prev));
    // A stripped ValueCont chain with one knot has an unknown last piece (its start value
    // is in segment index-2): a ValueCont after it stays Corrupt, as with init().
    if (!prev.grid && previous->term_offsets.size() == prev.axes.size() + 1)
      for (size_t ca = 0; ca < prev.axes.size(); ++ca)
        for (uint32_t ch = prev.axes[ca].chain_begin; ch < prev.axes[ca].chain_end; ++ch) {
          ChainData& cd = prev.chains[ch];
          if (!cd.value || cd.piece_end - cd.piece_begin != 1) continue;
          for (uint32_t i = previous->term_offsets[ca]; i < previous->term_offsets[ca + 1]; ++i)
            if (previous->terms[i].time == TimeKind::ValueCont && previous->terms[i].basis == cd.basis)
              cd.last_stored = false;
        }
  }
  return resolveSegment(segment, previous ? &prev : nullptr, &segments_[index]);
}

double Evaluator::policyTime(double t) const {
  const double dur = t_end_ - t_start_;
  if (options_.policy == TimePolicy::Loop && dur > 0) {
    double x = std::fmod(t - t_start_, dur);
    if (x < 0) x += dur;
    t = t_start_ + x;
  }
  return std::min(std::max(t, t_start_), t_end_);
}

void Evaluator::dropSegment(uint32_t index) {
  if (index < segment_count_) segments_[index] = SegmentData();
}

int Evaluator::segmentForTime(double t) const {
  if (!std::isfinite(t)) return -1;
  return segmentForPolicyTime(policyTime(t));
}

int Evaluator::segmentForPolicyTime(double t) const {
  if (segment_count_ == 0 || !std::isfinite(t)) return -1;
  // Segment i holds [t0, t1); the last segment also holds its t1.
  for (uint32_t i = 0; i < segment_count_; ++i) {
    const SegmentData& s = segments_[i];
    if (!s.loaded) continue;
    const bool last = (i + 1 == segment_count_);
    if (t >= s.t0 && (t < s.t1 || (last && t <= s.t1) || (s.t1 == s.t0 && t == s.t0))) return static_cast<int>(i);
  }
  return -1;
}

void Evaluator::evaluateCurves(const SegmentData& seg, double tau, uint32_t curve_begin, uint32_t curve_end,
                               float* positions) const {
  std::vector<float> acc(max_curve_points_);
  // The piece of each chain holding tau: the first whose upper knot is above tau (the
  // last piece also holds tau = 1). Knots are contiguous per chain.
  auto findPiece = [&seg, tau](const ChainData& chain_data) {
    const float* first = seg.knots.data() + chain_data.piece_begin;
    const float* last = seg.knots.data() + chain_data.piece_end - 1;
    return chain_data.piece_begin + static_cast<uint32_t>(std::upper_bound(first, last, tau) - first);
  };
  // Pieces are read once per chain at scattered addresses: fetch a few curves ahead
  // (measured: the piece loads were the largest cost of an evaluation).
  constexpr uint32_t kLookahead = 8;
  auto prefetchCurve = [&](uint32_t c2) {
    for (uint32_t a = 0; a < 3; ++a) {
      const AxisData& ad = seg.axes[3 * c2 + a];
      for (uint32_t ch = ad.chain_begin; ch < ad.chain_end; ++ch) {
        const uint32_t k = findPiece(seg.chains[ch]);
        __builtin_prefetch(seg.coef.data() + 8 * static_cast<size_t>(k) - (k > 0 ? 8 : 0));  // pieces k-1, k
        __builtin_prefetch(seg.coef.data() + 8 * static_cast<size_t>(k) + 7);
      }
    }
  };
  for (uint32_t c = curve_begin; c < std::min(curve_end, curve_begin + kLookahead); ++c) prefetchCurve(c);
  for (uint32_t c = curve_begin; c < curve_end; ++c) {
    if (c + kLookahead < curve_end) prefetchCurve(c + kLookahead);
    const CurveData& cd = curves_[c];
    const uint32_t n = cd.count;
    const uint32_t* chain = chain_.data() + cd.first_point;
    for (uint32_t a = 0; a < 3; ++a) {
      const uint32_t ca = 3 * c + a;
      const uint32_t nb = cd.basis_offset[a + 1] - cd.basis_offset[a];
      double kd[kMaxBasesPerAxis][4];
      for (uint32_t beta = 0; beta < nb; ++beta) kd[beta][0] = kd[beta][1] = kd[beta][2] = kd[beta][3] = 0.0;
      const AxisData& ad = seg.axes[ca];
      for (uint32_t ch = ad.chain_begin; ch < ad.chain_end; ++ch) {
        const ChainData& chain_data = seg.chains[ch];
        const uint32_t k = findPiece(chain_data);
        const double hi = seg.knots[k], lo = seg.knotLo(chain_data, k);
        const double s = (tau - lo) / (hi - lo);
        // The four Hermite functions of spec §12.3 (inlined timeFunctions, same formulas
        // and operation order, so the results are bit-identical).
        const double r = 1.0 - s;
        const double hs[2] = {(1.0 + 2.0 * s) * r * r, s * r * r};
        const double he[2] = {s * s * (3.0 - 2.0 * s), s * s * (s - 1.0)};
        // The piece's start: the chain's start, a jump's stored start, or piece k-1's end with
        // its slope rescaled.
        double start[8];
        if (k == chain_data.piece_begin) {
          for (int j = 0; j < 8; ++j) start[j] = chain_data.start[j];
        } else if (const double* js = seg.jumpStart(k)) {  // 2.2: a jump at knot k-1
          for (int j = 0; j < 8; ++j) start[j] = js[j];
        } else {
          const double ratio = (hi - lo) / (lo - seg.knotLo(chain_data, k - 1));
          for (int b = 0; b < 4; ++b) {
            start[b] = seg.endCoef(k - 1, b);
            start[4 + b] = seg.endCoef(k - 1, 4 + b) * ratio;
          }
        }
        for (int b = 0; b < 4; ++b)
          kd[chain_data.basis][b] += start[b] * hs[0] + start[4 + b] * hs[1] + seg.endCoef(k, b) * he[0] +
                                     seg.endCoef(k, 4 + b) * he[1];
      }
      for (uint32_t i = ad.extra_begin; i < ad.extra_end; ++i) {
        const Resolved& r = seg.extras[i];
        double T[2];
        timeFunctions(r.time, r.m, tau, T);
        for (int b = 0; b < 4; ++b) kd[r.basis][b] += r.c[b] * T[0] + r.c[4 + b] * T[1];
      }
      float* out = acc.data();
      if (cd.offset_start != kNoOffsets) {
        const float* off = offsets_.data() + cd.offset_start + static_cast<size_t>(a) * n;
        for (uint32_t i = 0; i < n; ++i) out[i] = off[i];
      } else {
        for (uint32_t i = 0; i < n; ++i) out[i] = 0.0f;
      }
      for (uint32_t beta = 0; beta < nb; ++beta) {
        const float* s = s_.data() + block_start_[cd.basis_offset[a] + beta];
        const float k0 = static_cast<float>(kd[beta][0]), k1 = static_cast<float>(kd[beta][1]);
        const float k2 = static_cast<float>(kd[beta][2]), k3 = static_cast<float>(kd[beta][3]);
        const float* s0 = s;
        const float* s1 = s + n;
        const float* s2 = s + 2 * n;
        const float* s3 = s + 3 * n;
        for (uint32_t i = 0; i < n; ++i) out[i] += k0 * s0[i] + k1 * s1[i] + k2 * s2[i] + k3 * s3[i];
      }
      for (uint32_t i = 0; i < n; ++i) positions[3 * static_cast<size_t>(chain[i]) + a] = out[i];
    }
  }
}

Status Evaluator::evaluateSegment(uint32_t segment, double tau, float* positions) const {
  if (segment >= segment_count_ || !segments_[segment].loaded)
    return Status(ErrorCode::NotAvailable, "segment " + std::to_string(segment) + " is not loaded");
  if (!positions) return Status(ErrorCode::InvalidArgument, "null output buffer");
  const SegmentData& seg = segments_[segment];
  if (seg.grid) {
    evaluateGrid(seg, seg.t0 + tau * (seg.t1 - seg.t0), positions);
    return Status();
  }
  // Threads are started per call (no pool): worth it only for large meshes.
  const uint32_t threads = std::min<uint32_t>(options_.threads, std::max<uint32_t>(1, curve_count_ / 4096));
  if (threads <= 1) {
    evaluateCurves(seg, tau, 0, curve_count_, positions);
    return Status();
  }
  std::vector<std::thread> pool;
  for (uint32_t k = 0; k < threads; ++k) {
    const uint32_t b = static_cast<uint32_t>(static_cast<uint64_t>(curve_count_) * k / threads);
    const uint32_t e = static_cast<uint32_t>(static_cast<uint64_t>(curve_count_) * (k + 1) / threads);
    pool.emplace_back([this, &seg, tau, b, e, positions] { evaluateCurves(seg, tau, b, e, positions); });
  }
  for (std::thread& t : pool) t.join();
  return Status();
}

Status Evaluator::evaluate(double t, float* positions, float* normals) const {
  if (std::isfinite(t)) t = policyTime(t);
  const int s = segmentForPolicyTime(t);
  if (s < 0) return Status(ErrorCode::NotAvailable, "no loaded segment holds t = " + std::to_string(t));
  const SegmentData& seg = segments_[s];
  const double tau = seg.t1 > seg.t0 ? (t - seg.t0) / (seg.t1 - seg.t0) : 0.0;
  PDEANIM_RETURN_IF_ERROR(evaluateSegment(static_cast<uint32_t>(s), tau, positions));
  if (!motion_.empty() && !seg.grid) {
    std::vector<PartTransform> transforms;
    motionAt(motion_, t_start_, fps_, t, &transforms);
    applyMotion(motion_, transforms, positions);
  }
  if (normals) computeNormals(positions, normals);
  return Status();
}

void Evaluator::evaluateGrid(const SegmentData& seg, double t, float* positions) const {
  // Frame coordinate of t among the segment's frames (spec "Grid segments"), snapped to
  // a frame within 1e-9 so that source frame times are exact.
  double s = (t - t_start_) * fps_ - seg.frame_begin;
  const double last = static_cast<double>(seg.frames - 1);
  if (!(s > 0)) s = 0;
  if (s > last) s = last;
  const double r = std::nearbyint(s);
  if (std::fabs(s - r) < 1e-9) s = r;
  uint32_t k = static_cast<uint32_t>(s);
  if (k + 1 >= seg.frames) k = seg.frames > 1 ? seg.frames - 2 : 0;
  const double w = s - k;
  const size_t n = 3 * static_cast<size_t>(vertex_count_);
  const int32_t* a = seg.grid_q.data() + k * n;
  if (w == 0.0 || seg.frames == 1) {
    for (size_t i = 0; i < n; ++i) positions[i] = static_cast<float>(a[i] * seg.grid_step);
    return;
  }
  const int32_t* b = a + n;
  for (size_t i = 0; i < n; ++i)
    positions[i] = static_cast<float>((1.0 - w) * (a[i] * seg.grid_step) + w * (b[i] * seg.grid_step));
}

void Evaluator::computeNormals(const float* p, float* normals) const {
  std::fill(normals, normals + 3 * static_cast<size_t>(vertex_count_), 0.0f);
  for (size_t i = 0; i + 2 < triangles_.size(); i += 3) {
    const uint32_t a = triangles_[i], b = triangles_[i + 1], c = triangles_[i + 2];
    const float e1[3] = {p[3 * b] - p[3 * a], p[3 * b + 1] - p[3 * a + 1], p[3 * b + 2] - p[3 * a + 2]};
    const float e2[3] = {p[3 * c] - p[3 * a], p[3 * c + 1] - p[3 * a + 1], p[3 * c + 2] - p[3 * a + 2]};
    const float n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    for (uint32_t v : {a, b, c})
      for (int k = 0; k < 3; ++k) normals[3 * v + k] += n[k];  // |n| = 2 area: area weighting
  }
  for (uint32_t v = 0; v < vertex_count_; ++v) {
    float* n = normals + 3 * static_cast<size_t>(v);
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (len > 0) {
      n[0] /= len; n[1] /= len; n[2] /= len;
    }
  }
}

size_t Evaluator::memoryBytes() const {
  size_t bytes = s_.size() * sizeof(float) + chain_.size() * sizeof(uint32_t) +
                 block_start_.size() * sizeof(uint32_t) + curves_.size() * sizeof(CurveData) +
                 triangles_.size() * sizeof(uint32_t);
  bytes += offsets_.size() * sizeof(float);
  bytes += motion_.vertex_part.size() * sizeof(uint32_t) + (motion_.rot.size() + motion_.trans.size()) * sizeof(int32_t) +
           motion_.pivot.size() * sizeof(motion_.pivot[0]);
  for (const SegmentData& s : segments_)
    bytes += s.grid_q.size() * sizeof(int32_t) + s.axes.size() * sizeof(AxisData) + s.chains.size() * sizeof(ChainData) + s.knots.size() * sizeof(float) +
             s.coef.size() * sizeof(double) + s.extras.size() * sizeof(Resolved) +
             s.jump_slot.size() * sizeof(uint32_t) + s.jump_start.size() * sizeof(double);
  return bytes;
}

}  // namespace pdeanim
