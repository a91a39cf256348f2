#include "codec/frame_source.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace pdeanim {

Status AnimationFrameSource::readFrames(uint32_t first, uint32_t count, float* out) {
  if (first > anim_.frame_count || count > anim_.frame_count - first)
    return Status(ErrorCode::InvalidArgument, "frames " + std::to_string(first) + " + " + std::to_string(count) +
                                                  " are outside the animation's " + std::to_string(anim_.frame_count));
  const size_t per = 3ull * anim_.vertex_count;
  std::copy_n(anim_.frame(first), per * count, out);
  return Status();
}

Status readWindow(FrameSource* source, uint32_t first, uint32_t count, Animation* out) {
  Animation w;
  w.vertex_count = source->vertexCount();
  w.frame_count = count;
  w.fps = source->fps();
  w.triangles = source->triangles();
  w.positions.resize(3ull * w.vertex_count * count);
  PDEANIM_RETURN_IF_ERROR(source->readFrames(first, count, w.positions.data()));
  *out = std::move(w);
  return Status();
}

Status readSample(FrameSource* source, uint32_t step, Animation* out) {
  step = std::max<uint32_t>(1, step);
  const uint32_t frames = source->frameCount();
  std::vector<uint32_t> picks;
  for (uint32_t f = 0; f < frames; f += step) picks.push_back(f);
  if (!picks.empty() && picks.back() != frames - 1 && step > 1) picks.push_back(frames - 1);
  Animation s;
  s.vertex_count = source->vertexCount();
  s.frame_count = static_cast<uint32_t>(picks.size());
  s.fps = source->fps() / step;
  s.triangles = source->triangles();
  s.positions.resize(3ull * s.vertex_count * s.frame_count);
  for (uint32_t i = 0; i < s.frame_count; ++i) PDEANIM_RETURN_IF_ERROR(source->readFrames(picks[i], 1, s.frame(i)));
  *out = std::move(s);
  return Status();
}

}  // namespace pdeanim
