#include "format/validate.h"

#include <array>
#include <cmath>
#include <vector>

#include "format/chunks.h"
#include "format/payloads.h"

namespace pdeanim {
namespace {

Status corrupt(const std::string& m) { return Status(ErrorCode::Corrupt, m); }
Status overLimit(const std::string& what, uint64_t value, uint64_t limit) {
  return Status(ErrorCode::LimitExceeded,
                what + " " + std::to_string(value) + " exceeds the limit of " + std::to_string(limit));
}

bool finiteNonNegative(double v) { return std::isfinite(v) && v >= 0.0; }

const char* const kAxisName[3] = {"x", "y", "z"};

std::string curveAxis(size_t c, size_t a) {
  return "curve " + std::to_string(c) + " axis " + kAxisName[a];
}

}  // namespace

// --- Value rules (spec invariants 11 "Frame count" and 12 "Value bounds"); one
// --- function each, shared by every version's reader.
namespace {

// Frame_Count against the time range and fps: source frame f is at t_start + f / fps,
// so the range [t_start, t_end] spans frame_count - 1 frame intervals, to within less
// than one frame (kFrameTolerance: a v1.0 file may end part of a frame after its last
// source frame, as tests/data/v1.0/tiny.pdeanim does). A count that does not match is
// Corrupt: a reader never sizes anything from a count that disagrees with what it
// describes, and this leaves a patched Frame_Count no room beyond one frame.
constexpr double kFrameTolerance = 1.0;  // frames, exclusive
Status checkFrameCount(const Header& h) {
  const double span = (h.t_end - h.t_start) * h.fps;  // fps, times finite (checked before)
  if (!(std::fabs(span - (static_cast<double>(h.frame_count) - 1.0)) < kFrameTolerance))  // also NaN/Inf
    return corrupt("frame_count " + std::to_string(h.frame_count) + " does not match the time range and fps: (t_end - t_start) * fps + 1 = " +
                   std::to_string(span + 1.0));
  return Status();
}

// A segment's source frames against its time range: frame_begin is at t0, frame_end at t1.
Status checkSegmentFrames(const Header& h, const Segment& s) {
  const double begin = (s.t0 - h.t_start) * h.fps, end = (s.t1 - h.t_start) * h.fps;
  if (!(std::fabs(begin - s.frame_begin) < kFrameTolerance && std::fabs(end - s.frame_end) < kFrameTolerance))
    return corrupt("frame range [" + std::to_string(s.frame_begin) + ", " + std::to_string(s.frame_end) +
                   "] does not match the segment's times at fps");
  return Status();
}

// Every stored value is bounded so that a decoded position is always finite: each
// coefficient |q * 2^stepExp(j)| and each detail offset |q * 2^offset_exp| is at most
// 2^kMaxValueExp (about 1.8e19 scene units). With |T_a|, |S_b| <= 1 and at most 1024
// terms a curve and axis, the plain (non-Hermite) sum stays below 2^76, far inside
// float32 (2^128). A file outside these bounds is Corrupt.
constexpr int kMaxValueExp = 64;
bool valueInBounds(int32_t q, int exp) {
  return q == 0 || std::ldexp(std::fabs(static_cast<double>(q)), exp) <= std::ldexp(1.0, kMaxValueExp);
}

}  // namespace

Status validateHeader(const Header& h, const Limits& limits) {
  if ((h.flags & ~(kHeaderFlagMotion | kHeaderFlagFrameInterpolation)) != 0)
    return Status(ErrorCode::ReservedBitSet, "header flags are " + std::to_string(h.flags) +
                                                 ", only bits 0 (motion frames) and 3 (frame interpolation) are defined");
  if (h.vertex_count == 0) return corrupt("vertex_count is 0");
  if (h.vertex_count > limits.max_vertices) return overLimit("vertex_count", h.vertex_count, limits.max_vertices);
  if (h.triangle_count > limits.max_triangles) return overLimit("triangle_count", h.triangle_count, limits.max_triangles);
  if (h.curve_count == 0) return corrupt("curve_count is 0");
  if (h.curve_count > limits.max_curves) return overLimit("curve_count", h.curve_count, limits.max_curves);
  if (h.curve_count > h.vertex_count)
    return corrupt("curve_count " + std::to_string(h.curve_count) + " > vertex_count " + std::to_string(h.vertex_count));
  if (h.segment_count == 0) return corrupt("segment_count is 0");
  if (h.segment_count > limits.max_segments) return overLimit("segment_count", h.segment_count, limits.max_segments);
  if (h.frame_count == 0) return corrupt("frame_count is 0");
  if (!std::isfinite(h.fps) || h.fps <= 0.0) return corrupt("fps is not finite and > 0");
  if (!std::isfinite(h.t_start) || !std::isfinite(h.t_end) || h.t_start > h.t_end)
    return corrupt("t_start, t_end are not finite with t_start <= t_end");
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(h.bbox_min[a]) || !std::isfinite(h.bbox_max[a]) || h.bbox_min[a] > h.bbox_max[a])
      return corrupt(std::string("bbox on axis ") + kAxisName[a] + " is not finite with min <= max");
  if (!finiteNonNegative(h.max_error)) return corrupt("max_error is not finite and >= 0");
  if (!finiteNonNegative(h.error_bound)) return corrupt("error_bound is not finite and >= 0");
  if (h.u_bits < 1 || h.u_bits > 24) return corrupt("u_bits " + std::to_string(h.u_bits) + " is not in 1..24");
  if (h.param > 2) return corrupt("param " + std::to_string(h.param) + " is not 0, 1 or 2");
  return checkFrameCount(h);
}

