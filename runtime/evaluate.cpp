#include "runtime/evaluate.h"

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

namespace {

constexpr uint32_t kMaxBasesPerAxis = 8;  // note: also a decoder limit in the spec
constexpr uint32_t kMaxTermsPerAxis = 1024;  // as format Limits::max_terms_per_curve_axis

Status corrupt(const std::string& what) { return Status(ErrorCode::Corrupt, what); }

// Never a non-finite position (spec §9 "Value bounds"). |w| <= |offset| + sum over <= 8 bases of
// sum_b |kappa_b| |S_b| with |S_b| <= 1, so positions are finite in binary32 if every
// factor kappa is at most 2^100 for every tau (offsets are at most 2^64, the spec's
// value bound). Files within the spec's value bounds (|c| <= 2^64) stay far below that;
// only a hostile file gets there (Hermite slopes rescaled across extreme knot spacings,
// or values beyond the bounds handed to the Evaluator without the reader's checks).
constexpr double kMaxFactor = 1.2676506002282294e30;  // 2^100
constexpr double kMaxOffset = 1.8446744073709552e19;  // 2^64

}  // namespace

// What evaluate() needs of a knot group at one tau (spec 12.6, 12.6.1): the piece p
// (1..K) holding tau, its Hermite functions and the knot differences of its slopes.
struct Evaluator::GroupPiece {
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

// The narrowest exact form of a chain's values (all finite): one exponent e with every
// v = q 2^e for an integer q, q in int16 (width 0) or int32 (width 1); else width 2
// (the doubles themselves, e = 0). Exact either way: q 2^e is v bit for bit.
void choosePacking(const std::vector<double>& v, int* width, int* exp) {
  int lo = INT_MAX, hi = INT_MIN;
  for (double x : v) {
    if (x == 0.0) continue;
    int e = 0;
    const double f = std::frexp(std::fabs(x), &e);  // |x| = f 2^e, 0.5 <= f < 1
    const uint64_t m = static_cast<uint64_t>(std::ldexp(f, 53));  // exact: 53-bit mantissa
    lo = std::min(lo, e - 53 + __builtin_ctzll(m));
    hi = std::max(hi, e);  // |x| < 2^e
  }
  *width = 2;
  *exp = 0;
  if (lo == INT_MAX) {  // all zero
    *width = 0;
  } else if (lo >= -128 && lo <= 127) {  // kPow2Table's range
    if (hi - lo <= 15) *width = 0, *exp = lo;  // |q| < 2^15
    else if (hi - lo <= 31) *width = 1, *exp = lo;
  }
}

// k_i of a group's knots (k_0 = 0): the binary64 of the f32 M; `shift` knots k_1.. are
// not held (a window: KnotGroup::shift()).
inline double knotAt(const float* knots, uint32_t i, uint32_t shift = 0) {
  return i == 0 ? 0.0 : static_cast<double>(knots[i - 1 - shift]);
}

// The piece holding tau: the first whose upper knot is above tau, or the last (which
// also holds tau = 1). Knots strictly increase (resolveSegment checks it), so that index
// is the number of knots below the last that are <= tau: found by a binary search whose
// steps depend only on the piece count (no branch on the data, so a random tau
// mispredicts none), the index std::upper_bound gives.
inline uint32_t findPiece(const float* knots, uint32_t pieces, double tau) {
  uint32_t len = pieces - 1;  // knots searched
  if (len == 0) return 1;
  const float* base = knots;
  while (len > 1) {
    const uint32_t half = len / 2;
    base = static_cast<double>(base[half]) <= tau ? base + half : base;
    len -= half;
  }
  return 1 + static_cast<uint32_t>(base - knots) + (static_cast<double>(*base) <= tau ? 1u : 0u);
}

// Piece p of a group at tau. knots: the group's held knots (k_i at i - 1 - shift); first:
// the first row held (the rows' indices are relative to it).
inline void groupPiece(const float* knots, uint32_t shift, uint32_t first, uint32_t K, uint32_t p, double tau,
                       float prev_lo, double start_ratio, Evaluator::GroupPiece* g) {
  auto k = [knots, shift](uint32_t i) { return knotAt(knots, i, shift); };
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
  triangle_count_ = header.triangle_count;
  if (options_.triangles) PDEANIM_RETURN_IF_ERROR(storeTriangles(triangles));
  if (!options_.curves) {  // grid segments only: no curve data (resolveSegment refuses the others)
    segments_.resize(segment_count_);
    return Status();
  }

  const double u_scale = 1.0 / static_cast<double>((1u << header.u_bits) - 1u);
  u_scale_ = u_scale;
  const bool u16 = header.u_bits <= 16;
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
  std::vector<uint32_t> chain;  // vertex index per point, curves concatenated
  chain.reserve(vertex_count_);
  s_.resize(total_floats);
  block_start_.reserve(blocks + 1);
  size_t cursor = 0;
  uint32_t block = 0;
  for (uint32_t c = 0; c < curve_count_; ++c) {
    const Curve& curve = curves[c];
    const uint32_t n = static_cast<uint32_t>(curve.vertices.size());
    CurveData& cd = curves_[c];
    cd.first_point = static_cast<uint32_t>(chain.size());
    cd.count = n;
    max_curve_points_ = std::max(max_curve_points_, n);
    for (uint32_t v : curve.vertices) {
      if (v >= vertex_count_ || seen[v]) return corrupt("curve " + std::to_string(c) + " repeats or exceeds a vertex");
      seen[v] = 1;
      chain.push_back(v);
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
            block_s0_.push_back(block_s0_[cd.basis_offset[a2] + beta]);
            shared = true;
          }
        if (shared) {
          ++block;
          continue;
        }
        for (uint32_t i = 0; i < n; ++i)
          if (curve.uq[curve.uIndex(a, i)] > (1u << header.u_bits) - 1u) return corrupt("u value out of range");
        if (basis.kind == SpaceKind::Poly) {  // u, u^2, u^3 computed at evaluation from u
          const size_t at = u16 ? u16_.size() : u32_.size();
          if (at > UINT32_MAX - n) return Status(ErrorCode::LimitExceeded, "too many points for the evaluator");
          block_start_.push_back(static_cast<uint32_t>(at));
          block_s0_.push_back(0);
          for (uint32_t i = 0; i < n; ++i) {
            const uint32_t uq = curve.uq[curve.uIndex(a, i)];
            if (u16) u16_.push_back(static_cast<uint16_t>(uq));
            else u32_.push_back(uq);
          }
          ++block;
          continue;
        }
        block_start_.push_back(static_cast<uint32_t>(cursor));
        block_s0_.push_back(1);
        for (uint32_t i = 0; i < n; ++i) {
          double s[4];
          spaceFunctions(basis.kind, basis.k, curve.uq[curve.uIndex(a, i)] * u_scale, s);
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
      bool narrow = curve.offset_exp >= -126 && curve.offset_exp <= 127 - 15;
      for (int32_t q : curve.offsets) {
        const double v = std::ldexp(static_cast<double>(q), curve.offset_exp);
        if (!(std::fabs(v) <= kMaxOffset))
          return corrupt("curve " + std::to_string(c) + " has an offset beyond the spec's value bound");
        narrow &= q >= INT16_MIN && q <= INT16_MAX;
      }
      // Narrow: 2 bytes an offset instead of 4. binary32(q) * 2^e is then exactly the
      // binary32 of q 2^e (|q| < 2^15, 2^e and the product normal binary32 numbers).
      if (narrow) {
        cd.offset_start = static_cast<uint32_t>(off16_.size());
        cd.offset_scale = std::ldexp(1.0f, curve.offset_exp);
        for (int32_t q : curve.offsets) off16_.push_back(static_cast<int16_t>(q));
      } else {
        cd.offset_start = static_cast<uint32_t>(offsets_.size());
        for (int32_t q : curve.offsets) offsets_.push_back(static_cast<float>(std::ldexp(static_cast<double>(q), curve.offset_exp)));
      }
    }
  }
  block_start_.push_back(static_cast<uint32_t>(cursor));
  block_s0_.push_back(0);
  s_.resize(cursor);
  s_.shrink_to_fit();
  u16_.shrink_to_fit();
  u32_.shrink_to_fit();
  if (chain.size() != vertex_count_) return corrupt("curves do not cover every vertex");
  if (vertex_count_ <= 65536u) chain16_.assign(chain.begin(), chain.end());
  else chain32_ = std::move(chain);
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
  // Each point's part in curve order (parts < 2^16: format Limits), read by evaluate()
  // instead of vertex_part[vertex].
  point_part_.clear();
  const bool have_curves = chain16_.size() + chain32_.size() == vertex_count_;  // not for all-grid files
  if (!motion.empty() && have_curves) {
    if (motion.part_count > 65536u) return corrupt("too many motion parts for the evaluator");
    point_part_.resize(vertex_count_);
    for (size_t i = 0; i < vertex_count_; ++i)
      point_part_[i] = static_cast<uint16_t>(motion.vertex_part[chain16_.empty() ? chain32_[i] : chain16_[i]]);
    std::vector<uint32_t>().swap(motion_.vertex_part);
  }
  rot_ = PackedKnots();
  trans_ = PackedKnots();
  // The knots packed (the same values, so the same transforms): offsets from a minimum per
  // block of knots, mostly one byte each (|q| <= 2^24; setMotion's caller validated it).
  if (!motion.empty() && motion.rot.size() < PackedKnots::kMaxValues) {
    if (!motionKnotsInRange(motion)) return corrupt("a motion knot value exceeds 2^24 in magnitude");
    rot_.pack(motion.rot, motion.part_count, motion.knot_count);
    trans_.pack(motion.trans, motion.part_count, motion.knot_count);
    std::vector<int32_t>().swap(motion_.rot);
    std::vector<int32_t>().swap(motion_.trans);
  }
  return Status();
}

Status Evaluator::setTriangles(const std::vector<uint32_t>& triangles) {
  if (triangles.size() != 3ull * triangle_count_) return corrupt("triangle count does not match the header");
  return storeTriangles(triangles);
}

Status Evaluator::storeTriangles(const std::vector<uint32_t>& triangles) {
  for (uint32_t v : triangles)
    if (v >= vertex_count_) return corrupt("triangle index out of range");
  // Triangles are kept only for normals: as 16-bit indices when they fit.
  tri16_.clear();
  tri32_.clear();
  if (vertex_count_ <= 65536u) tri16_.assign(triangles.begin(), triangles.end());
  else tri32_ = triangles;
  has_triangles_ = true;
  return Status();
}

uint32_t Evaluator::motionInterval(double t) const {
  const uint32_t n = motion_.knot_count;
  const uint32_t k = static_cast<uint32_t>(motionKnotCoordinate(motion_, t_start_, fps_, t));
  return n >= 2 ? std::min(k, n - 2) : 0u;
}

void Evaluator::motionKnotsFor(double t0, double t1, uint32_t* first, uint32_t* last) const {
  const uint32_t n = motion_.knot_count;
  *first = 1;
  *last = 0;
  if (motion_.empty() || n == 0) return;
  // motionInterval is non-decreasing in t.
  const uint32_t k0 = motionInterval(std::min(t0, t1)), k1 = motionInterval(std::max(t0, t1));
  // It reads knots k-1 .. k+2; one more each side as a margin.
  *first = k0 >= 2 ? k0 - 2 : 0;
  *last = static_cast<uint32_t>(std::min<uint64_t>(n - 1, uint64_t(k1) + 3));
}

bool Evaluator::motionKnotsCover(double t) const {
  if (motion_.empty() || !motion_.rot.empty()) return true;  // none, or all held unpacked
  const uint32_t n = motion_.knot_count;
  const uint32_t k = motionInterval(t);
  return rot_.covers(k >= 1 ? k - 1 : 0, std::min(k + 2, n - 1)) && trans_.covers(k >= 1 ? k - 1 : 0, std::min(k + 2, n - 1));
}

bool Evaluator::motionKnotsHeld(uint32_t* first, uint32_t* last) const {
  *first = 1;
  *last = 0;
  if (motion_.empty()) return false;
  if (!motion_.rot.empty()) {
    *first = 0;
    *last = motion_.knot_count - 1;
  } else if (rot_.knotCount() > 0) {
    *first = rot_.firstKnot();
    *last = rot_.firstKnot() + rot_.knotCount() - 1;
  }
  return *first <= *last;
}

Status Evaluator::setMotionKnots(const Motion& knots, uint32_t first, uint32_t last) {
  if (motion_.empty()) return Status(ErrorCode::InvalidArgument, "setMotionKnots: the file has no motion frames");
  const uint32_t n = motion_.knot_count;
  if (knots.part_count != motion_.part_count || knots.knot_count != n || knots.knot_step != motion_.knot_step ||
      knots.trans_exp != motion_.trans_exp || knots.rot_exp != motion_.rot_exp ||
      knots.rot.size() != 3ull * knots.part_count * n || knots.trans.size() != knots.rot.size())
    return Status(ErrorCode::InvalidArgument, "setMotionKnots: the knots do not match the static part's motion frames");
  if (!motionKnotsInRange(knots)) return corrupt("a motion knot value exceeds 2^24 in magnitude");
  if (first <= last && (last >= n || 3ull * knots.part_count * (last - first + 1) >= PackedKnots::kMaxValues))
    return Status(ErrorCode::InvalidArgument, "setMotionKnots: knot range out of bounds");
  std::vector<int32_t>().swap(motion_.rot);
  std::vector<int32_t>().swap(motion_.trans);
  rot_ = PackedKnots();
  trans_ = PackedKnots();
  if (first <= last) {
    rot_.pack(knots.rot, knots.part_count, n, first, last - first + 1);
    trans_.pack(knots.trans, knots.part_count, n, first, last - first + 1);
  }
  return Status();
}

void Evaluator::releaseMotionKnots() {
  if (motion_.empty()) return;
  std::vector<int32_t>().swap(motion_.rot);
  std::vector<int32_t>().swap(motion_.trans);
  rot_ = PackedKnots();
  trans_ = PackedKnots();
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
    // Per value (vertex and axis) a base and 16-bit offsets when every value's range over
    // the segment's frames fits (positions move little next to their step), else int32.
    const size_t n = 3 * static_cast<size_t>(vertex_count_);
    std::vector<int32_t> lo(n, INT32_MAX), hi(n, INT32_MIN);
    for (size_t f = 0; f < frames; ++f)
      for (size_t i = 0; i < n; ++i) {
        const int32_t q = segment.grid_q[f * n + i];
        lo[i] = std::min(lo[i], q);
        hi[i] = std::max(hi[i], q);
      }
    bool fits = true;
    for (size_t i = 0; i < n; ++i) fits &= static_cast<int64_t>(hi[i]) - lo[i] <= 0xFFFF;
    if (fits && frames > 2) {  // smaller from 3 frames on
      out->grid_base = lo;
      out->grid_off.resize(segment.grid_q.size());
      for (size_t f = 0; f < frames; ++f)
        for (size_t i = 0; i < n; ++i) out->grid_off[f * n + i] = static_cast<uint16_t>(segment.grid_q[f * n + i] - lo[i]);
    } else {
      out->grid_q = segment.grid_q;
    }
    out->loaded = true;
    return Status();
  }
  if (previous && previous->grid && segmentContinues(segment)) return corrupt("Cont term after a grid segment");
  if (previous && previous->curves_windowed)
    return Status(ErrorCode::InvalidArgument, "the previous segment is windowed (windowSegment): its last pieces are not held");
  if (curves_.size() != curve_count_)
    return Status(ErrorCode::InvalidArgument, "this Evaluator was built without curves (options.curves): grid segments only");
  if (segment.term_offsets.size() != 3 * static_cast<size_t>(curve_count_) + 1 || segment.term_offsets[0] != 0 ||
      segment.term_offsets.back() != segment.terms.size())
    return corrupt("segment term offsets do not match the curves");
  if (!std::isfinite(segment.t0) || !std::isfinite(segment.t1) || segment.t1 < segment.t0)
    return corrupt("segment has a bad time range");
  *out = SegmentData();
  out->t0 = segment.t0;
  out->t1 = segment.t1;
  out->chain_off.assign(3 * static_cast<size_t>(curve_count_) + 1, 0);
  out->group_off.assign(static_cast<size_t>(curve_count_) + 1, 0);
  std::vector<uint32_t> extra_off(3 * static_cast<size_t>(curve_count_) + 1, 0);
  const double d = segment.t1 - segment.t0;
  const double d_prev = previous ? previous->t1 - previous->t0 : 0.0;
  std::vector<double> rows;    // the chain being built: its values, exactly
  std::vector<int64_t> q;      // as integers (q 2^exp)
  std::vector<float> knots;    // and its knots
  for (uint32_t c = 0; c < curve_count_; ++c) {
    const uint32_t curve_groups = static_cast<uint32_t>(out->groups.size());
    out->group_off[c] = curve_groups;
    for (uint32_t a = 0; a < 3; ++a) {
      const uint32_t ca = 3 * c + a;
      const uint32_t begin = segment.term_offsets[ca], end = segment.term_offsets[ca + 1];
      if (end < begin || end - begin > kMaxTermsPerAxis) return corrupt("bad term count");
      const uint32_t nb = curves_[c].basis_offset[a + 1] - curves_[c].basis_offset[a];
      out->chain_off[ca] = static_cast<uint32_t>(out->chains.size());
      extra_off[ca] = static_cast<uint32_t>(out->extras.size());
      // Chain terms form one chain per basis, in order: a start, then its knots.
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
      for (uint32_t basis = 0; basis < nb; ++basis) {
        if (!starts[basis]) continue;
        const std::vector<const Term*>& chain_ends = ends[basis];
        if (chain_ends.empty() || chain_ends.back()->m != 1.0f) return corrupt("Hermite chain does not end at knot 1");
        if (pending_jump[basis]) return corrupt("HermiteJump term not between two HermiteEnd terms of its chain");
        const uint32_t K = static_cast<uint32_t>(chain_ends.size());
        const uint32_t chain_index = static_cast<uint32_t>(out->chains.size());
        ChainData cd;
        cd.basis = static_cast<uint8_t>(basis);
        const TimeKind start_kind = starts[basis]->time;
        const bool value = timeKindIsValue(start_kind);
        const bool cont = timeKindIsCont(start_kind);
        cd.flags = static_cast<uint8_t>((value ? kValue : 0) | (cont ? kCont : 0));
        const size_t n = value ? 4 : 8;  // values a row
        rows.clear();
        double ratio = 1.0;
        float prev_lo = 0.0f;
        if (cont) {
          // The chain's start continues the previous segment's chain of this curve, axis and basis.
          if (!previous) return Status(ErrorCode::NotAvailable, "HermiteCont term needs the previous segment");
          const ChainData* pc = nullptr;
          for (uint32_t k = previous->chainAt(ca); k < previous->chainAt(ca + 1); ++k)
            if (previous->chains[k].basis == basis) pc = &previous->chains[k];
          if (!pc || ((pc->flags & kValue) != 0) != value)
            return corrupt("a Cont term without a chain of its kind in the previous segment");
          if (value && !(pc->flags & kLastStored))
            return corrupt("ValueCont after a chain whose last piece is not stored in its segment");
          const KnotGroup& pg = previous->groups[pc->group];
          const uint32_t last = pg.pieces;  // K'
          const float* pk = previous->knots.data() + pg.knot_begin;
          const double prev_len = (pk[last - 1] - knotAt(pk, last - 1)) * d_prev;
          ratio = prev_len > 0 ? static_cast<double>(chain_ends[0]->m) * d / prev_len : 0.0;
          prev_lo = last >= 2 ? pk[last - 2] : 0.0f;
          if (value)  // V'_{K'-1}, then V_0 = V'_{K'}
            for (int64_t i : {int64_t(last) - 1, int64_t(last)})
              for (int b = 0; b < 4; ++b) rows.push_back(previous->value(*pc, i, b));
          else  // the previous chain's last end (its slopes rescaled at evaluation)
            for (int j = 0; j < 8; ++j) rows.push_back(previous->value(*pc, last, j));
        } else {
          for (size_t j = 0; j < n; ++j) rows.push_back(starts[basis]->coef(static_cast<int>(j)));
        }
        knots.clear();
        for (uint32_t e = 0; e < K; ++e) {
          const Term* t = chain_ends[e];
          knots.push_back(t->m);
          for (size_t j = 0; j < n; ++j) rows.push_back(t->coef(static_cast<int>(j)));
          if (!value && jumps[basis][e]) {  // piece e+1 starts from the jump's coefficients
            cd.flags |= kJumps;
            out->jump_keys.push_back(static_cast<uint64_t>(chain_index) << 32 | (e + 1));
            for (int j = 0; j < 8; ++j) out->jump_rows.push_back(jumps[basis][e]->coef(j));
          }
        }
        if (value && (K >= 2 || start_kind == TimeKind::ValueStart)) cd.flags |= kLastStored;
        // The chain's knot group: one of its curve's with the same knots (and start).
        uint32_t g = static_cast<uint32_t>(out->groups.size());
        for (uint32_t i = curve_groups; i < out->groups.size(); ++i) {
          KnotGroup& kg = out->groups[i];
          if (kg.pieces != K || !std::equal(knots.begin(), knots.end(), out->knots.begin() + kg.knot_begin)) continue;
          if (cont && kg.has_cont &&
              (std::memcmp(&kg.start_ratio, &ratio, sizeof ratio) != 0 || std::memcmp(&kg.prev_lo, &prev_lo, sizeof prev_lo) != 0))
            continue;
          g = i;
          break;
        }
        if (g == out->groups.size()) {
          KnotGroup kg;
          kg.knot_begin = static_cast<uint32_t>(out->knots.size());
          kg.pieces = K;
          kg.hi = static_cast<uint16_t>(K);  // K <= kMaxTermsPerAxis
          out->knots.insert(out->knots.end(), knots.begin(), knots.end());
          out->groups.push_back(kg);
        }
        if (cont && !out->groups[g].has_cont) {
          out->groups[g].start_ratio = ratio;
          out->groups[g].prev_lo = prev_lo;
          out->groups[g].has_cont = true;
        }
        cd.group = g;
        // The rows, in the narrowest exact form.
        int width = 0, exp = 0;
        choosePacking(rows, &width, &exp);
        cd.width = static_cast<Width>(width);
        cd.exp = static_cast<int8_t>(exp);
        const size_t skip = value && cont ? 4 : 0;  // row 0 follows V'_{K'-1}
        if (cd.width == Width::F64) {
          cd.row = static_cast<uint32_t>(out->qd.size() + skip);
          out->qd.insert(out->qd.end(), rows.begin(), rows.end());
        } else {
          // Most chains' values span little: per column a base and a byte a value, when
          // that is smaller.
          q.clear();
          for (double v : rows) q.push_back(static_cast<int64_t>(std::ldexp(v, -exp)));
          storeRows(q, n, skip, &cd, &out->q8, &out->q16, &out->q32);
        }
        out->chains.push_back(cd);
      }
      if (!factorsBounded(*out, ca, extra_off[ca], static_cast<uint32_t>(out->extras.size())))
        return corrupt("curve " + std::to_string(c) + " axis " + std::to_string(a) +
                       ": the coefficients could give a position outside float32 range (not a valid file)");
    }
  }
  out->chain_off.back() = static_cast<uint32_t>(out->chains.size());
  out->group_off.back() = static_cast<uint32_t>(out->groups.size());
  bool regular = out->chains.size() == 3 * static_cast<size_t>(curve_count_) && out->groups.size() == curve_count_;
  for (size_t i = 0; regular && i < out->chain_off.size(); ++i) regular = out->chain_off[i] == i;
  for (size_t i = 0; regular && i < out->group_off.size(); ++i) regular = out->group_off[i] == i;
  if (regular) {  // 16 bytes a curve less
    out->regular = true;
    out->chain_off = std::vector<uint32_t>();
    out->group_off = std::vector<uint32_t>();
  }
  extra_off.back() = static_cast<uint32_t>(out->extras.size());
  if (!out->extras.empty()) out->extra_off = std::move(extra_off);
  if (out->q16.size() > UINT32_MAX / 2 || out->q32.size() > UINT32_MAX / 2 || out->qd.size() > UINT32_MAX / 2 ||
      out->q8.size() > UINT32_MAX / 2)
    return Status(ErrorCode::LimitExceeded, "segment too large for the evaluator");
  out->q8.shrink_to_fit();
  out->q16.shrink_to_fit();
  out->q32.shrink_to_fit();
  out->qd.shrink_to_fit();
  out->knots.shrink_to_fit();
  out->chains.shrink_to_fit();
  out->groups.shrink_to_fit();
  out->loaded = true;
  return Status();
}

