// The cloth simulation at high resolution: XPBD with small steps stays stable however
// fine the grid (tools/sim/xpbd.cpp, solveConstraints: symmetric Gauss-Seidel sweeps).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "tools/sim/scenes.h"
#include "tools/sim/xpbd.h"

namespace pdeanim::sim {
namespace {

double dist(const Vec3& a, const Vec3& b) {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
}
double speed(const Vec3& v) { return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z); }

// The cause, in isolation: the 64 x 64 cloth's distance constraints (its edges and shear
// diagonals), no gravity, bending or colliders, at rest but for 1e-9 of in-plane noise.
// Nothing should move; a forward-only Gauss-Seidel sweep grew that noise to metres per
// second within 40 frames.
TEST(SimCloth, RoundingNoiseOnAFlatClothDoesNotGrow) {
  Scene scene = makeScene(SceneKind::Cloth, 64);
  scene.model.bendings.clear();
  scene.options.gravity = {0, 0, 0};
  scene.model.spheres.clear();
  scene.options.ground = false;
  uint32_t rng = 1;
  auto noise = [&] {
    rng = rng * 1664525u + 1013904223u;
    return 1e-9 * (static_cast<double>(rng >> 8) / (1u << 24) - 0.5);
  };
  for (Vec3& x : scene.model.x) x.x += noise(), x.z += noise();
  XpbdSolver solver(scene.model, scene.options);
  for (int f = 0; f < 40; ++f) solver.step(1.0 / 60.0);
  double fastest = 0.0;
  for (const Vec3& v : solver.model().v) fastest = std::max(fastest, speed(v));
  EXPECT_LT(fastest, 1e-6);  // m/s
}

// The scene at 128 cells across (twice the old cap): it falls, lands on the sphere and
// starts to drape; every frame stays finite, slower than free fall allows and within 10 %
// of its edge lengths, and the centre rests on the sphere while the rim hangs below it.
TEST(SimCloth, A128ClothDrapesAndStaysBounded) {
  const Scene scene = makeScene(SceneKind::Cloth, 128);
  XpbdSolver solver(scene.model, scene.options);
  const SphereCollider& sphere = scene.model.spheres[0];
  const double top = sphere.center.y + sphere.radius;
  double worst_stretch = 0.0, fastest = 0.0;
  bool finite = true;
  for (int f = 0; f < 45; ++f) {  // 0.75 s: the centre lands at about 0.55 s
    solver.step(1.0 / 60.0);
    const XpbdModel& m = solver.model();
    for (uint32_t p = 0; p < m.particleCount(); ++p) {
      finite = finite && std::isfinite(m.x[p].x) && std::isfinite(m.x[p].y) && std::isfinite(m.x[p].z);
      fastest = std::max(fastest, speed(m.v[p]));
    }
    for (const DistanceConstraint& d : m.distances)
      worst_stretch = std::max(worst_stretch, std::abs(dist(m.x[d.i], m.x[d.j]) - d.rest) / d.rest);
  }
  ASSERT_TRUE(finite);
  EXPECT_LT(fastest, 9.81 * 0.75 + 2.0);  // free fall for 0.75 s, plus the whip of the rim
  EXPECT_LT(worst_stretch, 0.10);
  const XpbdModel& m = solver.model();
  const uint32_t n = 129;
  const Vec3& centre = m.x[64 + n * 64];
  EXPECT_GT(centre.y, top - 0.05);
  EXPECT_LT(centre.y, top + 0.1);
  double rim = 0.0;
  for (uint32_t i : {0u, n - 1, n * (n - 1), n * n - 1}) rim += m.x[i].y / 4;
  EXPECT_LT(rim, top);
}

}  // namespace
}  // namespace pdeanim::sim
