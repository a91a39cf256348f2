// pdeanim format (internal) — 'SEGR' (2.2): a 'SEGM' whose term fields and q values are
// one range-coded "Segment_Stream" (spec/pdeanim-format.md §8.13).
//
// It holds exactly what a 'SEGM' holds and decodes to the same Segment: the fixed part
// and "Term_Counts" as in 'SEGM', then per term, in term order, its basis, time kind, M
// and step, each coded as the difference to a prediction from terms decoded before it
// (above all the term at the same place of the previous axis of the curve: the encoder
// gives the three axes of a curve the same chains, knots and steps), and a HermiteEnd
// knot from the segment's frame grid; then the q values exactly as "Q_Stream" codes them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "format/pdeanim_format.h"

namespace pdeanim {

// A decoder refuses a 'SEGR' that claims more terms than this per byte of its stream:
// the bound on what a short stream can make a decoder allocate. Every term codes at least
// 2 context bits (basis, time kind), and a term with coefficients 12, so an encoder
// rarely gets near it; the writer stores a 'SEGM' when it would (segmentStreamFits).
constexpr uint64_t kMaxCodedTermsPerByte = 64;

// The whole 'SEGR' payload of a valid non-grid segment.
void encodeSegmentStream(const Segment& segment, std::vector<uint8_t>* out);
// The whole 'SEGQ' payload (2.4, §8.15): the same fixed part, counts and fields, the
// fields' range-coded stream closed and sized, then the q values as "Q_Rans".
void encodeSegmentRans(const Segment& segment, std::vector<uint8_t>* out);
// Measurements (research/streams_study.cpp): the bytes of a stream that codes only field
// `only` of the term fields (0 basis, 1 time, 2-6 M by path, 7 step), 8 the counts, 9 the q values.
size_t segmentStreamFieldBytes(const Segment& segment, int only);
// Whether a decoder accepts the term count of this payload (kMaxCodedTermsPerByte).
bool segmentStreamFits(const Segment& segment, const std::vector<uint8_t>& payload);
// buffers: reused from one call to the next (range_coder.h DecodeBuffers), or null.
struct DecodeBuffers;
Status decodeSegmentStream(const uint8_t* p, size_t size, uint32_t curve_count, const Limits& limits, Segment* out,
                           DecodeBuffers* buffers = nullptr);
Status decodeSegmentRans(const uint8_t* p, size_t size, uint32_t curve_count, const Limits& limits, Segment* out,
                         DecodeBuffers* buffers = nullptr);
// A 'SEGR' (decodeSegmentStream) or 'SEGQ' (decodeSegmentRans) chunk of `type` in a file of
// this "Version_Minor": 'SEGR' before 2.2 and 'SEGQ' before 2.4 are Corrupt.
Status decodeCodedSegmentChecked(uint32_t type, const uint8_t* p, size_t size, uint32_t curve_count,
                                 const Limits& limits, uint16_t version_minor, Segment* out,
                                 DecodeBuffers* buffers = nullptr);

}  // namespace pdeanim
