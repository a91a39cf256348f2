// pdeanim codec — clip cuts: the frame intervals where an animation jumps (spec §12.6,
// HermiteJump). Game animations are clips laid end to end; between two clips the pose jumps
// with no transition. The encoder ends its Hermite pieces at a cut and restarts the
// chain there with a stored start (format 2.2 HermiteJump), instead of spending a burst
// of short C1 pieces on the jump.
#pragma once

#include <cstdint>
#include <vector>

#include "codec/animation.h"

namespace pdeanim {

struct CutOptions {
  // A cut's jump must be this many times the local second-difference level (the
  // median over kCutWindow intervals on each side) ...
  double ratio = 8.0;
  // ... and at least this fraction of the reference length (first-frame bbox diagonal):
  // below it a jump is no more than noise or source quantization.
  double min_jump = 2e-3;
};

struct CutInfo {
  uint32_t frame = 0;   // the cut is between source frames `frame` and `frame` + 1
  double jump = 0.0;    // its jump score, scene units
  double level = 0.0;   // the local second-difference level it was compared with
};

// The cuts of `anim`, in frame order, from the data alone. Per frame interval
// (f, f+1) and vertex, with d_f = x_{f+1} - x_f and the second differences
// a = d_f - d_{f-1}, b = d_{f+1} - d_f: a jump J gives a ~ J and b ~ -J (two adjacent
// second differences of opposite sign), whereas a velocity kink (a bounce, a collision)
// gives one large second difference or two of the same sign. The vertex's jump score is
// max(0, -a.b) / max(|a|, |b|) (J for a jump J, never more than min(|a|, |b|), so the
// intervals next to a cut score no more than their own second difference); the
// interval's, its 90th percentile over the vertices. A cut is an
// interval whose score exceeds both ratio x the local level (the median, over the
// neighbouring intervals, of the 90th-percentile second difference) and
// min_jump x reference_length. Intervals at the two ends (no neighbour on one side) are
// never cuts. Deterministic; O(frames x vertices).
std::vector<CutInfo> detectCuts(const Animation& anim, double reference_length, const CutOptions& options = {});

// detectCuts over frames given one at a time (the same cuts): holds four frames and two
// numbers per frame, for an animation that is not held whole (codec/plan.h).
class CutDetector {
 public:
  CutDetector(uint32_t vertex_count, double reference_length, const CutOptions& options = {});
  void addFrame(const float* positions);  // vertex_count * 3 floats, frames in order
  std::vector<CutInfo> finish();          // once, after the last frame

 private:
  void step(bool last);
  uint32_t nv_;
  double reference_length_;
  CutOptions options_;
  uint32_t frames_ = 0;
  std::vector<float> ring_;             // the last four frames, frame f at f % 4
  std::vector<double> accel_, score_;   // per interval f as in detectCuts, f < frames - 2 so far
  std::vector<double> tmp_, jmp_;
};

}  // namespace pdeanim
