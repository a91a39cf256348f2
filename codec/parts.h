// pdeanim codec — motion frames: partition the mesh into parts that move together and
// fit each part a rigid motion over time (spec §12.11 "Motion frames").
// Encoder side only.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "codec/animation.h"
#include "codec/frame_source.h"

namespace pdeanim {

struct MotionFitOptions {
  uint32_t parts = 16;          // target part count (>= 1); empty parts are dropped
  double bound = 0.0;           // the position bound, scene units (> 0)
  // Quantization steps: translation step_fraction * bound, rotation step_fraction *
  // bound / part radius. The residual absorbs the quantization, so this trades knot
  // bits against residual smoothness; it never costs the bound.
  double step_fraction = 0.5;
  // Knots every knot_step source frames; 0 = the longest of 8, 4, 2, 1 whose
  // interpolated motion stays within knot_tolerance * bound of the per-frame fits.
  uint32_t knot_step = 0;
  double knot_tolerance = 1.0;
  uint32_t sample_frames = 16;  // frames used to cluster
  uint32_t iterations = 4;      // rigid reassignment rounds after k-means
};

// The part counts worth trying for `anim` (EncodeOptions::parts = -1): 0 (no motion
// frames: the curves alone) and counts that scale with the mesh, about one part per 16
// vertices (at most 64), plus a finer max(2x that, 24) for meshes under 2048 vertices,
// whose best count varies most (spec/rationale.md, "Part counts"). encodeFile estimates
// each on every 4th frame and keeps the smallest file; encode() alone uses the second.
std::vector<int> partCandidates(const Animation& anim);

// Partitions the vertices (k-means on sampled trajectories, then reassignment to the
// part whose rigid motion explains each vertex best) and returns vertex -> part.
std::vector<uint32_t> partitionVertices(const Animation& anim, const MotionFitOptions& options);

// Fits and quantizes the motion of the given partition on every frame, and computes
// the local animation l = M^-1 (x - o) with the quantized transforms exactly as the
// runtime evaluates them (codec/motion.h), so that |x' - x| = |l' - l| for any l'.
Status fitMotion(const Animation& anim, const std::vector<uint32_t>& vertex_part, const MotionFitOptions& options,
                 Motion* motion, Animation* local);

// fitMotion's motion (the same knots) from frames read one at a time: what the plan
// (codec/plan.h) uses on an animation it does not hold. each_frame (if given) sees every
// frame as it is read, in order, so that another pass over the frames can share the read.
Status fitMotionFrames(FrameSource* source, const std::vector<uint32_t>& vertex_part, const MotionFitOptions& options,
                       Motion* motion, const std::function<void(const float*)>& each_frame = {});

// Source frame f (src, vertex-major xyz) in its parts' local frames l = M^-1 (x - o), with
// the quantized transforms exactly as the runtime evaluates them (fitMotion's `local`).
void localFrame(const Motion& motion, double fps, uint32_t f, uint32_t vertex_count, const float* src, float* out);

}  // namespace pdeanim
