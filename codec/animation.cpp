#include <cmath>
#include <string>

#include "codec/animation.h"

namespace pdeanim {

Status validateAnimation(const Animation& anim) {
  if (anim.vertex_count == 0) return Status(ErrorCode::BadInput, "animation has no vertices");
  if (anim.frame_count == 0) return Status(ErrorCode::BadInput, "animation has no frames");
  if (!(anim.fps > 0.0) || !std::isfinite(anim.fps))
    return Status(ErrorCode::BadInput, "frame rate must be a positive finite number");
  if (anim.triangles.size() % 3 != 0)
    return Status(ErrorCode::BadInput, "triangle index count is not a multiple of 3");
  const size_t expected = static_cast<size_t>(anim.frame_count) * anim.vertex_count * 3;
  if (anim.positions.size() != expected)
    return Status(ErrorCode::BadInput, "positions hold " + std::to_string(anim.positions.size()) +
                                           " floats, expected frames*vertices*3 = " + std::to_string(expected));
  for (size_t i = 0; i < anim.triangles.size(); ++i)
    if (anim.triangles[i] >= anim.vertex_count)
      return Status(ErrorCode::BadInput, "triangle " + std::to_string(i / 3) + " references vertex " +
                                             std::to_string(anim.triangles[i]) + " of " +
                                             std::to_string(anim.vertex_count));
  for (size_t i = 0; i < anim.positions.size(); ++i)
    if (!std::isfinite(anim.positions[i])) {
      const size_t per_frame = static_cast<size_t>(anim.vertex_count) * 3;
      return Status(ErrorCode::BadInput, "non-finite position at frame " + std::to_string(i / per_frame) +
                                             ", vertex " + std::to_string((i % per_frame) / 3));
    }
  return Status();
}

double Bounds::diagonal() const {
  double s = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double d = static_cast<double>(max[a]) - min[a];
    s += d * d;
  }
  return std::sqrt(s);
}

Bounds frameBounds(const Animation& anim, uint32_t frame) {
  Bounds b;
  if (anim.vertex_count == 0 || frame >= anim.frame_count) return b;
  const float* p = anim.frame(frame);
  for (int a = 0; a < 3; ++a) b.min[a] = b.max[a] = p[a];
  for (uint32_t v = 1; v < anim.vertex_count; ++v)
    for (int a = 0; a < 3; ++a) {
      const float x = p[3 * v + a];
      if (x < b.min[a]) b.min[a] = x;
      if (x > b.max[a]) b.max[a] = x;
    }
  return b;
}

}  // namespace pdeanim