Status validateTriangles(const Header& h, const std::vector<uint32_t>& triangles) {
  if (triangles.size() != 3ull * h.triangle_count)
    return corrupt("triangles has " + std::to_string(triangles.size()) + " indices, 3 * triangle_count is " +
                   std::to_string(3ull * h.triangle_count));
  for (size_t i = 0; i < triangles.size(); ++i)
    if (triangles[i] >= h.vertex_count)
      return corrupt("triangle " + std::to_string(i / 3) + ": vertex index " + std::to_string(triangles[i]) +
                     " >= vertex_count " + std::to_string(h.vertex_count));
  return Status();
}

Status validateChains(const Header& h, const std::vector<Curve>& curves, const Limits& limits) {
  if (curves.size() != h.curve_count)
    return corrupt(std::to_string(curves.size()) + " curves, curve_count is " + std::to_string(h.curve_count));
  std::vector<uint8_t> seen(h.vertex_count, 0);
  uint64_t total = 0;
  for (size_t c = 0; c < curves.size(); ++c) {
    const Curve& curve = curves[c];
    if (curve.vertices.empty()) return corrupt("curve " + std::to_string(c) + " has no vertices");
    total += curve.vertices.size();
    if (total > h.vertex_count)
      return corrupt("curves hold more than vertex_count " + std::to_string(h.vertex_count) + " vertices");
    for (size_t n = 0; n < curve.vertices.size(); ++n) {
      const uint32_t v = curve.vertices[n];
      if (v >= h.vertex_count)
        return corrupt("curve " + std::to_string(c) + " point " + std::to_string(n) + ": vertex " + std::to_string(v) +
                       " >= vertex_count " + std::to_string(h.vertex_count));
      if (seen[v]) return corrupt("curve " + std::to_string(c) + " point " + std::to_string(n) + ": vertex " +
                                  std::to_string(v) + " is already on a curve");
      seen[v] = 1;
    }
    for (size_t a = 0; a < 3; ++a) {
      const auto& bases = curve.bases[a];
      if (bases.empty()) return corrupt(curveAxis(c, a) + " has no space basis");
      if (bases.size() > limits.max_bases_per_curve_axis || bases.size() > 256)
        return overLimit(curveAxis(c, a) + ": basis count", bases.size(),
                         limits.max_bases_per_curve_axis < 256 ? limits.max_bases_per_curve_axis : 256);
      for (size_t b = 0; b < bases.size(); ++b) {
        const uint8_t kind = static_cast<uint8_t>(bases[b].kind);
        if (kind >= kSpaceKindCount)
          return corrupt(curveAxis(c, a) + " basis " + std::to_string(b) + ": space kind " + std::to_string(kind) +
                         " is not 0..2");
        if (bases[b].kind != SpaceKind::Poly && !finiteNonNegative(bases[b].k))
          return corrupt(curveAxis(c, a) + " basis " + std::to_string(b) + ": K is not finite and >= 0");
      }
    }
  }
  if (total != h.vertex_count)
    return corrupt("curves hold " + std::to_string(total) + " vertices, vertex_count is " + std::to_string(h.vertex_count));
  return Status();
}

