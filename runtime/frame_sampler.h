// pdeanim runtime — positions between source frames (spec §12.13, files with header flag
// bit 3): the Catmull-Rom interpolation of the positions at the four source frames around
// t, whose taps do not cross a clip cut ('CUTS'); linear across the interval of a cut.
//
// At a source frame time the position is the Evaluator's (the one the encoder verified);
// between two frames it is a fixed 4-tap blend of frame positions, so a file never
// evaluates worse between frames than a cubic through its own verified frames, and the
// per-vertex work of a t between held frames is a short loop over contiguous arrays.
// The sampler holds the positions of the last few frames it evaluated (kHeldFrames), so
// forward playback computes each source frame once however many times it is shown.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "runtime/evaluate.h"
#include "format/encoded.h"
#include "format/status.h"

namespace pdeanim {

class FrameSampler {
 public:
  static constexpr int kHeldFrames = 4;

  // `evaluator` (not owned) must outlive the sampler; header gives T_Start, Fps,
  // Frame_Count and the flags, `cuts` the file's 'CUTS' (Encoded::cuts). The evaluator's
  // time policy applies to t. Without header flag bit 3 (files before 2.3) the sampler
  // evaluates the closed form at t, as those versions define.
  Status init(const Evaluator* evaluator, const Header& header, const std::vector<uint32_t>& cuts);
  bool interpolates() const { return interpolate_; }
  // Where the positions at a source frame time come from: the evaluator by default; a
  // runtime that loads segments lazily gives its own evaluation (it must give what the
  // evaluator gives at that time).
  using FrameSource = std::function<Status(double t, float* positions)>;
  void setFrameSource(FrameSource source) { source_ = std::move(source); }
  // t (after the time policy) lies between two source frames of a file that
  // interpolates: evaluate() blends frames; else it is one evaluation at t.
  bool between(double t) const;
  // When t is not between frames: the time at which the closed form gives its position,
  // the source frame's time in a file that interpolates (t snapped to it, or clamped to the
  // last frame, spec §12.13 steps 1-2), t itself otherwise.
  double closedTime(double t) const;

  // The Catmull-Rom weights of spec §12.13 for t (after the time policy): frames
  // first .. first + 3 (indices clamped to the file's frames, see the spec) and their
  // weights. *exact: t is a source frame time (within 1e-9 of a frame): frame `first + 1`
  // with weight 1.
  // Only with interpolates().
  void weights(double t, int64_t* first, float w[4], bool* exact) const;

  // The times the evaluator is asked for to evaluate t (after the time policy): t itself
  // when the sampler does not interpolate, the frame time at a source frame, else the
  // distinct frame times of the taps with a nonzero weight. Returns their count (1..4);
  // a runtime that loads segments lazily loads the segments holding them.
  int timesFor(double t, double times[4]) const;

  // true (default): evaluate() holds the frames it evaluated (up to kHeldFrames poses),
  // so that times between the same frames cost only the blend; false: it evaluates the
  // frames t needs every time, through one transient pose, and holds none (prepare()
  // still holds them, for evaluateRange). The same positions either way.
  void setHoldFrames(bool hold) { hold_frames_ = hold; }

  // positions (and normals, if non-null): 3 * vertexCount() floats. NotAvailable if a
  // frame it needs is in a segment the evaluator does not hold.
  Status evaluate(double t, float* positions, float* normals = nullptr);

  // Between frames: computes and holds the frames t needs, after which evaluateRange(t)
  // only reads (several threads may call it at once). A no-op otherwise.
  Status prepare(double t);
  // Between frames, after prepare(t) (and no evaluation at another t since): the blend
  // for vertices [first, first + count), written at their places in a 3 * vertexCount()
  // buffer; bit for bit what evaluate(t) writes there. NotAvailable if the frames are not
  // held.
  Status evaluateRange(double t, uint32_t first, uint32_t count, float* positions) const;

  // Forget the held frames (after the evaluator's segments changed content: never
  // needed for a file's own segments, whose frames do not change).
  void clear();
  size_t memoryBytes() const;

 private:
  // Frames are only ever asked for with a nonzero weight, which spec §12.13 keeps in
  // 0 .. Frame_Count - 1.
  Status frame(int64_t f, const float** out);
  Status evaluateFrame(int64_t f, float* positions) const;  // through the source or the evaluator
  double frameTime(int64_t f) const;
  // The held frame f, or null.
  const float* held(int64_t f) const;
  FrameSource source_;
  const Evaluator* ev_ = nullptr;
  double t_start_ = 0, fps_ = 0;
  uint32_t frames_ = 0, vertices_ = 0;
  bool interpolate_ = false;
  bool hold_frames_ = true;
  std::vector<uint32_t> cuts_;
  bool cutAfter(int64_t frame) const;  // a cut between `frame` and `frame` + 1
  struct Held {
    int64_t frame = -1;
    uint64_t used = 0;
    std::vector<float> p;
  };
  Held held_[kHeldFrames];
  uint64_t clock_ = 0;
};

}  // namespace pdeanim
