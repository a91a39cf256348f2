// pdeanim tools — glTF 2.0 in and out.
//
// Writing (gltf_write.cpp): animated meshes as morph targets (.glb), the way a real
// engine would ship them: the first frame is the base mesh, every later frame is one
// morph target (its POSITION displacement from the base), and an animation drives the
// node's `weights` one-hot with STEP interpolation at the frame times, so frame f shows
// exactly target f. Built with tinygltf.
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
// writer lets tinygltf produce the .glb and then rewrites its JSON chunk to add them.
//
// Reading (gltf_read.cpp): any glTF 2.0 file (.glb or .gltf) with one animated mesh, parsed
// with its own checks (nlohmann::json, no tinygltf): morph targets, skins and node
// animation sampled into frames, EXT_meshopt_compression decoded with meshoptimizer.
// It is meant for untrusted input: every count is checked against the buffer sizes and
// limits before allocating, and a malformed file is an error, never a crash.
//
// PDEANIM_mesh_animation (the .pdeanim embedded in a .glb) is gltf_embed.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "codec/animation.h"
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
  // NORMAL on the base mesh and a NORMAL displacement per target (area-weighted vertex
  // normals of each frame, float32; with meshopt through the vertex codec, filter NONE).
  bool normals = false;
  // LINEAR instead of STEP weights: between two frame times a viewer blends the two
  // frames linearly (at the frame times the frames are exact either way).
  bool linear = false;
  // > 0: the largest distance (scene units) a written position may be from the frame's,
  // as a viewer reconstructs it (dequantized base + weight x target in float32). Int16
  // then takes the coarsest step within it (when `step` is 0), or, if even the finest
  // int16 step is not, writes Float32 (with meshopt: the fewest EXPONENTIAL mantissa
  // bits within it; 24 at most).
  double max_error = 0.0;
  // The node and the animation clip (unnamed / "frames" if empty); the mesh is
  // "pdeanim". target_names: the targets are named frame_0001... in
  // mesh.extras.targetNames (Blender's shape-key names, three.js's morphTargetDictionary).
  std::string name;
  bool target_names = false;
};

struct GltfMorphInfo {
  double step = 0.0;       // Int16: the step used (scene units); Float32: 0
  double min_step = 0.0;   // Int16: the finest step the int16 range allows for these frames
  GltfPositions positions = GltfPositions::Float32;  // what was written
  int exp_bits = 0;        // Float32 + meshopt: the EXPONENTIAL mantissa bits
  double max_error = 0.0;  // largest distance of a written position from its frame (scene units)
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

// The same file as .gltf text: the .glb's JSON with buffer 0 embedded as a base64 data URI.
Status gltfTextFromGlb(const std::vector<uint8_t>& glb, std::string* gltf);

// Any glTF 2.0 file (.glb or .gltf) with one animated mesh -> frames.
//   * The mesh: the one instanced by a node that has morph targets, a skin or an
//     animated transform (or the one named GltfReadOptions::mesh_name, by mesh or node
//     name). Several such meshes without a name is an error that lists them. Every
//     primitive must be TRIANGLES; all primitives are merged (indices offset), in order.
//   * The animation: GltfReadOptions::animation (a name, else an index); by default
//     every animation with a channel on that node's weights, on its node chain's
//     translation/rotation/scale or (skinned) on a joint's chain whose values change
//     over its keys, merged (an error that lists them if two move the same channel);
//     if none changes anything, the first that drives it. A result whose frames are all
//     the same gets a warning in info->warnings. STEP, LINEAR (rotation: slerp) and
//     CUBICSPLINE.
//   * Frame positions: local = POSITION + sum_i w_i x target_i.POSITION (w sampled from
//     the weights channel, else 0); unskinned: the node's world matrix x local;
//     skinned: linear blend skinning, sum_k weight_k x world(joint_k) x inverseBind_k x
//     local over JOINTS_n/WEIGHTS_n (the node's own transform ignored, as glTF says;
//     weights normalized to sum 1).
//   * Sample times: the union of the key times of the channels read. With options.fps
//     > 0, t0 + k / fps up to the last key time; else the key times if they are uniform
//     (within 0.1 % of the interval), else uniformly at 1 / (smallest key interval),
//     rounded to a whole fps (info->resampled).
//   * Accessors: FLOAT, or (KHR_mesh_quantization) normalized or plain BYTE/SHORT and
//     unsigned; sparse accessors; EXT_meshopt_compression views (ATTRIBUTES, TRIANGLES,
//     INDICES; filters NONE, OCTAHEDRAL, QUATERNION, EXPONENTIAL; the fallback buffer
//     may have no data). .gltf buffers: data: URIs or files next to the .gltf.
//   * Not supported, each an error that names it: a mesh with nothing animated,
//     non-triangle primitives, KHR_draco_mesh_compression, channel paths other than
//     weights/translation/rotation/scale.
// Every count and offset is checked against the buffers before it is used: damaged
// files give Corrupt/Truncated/BadMagic, unsupported content BadInput, never a crash.
struct GltfReadOptions {
  std::string mesh_name;  // empty: the only mesh with morph targets
  double fps = 0.0;       // > 0: resample at this rate
  std::string base_dir;   // .gltf from memory: where relative buffer URIs are resolved
  bool key_times = false; // sample at the key times even if they are not uniform
  std::string animation;  // empty: every animation that moves the mesh; else its name or index
  // Buffer uris may name any file (absolute, "..", other schemes than data:); by
  // default only data: URIs and files inside the .gltf's folder are read.
  bool allow_external_uris = false;
};
struct GltfReadInfo {
  std::string mesh_name;     // the mesh read
  uint32_t primitives = 0, targets = 0, keys = 0;
  std::string interpolation;  // of the weights sampler
  bool resampled = false;     // the key times were not uniform (or options.fps was given)
  bool skinned = false;       // positions by linear blend skinning
  uint32_t moving_nodes = 0;  // nodes with animated translation/rotation/scale that were sampled
  double fps = 0.0;           // anim->fps
  std::vector<std::string> files;  // the external buffer files read (a .gltf's .bin), as opened
  std::string animations;          // the animations read, e.g. "1 'KeyAction'"
  uint32_t animation_count = 0;    // animations in the file
  std::vector<std::string> warnings;  // e.g. the result does not move
};
Status readGltfAnimation(const uint8_t* data, size_t size, const GltfReadOptions& options, Animation* anim,
                         std::vector<double>* times = nullptr, GltfReadInfo* info = nullptr);
Status readGltfAnimationFile(const std::string& path, const GltfReadOptions& options, Animation* anim,
                             std::vector<double>* times = nullptr, GltfReadInfo* info = nullptr);

// A .glb written by writeGltfMorph (or any file readGltfAnimation reads) back into
// frames at its key times; anim->fps from the first two times (60 for one frame).
Status readGltfMorph(const uint8_t* data, size_t size, Animation* anim, std::vector<double>* times = nullptr);
Status readGltfMorphFile(const std::string& path, Animation* anim, std::vector<double>* times = nullptr);

// A static mesh with one RGB colour per vertex (COLOR_0, float, linear 0..1), e.g. an
// error heat map: vertex_count * 3 positions and colours.
Status writeGltfColoredMeshFile(const std::string& path, const float* positions, const float* colors,
                                uint32_t vertex_count, const std::vector<uint32_t>& triangles);

}  // namespace pdeanim::io
