// mesh.obj + anim.pc2 -> Animation.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <new>
#include <string>
#include <utility>

#include "tools/io/animation_io.h"

namespace pdeanim::io {

namespace {

// The largest distance between the OBJ's vertices and the cache's frame 0, and where.
std::string objCacheMismatch(const std::string& mesh_path, const std::string& cache_path,
                             const std::vector<float>& obj, const std::vector<float>& cache, size_t vertices) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  double worst = 0.0;
  size_t worst_v = 0;
  for (size_t v = 0; v < vertices; ++v) {
    double d2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double c = cache[3 * v + a];
      lo[a] = std::min(lo[a], c);
      hi[a] = std::max(hi[a], c);
      const double d = static_cast<double>(obj[3 * v + a]) - c;
      d2 += d * d;
    }
    if (d2 > worst * worst) {
      worst = std::sqrt(d2);
      worst_v = v;
    }
  }
  const double diag = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                (hi[2] - lo[2]) * (hi[2] - lo[2]));
  const double tolerance = diag > 0 ? kObjCacheTolerance * diag : 0.0;
  if (worst <= tolerance) return std::string();
  char text[160];
  std::snprintf(text, sizeof text, "differ from frame 0 of the cache by up to %.3g (%.3g of its bbox diagonal) at vertex %zu",
                worst, diag > 0 ? worst / diag : INFINITY, worst_v);
  return mesh_path + " positions " + text + " of " + cache_path +
         "; the cache's positions are encoded, the OBJ gives only the triangles";
}

}  // namespace

Status animationFromMeshAndCache(const std::string& mesh_path, const std::string& cache_path, ObjMesh mesh,
                                 uint32_t points, uint32_t frames, std::vector<float> positions, double fps,
                                 Animation* anim, std::string* warning) {
  if (warning) warning->clear();
  const size_t mesh_vertices = mesh.positions.size() / 3;
  if (points != mesh_vertices)
    return Status(ErrorCode::BadInput, cache_path + ": point cache has " + std::to_string(points) + " points but " +
                                           mesh_path + " has " + std::to_string(mesh_vertices) + " vertices");
  if (warning) *warning = objCacheMismatch(mesh_path, cache_path, mesh.positions, positions, mesh_vertices);
  Animation result;
  result.vertex_count = points;
  result.frame_count = frames;
  result.fps = fps;
  result.triangles = std::move(mesh.triangles);
  result.positions = std::move(positions);
  Status status = validateAnimation(result);
  if (!status.ok()) return Status(status.code(), mesh_path + " + " + cache_path + ": " + status.message());
  *anim = std::move(result);
  return Status();
}

Status loadAnimation(const std::string& mesh_path, const std::string& cache_path, double fps,
                     Animation* anim, std::string* warning, PointCache* pc2) {
  if (warning) warning->clear();
  try {
    ObjMesh mesh;
    PDEANIM_RETURN_IF_ERROR(readObj(mesh_path, &mesh));
    PointCache cache;
    PDEANIM_RETURN_IF_ERROR(readPc2(cache_path, &cache));
    if (pc2) {
      pc2->point_count = cache.point_count;
      pc2->sample_count = cache.sample_count;
      pc2->start_frame = cache.start_frame;
      pc2->sample_rate = cache.sample_rate;
    }
    // PC2 is sample-major, which is exactly Animation's frame-major layout.
    return animationFromMeshAndCache(mesh_path, cache_path, std::move(mesh), cache.point_count, cache.sample_count,
                                     std::move(cache.positions), fps, anim, warning);
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::LimitExceeded, mesh_path + " + " + cache_path + ": out of memory");
  }
}

}  // namespace pdeanim::io
