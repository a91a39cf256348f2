// TOPO study (format 2.2, spec §8.2): the 'TOPO' chunk of each scene's mesh, as the
// writer stores it (payload, then zstd 19 if smaller, 16-byte chunk header), for
// "Topology_Method" 0 (delta varints) and 1 (meshoptimizer's index codec) on each
// triangle order of codec/triangle_order.h. Only the triangles matter, so no encode.
//   cmake --build build-research -j2 --target pdeanim_topo_study
//   build-research/bin/pdeanim_topo_study /work/shared/data/pbd/*/ /work/shared/data/articulated/*/
// Prints TSV: scene, V, T, order, method-0 chunk bytes, method-1 chunk bytes (- if the
// codec does not give the triangles back exactly), the writer's choice.
#include <zstd.h>

#include <cstdio>
#include <string>
#include <vector>

#include <meshoptimizer.h>

#include "codec/triangle_order.h"
#include "format/chunks.h"
#include "format/payloads.h"
#include "format/pdeanim_format.h"
#include "tools/io/animation_io.h"

using namespace pdeanim;

namespace {
size_t chunkBytes(const std::vector<uint8_t>& payload, ZSTD_CCtx* cctx) {
  std::vector<uint8_t> chunk;
  if (!appendChunk(&chunk, kChunkTopo, payload, 19, cctx).ok()) return 0;
  return chunk.size();
}
// The orders the encoder does not choose from, for comparison.
enum class StudyOrder { VertexCache, VertexCacheFifo, SourceRotated };
std::vector<uint32_t> studyOrder(const std::vector<uint32_t>& tri, uint32_t V, StudyOrder order) {
  std::vector<uint32_t> out(tri.size());
  switch (order) {
    case StudyOrder::VertexCache: meshopt_optimizeVertexCache(out.data(), tri.data(), tri.size(), V); break;
    case StudyOrder::VertexCacheFifo: meshopt_optimizeVertexCacheFifo(out.data(), tri.data(), tri.size(), V, 16); break;
    case StudyOrder::SourceRotated: out = tri; break;
  }
  return rotateTrianglesForTopo(std::move(out));
}
}  // namespace

int main(int argc, char** argv) {
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  const struct {
    int order;  // < 3: TriangleOrder, else StudyOrder + 3
    const char* name;
  } orders[] = {{0, "source"},       {3, "vcache"},         {1, "vcache-strip"},
                {4, "vcache-fifo16"}, {5, "source-rotated"}, {2, "sorted-rotated"}};
  std::printf("scene\tV\tT\torder\tmethod0\tmethod1\tchosen\n");
  for (int i = 1; i < argc; ++i) {
    std::string dir = argv[i];
    if (!dir.empty() && dir.back() == '/') dir.pop_back();
    io::ObjMesh mesh;
    const Status st = io::readObj(dir + "/mesh.obj", &mesh);
    if (!st.ok()) {
      std::fprintf(stderr, "%s: %s\n", dir.c_str(), st.toString().c_str());
      continue;
    }
    const uint32_t V = static_cast<uint32_t>(mesh.positions.size() / 3);
    const std::string scene = dir.substr(dir.find_last_of('/') + 1);
    for (const auto& o : orders) {
      const std::vector<uint32_t> t =
          o.order < 3 ? orderTriangles(mesh.triangles, V, static_cast<TriangleOrder>(o.order))
                      : studyOrder(mesh.triangles, V, static_cast<StudyOrder>(o.order - 3));
      std::vector<uint8_t> p0, p1;
      encodeTopo(t, &p0);
      const size_t c0 = chunkBytes(p0, cctx);
      const bool exact = encodeTopoMeshopt(t, &p1);
      const size_t c1 = exact ? chunkBytes(p1, cctx) : 0;
      std::printf("%s\t%u\t%zu\t%s\t%zu\t%s\t%zu\n", scene.c_str(), V, t.size() / 3, o.name, c0,
                  exact ? std::to_string(c1).c_str() : "-", exact && c1 < c0 ? c1 : c0);
    }
    // What the encoder stores by default (smallestTriangleOrder), as the writer writes it.
    uint64_t chosen = 0;
    topologyChunkBytes(smallestTriangleOrder(mesh.triangles, V), WriteOptions(), &chosen);
    std::printf("%s\t%u\t%zu\tencoder\t-\t-\t%llu\n", scene.c_str(), V, mesh.triangles.size() / 3,
                static_cast<unsigned long long>(chosen));
  }
  ZSTD_freeCCtx(cctx);
  return 0;
}