Status validateParams(const Header& h, const std::vector<Curve>& curves) {
  const uint32_t u_max = (1u << h.u_bits) - 1u;  // u_bits in 1..24 (validateHeader)
  bool any_chord = false, any_per_axis = false;
  for (size_t c = 0; c < curves.size(); ++c) {
    const Curve& curve = curves[c];
    const uint8_t kind = static_cast<uint8_t>(curve.param);
    if (kind > 1) return corrupt("curve " + std::to_string(c) + ": param kind " + std::to_string(kind) + " is not 0 or 1");
    const size_t expected = curve.vertices.size() * (curve.param == ParamKind::Chord ? 1 : 3);
    if (curve.uq.size() != expected)
      return corrupt("curve " + std::to_string(c) + ": " + std::to_string(curve.uq.size()) + " u values, expected " +
                     std::to_string(expected));
    for (size_t i = 0; i < curve.uq.size(); ++i)
      if (curve.uq[i] > u_max)
        return corrupt("curve " + std::to_string(c) + ": u value " + std::to_string(i) + " is " +
                       std::to_string(curve.uq[i]) + " >= 2^u_bits");
    (curve.param == ParamKind::Chord ? any_chord : any_per_axis) = true;
  }
  const uint8_t expected_param = any_chord && any_per_axis ? 2 : (any_per_axis ? 1 : 0);
  if (h.param != expected_param)
    return corrupt("header param " + std::to_string(h.param) + " does not match the curves (expected " +
                   std::to_string(expected_param) + ")");
  return Status();
}

