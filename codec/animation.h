// pdeanim codec — the in-memory animation the encoder takes (tools/io reads it from files):
// a triangle mesh with frame_count poses, plus its validation and bounding boxes. The
// encoder's entry point is codec/encode_file.h; the runtime's is runtime/pdeanim.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "format/encoded.h"
#include "format/status.h"

namespace pdeanim {

// A deforming triangle mesh: constant connectivity, frame_count poses of vertex_count
// vertices, sampled at fps frames per second starting at t = 0.
struct Animation {
  uint32_t vertex_count = 0;
  uint32_t frame_count = 0;
  double fps = 60.0;
  std::vector<uint32_t> triangles;  // 3 per triangle, indices < vertex_count
  std::vector<float> positions;     // frame-major: [frame][vertex][xyz], frame_count*vertex_count*3

  const float* frame(uint32_t f) const { return positions.data() + static_cast<size_t>(f) * vertex_count * 3; }
  float* frame(uint32_t f) { return positions.data() + static_cast<size_t>(f) * vertex_count * 3; }
  double frameTime(uint32_t f) const { return f / fps; }
};

// Checks sizes, index ranges, finite positions and fps > 0. Error code BadInput.
Status validateAnimation(const Animation& anim);

// Axis-aligned bounding box of one frame and its diagonal length.
struct Bounds {
  float min[3] = {0, 0, 0}, max[3] = {0, 0, 0};
  double diagonal() const;
};
Bounds frameBounds(const Animation& anim, uint32_t frame);

}  // namespace pdeanim
