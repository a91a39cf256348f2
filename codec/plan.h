// pdeanim codec — encoding an animation that is not held whole: a plan, ranges of
// segments, and their join (the streaming encoder and the plan / range / join pipeline).
//
// The plan holds what spans the whole animation (spec/rationale.md, "Plans and ranges"):
// the static part (triangle order, curves with their u and offsets, the parts of the
// motion frames and u_bits), chosen by encodeFile on a sample of the frames (its curves
// then checked on every frame and split where their shape misses); the motion
// knots, fitted from every frame read one at a time; the clip cuts; the bound; and the
// segment boundaries. It is an Encoded whose segments are placeholders (no terms), so it
// is stored as a .pdeanim. A range encode fits whole segments of the plan from their
// frames alone, verifies every frame it covers, and gives the plan with those segments
// filled in (a partial); the join takes each segment from the partial that holds it. The
// chains of a range start at its first frame, so a segment depends on nothing outside its
// range: the join decodes on every source frame exactly as its partials did.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "codec/encode.h"
#include "codec/encode_file.h"
#include "codec/frame_source.h"

namespace pdeanim {

struct PlanOptions {
  // The static part is chosen from every sample_step-th frame (0: the smallest step whose
  // sample holds at most sample_vertex_frames vertex-frames; 1: every frame).
  uint32_t sample_step = 0;
  uint64_t sample_vertex_frames = 1ull << 25;
  // encodeStreaming: the automatic sample also holds at most this fraction of one
  // segment's frames (0: no such limit), so that encoding the sample needs no more memory
  // than the segments do (spec/rationale.md, "Plans and ranges").
  double stream_sample_segments = 1.0 / 3.0;
};

struct PlanStats {
  uint32_t sample_step = 1, sample_frames = 0;
  uint32_t curve_splits = 0;  // curves of the sample's static part split on frames outside the sample
  EncodeStats sample;  // of encodeFile on the sample
};

// A segment of a plan or a partial that a range has not encoded: no terms, not a grid segment.
bool segmentIsPlaceholder(const Segment& s);

// The plan of `source` for `options` (options.parts, curves, clip_cuts, max_segment_frames,
// motion_* as for encodeFile; the bound from options.max_error or max_error_abs).
// metadata_json is stored in the plan (and so in its partials and their join).
Status makePlan(FrameSource* source, const EncodeOptions& options, const PlanOptions& plan_options,
                const std::string& metadata_json, Encoded* plan, PlanStats* stats = nullptr);

// Encodes the segments of `plan` from source frame frame_a to frame_b (both segment
// boundaries of the plan: frame_a a segment's first frame, frame_b a segment's last),
// reading only their frames from `source` (which must be the plan's: vertex and frame
// counts, fps). *partial is the plan with those segments filled in, header.max_error the
// largest error on the frames the range decides (frame_b belongs to the next range unless
// it is the last frame). Options used: threads, grid_fallback, value_fast_refit,
// progress. A segment whose curves cannot meet the bound becomes a grid segment.
Status encodeRange(FrameSource* source, const Encoded& plan, uint32_t frame_a, uint32_t frame_b,
                   const EncodeOptions& options, Encoded* partial, EncodeStats* stats = nullptr);

// The file of the partials of one plan: each segment from the one partial that encoded
// it (an error if a segment is in none or in two, or if the partials are not of one
// plan). header.max_error is the largest of theirs.
Status joinPartials(const std::vector<Encoded>& partials, Encoded* out);

// The streaming encoder: makePlan, then encodeRange over every frame (the chains continue
// across all segments), each segment written when it is verified and the file read back a
// segment at a time. Memory: the sample's encode (its automatic sample at most
// stream_sample_segments of a segment), the static part, one segment's frames and the
// file's bytes. When the sample is every frame, it is encodeFile of the animation.
Status encodeStreaming(FrameSource* source, const EncodeOptions& options, const PlanOptions& plan_options,
                       const std::string& metadata_json, EncodeResult* result);

}  // namespace pdeanim
