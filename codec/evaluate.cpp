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
      if (t.time == TimeKind::HermiteCont) return corrupt("HermiteCont term after a grid segment");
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
      for (uint32_t i = begin; i < end; ++i) {
        const Term& t = segment.terms[i];
        if (t.basis >= nb) return corrupt("term basis index out of range");
        if (static_cast<uint8_t>(t.time) >= kTimeKindCount || !std::isfinite(t.m) || t.m < 0)
          return corrupt("bad term time kind or M");
        switch (t.time) {
          case TimeKind::HermiteStart:
          case TimeKind::HermiteCont:
            if (starts[t.basis]) return corrupt("two Hermite chain starts for one curve, axis and basis");
            starts[t.basis] = &t;
            break;
          case TimeKind::HermiteEnd: {
            if (!starts[t.basis]) return corrupt("HermiteEnd term before its chain start");
            const float knot = ends[t.basis].empty() ? 0.0f : ends[t.basis].back()->m;
            if (!(t.m > knot) || t.m > 1.0f) return corrupt("Hermite knots not increasing in (0, 1]");
            ends[t.basis].push_back(&t);
            break;
          }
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
        ChainData cd;
        cd.basis = static_cast<uint8_t>(basis);
        // The chain's first start: stored, or continued from the previous segment.
        if (starts[basis]->time == TimeKind::HermiteStart) {
          for (int j = 0; j < 8; ++j) cd.start_q[j] = starts[basis]->q[j];
          cd.start_exp = starts[basis]->step_exp;
        } else {
          if (!previous) return Status(ErrorCode::NotAvailable, "HermiteCont term needs the previous segment");
          const AxisData& pa = previous->axes[ca];
          const ChainData* pc = nullptr;
          for (uint32_t k = pa.chain_begin; k < pa.chain_end; ++k)
            if (previous->chains[k].basis == basis) pc = &previous->chains[k];
          if (!pc) return corrupt("HermiteCont term without a Hermite chain in the previous segment");
          const uint32_t last = pc->piece_end - 1;
          const double prev_len = (previous->knots[last] - previous->knotLo(*pc, last)) * d_prev;
          const double ratio = prev_len > 0 ? static_cast<double>(chain_ends[0]->m) * d / prev_len : 0.0;
          const size_t qi = 8 * (static_cast<size_t>(pc->q_begin) + (last - pc->piece_begin));
          for (int j = 0; j < 8; ++j) cd.start_q[j] = pc->wide ? previous->q[qi + j] : previous->q16[qi + j];
          cd.start_exp = previous->step_exp[last];
          cd.start_ratio = ratio;
        }
        cd.piece_begin = static_cast<uint32_t>(out->knots.size());
        // Quantized coefficients are mostly small: a chain whose values all fit in int16
        // keeps them so (the values, and so every result, are the same).
        for (const Term* t : chain_ends)
          for (int32_t v : t->q) cd.wide |= v < INT16_MIN || v > INT16_MAX;
        cd.q_begin = static_cast<uint32_t>((cd.wide ? out->q.size() : out->q16.size()) / 8);
        for (const Term* t : chain_ends) {
          out->knots.push_back(t->m);
          if (cd.wide)
            out->q.insert(out->q.end(), t->q.begin(), t->q.end());
          else
            out->q16.insert(out->q16.end(), t->q.begin(), t->q.end());
          out->step_exp.push_back(t->step_exp);
        }
        cd.piece_end = static_cast<uint32_t>(out->knots.size());
        out->chains.push_back(cd);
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
      for (int j = 0; j < 8; ++j) piece += std::fabs(seg.endCoef(c, k, j));
      if (k == c.piece_begin) {
        for (int j = 0; j < 8; ++j) piece += std::fabs(c.start(j));
      } else {
        const double hi = seg.knots[k], lo = seg.knotLo(c, k);
        const double ratio = (hi - lo) / (lo - seg.knotLo(c, k - 1));  // as evaluateCurves
        for (int b = 0; b < 4; ++b) piece += std::fabs(seg.endCoef(c, k - 1, b)) + std::fabs(seg.endCoef(c, k - 1, 4 + b) * ratio);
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
    PDEANIM_RETURN_IF_ERROR(resolveSegment(stripped, nullptr, &prev));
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

namespace {

// Per-thread scratch of evaluate() (it is const and may run on many threads at once):
// allocated once per thread, not per call.
struct EvalScratch {
  std::vector<float> local;               // 3 * max curve points: w per axis, axis-major
  std::vector<PartTransform> transforms;  // motion parts at the current t
  std::vector<uint32_t> pieces;           // per chain the piece holding tau
};
EvalScratch& evalScratch() {
  thread_local EvalScratch scratch;
  return scratch;
}

}  // namespace

void Evaluator::evaluateCurves(const SegmentData& seg, double tau, uint32_t curve_begin, uint32_t curve_end,
                               const PartTransform* transforms, float* positions) const {
  std::vector<float>& local = evalScratch().local;
  if (local.size() < 3 * static_cast<size_t>(max_curve_points_)) local.resize(3 * static_cast<size_t>(max_curve_points_));
  const float* knots = seg.knots.data();
  const int8_t* step_exp = seg.step_exp.data();
  // A chain's end coefficients: 8 values per piece, from q (wide chains) or q16.
  auto coefs = [&seg](const ChainData& chain_data, uint32_t k) -> const void* {
    const size_t i = 8 * (static_cast<size_t>(chain_data.q_begin) + (k - chain_data.piece_begin));
    return chain_data.wide ? static_cast<const void*>(seg.q.data() + i) : static_cast<const void*>(seg.q16.data() + i);
  };
  const uint32_t* vertex_part = transforms ? motion_.vertex_part.data() : nullptr;
  // The piece of a chain holding tau: the first whose upper knot is above tau, or the
  // last (which also holds tau = 1). Knots strictly increase (resolveSegment checks it),
  // so that index is the number of knots below the last that are <= tau: found by a
  // binary search whose steps depend only on the piece count (no branch on the data, so
  // a random tau mispredicts none), the index std::upper_bound gives.
  auto findPiece = [knots, tau](const ChainData& chain_data) {
    const float* first = knots + chain_data.piece_begin;
    uint32_t len = chain_data.piece_end - chain_data.piece_begin - 1;  // knots searched
    if (len == 0) return chain_data.piece_begin;
    const float* base = first;
    while (len > 1) {
      const uint32_t half = len / 2;
      base = static_cast<double>(base[half]) <= tau ? base + half : base;
      len -= half;
    }
    return chain_data.piece_begin + static_cast<uint32_t>(base - first) + (static_cast<double>(*base) <= tau ? 1u : 0u);
  };
  // First every chain's piece (the knots are read in order, and the searches of
  // different chains are independent, so they overlap), each piece's coefficients
  // prefetched; then the curves. Measured: the piece loads at scattered addresses are
  // the largest cost of an evaluation whose segment exceeds the caches, and a search
  // done twice (to prefetch, then to use) cost more than it saved.
  std::vector<uint32_t>& pieces = evalScratch().pieces;
  const uint32_t chain_begin = curve_begin < curve_end ? seg.axes[3 * static_cast<size_t>(curve_begin)].chain_begin : 0;
  const uint32_t chain_end = curve_begin < curve_end ? seg.axes[3 * static_cast<size_t>(curve_end) - 1].chain_end : 0;
  if (pieces.size() < chain_end - chain_begin) pieces.resize(chain_end - chain_begin);
  for (uint32_t ch = chain_begin; ch < chain_end; ++ch) {
    const ChainData& chain_data = seg.chains[ch];
    const uint32_t k = findPiece(chain_data);
    pieces[ch - chain_begin] = k;
    const char* end = static_cast<const char*>(coefs(chain_data, k));
    __builtin_prefetch(end + (chain_data.wide ? 31 : 15));  // pieces k-1 and k
    if (k > chain_data.piece_begin) __builtin_prefetch(end - (chain_data.wide ? 32 : 16));
  }
  for (uint32_t c = curve_begin; c < curve_end; ++c) {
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
        const uint32_t k = pieces[ch - chain_begin];
        const double hi = knots[k], lo = seg.knotLo(chain_data, k);
        const double s = (tau - lo) / (hi - lo);
        // The four Hermite functions of spec §12.3 (inlined timeFunctions, same formulas
        // and operation order, so the results are bit-identical).
        const double r = 1.0 - s;
        const double hs[2] = {(1.0 + 2.0 * s) * r * r, s * r * r};
        const double he[2] = {s * s * (3.0 - 2.0 * s), s * s * (s - 1.0)};
        // The coefficients q 2^e (slopes q 2^(e+2)): exact products, as endCoef.
        const double se = pow2(step_exp[k]), se4 = se * (1 << kHermiteSlopeStepShift);
        auto addPiece = [&](const auto* qe) {
          // The piece's start: the chain's start, or piece k-1's end with its slope rescaled.
          double start[8];
          if (k == chain_data.piece_begin) {
            for (int j = 0; j < 8; ++j) start[j] = chain_data.start(j);
          } else {
            const double ratio = (hi - lo) / (lo - seg.knotLo(chain_data, k - 1));
            const auto* qs = qe - 8;
            const double ss = pow2(step_exp[k - 1]), ss4 = ss * (1 << kHermiteSlopeStepShift);
            for (int b = 0; b < 4; ++b) {
              start[b] = qs[b] * ss;
              start[4 + b] = (qs[4 + b] * ss4) * ratio;
            }
          }
          for (int b = 0; b < 4; ++b)
            kd[chain_data.basis][b] += start[b] * hs[0] + start[4 + b] * hs[1] + qe[b] * se * he[0] + qe[4 + b] * se4 * he[1];
        };
        if (chain_data.wide)
          addPiece(static_cast<const int32_t*>(coefs(chain_data, k)));
        else
          addPiece(static_cast<const int16_t*>(coefs(chain_data, k)));
      }
      for (uint32_t i = ad.extra_begin; i < ad.extra_end; ++i) {
        const Resolved& r = seg.extras[i];
        double T[2];
        timeFunctions(r.time, r.m, tau, T);
        for (int b = 0; b < 4; ++b) kd[r.basis][b] += r.c[b] * T[0] + r.c[4 + b] * T[1];
      }
      float* __restrict out = local.data() + static_cast<size_t>(a) * n;
      if (cd.offset_start != kNoOffsets) {
        const float* off = offsets_.data() + cd.offset_start + static_cast<size_t>(a) * n;
        for (uint32_t i = 0; i < n; ++i) out[i] = off[i];
      } else {
        for (uint32_t i = 0; i < n; ++i) out[i] = 0.0f;
      }
      for (uint32_t beta = 0; beta < nb; ++beta) {
        const float* __restrict s = s_.data() + block_start_[cd.basis_offset[a] + beta];
        const float k0 = static_cast<float>(kd[beta][0]), k1 = static_cast<float>(kd[beta][1]);
        const float k2 = static_cast<float>(kd[beta][2]), k3 = static_cast<float>(kd[beta][3]);
        const float* __restrict s0 = s;
        const float* __restrict s1 = s + n;
        const float* __restrict s2 = s + 2 * n;
        const float* __restrict s3 = s + 3 * n;
        for (uint32_t i = 0; i < n; ++i) out[i] += k0 * s0[i] + k1 * s1[i] + k2 * s2[i] + k3 * s3[i];
      }
    }
    // One write per vertex, with its part's transform when there are motion frames.
    const float* lx = local.data();
    const float* ly = lx + n;
    const float* lz = ly + n;
    if (vertex_part) {
      for (uint32_t i = 0; i < n; ++i) {
        const PartTransform& x = transforms[vertex_part[chain[i]]];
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
}

void Evaluator::evaluateAllCurves(const SegmentData& seg, double tau, const PartTransform* transforms,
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

Status Evaluator::evaluateSegment(uint32_t segment, double tau, float* positions) const {
  if (segment >= segment_count_ || !segments_[segment].loaded)
    return Status(ErrorCode::NotAvailable, "segment " + std::to_string(segment) + " is not loaded");
  if (!positions) return Status(ErrorCode::InvalidArgument, "null output buffer");
  const SegmentData& seg = segments_[segment];
  if (seg.grid) {
    evaluateGrid(seg, seg.t0 + tau * (seg.t1 - seg.t0), positions);
    return Status();
  }
  evaluateAllCurves(seg, tau, nullptr, positions);
  return Status();
}

Status Evaluator::evaluate(double t, float* positions, float* normals) const {
  if (std::isfinite(t)) t = policyTime(t);
  const int s = segmentForPolicyTime(t);
  if (s < 0) return Status(ErrorCode::NotAvailable, "no loaded segment holds t = " + std::to_string(t));
  if (!positions) return Status(ErrorCode::InvalidArgument, "null output buffer");
  const SegmentData& seg = segments_[s];
  const double tau = seg.t1 > seg.t0 ? (t - seg.t0) / (seg.t1 - seg.t0) : 0.0;
  if (seg.grid) {
    evaluateGrid(seg, seg.t0 + tau * (seg.t1 - seg.t0), positions);
  } else if (!motion_.empty()) {
    std::vector<PartTransform>& transforms = evalScratch().transforms;
    motionAt(motion_, t_start_, fps_, t, &transforms);
    evaluateAllCurves(seg, tau, transforms.data(), positions);
  } else {
    evaluateAllCurves(seg, tau, nullptr, positions);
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

Evaluator::MemoryBreakdown Evaluator::memoryBreakdown() const {
  MemoryBreakdown m;
  m.space_blocks = s_.size() * sizeof(float);
  m.vertex_index = chain_.size() * sizeof(uint32_t);
  m.curve_table = block_start_.size() * sizeof(uint32_t) + curves_.size() * sizeof(CurveData);
  m.triangles = triangles_.size() * sizeof(uint32_t);
  m.offsets = offsets_.size() * sizeof(float);
  m.motion = motion_.vertex_part.size() * sizeof(uint32_t) + (motion_.rot.size() + motion_.trans.size()) * sizeof(int32_t) +
             motion_.pivot.size() * sizeof(motion_.pivot[0]);
  for (const SegmentData& s : segments_) {
    m.grid += s.grid_q.size() * sizeof(int32_t);
    m.axes += s.axes.size() * sizeof(AxisData);
    m.chains += s.chains.size() * sizeof(ChainData);
    m.pieces += s.knots.size() * sizeof(float) + s.q.size() * sizeof(int32_t) + s.q16.size() * sizeof(int16_t) +
                s.step_exp.size() * sizeof(int8_t);
    m.extras += s.extras.size() * sizeof(Resolved);
  }
  return m;
}

size_t Evaluator::memoryBytes() const { return memoryBreakdown().total(); }

}  // namespace pdeanim
