// pdeanim format (internal) — the pieces of validateEncoded, so that a reader can check
// each part of a file as soon as it has decoded it (spec "Invariants").
#pragma once

#include <string>

#include "format/pdeanim_format.h"

namespace pdeanim {

// Which per-term fields a time kind stores (spec 'SEGM'): M for Exp, Trig (the
// frequency) and HermiteEnd (the knot); step_exp and q for all but HermiteCont.
inline bool timeKindHasM(TimeKind k) {
  return k == TimeKind::Exp || k == TimeKind::Trig || k == TimeKind::HermiteEnd || k == TimeKind::ValueKnot;
}
inline bool timeKindHasCoefficients(TimeKind k) { return timeKindCoefficientCount(k) > 0; }
// True if segment s holds a term of kind 8-10 (defined from version 2.2).
inline bool segmentHasValueKinds(const Segment& s) {
  for (const Term& t : s.terms)
    if (timeKindIsValue(t.time)) return true;
  return false;
}
inline bool timeKindIsHermite(TimeKind k) {
  return k == TimeKind::HermiteStart || k == TimeKind::HermiteEnd || k == TimeKind::HermiteCont ||
         k == TimeKind::HermiteJump;
}

// Header fields alone: reserved flags, ranges, counts within limits. Run before any
// count from the header is used to size anything.
Status validateHeader(const Header& header, const Limits& limits);
// triangles.size() == 3 * triangle_count and every index < vertex_count.
Status validateTriangles(const Header& header, const std::vector<uint32_t>& triangles);
// Curve chains and space bases: count == curve_count, N >= 1, vertices a permutation of
// [0, vertex_count), 1 <= basis count <= limits, kinds valid, K finite >= 0 where used.
Status validateChains(const Header& header, const std::vector<Curve>& curves, const Limits& limits);
// Parameterization: kinds valid, uq sizes N or 3N, uq < 2^u_bits, header.param consistent.
Status validateParams(const Header& header, const std::vector<Curve>& curves);
// Detail layer: offsets empty or 3N per curve.
Status validateDetail(const std::vector<Curve>& curves);
// Motion frames (2.0): empty, or vertex_part has vertex_count entries < part_count,
// part_count finite pivots with |c| <= 2^64, knot_step 1..2^16, knot_count == motionKnotCount(frame_count, knot_step), exponents in
// [kMotionMinExp, kMotionMaxExp], |q| <= kMotionMaxQ, array sizes 3 * parts * knots.
// With these bounds every decoded position is finite (spec "Motion frames").
Status validateMotion(const Header& header, const Motion& motion);
// Valid UTF-8, size <= max_metadata_bytes.
// (2.3) Clip cuts (spec §8.14): only with Header_Flags bit 3; strictly increasing frames
// f with f + 1 < Frame_Count.
Status validateCuts(const Header& header, const std::vector<uint32_t>& cuts);
Status validateMetadata(const std::string& json, const Limits& limits);
// One segment against the static part (curves, header): term_offsets shape, term counts
// <= limits, basis indices, time kinds, M, Hermite chains; t0 <= t1 finite; frames <
// frame_count. index is the segment's index; previous is segment index-1, or nullptr
// when it is not at hand (RandomAccessReader): then the HermiteCont checks that need it are
// skipped (a HermiteCont in segment 0 is always an error).
Status validateSegment(const Encoded& static_part, const Segment& segment, size_t index, const Segment* previous,
                       const Limits& limits);
// The same against only what it reads of the static part: the header and, per curve and
// axis, the number of space bases (basis_counts[3 c + a]; 3 per curve).
Status validateSegment(const Header& header, const std::vector<uint16_t>& basis_counts, const Segment& segment,
                       size_t index, const Segment* previous, const Limits& limits);
// Segment i's place in time: t0 == previous t1 (or t_start for i == 0); the last one
// (i == segment_count - 1) must end at t_end.
Status validateSegmentTime(const Header& header, const Segment* previous, const Segment& segment, size_t index);

}  // namespace pdeanim
