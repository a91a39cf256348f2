// MDD point caches and OBJ sequences -> Animation (tools/io/animation_io.h).
// MDD layout, big-endian (as Blender's io_shape_mdd and LightWave write it):
//   int32 totalFrames | int32 totalPoints | float32 times[totalFrames] |
//   totalFrames x totalPoints x {float32 x, y, z}
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "format/pdeanim_format.h"
#include "tools/io/animation_io.h"
#include "tools/io/io_util.h"
#include "tools/io/output_files.h"

namespace pdeanim::io {
namespace {

uint32_t readBE32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) << 24 | static_cast<uint32_t>(p[1]) << 16 | static_cast<uint32_t>(p[2]) << 8 | p[3];
}
float readBEFloat(const uint8_t* p) {
  const uint32_t bits = readBE32(p);
  float v;
  std::memcpy(&v, &bits, 4);  // a bit cast of one scalar
  return v;
}
void putBE32(std::vector<uint8_t>* out, uint32_t v) {
  for (int i = 3; i >= 0; --i) out->push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void putBEFloat(std::vector<uint8_t>* out, float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, 4);
  putBE32(out, bits);
}

bool fileExists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

}  // namespace

Status readMdd(const std::string& path, MddCache* cache) {
  std::vector<uint8_t> b;
  PDEANIM_RETURN_IF_ERROR(readFile(path, &b));
  if (b.size() < 8) return Status(ErrorCode::BadInput, path + ": MDD file shorter than its 8-byte header");
  const int32_t frames = static_cast<int32_t>(readBE32(b.data())), points = static_cast<int32_t>(readBE32(b.data() + 4));
  if (frames <= 0 || points <= 0)
    return Status(ErrorCode::BadInput, path + ": MDD header says " + std::to_string(frames) + " frames and " +
                                           std::to_string(points) + " points");
  const uint64_t want = 8 + 4ull * frames + 12ull * frames * points;
  if (want != b.size())
    return Status(ErrorCode::BadInput, path + ": MDD header (" + std::to_string(frames) + " frames x " + std::to_string(points) +
                                           " points) needs " + std::to_string(want) + " bytes, the file has " +
                                           std::to_string(b.size()));
  MddCache c;
  c.frame_count = static_cast<uint32_t>(frames);
  c.point_count = static_cast<uint32_t>(points);
  c.times.resize(c.frame_count);
  for (uint32_t f = 0; f < c.frame_count; ++f) {
    c.times[f] = readBEFloat(b.data() + 8 + 4 * f);
    // A NaN compares false with everything, so the uniformity check would let it through.
    if (!std::isfinite(c.times[f]))
      return Status(ErrorCode::BadInput, path + ": MDD frame time " + std::to_string(f) + " is not finite");
  }
  const size_t n = static_cast<size_t>(frames) * points * 3;
  c.positions.resize(n);
  const uint8_t* p = b.data() + 8 + 4 * static_cast<size_t>(frames);
  for (size_t i = 0; i < n; ++i) {
    c.positions[i] = readBEFloat(p + 4 * i);
    if (!std::isfinite(c.positions[i]))
      return Status(ErrorCode::BadInput, path + ": MDD position " + std::to_string(i / 3 % points) + " of frame " +
                                             std::to_string(i / 3 / points) + " is not finite");
  }
  *cache = std::move(c);
  return Status();
}

Status writeMdd(const std::string& path, const MddCache& cache) {
  if (cache.frame_count == 0 || cache.point_count == 0 || cache.times.size() != cache.frame_count ||
      cache.positions.size() != static_cast<size_t>(cache.frame_count) * cache.point_count * 3 ||
      cache.frame_count > 0x7fffffffu || cache.point_count > 0x7fffffffu)
    return Status(ErrorCode::InvalidArgument, "MDD writer: inconsistent cache");
  std::vector<uint8_t> b;
  b.reserve(8 + 4 * cache.times.size() + 4 * cache.positions.size());
  putBE32(&b, cache.frame_count);
  putBE32(&b, cache.point_count);
  for (float t : cache.times) putBEFloat(&b, t);
  for (float x : cache.positions) putBEFloat(&b, x);
  return writeFileAtomic(path, b.data(), b.size());
}

