// pdeanim tools — encode (which measures its result with the runtime Evaluator on every
// source frame and guarantees the bound), write to bytes, check that the bytes read back
// to exactly what was encoded; choose the part count and the grid fallback by file size.
// Shared by `encode`, `demo` and `bench`.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "codec/encode.h"
#include "codec/parts.h"
#include "codec/paper/paper.h"
#include "format/pdeanim_format.h"

namespace pdeanim {

struct EncodeResult {
  std::vector<uint8_t> bytes;    // the verified file
  EncodeStats stats;             // stats.errors: of `bytes`, every source frame
  double encode_seconds = 0.0;
};

// Encodes and serializes with `metadata_json`; the bytes read back to exactly the
// encoded data, whose errors encode() measured (stats.errors); never bytes that violate
// the bound.
// options.parts < 0 (automatic motion frames): encodes with each of partCandidates()
// (codec/parts.h) and keeps the smallest file.
Status encodeVerified(const Animation& anim, const EncodeOptions& options, const std::string& metadata_json,
                      EncodeResult* result);

// The paper's method (codec/paper/paper.h), serialized and read back the same way; it
// has no bound and reports the error it reached (stats.errors).
Status encodePaperVerified(const Animation& anim, const PaperOptions& options, const std::string& metadata_json,
                           EncodeResult* result);

// Triangle orders for 'TOPO' (spec §8.2): meshoptimizer's index codec ("Topology_Method"
// 1) is much smaller on a vertex-cache-friendly order. Vertex ids never change (curves
// reference them), only the order of the triangles and the rotation of their corners.
enum class TriangleOrder : uint8_t {
  Source,            // as given
  VertexCache,       // meshopt_optimizeVertexCache
  VertexCacheStrip,  // meshopt_optimizeVertexCacheStrip
  VertexCacheFifo,   // meshopt_optimizeVertexCacheFifo, cache size 16
  SourceRotated,     // as given, each rotated as the index codec gives it back
  SortedRotated,     // each rotated to start at its smallest index, sorted by (a, b, c)
};

// The same triangles (as sets of corners with their orientation) in `order`; unless
// Source, each then rotated the way meshoptimizer's index codec gives it back, so that
// 'TOPO' method 1 stores them exactly. Deterministic.
std::vector<uint32_t> orderTriangles(const std::vector<uint32_t>& triangles, uint32_t vertex_count,
                                     TriangleOrder order);

// The order encodeVerified stores (unless options.keep_triangle_order): of Source,
// VertexCacheStrip and SortedRotated, the one whose 'TOPO' chunk is smallest (ties: the
// first). Nothing the encoder fits depends on the order (curve extraction sorts the mesh
// edges), so it is chosen after the fit. Deterministic.
std::vector<uint32_t> smallestTriangleOrder(const std::vector<uint32_t>& triangles, uint32_t vertex_count);

}  // namespace pdeanim