Status validateMetadata(const std::string& json, const Limits& limits) {
  if (json.size() > limits.max_metadata_bytes) return overLimit("metadata size", json.size(), limits.max_metadata_bytes);
  // Well-formed UTF-8 (RFC 3629): no overlong forms, no surrogates, <= U+10FFFF.
  const auto* s = reinterpret_cast<const uint8_t*>(json.data());
  const size_t n = json.size();
  for (size_t i = 0; i < n;) {
    const uint8_t b = s[i];
    size_t len;
    uint32_t cp, min;
    if (b < 0x80) { ++i; continue; }
    if ((b & 0xE0) == 0xC0) { len = 2; cp = b & 0x1F; min = 0x80; }
    else if ((b & 0xF0) == 0xE0) { len = 3; cp = b & 0x0F; min = 0x800; }
    else if ((b & 0xF8) == 0xF0) { len = 4; cp = b & 0x07; min = 0x10000; }
    else return corrupt("metadata is not valid UTF-8 at byte " + std::to_string(i));
    if (n - i < len) return corrupt("metadata is not valid UTF-8 at byte " + std::to_string(i));
    for (size_t k = 1; k < len; ++k) {
      if ((s[i + k] & 0xC0) != 0x80) return corrupt("metadata is not valid UTF-8 at byte " + std::to_string(i));
      cp = (cp << 6) | (s[i + k] & 0x3F);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
      return corrupt("metadata is not valid UTF-8 at byte " + std::to_string(i));
    i += len;
  }
  return Status();
}

Status validateDetail(const std::vector<Curve>& curves) {
  for (size_t c = 0; c < curves.size(); ++c) {
    const size_t n = curves[c].offsets.size();
    if (n != 0 && n != 3 * curves[c].vertices.size())
      return corrupt("curve " + std::to_string(c) + ": " + std::to_string(n) + " offsets, expected 0 or " +
                     std::to_string(3 * curves[c].vertices.size()));
    for (size_t i = 0; i < n; ++i)
      if (!valueInBounds(curves[c].offsets[i], curves[c].offset_exp))
        return corrupt("curve " + std::to_string(c) + ": offset " + std::to_string(i) + " exceeds 2^" +
                       std::to_string(kMaxValueExp) + " in magnitude");
  }
  return Status();
}

namespace {

// True if slot [begin, end) of segment p holds a Hermite chain on basis b (any
// HermiteEnd on it: chains are validated when their own segment is).
bool hasChain(const Segment& p, size_t slot, uint8_t b) {
  for (uint32_t t = p.term_offsets[slot]; t < p.term_offsets[slot + 1]; ++t)
    if (p.terms[t].time == TimeKind::HermiteEnd && p.terms[t].basis == b) return true;
  return false;
}

// (2.2) True if slot of segment p holds a Value chain on basis b whose last piece's two
// values are stored in p: at least two ValueKnot terms, or a ValueStart and one
// ValueKnot (so a ValueCont after it needs p alone, spec 12.6).
bool hasValueChain(const Segment& p, size_t slot, uint8_t b) {
  int knots = 0;
  bool stored_start = false;
  for (uint32_t t = p.term_offsets[slot]; t < p.term_offsets[slot + 1]; ++t) {
    if (p.terms[t].basis != b) continue;
    knots += p.terms[t].time == TimeKind::ValueKnot;
    stored_start = stored_start || p.terms[t].time == TimeKind::ValueStart;
  }
  return knots >= 2 || (knots == 1 && stored_start);
}

}  // namespace

namespace {

// basis_count(c, a): the number of space bases of curve c on axis a.
template <typename BasisCount>
Status validateSegmentShape(const Header& h, size_t curve_count, BasisCount basis_count_of, const Segment& s,
                            size_t index, const Segment* previous, const Limits& limits) {
  if (!std::isfinite(s.t0) || !std::isfinite(s.t1) || s.t0 > s.t1)
    return corrupt("t0, t1 are not finite with t0 <= t1");
  // A zero-length segment would cover no time (spec "Which segment"), so it is allowed
  // only as the single segment of a one-instant animation.
  if (s.t0 == s.t1 && h.segment_count != 1) return corrupt("zero-length segment (t0 == t1) among several");
  if (s.frame_begin > s.frame_end || s.frame_end >= h.frame_count)
    return corrupt("frame range [" + std::to_string(s.frame_begin) + ", " + std::to_string(s.frame_end) +
                   "] is not inside [0, frame_count " + std::to_string(h.frame_count) + ")");
  PDEANIM_RETURN_IF_ERROR(checkSegmentFrames(h, s));
  if (s.grid) {  // 2.0 grid segment
    if (!s.terms.empty() || !s.term_offsets.empty()) return corrupt("a grid segment has terms");
    if (!(s.grid_step >= kGridMinStep && s.grid_step <= kGridMaxStep))
      return corrupt("grid step is not a finite number in [2^-40, 2^30]");
    if (s.grid_q.size() != 3ull * h.vertex_count * (uint64_t(s.frame_end) - s.frame_begin + 1))
      return corrupt("grid segment does not hold 3 * vertex_count values per frame");
    for (int32_t q : s.grid_q)
      if (q > kGridMaxQ || q < -kGridMaxQ) return corrupt("a grid value exceeds 2^30 in magnitude");
    if (s.grid_predictor < 1 || s.grid_predictor > 4) return corrupt("grid predictor is not 1 to 4");
    if (!gridResidualsFit(s, h.vertex_count)) return corrupt("a grid residual does not fit 32 bits");
    return Status();
  }
  const size_t slots = 3ull * curve_count;
  if (s.term_offsets.size() != slots + 1)
    return corrupt("term_offsets has " + std::to_string(s.term_offsets.size()) + " entries, expected 3 * curve_count + 1 = " +
                   std::to_string(slots + 1));
  if (s.term_offsets[0] != 0) return corrupt("term_offsets[0] is not 0");
  if (s.term_offsets[slots] != s.terms.size())
    return corrupt("term_offsets ends at " + std::to_string(s.term_offsets[slots]) + ", there are " +
                   std::to_string(s.terms.size()) + " terms");
  // Monotonic first, so that every offset is <= terms.size() before any is used.
  for (size_t slot = 0; slot < slots; ++slot)
    if (s.term_offsets[slot + 1] < s.term_offsets[slot])
      return corrupt("term_offsets decreases at " + curveAxis(slot / 3, slot % 3));
  const bool previous_ok = previous != nullptr && previous->term_offsets.size() == slots + 1;
  // Per basis of the current slot: 0 no chain, 1 Hermite started, 2 has ends, 3 Value
  // started, 4 has knots, 5 just after a HermiteJump (an end must follow); and its last
  // knot.
  std::vector<uint8_t> chain;
  std::vector<float> knot;
  for (size_t slot = 0; slot < slots; ++slot) {
    const size_t c = slot / 3, a = slot % 3;
    const uint32_t begin = s.term_offsets[slot], end = s.term_offsets[slot + 1];
    if (end - begin > limits.max_terms_per_curve_axis)
      return overLimit(curveAxis(c, a) + ": term count", end - begin, limits.max_terms_per_curve_axis);
    const size_t basis_count = basis_count_of(c, a);
    chain.assign(basis_count, 0);
    knot.assign(basis_count, 0.0f);
    for (uint32_t t = begin; t < end; ++t) {
      const Term& term = s.terms[t];
      const std::string where = curveAxis(c, a) + " term " + std::to_string(t - begin);
      if (term.basis >= basis_count)
        return corrupt(where + ": term basis index " + std::to_string(term.basis) + " >= " + std::to_string(basis_count));
      const uint8_t kind = static_cast<uint8_t>(term.time);
      if (!timeKindDefined(kind)) return corrupt(where + ": time kind " + std::to_string(kind) + " is not 0..10");
      for (int j = timeKindCoefficientCount(term.time); j < 8; ++j)
        if (term.q[j] != 0) return corrupt(where + ": a coefficient the time kind does not store is not 0");
      for (int j = 0; j < 8; ++j)
        if (!valueInBounds(term.q[j], term.stepExp(j)))
          return corrupt(where + ": coefficient " + std::to_string(j) + " exceeds 2^" + std::to_string(kMaxValueExp) +
                         " in magnitude");
      const uint8_t b = term.basis;
      switch (term.time) {
        case TimeKind::Exp:
        case TimeKind::Trig:
          if (!finiteNonNegative(term.m)) return corrupt(where + ": M is not finite and >= 0");
          break;
        case TimeKind::HermiteCont:
          if (index == 0) return corrupt(where + ": HermiteCont in the first segment");
          if (term.step_exp != 0 || term.q != std::array<int32_t, 8>{})
            return corrupt(where + ": HermiteCont with non-zero q or step_exp");
          if (previous != nullptr && previous->grid)
            return corrupt(where + ": HermiteCont after a grid segment (it has no chain to continue)");
          if (previous_ok && !hasChain(*previous, slot, b))
            return corrupt(where + ": HermiteCont without a chain on basis " + std::to_string(b) +
                           " in the previous segment");
          [[fallthrough]];
        case TimeKind::HermiteStart:
          if (chain[b] != 0) return corrupt(where + ": second Hermite chain start on basis " + std::to_string(b));
          chain[b] = 1;
          break;
        case TimeKind::ValueCont:
          if (index == 0) return corrupt(where + ": ValueCont in the first segment");
          if (term.step_exp != 0) return corrupt(where + ": ValueCont with non-zero step_exp");
          if (previous != nullptr && previous->grid)
            return corrupt(where + ": ValueCont after a grid segment (it has no chain to continue)");
          if (previous_ok && !hasValueChain(*previous, slot, b))
            return corrupt(where + ": ValueCont without a Value chain on basis " + std::to_string(b) +
                           " whose last piece is stored in the previous segment");
          [[fallthrough]];
        case TimeKind::ValueStart:
          if (chain[b] != 0) return corrupt(where + ": second chain start on basis " + std::to_string(b));
          chain[b] = 3;
          break;
        case TimeKind::ValueKnot:
          if (chain[b] == 0) return corrupt(where + ": ValueKnot before a chain start on basis " + std::to_string(b));
          if (chain[b] == 1 || chain[b] == 2 || chain[b] == 5)
            return corrupt(where + ": ValueKnot in a Hermite chain on basis " + std::to_string(b) + " (mixing is not allowed)");
          if (!(std::isfinite(term.m) && term.m > knot[b] && term.m <= 1.0f))
            return corrupt(where + ": Value knot M is not in (previous knot, 1]");
          chain[b] = 4;
          knot[b] = term.m;
          break;
        case TimeKind::HermiteEnd:
          if (chain[b] == 0) return corrupt(where + ": HermiteEnd before a chain start on basis " + std::to_string(b));
          if (chain[b] == 3 || chain[b] == 4)
            return corrupt(where + ": HermiteEnd in a Value chain on basis " + std::to_string(b) + " (mixing is not allowed)");
          if (!(std::isfinite(term.m) && term.m > knot[b] && term.m <= 1.0f))
            return corrupt(where + ": Hermite knot M is not in (previous knot, 1]");
          chain[b] = 2;
          knot[b] = term.m;
          break;
        case TimeKind::HermiteJump:  // 2.2: between two HermiteEnd terms of its chain
          if (chain[b] != 2)
            return corrupt(where + ": HermiteJump not after a HermiteEnd of its chain on basis " + std::to_string(b));
          chain[b] = 5;
          break;
        case TimeKind::Poly01:
        case TimeKind::Poly23:
          break;
      }
    }
    for (size_t b = 0; b < basis_count; ++b)
      if (chain[b] != 0 && ((chain[b] != 2 && chain[b] != 4) || knot[b] != 1.0f))
        return corrupt(curveAxis(c, a) + ": chain on basis " + std::to_string(b) + " does not end at knot 1");
  }
  return Status();
}

}  // namespace

Status validateSegment(const Encoded& st, const Segment& s, size_t index, const Segment* previous,
                       const Limits& limits) {
  return validateSegmentShape(
      st.header, st.curves.size(), [&st](size_t c, size_t a) { return st.curves[c].bases[a].size(); }, s, index,
      previous, limits);
}

Status validateSegment(const Header& header, const std::vector<uint16_t>& basis_counts, const Segment& s, size_t index,
                       const Segment* previous, const Limits& limits) {
  return validateSegmentShape(
      header, basis_counts.size() / 3, [&basis_counts](size_t c, size_t a) { return size_t{basis_counts[3 * c + a]}; },
      s, index, previous, limits);
}

Status validateSegmentTime(const Header& h, const Segment* previous, const Segment& s, size_t index) {
  if (previous == nullptr) {
    if (s.t0 != h.t_start) return corrupt("first segment starts at t0 != t_start");
  } else if (s.t0 != previous->t1) {
    return corrupt("t0 does not equal the previous segment's t1 (segments must be contiguous)");
  }
  if (index + 1 == h.segment_count && s.t1 != h.t_end) return corrupt("last segment ends at t1 != t_end");
  return Status();
}

Status validateMotion(const Header& h, const Motion& m) {
  if (((h.flags & kHeaderFlagMotion) != 0) != (m.part_count != 0))
    return corrupt(m.part_count ? "motion frames present but header flag 0 (motion) is clear"
                                : "header flag 0 (motion) is set but there are no motion frames");
  if (m.part_count == 0) {
    if (!m.vertex_part.empty() || !m.pivot.empty() || !m.rot_exp.empty() || !m.rot.empty() || !m.trans.empty())
      return corrupt("motion arrays are not empty but part_count is 0");
    return Status();
  }
  if (m.part_count > h.vertex_count)
    return corrupt("part_count " + std::to_string(m.part_count) + " exceeds vertex_count");
  if (m.vertex_part.size() != h.vertex_count)
    return corrupt(std::to_string(m.vertex_part.size()) + " vertex parts for " + std::to_string(h.vertex_count) +
                   " vertices");
  for (size_t v = 0; v < m.vertex_part.size(); ++v)
    if (m.vertex_part[v] >= m.part_count)
      return corrupt("vertex " + std::to_string(v) + " is in part " + std::to_string(m.vertex_part[v]) +
                     ", part_count is " + std::to_string(m.part_count));
  if (m.pivot.size() != m.part_count || m.rot_exp.size() != m.part_count)
    return corrupt("pivot or rotation-step count differs from part_count");
  for (size_t p = 0; p < m.pivot.size(); ++p)
    for (float c : m.pivot[p])
      if (!std::isfinite(c) || std::fabs(c) > 0x1p64f)
        return corrupt("part " + std::to_string(p) + ": pivot coordinate is not finite or exceeds 2^64");
  if (m.knot_step == 0 || m.knot_step > kMotionMaxKnotStep)
    return corrupt("knot_step " + std::to_string(m.knot_step) + " is not in 1..2^16");
  if (m.knot_count != motionKnotCount(h.frame_count, m.knot_step))
    return corrupt("knot_count " + std::to_string(m.knot_count) + " does not cover frame_count " +
                   std::to_string(h.frame_count) + " at knot_step " + std::to_string(m.knot_step));
  auto expOk = [](int e) { return e >= kMotionMinExp && e <= kMotionMaxExp; };
  if (!expOk(m.trans_exp)) return corrupt("translation step exponent " + std::to_string(m.trans_exp) + " out of range");
  for (size_t p = 0; p < m.rot_exp.size(); ++p)
    if (!expOk(m.rot_exp[p]))
      return corrupt("part " + std::to_string(p) + ": rotation step exponent " + std::to_string(m.rot_exp[p]) +
                     " out of range");
  const size_t values = 3ull * m.part_count * m.knot_count;
  if (m.rot.size() != values || m.trans.size() != values)
    return corrupt("motion knot arrays do not hold 3 * part_count * knot_count values");
  if (!motionKnotsInRange(m)) return corrupt("a motion knot value exceeds 2^24 in magnitude");
  return Status();
}

Status validateCuts(const Header& h, const std::vector<uint32_t>& cuts) {
  if (!cuts.empty() && (h.flags & kHeaderFlagFrameInterpolation) == 0)
    return corrupt("cuts without header flag bit 3 (frame interpolation)");
  for (size_t i = 0; i < cuts.size(); ++i) {
    if (i > 0 && cuts[i] <= cuts[i - 1])
      return corrupt("cut " + std::to_string(i) + " after frame " + std::to_string(cuts[i]) +
                     ": cuts must increase strictly");
    if (uint64_t(cuts[i]) + 1 >= h.frame_count)
      return corrupt("cut " + std::to_string(i) + " after frame " + std::to_string(cuts[i]) + ": the last frame is " +
                     std::to_string(h.frame_count > 0 ? h.frame_count - 1 : 0));
  }
  return Status();
}

Status validateEncoded(const Encoded& e, const Limits& limits) {
  const Header& h = e.header;
  PDEANIM_RETURN_IF_ERROR(withContext(validateHeader(h, limits), "header"));
  PDEANIM_RETURN_IF_ERROR(withContext(validateTriangles(h, e.triangles), "triangles"));
  PDEANIM_RETURN_IF_ERROR(withContext(validateChains(h, e.curves, limits), "curves"));
  PDEANIM_RETURN_IF_ERROR(withContext(validateParams(h, e.curves), "curves"));
  PDEANIM_RETURN_IF_ERROR(withContext(validateDetail(e.curves), "curves"));
  PDEANIM_RETURN_IF_ERROR(withContext(validateMotion(h, e.motion), "motion"));
  PDEANIM_RETURN_IF_ERROR(withContext(validateMetadata(e.metadata_json, limits), "metadata"));
  PDEANIM_RETURN_IF_ERROR(withContext(validateCuts(h, e.cuts), "cuts"));
  if (e.segments.size() != h.segment_count)
    return corrupt(std::to_string(e.segments.size()) + " segments, segment_count is " + std::to_string(h.segment_count));
  for (size_t i = 0; i < e.segments.size(); ++i) {
    const std::string where = "segment " + std::to_string(i);
    const Segment* previous = i == 0 ? nullptr : &e.segments[i - 1];
    PDEANIM_RETURN_IF_ERROR(withContext(validateSegment(e, e.segments[i], i, previous, limits), where));
    PDEANIM_RETURN_IF_ERROR(
        withContext(validateSegmentTime(h, previous, e.segments[i], i), where));
  }
  return Status();
}

}  // namespace pdeanim
