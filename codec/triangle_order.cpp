#include "codec/triangle_order.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <array>
#include <cstdint>

#include "format/pdeanim_format.h"

namespace pdeanim {

std::vector<uint32_t> orderTriangles(const std::vector<uint32_t>& triangles, uint32_t vertex_count,
                                     TriangleOrder order) {
  if (order == TriangleOrder::Source || triangles.size() % 3 != 0) return triangles;
  for (uint32_t v : triangles)
    if (v >= vertex_count) return triangles;  // not a valid mesh: left to validation
  std::vector<uint32_t> out(triangles.size());
  switch (order) {
    case TriangleOrder::Source:
      break;
    case TriangleOrder::VertexCacheStrip:
      meshopt_optimizeVertexCacheStrip(out.data(), triangles.data(), triangles.size(), vertex_count);
      break;
    case TriangleOrder::SortedRotated: {
      std::vector<std::array<uint32_t, 3>> tri(triangles.size() / 3);
      for (size_t i = 0; i < tri.size(); ++i) {
        const uint32_t* c = &triangles[3 * i];
        const int r = c[1] < c[0] && c[1] <= c[2] ? 1 : (c[2] < c[0] && c[2] < c[1] ? 2 : 0);
        tri[i] = {c[r], c[(r + 1) % 3], c[(r + 2) % 3]};
      }
      std::sort(tri.begin(), tri.end());
      for (size_t i = 0; i < tri.size(); ++i) std::copy(tri[i].begin(), tri[i].end(), &out[3 * i]);
      break;
    }
  }
  return rotateTrianglesForTopo(std::move(out));
}

std::vector<uint32_t> smallestTriangleOrder(const std::vector<uint32_t>& triangles, uint32_t vertex_count) {
  std::vector<uint32_t> best = triangles;
  uint64_t best_bytes = UINT64_MAX;
  for (TriangleOrder order : {TriangleOrder::Source, TriangleOrder::VertexCacheStrip, TriangleOrder::SortedRotated}) {
    std::vector<uint32_t> t = orderTriangles(triangles, vertex_count, order);
    uint64_t bytes = 0;
    if (!topologyChunkBytes(t, WriteOptions(), &bytes).ok()) continue;
    if (bytes < best_bytes) best_bytes = bytes, best = std::move(t);
  }
  return best;
}

}  // namespace pdeanim
