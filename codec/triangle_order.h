// pdeanim codec — the order in which 'TOPO' stores the triangles (spec §8.2). Vertex ids
// never change (curves reference them), only the order of the triangles and the rotation
// of their corners; nothing the encoder fits depends on it (curve extraction sorts the
// mesh edges), so encodeFile chooses it after the fit.
#pragma once

#include <cstdint>
#include <vector>

namespace pdeanim {

// The orders encodeFile chooses from. meshoptimizer's index codec ("Topology_Method" 1)
// is much smaller on a vertex-cache-friendly order.
enum class TriangleOrder : uint8_t {
  Source,            // as given
  VertexCacheStrip,  // meshopt_optimizeVertexCacheStrip
  SortedRotated,     // each rotated to start at its smallest index, sorted by (a, b, c)
};

// The same triangles (as sets of corners with their orientation) in `order`; unless
// Source, each then rotated the way meshoptimizer's index codec gives it back, so that
// 'TOPO' method 1 stores them exactly. Deterministic.
std::vector<uint32_t> orderTriangles(const std::vector<uint32_t>& triangles, uint32_t vertex_count,
                                     TriangleOrder order);

// Of the TriangleOrder values, the order whose 'TOPO' chunk is smallest (ties: the
// first). Deterministic.
std::vector<uint32_t> smallestTriangleOrder(const std::vector<uint32_t>& triangles, uint32_t vertex_count);

}  // namespace pdeanim
