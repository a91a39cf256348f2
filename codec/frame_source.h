// pdeanim codec — where the encoder's frames come from when it does not hold the whole
// animation: a FrameSource gives any run of source frames on request, so the streaming
// encoder and the plan / range encoder (codec/plan.h) keep only the frames they work on.
// codec/ does no I/O: tools/io implements the file-backed sources (PC2, MDD, OBJ
// sequences); AnimationFrameSource serves an Animation held in memory.
#pragma once

#include <cstdint>
#include <vector>

#include "codec/animation.h"
#include "format/status.h"

namespace pdeanim {

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual uint32_t vertexCount() const = 0;
  virtual uint32_t frameCount() const = 0;
  virtual double fps() const = 0;
  virtual const std::vector<uint32_t>& triangles() const = 0;
  // Frames first .. first + count - 1 into out (count * vertexCount() * 3 floats,
  // frame-major). The frames must exist; the values must be finite (else BadInput).
  virtual Status readFrames(uint32_t first, uint32_t count, float* out) = 0;
};

// An Animation in memory as a FrameSource (not copied: it must outlive the source).
class AnimationFrameSource : public FrameSource {
 public:
  explicit AnimationFrameSource(const Animation& anim) : anim_(anim) {}
  uint32_t vertexCount() const override { return anim_.vertex_count; }
  uint32_t frameCount() const override { return anim_.frame_count; }
  double fps() const override { return anim_.fps; }
  const std::vector<uint32_t>& triangles() const override { return anim_.triangles; }
  Status readFrames(uint32_t first, uint32_t count, float* out) override;

 private:
  const Animation& anim_;
};

// The Animation of frames first .. first + count - 1 of `source` (fps as the source's;
// its frame 0 is source frame `first`).
Status readWindow(FrameSource* source, uint32_t first, uint32_t count, Animation* out);

// Every `step`-th frame of `source` from frame 0, and its last frame if the step skips
// it, at fps / step (the sample the plan decides its static part from).
Status readSample(FrameSource* source, uint32_t step, Animation* out);

}  // namespace pdeanim
