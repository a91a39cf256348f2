// pdeanim tools — animated meshes as glTF 2.0 morph targets (.glb), the way a real
// engine would ship them: the first frame is the base mesh, every later frame is one
// morph target (its POSITION displacement from the base), and an animation drives the
// node's `weights` one-hot with STEP interpolation at the frame times, so frame f shows
// exactly target f. Written with tinygltf; read back with tinygltf (after undoing
// EXT_meshopt_compression with meshoptimizer's decoder).
//
// Encodings (GltfMorphOptions):
//   Float32  — POSITION and targets as FLOAT VEC3 (lossless).
//   Int16    — KHR_mesh_quantization: POSITION and targets as normalized SHORT VEC3
//              (byteStride 8), the node's translation/scale mapping [-1, 1] back to
//              scene units; one grid step (scene units) for all three axes.
//   meshopt  — additionally EXT_meshopt_compression: every vertex stream through
//              meshopt_encodeVertexBuffer (filter NONE for int16, EXPONENTIAL for
//              float32), the indices through meshopt_encodeIndexBuffer, the weights
//              through the vertex codec. The uncompressed data lives in a fallback
//              buffer with no bytes ("fallback": true), so the extension is required.
//
// tinygltf 2.7 (Debian) serializes neither bufferView nor buffer extensions, so the
// writer lets tinygltf produce the .glb and then rewrites its JSON chunk to add them;
// the reader decodes the compressed views into a plain .glb before tinygltf parses it.
// The reader only accepts what this writer produces (one mesh, one primitive, POSITION
// targets, one weights animation) and checks every count against the buffer sizes; it
// is safe on untrusted input in that malformed files return an error.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "codec/pdeanim_codec.h"
#include "format/status.h"

namespace pdeanim::io {

enum class GltfPositions : uint8_t {
  Float32 = 0,  // FLOAT VEC3
  Int16 = 1,    // KHR_mesh_quantization, normalized SHORT VEC3 + node scale/offset
};

struct GltfMorphOptions {
  GltfPositions positions = GltfPositions::Float32;
  // Int16 only: the quantization step in scene units (positions are rounded to
  // offset + step * n). 0 = the finest step the int16 range allows; a step smaller than
  // that is raised to it (see GltfMorphInfo::step).
  double step = 0.0;
  bool meshopt = false;    // EXT_meshopt_compression
  int exp_bits = 15;       // meshopt + Float32: mantissa bits of the EXPONENTIAL filter (1..24)
};

struct GltfMorphInfo {
  double step = 0.0;       // Int16: the step used (scene units); Float32: 0
  double min_step = 0.0;   // Int16: the finest step the int16 range allows for these frames
};

// Smallest Int16 step for which every frame and every displacement from frame 0 fits
// in [-32767, 32767] around the centre of all frames' bounding box.
double gltfMinInt16Step(const Animation& anim);

// Writes anim as a .glb into *glb. times: one time in seconds per frame (empty: the
// frame times f / fps). Needs frame_count >= 1 and triangles; indices are uint16 when
// vertex_count <= 65535, else uint32.
Status writeGltfMorph(const Animation& anim, const std::vector<double>& times, const GltfMorphOptions& options,
                      std::vector<uint8_t>* glb, GltfMorphInfo* info = nullptr);
Status writeGltfMorphFile(const std::string& path, const Animation& anim, const std::vector<double>& times,
                          const GltfMorphOptions& options, GltfMorphInfo* info = nullptr);

// Reads a .glb written by writeGltfMorph back into frames (frame f = base + target f,
// through the node's translation/scale), the triangles and the keyframe times.
// anim->fps is set from the first two times (60 if there is one frame).
Status readGltfMorph(const uint8_t* data, size_t size, Animation* anim, std::vector<double>* times = nullptr);
Status readGltfMorphFile(const std::string& path, Animation* anim, std::vector<double>* times = nullptr);

// A static mesh with one RGB colour per vertex (COLOR_0, float, linear 0..1), e.g. an
// error heat map: vertex_count * 3 positions and colours.
Status writeGltfColoredMeshFile(const std::string& path, const float* positions, const float* colors,
                                uint32_t vertex_count, const std::vector<uint32_t>& triangles);

}  // namespace pdeanim::io
