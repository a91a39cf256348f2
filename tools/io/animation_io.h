// pdeanim tools — reading and writing source animations (the only place that knows
// OBJ and PC2). Every function returns a Status; bad input is ErrorCode::BadInput (or
// Io for files that cannot be opened/written) with a message naming the file and, for
// text formats, the line.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "codec/animation.h"
#include "format/status.h"

namespace pdeanim::io {

struct ObjMesh {
  std::vector<float> positions;     // 3 per vertex
  std::vector<uint32_t> triangles;  // 3 per triangle, 0-based; polygons fanned
};

// OBJ: `v x y z` and `f a b c ...` lines (polygons fanned into triangles; `a`, `a/b`,
// `a//c`, `a/b/c` index forms; negative (relative) indices; other lines ignored).
Status readObj(const std::string& path, ObjMesh* mesh);
Status writeObj(const std::string& path, const float* positions, uint32_t vertex_count,
                const std::vector<uint32_t>& triangles);

struct PointCache {
  uint32_t point_count = 0;
  uint32_t sample_count = 0;
  float start_frame = 0.0f;
  float sample_rate = 1.0f;
  std::vector<float> positions;  // sample-major, sample_count * point_count * 3
};

// PC2 ("POINTCACHE2\0", int32 version 1, int32 points, float start, float rate,
// int32 samples, then samples*points*3 float32), little-endian. Counts are checked
// against the file length before anything is allocated.
Status readPc2(const std::string& path, PointCache* cache);
Status writePc2(const std::string& path, const PointCache& cache);

// Writes a PC2 one sample at a time (header first), so that memory does not grow with
// the sample count: open(), sample_count x writeSample(), close(). Errors carry
// strerror. The file is whatever was written so far if close() is not reached (the
// caller writes to a temporary: tools/io/output_files.h).
class Pc2Writer {
 public:
  Pc2Writer() = default;
  ~Pc2Writer();
  Pc2Writer(const Pc2Writer&) = delete;
  Pc2Writer& operator=(const Pc2Writer&) = delete;
  Status open(const std::string& path, uint32_t point_count, uint32_t sample_count, float start_frame = 0.0f,
              float sample_rate = 1.0f);
  Status writeSample(const float* positions);  // point_count * 3 floats
  Status close();                              // flush + fsync; all samples must be written

 private:
  std::FILE* file_ = nullptr;
  std::string path_;
  uint32_t points_ = 0, samples_ = 0, written_ = 0;
  std::vector<unsigned char> block_;
};

// mesh.obj + anim.pc2 -> Animation (vertex counts must match; positions finite).
// fps is the frame rate to record (PC2 has no absolute rate).
// The positions come from the cache; the OBJ gives the topology. If warning is given and
// the OBJ's positions differ from the cache's frame 0 by more than
// kObjCacheTolerance x the frame-0 bbox diagonal (printed rounding of a float32 is far
// below that), *warning says by how much and where (else it is cleared).
constexpr double kObjCacheTolerance = 1e-5;
// *pc2 (if given) gets the cache's own timing fields: startFrame and sampleRate (the
// frames between two samples; the frame rate itself is not in a PC2).
Status loadAnimation(const std::string& mesh_path, const std::string& cache_path, double fps,
                     Animation* anim, std::string* warning = nullptr, PointCache* pc2 = nullptr);

// The Animation of a mesh read from mesh_path and a point cache read from cache_path
// (points per frame, frames, frame-major positions): the checks and the warning of
// loadAnimation, shared by every mesh + cache reader. Messages name both files.
Status animationFromMeshAndCache(const std::string& mesh_path, const std::string& cache_path, ObjMesh mesh,
                                 uint32_t points, uint32_t frames, std::vector<float> positions, double fps,
                                 Animation* anim, std::string* warning);

// MDD point cache (Blender, LightWave), big-endian: int32 frames, int32 points,
// float32 times[frames] (seconds), then frames x points x {float32 x, y, z}. Positions
// are read and written as stored (no axis swap). Counts are checked against the file
// length before anything is allocated.
struct MddCache {
  uint32_t point_count = 0, frame_count = 0;
  std::vector<float> times;      // frame_count
  std::vector<float> positions;  // frame-major, frame_count * point_count * 3
};
Status readMdd(const std::string& path, MddCache* cache);
Status writeMdd(const std::string& path, const MddCache& cache);

// mesh.obj + cache.mdd -> Animation. The frame rate: `fps` if > 0, else from the MDD's
// times, which must then be uniform (within 0.1 % of the interval; one frame: 60).
// warning as for loadAnimation.
Status loadMddAnimation(const std::string& mesh_path, const std::string& mdd_path, double fps, Animation* anim,
                        std::string* warning = nullptr);

// "pose_%04d.obj" -> "pose_0007.obj": exactly one %d conversion, optionally with a width
// of at most kMaxPatternWidth digits (wider ones could truncate, and two frames could
// then share a file name); no other '%'. False if the pattern is not of that form.
constexpr int kMaxPatternWidth = 32;
bool formatFramePath(const std::string& pattern, uint32_t index, std::string* out);

// One OBJ per frame: `pattern` as for formatFramePath. The first frame is index 0 if
// that file exists, else index 1; frames follow until the first missing index. Every
// frame must have the first frame's vertex count and face list (else BadInput naming
// the first file that differs). *files (optional) gets the files read.
Status loadObjSequence(const std::string& pattern, double fps, Animation* anim,
                       std::vector<std::string>* files = nullptr);

// An explicit curve list: one curve per line, whitespace-separated 0-based vertex
// indices; '#' starts a comment; blank lines ignored. Indices must be < vertex_count.
// (Coverage is not required here; the caller decides what it needs.)
Status readCurvesFile(const std::string& path, uint32_t vertex_count,
                      std::vector<std::vector<uint32_t>>* curves);
Status writeCurvesFile(const std::string& path, const std::vector<std::vector<uint32_t>>& curves);

}  // namespace pdeanim::io
