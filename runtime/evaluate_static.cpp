// The Evaluator's static part (spec §12.4, §12.5): curves, u and S_b(u_n) per point, static
// offsets, triangles; the memory it holds.
#include "runtime/evaluate_internal.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>

#include "runtime/basis.h"

namespace pdeanim {

using namespace evaluate_detail;

Status EvaluatorCore::initCurves(const Header& header, const std::vector<Curve>& curves,
                             const std::vector<uint32_t>& triangles, const EvaluatorOptions& options) {
  *this = EvaluatorCore();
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

Status EvaluatorCore::setTriangles(const std::vector<uint32_t>& triangles) {
  if (triangles.size() != 3ull * triangle_count_) return corrupt("triangle count does not match the header");
  return storeTriangles(triangles);
}

Status EvaluatorCore::storeTriangles(const std::vector<uint32_t>& triangles) {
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

Status EvaluatorCore::initStatic(const Encoded& e, const EvaluatorOptions& options) {
  PDEANIM_RETURN_IF_ERROR(initCurves(e.header, e.curves, e.triangles, options));
  return setMotion(e.motion);
}

Status EvaluatorCore::init(const Encoded& encoded, const EvaluatorOptions& options) {
  PDEANIM_RETURN_IF_ERROR(initStatic(encoded, options));
  if (encoded.segments.size() != segment_count_) return corrupt("segment count does not match the header");
  for (const Segment& s : encoded.segments) PDEANIM_RETURN_IF_ERROR(addSegment(s));
  return Status();
}

void EvaluatorCore::copyTriangles(uint32_t* out) const {
  std::copy(tri16_.begin(), tri16_.end(), out);
  std::copy(tri32_.begin(), tri32_.end(), out);
}

EvaluatorCore::MemoryBreakdown EvaluatorCore::memoryBreakdown() const {
  MemoryBreakdown m;
  m.space_blocks = s_.size() * sizeof(float) + u16_.size() * sizeof(uint16_t) + u32_.size() * sizeof(uint32_t);
  m.vertex_index = chain16_.size() * sizeof(uint16_t) + chain32_.size() * sizeof(uint32_t);
  m.curve_table = block_start_.size() * sizeof(uint32_t) + block_s0_.size() + curves_.size() * sizeof(CurveData) +
                  curve_span_.size() * sizeof(uint32_t);
  m.triangles = tri16_.size() * sizeof(uint16_t) + tri32_.size() * sizeof(uint32_t);
  m.offsets = offsets_.size() * sizeof(float) + off16_.size() * sizeof(int16_t);
  m.motion = point_part_.size() * sizeof(uint16_t) + (motion_.rot.size() + motion_.trans.size()) * sizeof(int32_t) +
             rot_.bytes() + trans_.bytes() +
             motion_.pivot.size() * sizeof(motion_.pivot[0]) + motion_.rot_exp.size();
  for (const SegmentData& s : segments_) s.addMemory(&m);
  return m;
}

void EvaluatorCore::SegmentData::addMemory(MemoryBreakdown* m) const {
  m->grid += grid_q.size() * sizeof(int32_t) + grid_base.size() * sizeof(int32_t) + grid_off.size() * sizeof(uint16_t);
  m->grid_stream += reader.heldBytes();
  m->axes += (chain_off.size() + extra_off.size() + group_off.size()) * sizeof(uint32_t);
  m->chains += chains.size() * sizeof(ChainData);
  m->knots += groups.size() * sizeof(KnotGroup) + knots.size() * sizeof(float) + knot_idx.size() +
              knot_values.size() * sizeof(float);
  m->pieces += q8.size() + q16.size() * sizeof(int16_t) + q32.size() * sizeof(int32_t) + qd.size() * sizeof(double) +
               jump_keys.size() * sizeof(uint64_t) + jump_rows.size() * sizeof(double);
  m->extras += extras.size() * sizeof(Resolved);
}

EvaluatorCore::PreparedSegment::PreparedSegment() = default;
// A moved-from PreparedSegment is empty, index included.
EvaluatorCore::PreparedSegment::PreparedSegment(PreparedSegment&& o) noexcept
    : index(std::exchange(o.index, UINT32_MAX)), data(std::move(o.data)) {}
EvaluatorCore::PreparedSegment& EvaluatorCore::PreparedSegment::operator=(PreparedSegment&& o) noexcept {
  index = std::exchange(o.index, UINT32_MAX);
  data = std::move(o.data);
  return *this;
}
EvaluatorCore::PreparedSegment::~PreparedSegment() = default;

size_t EvaluatorCore::PreparedSegment::bytes() const {
  if (!data) return 0;
  MemoryBreakdown m;
  data->addMemory(&m);
  return m.total();
}

EvaluatorCore::PreparedSegment EvaluatorCore::takeSegment(uint32_t index) {
  PreparedSegment p;
  if (index < segment_count_ && segments_[index].loaded) {
    p.index = index;
    p.data = std::make_unique<SegmentData>(std::move(segments_[index]));
  }
  if (index < segment_count_) segments_[index] = SegmentData();
  return p;
}

void EvaluatorCore::installSegment(PreparedSegment* p) {
  if (p->data && p->index < segment_count_) segments_[p->index] = std::move(*p->data);
  p->data.reset();
  p->index = UINT32_MAX;
}

size_t EvaluatorCore::memoryBytes() const { return memoryBreakdown().total(); }

void EvaluatorCore::buildCurveSpans() {
  if (!curve_span_.empty()) return;
  std::vector<uint32_t> span(2 * static_cast<size_t>(curves_.size()));
  for (size_t c = 0; c < curves_.size(); ++c) {
    const CurveData& cd = curves_[c];
    uint32_t lo = UINT32_MAX, hi = 0;
    for (uint32_t i = cd.first_point; i < cd.first_point + cd.count; ++i) {
      const uint32_t v = chain16_.empty() ? chain32_[i] : chain16_[i];
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    span[2 * c] = lo;
    span[2 * c + 1] = hi;
  }
  curve_span_ = std::move(span);
}

}  // namespace pdeanim
