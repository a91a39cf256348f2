// pdeanim bench — the Draco per-frame baseline: every frame encoded as its own Draco
// mesh (Edgebreaker), with the coarsest position quantization that meets a bound.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "codec/animation.h"
#include "format/status.h"

namespace pdeanim::bench {

// The speed every Draco figure uses unless told otherwise: draco_encoder's default
// (compression level 7 = speed 3), what a user of the tool gets.
constexpr int kDracoSpeed = 3;

struct DracoFrames {
  std::vector<std::vector<uint8_t>> frames;  // one Draco buffer per source frame
  std::vector<int> bits;                     // position quantization bits per frame
  size_t total_bytes = 0;
  double max_error = 0.0;                    // largest vertex error over all frames, scene units
  double encode_seconds = 0.0;
};

// Largest vertex error Draco's position quantization (bits) gives on one frame: Draco
// quantizes each coordinate x to round((x - min) * (2^bits - 1) / range), range the
// largest bounding-box side of the frame, and dequantizes by the inverse; the decoded
// positions are exactly these (edgebreaker only reorders them).
double dracoQuantizationError(const float* positions, uint32_t vertex_count, int bits);

// At most this many quantization bits: Draco's entropy coder allocates a histogram of
// 2^bits entries per attribute (draco::ComputeShannonEntropy), so 30 bits costs 4 GiB
// and minutes per frame. 20 bits is a step of 1e-6 of the range, below every bound the
// benchmark uses.
constexpr int kMaxDracoBits = 20;

// Encodes every frame with the coarsest bits in [1, kMaxDracoBits] whose error is <=
// bound_abs, or kMaxDracoBits where none is (max_error then says by how much the bound
// is missed) (speed 0 .. 10: Draco's encoder/decoder speed setting; 5 = the library's
// default, 3 = draco_encoder's default compression level 7).
Status dracoEncodeFrames(const Animation& anim, double bound_abs, int speed, DracoFrames* out);

// The mesh a positions-only Draco user encodes: vertices whose positions are equal (bit
// for bit) on every frame merged into one, as draco_encoder's OBJ loader merges equal
// positions (texture-seam duplicates: 25-45 % of the articulated meshes' vertices; none
// in the PBD scenes). *welded gets the merged animation (triangles remapped, vertex
// order of first occurrence), (*source_to_welded)[v] the merged vertex of source vertex v.
void weldIdenticalVertices(const Animation& anim, Animation* welded, std::vector<uint32_t>* source_to_welded);

// Decodes one Draco buffer into positions (in Draco's vertex order). Returns the vertex
// count through *vertices. For timing decode in bench-decode.
Status dracoDecodeFrame(const std::vector<uint8_t>& buffer, std::vector<float>* positions, uint32_t* vertices);

// Draco's Edgebreaker renumbers the vertices in traversal order, which depends on the
// connectivity only: the decoded point i of every frame is source vertex (*order)[i].
// Found by encoding a probe frame whose x coordinate is the vertex index. There may be
// more points than vertices (Draco splits non-manifold vertices).
Status dracoPointOrder(const Animation& anim, int speed, std::vector<uint32_t>* order);

}  // namespace pdeanim::bench