Status loadMddAnimation(const std::string& mesh_path, const std::string& mdd_path, double fps, Animation* anim,
                        std::string* warning) {
  if (warning) warning->clear();
  try {
    ObjMesh mesh;
    PDEANIM_RETURN_IF_ERROR(readObj(mesh_path, &mesh));
    MddCache cache;
    PDEANIM_RETURN_IF_ERROR(readMdd(mdd_path, &cache));
    if (fps <= 0 && cache.point_count == mesh.positions.size() / 3) {
      PDEANIM_RETURN_IF_ERROR(mddFrameRate(mdd_path, cache.times, &fps));
    }
    return animationFromMeshAndCache(mesh_path, mdd_path, std::move(mesh), cache.point_count, cache.frame_count,
                                     std::move(cache.positions), fps, anim, warning);
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::LimitExceeded, mdd_path + ": out of memory");
  }
}

bool formatFramePath(const std::string& pattern, uint32_t index, std::string* out) {
  const size_t p = pattern.find('%');
  if (p == std::string::npos) return false;
  size_t q = p + 1;
  while (q < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[q]))) ++q;
  if (q >= pattern.size() || pattern[q] != 'd' || pattern.find('%', q) != std::string::npos) return false;
  const std::string width = pattern.substr(p + 1, q - p - 1);
  if (width.size() > 3 || (!width.empty() && std::atoi(width.c_str()) > kMaxPatternWidth)) return false;
  char buf[64];
  const int n = std::snprintf(buf, sizeof buf, ("%" + width + "u").c_str(), index);
  if (n < 0 || n >= static_cast<int>(sizeof buf)) return false;
  *out = pattern.substr(0, p) + buf + pattern.substr(q + 1);
  return true;
}

Status loadObjSequence(const std::string& pattern, double fps, Animation* anim, std::vector<std::string>* files) {
  std::string path;
  if (!formatFramePath(pattern, 0, &path))
    return Status(ErrorCode::InvalidArgument, "--obj-sequence needs one frame pattern such as frames/f_%04d.obj");
  try {
    uint32_t first = 0;
    if (!fileExists(path)) {
      formatFramePath(pattern, 1, &path);
      if (!fileExists(path))
        return Status(ErrorCode::Io, "OBJ sequence " + pattern + ": neither frame 0 nor frame 1 exists (" + path + ")");
      first = 1;
    }
    Animation result;
    result.fps = fps;
    std::vector<std::string> read;
    for (uint32_t i = first;; ++i) {
      if (!formatFramePath(pattern, i, &path) || !fileExists(path)) break;
      if (result.frame_count >= (1u << 20)) return Status(ErrorCode::LimitExceeded, pattern + ": more than 2^20 frames");
      ObjMesh mesh;
      PDEANIM_RETURN_IF_ERROR(readObj(path, &mesh));
      if (read.empty()) {
        result.vertex_count = static_cast<uint32_t>(mesh.positions.size() / 3);
        result.triangles = mesh.triangles;
      } else if (mesh.positions.size() / 3 != result.vertex_count) {
        return Status(ErrorCode::BadInput, path + ": " + std::to_string(mesh.positions.size() / 3) + " vertices, " +
                                               read.front() + " has " + std::to_string(result.vertex_count) +
                                               " (an OBJ sequence needs one vertex count)");
      } else if (mesh.triangles != result.triangles) {
        return Status(ErrorCode::BadInput, path + ": the face list differs from " + read.front() +
                                               " (an OBJ sequence needs one connectivity)");
      }
      result.positions.insert(result.positions.end(), mesh.positions.begin(), mesh.positions.end());
      ++result.frame_count;
      read.push_back(path);
      if (result.positions.size() > (size_t(1) << 28)) return Status(ErrorCode::LimitExceeded, pattern + ": too large");
    }
    const Status st = validateAnimation(result);
    if (!st.ok()) return Status(st.code(), pattern + ": " + st.message());
    *anim = std::move(result);
    if (files) *files = std::move(read);
    return Status();
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::LimitExceeded, pattern + ": out of memory");
  }
}

}  // namespace pdeanim::io