double Evaluator::SegmentData::value(const ChainData& c, int64_t i, int j) const {
  const int64_t at = static_cast<int64_t>(c.row) + (i - groups[c.group].first) * ((c.flags & kValue) ? 4 : 8) + j;
  switch (c.width) {
    case Width::U8:
    case Width::U8S: {
      int32_t base[8];
      u8Bases(q8, c, base);
      return static_cast<double>(base[j] + static_cast<int32_t>(q8[static_cast<size_t>(at)])) * pow2(c.exp);
    }
    case Width::I16: return q16[static_cast<size_t>(at)] * pow2(c.exp);
    case Width::I32: return q32[static_cast<size_t>(at)] * pow2(c.exp);
    case Width::F64: break;
  }
  return qd[static_cast<size_t>(at)];
}

void Evaluator::u8Bases(const std::vector<uint8_t>& q8, const ChainData& c, int32_t* base) {
  const uint8_t* b = q8.data() + u8BasesAt(c);
  const size_t n = rowSize(c);
  if (c.width == Width::U8S) {
    int16_t b16[8];
    std::memcpy(b16, b, 2 * n);
    for (size_t j = 0; j < n; ++j) base[j] = b16[j];
  } else {
    std::memcpy(base, b, 4 * n);
  }
}

void Evaluator::storeRows(const std::vector<int64_t>& q, size_t n, size_t before, ChainData* c,
                          std::vector<uint8_t>* q8, std::vector<int16_t>* q16, std::vector<int32_t>* q32) {
  int64_t lo[8], hi[8];
  for (size_t j = 0; j < n; ++j) lo[j] = INT64_MAX, hi[j] = INT64_MIN;
  bool fits16 = true, fits8 = true, bases16 = true;
  for (size_t i = 0; i < q.size(); ++i) {
    lo[i % n] = std::min(lo[i % n], q[i]);
    hi[i % n] = std::max(hi[i % n], q[i]);
    fits16 &= q[i] >= INT16_MIN && q[i] <= INT16_MAX;
  }
  for (size_t j = 0; j < n && !q.empty(); ++j) {
    fits8 &= hi[j] - lo[j] <= 255;
    bases16 &= lo[j] >= INT16_MIN && lo[j] <= INT16_MAX;
  }
  const size_t bytes_u8 = (bases16 ? 2 : 4) * n + q.size(), bytes_int = (fits16 ? 2 : 4) * q.size();
  if (fits8 && !q.empty() && bytes_u8 < bytes_int) {
    c->width = bases16 ? Width::U8S : Width::U8;
    for (size_t j = 0; j < n; ++j) {
      uint8_t b[4];
      const int32_t b32 = static_cast<int32_t>(lo[j]);
      const int16_t b16 = static_cast<int16_t>(lo[j]);
      if (bases16) std::memcpy(b, &b16, 2);
      else std::memcpy(b, &b32, 4);
      q8->insert(q8->end(), b, b + (bases16 ? 2 : 4));
    }
    c->row = static_cast<uint32_t>(q8->size() + before);
    for (size_t i = 0; i < q.size(); ++i) q8->push_back(static_cast<uint8_t>(q[i] - lo[i % n]));
  } else if (fits16) {
    c->width = Width::I16;
    c->row = static_cast<uint32_t>(q16->size() + before);
    for (int64_t x : q) q16->push_back(static_cast<int16_t>(x));
  } else {
    c->width = Width::I32;
    c->row = static_cast<uint32_t>(q32->size() + before);
    for (int64_t x : q) q32->push_back(static_cast<int32_t>(x));
  }
}

