// pdeanim tools — the built-in PBD scenes of `pdeanim simulate --scene` (run by the
// XPBD solver of tools/sim/xpbd.h) and their output surfaces.
//
// Soft bodies are regular tetrahedral lattices: each cubic cell is split into 6 tets
// around its main diagonal (Freudenthal / Kuhn split, conforming without alternating
// cells), with a distance constraint on every tet edge and a volume constraint per tet.
// The output surface is embedded in the lattice by barycentric coordinates (4 nodes and
// weights per surface vertex): for `twist-bar` it is the lattice boundary itself (weight
// 1 on one node, like the shared bar_twist scene), for `drop` a UV sphere inside the
// lattice cells that the sphere touches (as the PositionBasedDynamics library embeds a
// visual mesh in a tet mesh).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "codec/animation.h"
#include "tools/sim/xpbd.h"

namespace pdeanim::sim {

enum class SceneKind : uint8_t {
  TwistBar = 0,  // a soft bar: x=0 end pinned, x=L end twisted 360 deg and pulled 25% over 3 s, then held
  Drop = 1,      // a soft ball falls on the ground with a sideways velocity, bounces and rolls
  Cloth = 2,     // a square cloth falls onto a sphere, drapes over it and folds onto the ground
};

bool parseScene(const std::string& name, SceneKind* kind);
const char* sceneName(SceneKind kind);  // twist-bar, drop, cloth

// Output surface vertex k = sum_j weight[4k+j] * x[node[4k+j]].
struct Embedding {
  std::vector<uint32_t> node;
  std::vector<double> weight;
  uint32_t vertexCount() const { return static_cast<uint32_t>(node.size() / 4); }
};

struct Scene {
  SceneKind kind = SceneKind::TwistBar;
  XpbdModel model;
  XpbdOptions options;
  Embedding surface;
  std::vector<uint32_t> triangles;       // of the output surface
  std::vector<uint32_t> pinned;          // particles with inverse mass 0 that never move
  uint32_t tetrahedra = 0;
  uint32_t default_frames = 0;
  // For meta.json.
  std::string method, description, model_source;
  std::vector<std::string> details;
};

// resolution: cells across the bar's / ball's short side, or across the cloth (0 = the
// scene's default: twist-bar 6, drop 8, cloth 50).
Scene makeScene(SceneKind kind, uint32_t resolution = 0);
uint32_t defaultResolution(SceneKind kind);

// Output surface positions of the current solver state (vertexCount()*3 floats).
void surfacePositions(const Scene& scene, const XpbdModel& model, float* out);

struct SimulateOptions {
  uint32_t frames = 0;       // 0 = the scene's default
  double fps = 60.0;
  uint32_t frame_stride = 1; // K: store every K-th frame, stepping K/fps per stored frame with
                             // the same substeps per step (K times less work)
};

struct SimulateResult {
  Animation anim;            // frames 1 + (frames-1)/K at fps/K
  double seconds = 0.0;      // wall time of the solver steps (not the scene set-up)
  uint32_t substeps_per_frame = 0;
};

// Runs the scene; deterministic (bit-identical for the same inputs).
SimulateResult simulateScene(const Scene& scene, const SimulateOptions& options);

}  // namespace pdeanim::sim