const double* Evaluator::SegmentData::jumpStart(uint32_t chain, uint32_t p) const {
  const uint64_t key = static_cast<uint64_t>(chain) << 32 | p;
  const auto it = std::lower_bound(jump_keys.begin(), jump_keys.end(), key);
  return it != jump_keys.end() && *it == key ? jump_rows.data() + 8 * static_cast<size_t>(it - jump_keys.begin()) : nullptr;
}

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
__attribute__((always_inline)) inline void Evaluator::valuePiece(const ChainData& c, const GroupPiece& gp, const Q* q,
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
__attribute__((always_inline)) inline void Evaluator::valueFactors(const ChainData& c, const GroupPiece& gp, const Q* q,
                                                                   const int32_t* base, double k[4]) {
  double A[8], E[8];
  valuePiece<Q, kBase>(c, gp, q, base, A, E);
  for (int b = 0; b < 4; ++b) k[b] = 0.0 + (A[b] * gp.h[0] + A[4 + b] * gp.h[1] + E[b] * gp.h[2] + E[4 + b] * gp.h[3]);
}

// Spec 12.6 for a Hermite chain (its start, or piece p-1's end with its slopes rescaled,
// or a jump's stored start; its end), and valuePiece for a Value chain.
// (Inlined into evaluateCurves: a call per chain would pass A, E through memory.)
template <typename Q, bool kBase>
__attribute__((always_inline)) inline void Evaluator::chainPiece(const SegmentData& seg, uint32_t ch,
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

__attribute__((always_inline)) inline void Evaluator::chainPiece(const SegmentData& seg, uint32_t ch,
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

__attribute__((always_inline)) inline void Evaluator::valueFactors(const SegmentData& seg, const ChainData& c,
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
bool Evaluator::factorsBounded(const SegmentData& seg, uint32_t ca, uint32_t extra_begin, uint32_t extra_end) {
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
    // Only the previous segment's last pieces are read (their stored values and the last
    // knot interval), so resolve it without its own predecessor.
    Segment stripped = *previous;
    for (Term& t : stripped.terms)
      if (t.time == TimeKind::HermiteCont) t.time = TimeKind::HermiteStart;  // q = 0: start unused
      else if (t.time == TimeKind::ValueCont) t.time = TimeKind::ValueStart;  // only read if its chain has 2+ knots
    PDEANIM_RETURN_IF_ERROR(resolveSegment(stripped, nullptr, &prev));
    // A stripped ValueCont chain with one knot has an unknown last piece (its start value
    // is in segment index-2): a ValueCont after it stays Corrupt, as with init().
    if (!prev.grid && previous->term_offsets.size() == 3 * static_cast<size_t>(curve_count_) + 1)
      for (size_t ca = 0; ca < 3 * static_cast<size_t>(curve_count_); ++ca)
        for (uint32_t ch = prev.chainAt(ca); ch < prev.chainAt(ca + 1); ++ch) {
          ChainData& cd = prev.chains[ch];
          if (!(cd.flags & kValue) || prev.groups[cd.group].pieces != 1) continue;
          for (uint32_t i = previous->term_offsets[ca]; i < previous->term_offsets[ca + 1]; ++i)
            if (previous->terms[i].time == TimeKind::ValueCont && previous->terms[i].basis == cd.basis)
              cd.flags = static_cast<uint8_t>(cd.flags & ~kLastStored);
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

Status Evaluator::setGridSegment(uint32_t index, GridFrameReader reader, bool forward_only) {
  if (index >= segment_count_) return Status(ErrorCode::InvalidArgument, "segment index out of range");
  const Segment& f = reader.segment();
  if (!f.grid || f.frame_end < f.frame_begin || reader.valuesPerFrame() != 3ull * vertex_count_ ||
      !(f.grid_step >= kGridMinStep && f.grid_step <= kGridMaxStep))
    return corrupt("grid segment does not match the vertices");
  if (!std::isfinite(f.t0) || !std::isfinite(f.t1) || f.t1 < f.t0) return corrupt("segment has a bad time range");
  SegmentData sd;
  sd.t0 = f.t0;
  sd.t1 = f.t1;
  sd.grid = true;
  sd.frame_begin = f.frame_begin;
  sd.frames = reader.frameCount();
  sd.grid_step = f.grid_step;
  sd.windowed = true;
  sd.forward_only = forward_only;
  sd.grid_q.assign(std::min<size_t>(2, sd.frames) * reader.valuesPerFrame(), 0);
  sd.reader = std::move(reader);
  if (sd.reader.nextFrame() != 0 && !sd.reader.rewind())
    return Status(ErrorCode::InvalidArgument, "setGridSegment: the reader has dropped its first frames");
  sd.loaded = true;
  segments_[index] = std::move(sd);
  return Status();
}

const int32_t* Evaluator::SegmentData::windowFrame(uint32_t k) const {
  if (!windowed || window == 0) return nullptr;
  const size_t n = reader.valuesPerFrame();
  const uint32_t newest_frame = reader.nextFrame() - 1;
  if (k == newest_frame) return grid_q.data() + newest * n;
  if (window == 2 && k + 1 == newest_frame) return grid_q.data() + (1 - newest) * n;
  return nullptr;
}

namespace {
// tau of t in a segment, as evaluate() computes it.
template <typename S>
double segmentTau(const S& seg, double t) {
  return seg.t1 > seg.t0 ? (t - seg.t0) / (seg.t1 - seg.t0) : 0.0;
}
// The time evaluate() hands evaluateGrid for t in `seg` (through tau).
template <typename S>
double gridTime(const S& seg, double t) {
  return seg.t0 + segmentTau(seg, t) * (seg.t1 - seg.t0);
}
}  // namespace

uint32_t Evaluator::gridDecodeTarget(const SegmentData& seg, double t) const {
  uint32_t first = 0, last = 0;
  gridFramesFor(seg, t, &first, &last);
  return std::max<uint32_t>(last, seg.frames > 1 ? 1 : 0);
}

Status Evaluator::prepareGrid(double t, uint32_t* decoded) {
  if (decoded) *decoded = 0;
  if (std::isfinite(t)) t = policyTime(t);
  const int si = segmentForPolicyTime(t);
  if (si < 0) return Status(ErrorCode::NotAvailable, "no loaded segment holds t = " + std::to_string(t));
  SegmentData& seg = segments_[si];
  if (!seg.windowed) return Status();
  const double tg = gridTime(seg, t);
  if (gridFramesHeld(seg, tg)) return Status();
  const uint32_t target = gridDecodeTarget(seg, tg);
  if (target >= seg.reader.framesHeld())
    return Status(ErrorCode::NotAvailable, "the grid frames around t = " + std::to_string(t) + " are not held (loadGridSegment's until)");
  if (seg.reader.nextFrame() > target) {  // a backward seek: from the segment's first frame
    if (!seg.reader.rewind())
      return Status(ErrorCode::NotAvailable, "the grid frames around t = " + std::to_string(t) + " were dropped (forward_only)");
    seg.window = 0;
  }
  const size_t n = seg.reader.valuesPerFrame();
  int32_t* half[2] = {seg.grid_q.data(), seg.grid_q.data() + (seg.frames > 1 ? n : 0)};
  while (seg.reader.nextFrame() <= target) {
    const uint32_t f = seg.reader.nextFrame();
    // Window 0: into half 0; 1: the free half; 2: over the older frame (in place).
    const uint8_t out = seg.window == 0 ? 0 : static_cast<uint8_t>(1 - seg.newest);
    const Status st = seg.reader.decodeNext(f >= 1 ? half[seg.newest] : nullptr, f >= 2 ? half[1 - seg.newest] : nullptr,
                                            half[out]);
    if (!st.ok()) {
      if (!seg.reader.rewind()) seg = SegmentData();  // the frames before are gone: set it again
      else seg.window = 0;
      return st;
    }
    seg.newest = out;
    seg.window = std::min<uint32_t>(2, seg.window + 1);
    if (decoded) ++*decoded;
  }
  if (seg.forward_only) seg.reader.dropDecoded();
  return Status();
}

void Evaluator::dropSegment(uint32_t index) {
  if (index < segment_count_) segments_[index] = SegmentData();
}

Status Evaluator::windowSegment(uint32_t index, double t_lo, double t_hi) {
  if (index >= segment_count_ || !segments_[index].loaded)
    return Status(ErrorCode::InvalidArgument, "windowSegment: segment not loaded");
  if (!(t_lo <= t_hi)) return Status(ErrorCode::InvalidArgument, "windowSegment: bad time range");
  SegmentData& seg = segments_[index];
  if (seg.grid) return Status();
  if (seg.curves_windowed) return Status(ErrorCode::InvalidArgument, "windowSegment: the segment is windowed already");
  // tau is monotone in t (evaluate computes it the same way), so every t in [t_lo, t_hi]
  // has its tau in [tau_lo, tau_hi], and its piece between those of the two ends.
  const double tau_lo = std::min(1.0, std::max(0.0, segmentTau(seg, t_lo)));
  const double tau_hi = std::min(1.0, std::max(0.0, segmentTau(seg, t_hi)));
  std::vector<float> knots;
  for (KnotGroup& g : seg.groups) {
    const float* all = seg.knots.data() + g.knot_begin;
    const uint32_t lo = findPiece(all, g.pieces, tau_lo), hi = findPiece(all, g.pieces, tau_hi);
    g.lo = static_cast<uint16_t>(lo);
    g.hi = static_cast<uint16_t>(hi);
    g.first = static_cast<uint16_t>(lo >= 2 ? lo - 2 : 0);
    const uint32_t from = std::max<uint32_t>(g.first, 1), to = std::min<uint32_t>(g.pieces, hi + 1);  // knots k_from .. k_to
    const uint32_t at = static_cast<uint32_t>(knots.size());
    knots.insert(knots.end(), all + (from - 1), all + to);
    g.knot_begin = at;
  }
  // Each chain's rows first - 1 (the row before, for a continued Value chain) .. min(K, hi + 1),
  // after a U8 chain's column bases.
  std::vector<uint8_t> q8;
  std::vector<int16_t> q16;
  std::vector<int32_t> q32;
  std::vector<double> qd;
  std::vector<int64_t> q;  // a chain's rows held, as integers
  for (ChainData& c : seg.chains) {
    const KnotGroup& g = seg.groups[c.group];
    const size_t n = rowSize(c);
    const size_t before = (c.flags & kValue) && (c.flags & kCont) ? n : 0;  // the row before row `first`
    const size_t last = std::min<uint32_t>(g.pieces, g.hi + 1u);
    const size_t begin = c.row + n * g.first - before, end = c.row + n * (last + 1);  // c.row: row 0 (not windowed)
    if (c.width == Width::F64) {
      c.row = static_cast<uint32_t>(qd.size() + before);
      qd.insert(qd.end(), seg.qd.begin() + static_cast<long>(begin), seg.qd.begin() + static_cast<long>(end));
      continue;
    }
    // The q of the rows held, then the narrowest exact form for them alone (a few rows:
    // int16 often beats a byte over per-column bases).
    q.clear();
    int32_t base[8] = {};
    const bool bytes = c.width == Width::U8 || c.width == Width::U8S;
    if (bytes) u8Bases(seg.q8, c, base);
    for (size_t i = begin; i < end; ++i)
      q.push_back(bytes ? int64_t(base[(i - begin) % n]) + seg.q8[i]
                  : c.width == Width::I16 ? int64_t(seg.q16[i])
                                          : int64_t(seg.q32[i]));
    storeRows(q, n, before, &c, &q8, &q16, &q32);
  }
  seg.knots = std::move(knots);
  seg.q8 = std::move(q8);
  seg.q16 = std::move(q16);
  seg.q32 = std::move(q32);
  seg.qd = std::move(qd);
  seg.curves_windowed = true;
  seg.tau_lo = tau_lo;
  seg.tau_hi = tau_hi;
  return Status();
}

bool Evaluator::segmentHolds(uint32_t index, double t) const {
  if (index >= segment_count_ || !segments_[index].loaded) return false;
  const SegmentData& seg = segments_[index];
  if (seg.windowed) {  // a grid segment of setGridSegment: the frames t needs are held or reachable
    const double tg = gridTime(seg, t);
    if (gridFramesHeld(seg, tg)) return true;
    const uint32_t target = gridDecodeTarget(seg, tg);
    return target < seg.reader.framesHeld() && (seg.reader.nextFrame() <= target || seg.reader.canRewind());
  }
  return seg.holdsTau(segmentTau(seg, t));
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
  std::vector<float> local;                       // 3 * max curve points: w per axis, axis-major
  std::vector<float> poly;                        // 9 * max curve points: S_1..S_3 of Poly blocks, per axis
  std::vector<float> offsets;                     // 3 * max curve points: a curve's narrow offsets as floats
  std::vector<PartTransform> transforms;          // motion parts at the current t
  std::vector<Evaluator::GroupPiece> pieces;      // per knot group its piece at tau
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
template <typename I>
__attribute__((always_inline)) inline void writePoints(uint32_t n, const I* chain, const float* lx, const uint16_t* part,
                                                       const PartTransform* transforms, float* positions) {
  const float* ly = lx + n;
  const float* lz = ly + n;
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

__attribute__((always_inline)) inline void Evaluator::polyBlock(uint32_t block, uint32_t n, float* s) const {
  const uint32_t at = block_start_[block];
  if (!u16_.empty()) polyFunctions(u16_.data() + at, n, u_scale_, s);
  else polyFunctions(u32_.data() + at, n, u_scale_, s);
}

__attribute__((always_inline)) inline const float* Evaluator::curveOffsets(const CurveData& cd, float* scratch) const {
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
void Evaluator::evaluateCurves(const SegmentData& seg, double tau, uint32_t curve_begin, uint32_t curve_end,
                               const PartTransform* transforms, float* positions) const {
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
  for (uint32_t g = group_begin; g < group_end; ++g) {
    const KnotGroup& kg = seg.groups[g];
    const float* knots = seg.knots.data() + kg.knot_begin;
    const uint32_t shift = kg.shift();  // a window searches its pieces lo..hi (all unless windowed)
    const uint32_t p = (kg.lo - 1u) + findPiece(knots + (kg.lo - 1u - shift), kg.hi - kg.lo + 1u, tau);
    groupPiece(knots, shift, kg.first, kg.pieces, p, tau, kg.prev_lo, kg.start_ratio, &pieces[g - group_begin]);
  }
  const GroupPiece* gps = pieces.data() - group_begin;
  for (uint32_t ch = seg.chainAt(3 * curve_begin); ch < seg.chainAt(3 * curve_end); ++ch) {
    const ChainData& c = seg.chains[ch];
    const uint32_t n = (c.flags & kValue) ? 4 : 8;
    const size_t first = c.row + static_cast<size_t>(n) * (gps[c.group].r - 1) - ((c.flags & kValue) && gps[c.group].p > 1 ? 4 : 0);
    const char* at = c.width == Width::I16   ? reinterpret_cast<const char*>(seg.q16.data() + first)
                     : c.width == Width::I32 ? reinterpret_cast<const char*>(seg.q32.data() + first)
                     : c.width >= Width::U8  ? reinterpret_cast<const char*>(seg.q8.data() + first)
                                             : reinterpret_cast<const char*>(seg.qd.data() + first);
    __builtin_prefetch(at);
    __builtin_prefetch(at + (c.width >= Width::U8 ? 15 : c.width == Width::I16 ? 31 : 63));
  }
  const bool any_extras = !seg.extra_off.empty();
  for (uint32_t c = curve_begin; c < curve_end; ++c) {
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
      if (!chain16_.empty()) writePoints(n, chain16_.data() + cd.first_point, lx, part, transforms, positions);
      else writePoints(n, chain32_.data() + cd.first_point, lx, part, transforms, positions);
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
    if (!chain16_.empty()) writePoints(n, chain16_.data() + cd.first_point, local.data(), part, transforms, positions);
    else writePoints(n, chain32_.data() + cd.first_point, local.data(), part, transforms, positions);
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

Status Evaluator::evaluate(double t, float* positions, float* normals) const {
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
    if (!motionKnotsCover(t))
      return Status(ErrorCode::NotAvailable, "the motion knots around t = " + std::to_string(t) + " are not held (setMotionKnots)");
    std::vector<PartTransform>& transforms = evalScratch().transforms;
    if (!rot_.empty())
      motionAt(motion_, rot_, trans_, t_start_, fps_, t, &transforms);
    else
      motionAt(motion_, t_start_, fps_, t, &transforms);
    evaluateAllCurves(seg, tau, transforms.data(), positions);
  } else {
    evaluateAllCurves(seg, tau, nullptr, positions);
  }
  if (normals) computeNormals(positions, normals);
  return Status();
}

void Evaluator::gridCoordinate(const SegmentData& seg, double t_start, double fps, double t, uint32_t* k_out,
                               double* w_out) {
  // Frame coordinate of t among the segment's frames (spec "Grid segments"), snapped to
  // a frame within 1e-9 so that source frame times are exact.
  double s = (t - t_start) * fps - seg.frame_begin;
  const double last = static_cast<double>(seg.frames - 1);
  if (!(s > 0)) s = 0;
  if (s > last) s = last;
  const double r = std::nearbyint(s);
  if (std::fabs(s - r) < 1e-9) s = r;
  uint32_t k = static_cast<uint32_t>(s);
  if (k + 1 >= seg.frames) k = seg.frames > 1 ? seg.frames - 2 : 0;
  *k_out = k;
  *w_out = s - k;
}

void Evaluator::gridFramesFor(const SegmentData& seg, double t, uint32_t* first, uint32_t* last) const {
  double w = 0;
  gridCoordinate(seg, t_start_, fps_, t, first, &w);
  *last = (w == 0.0 || seg.frames == 1) ? *first : *first + 1;
}

bool Evaluator::gridFramesHeld(const SegmentData& seg, double t) const {
  if (!seg.windowed) return true;
  uint32_t first = 0, last = 0;
  gridFramesFor(seg, t, &first, &last);
  return seg.windowFrame(first) && seg.windowFrame(last);
}

void Evaluator::evaluateGrid(const SegmentData& seg, double t, float* positions) const {
  uint32_t k = 0;
  double w = 0;
  gridCoordinate(seg, t_start_, fps_, t, &k, &w);
  const size_t n = 3 * static_cast<size_t>(vertex_count_);
  if (!seg.grid_off.empty()) {  // q = base + offset: the same integers as grid_q
    const int32_t* base = seg.grid_base.data();
    const uint16_t* oa = seg.grid_off.data() + k * n;
    if (w == 0.0 || seg.frames == 1) {
      for (size_t i = 0; i < n; ++i) positions[i] = static_cast<float>((base[i] + static_cast<int32_t>(oa[i])) * seg.grid_step);
      return;
    }
    const uint16_t* ob = oa + n;
    for (size_t i = 0; i < n; ++i)
      positions[i] = static_cast<float>((1.0 - w) * ((base[i] + static_cast<int32_t>(oa[i])) * seg.grid_step) +
                                        w * ((base[i] + static_cast<int32_t>(ob[i])) * seg.grid_step));
    return;
  }
  // Every frame in grid_q, or (setGridSegment) the two held (evaluate() checked them).
  const int32_t* a = seg.windowed ? seg.windowFrame(k) : seg.grid_q.data() + k * n;
  if (!a) return;
  if (w == 0.0 || seg.frames == 1) {
    for (size_t i = 0; i < n; ++i) positions[i] = static_cast<float>(a[i] * seg.grid_step);
    return;
  }
  const int32_t* b = seg.windowed ? seg.windowFrame(k + 1) : a + n;
  if (!b) return;
  for (size_t i = 0; i < n; ++i)
    positions[i] = static_cast<float>((1.0 - w) * (a[i] * seg.grid_step) + w * (b[i] * seg.grid_step));
}

void Evaluator::copyTriangles(uint32_t* out) const {
  std::copy(tri16_.begin(), tri16_.end(), out);
  std::copy(tri32_.begin(), tri32_.end(), out);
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

void Evaluator::computeNormals(const float* p, float* normals) const {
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

Evaluator::MemoryBreakdown Evaluator::memoryBreakdown() const {
  MemoryBreakdown m;
  m.space_blocks = s_.size() * sizeof(float) + u16_.size() * sizeof(uint16_t) + u32_.size() * sizeof(uint32_t);
  m.vertex_index = chain16_.size() * sizeof(uint16_t) + chain32_.size() * sizeof(uint32_t);
  m.curve_table = block_start_.size() * sizeof(uint32_t) + block_s0_.size() + curves_.size() * sizeof(CurveData);
  m.triangles = tri16_.size() * sizeof(uint16_t) + tri32_.size() * sizeof(uint32_t);
  m.offsets = offsets_.size() * sizeof(float) + off16_.size() * sizeof(int16_t);
  m.motion = point_part_.size() * sizeof(uint16_t) + (motion_.rot.size() + motion_.trans.size()) * sizeof(int32_t) +
             rot_.bytes() + trans_.bytes() +
             motion_.pivot.size() * sizeof(motion_.pivot[0]) + motion_.rot_exp.size();
  for (const SegmentData& s : segments_) {
    m.grid += s.grid_q.size() * sizeof(int32_t) + s.grid_base.size() * sizeof(int32_t) + s.grid_off.size() * sizeof(uint16_t);
    m.grid_stream += s.reader.heldBytes();
    m.axes += (s.chain_off.size() + s.extra_off.size() + s.group_off.size()) * sizeof(uint32_t);
    m.chains += s.chains.size() * sizeof(ChainData);
    m.knots += s.groups.size() * sizeof(KnotGroup) + s.knots.size() * sizeof(float);
    m.pieces += s.q8.size() + s.q16.size() * sizeof(int16_t) + s.q32.size() * sizeof(int32_t) + s.qd.size() * sizeof(double) +
                s.jump_keys.size() * sizeof(uint64_t) + s.jump_rows.size() * sizeof(double);
    m.extras += s.extras.size() * sizeof(Resolved);
  }
  return m;
}

size_t Evaluator::memoryBytes() const { return memoryBreakdown().total(); }

}  // namespace pdeanim
