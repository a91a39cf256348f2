// The XPBD solver and its scenes (tools/sim/xpbd.h, scenes.h): determinism, the
// constraints holding, contacts, pins and drivers, and the simulated cloth encoding
// within its bound on every frame. Small resolutions and few frames: fast.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "codec/encode.h"
#include "codec/encode_file.h"
#include "tools/sim/scenes.h"
#include "tools/sim/xpbd.h"

namespace pdeanim::sim {
namespace {

double dist(const Vec3& a, const Vec3& b) {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
}

double totalVolume(const XpbdModel& m) {
  double v = 0.0;
  for (const VolumeConstraint& t : m.volumes) v += tetVolume(m.x[t.p[0]], m.x[t.p[1]], m.x[t.p[2]], m.x[t.p[3]]);
  return v;
}

double restVolume(const XpbdModel& m) {
  double v = 0.0;
  for (const VolumeConstraint& t : m.volumes) v += t.rest;
  return v;
}

TEST(Sim, ScenesAreDeterministic) {
  for (SceneKind kind : {SceneKind::TwistBar, SceneKind::Drop, SceneKind::Cloth}) {
    const uint32_t res = kind == SceneKind::Cloth ? 10 : 3;
    SimulateOptions o;
    o.frames = 20;
    const SimulateResult a = simulateScene(makeScene(kind, res), o);
    const SimulateResult b = simulateScene(makeScene(kind, res), o);
    ASSERT_EQ(a.anim.positions.size(), b.anim.positions.size()) << sceneName(kind);
    ASSERT_GT(a.anim.positions.size(), 0u);
    EXPECT_EQ(std::memcmp(a.anim.positions.data(), b.anim.positions.data(), a.anim.positions.size() * sizeof(float)), 0)
        << sceneName(kind);
    EXPECT_EQ(a.anim.triangles, b.anim.triangles);
    EXPECT_TRUE(validateAnimation(a.anim).ok()) << sceneName(kind);
    // It moves.
    EXPECT_NE(std::memcmp(a.anim.frame(0), a.anim.frame(19), a.anim.vertex_count * 3 * sizeof(float)), 0);
  }
}

TEST(Sim, ParseSceneNames) {
  SceneKind k;
  for (const char* name : {"twist-bar", "drop", "cloth"}) {
    ASSERT_TRUE(parseScene(name, &k));
    EXPECT_STREQ(sceneName(k), name);
  }
  EXPECT_FALSE(parseScene("twist", &k));
}

TEST(Sim, StiffClothKeepsItsEdgeLengthsAndStaysOutsideColliders) {
  const Scene scene = makeScene(SceneKind::Cloth, 12);
  XpbdSolver solver(scene.model, scene.options);
  for (int f = 0; f < 90; ++f) solver.step(1.0 / 60.0);  // 1.5 s: lands on the sphere and drapes
  const XpbdModel& m = solver.model();
  double worst = 0.0;
  for (const DistanceConstraint& d : m.distances) worst = std::max(worst, std::abs(dist(m.x[d.i], m.x[d.j]) - d.rest) / d.rest);
  EXPECT_LT(worst, 0.05);  // every edge within 5% of its rest length
  double lowest = 1e9, min_sphere = 1e9, max_drop = 0.0;
  for (uint32_t p = 0; p < m.particleCount(); ++p) {
    lowest = std::min(lowest, m.x[p].y);
    min_sphere = std::min(min_sphere, dist(m.x[p], scene.model.spheres[0].center));
    max_drop = std::max(max_drop, scene.model.x[p].y - m.x[p].y);
  }
  EXPECT_GE(lowest, scene.options.ground_y - 1e-3);
  EXPECT_GE(min_sphere, scene.model.spheres[0].radius - 0.02);
  EXPECT_GT(max_drop, 1.0);  // it fell
}

TEST(Sim, DropKeepsVolumeAndStaysAboveTheGround) {
  const Scene scene = makeScene(SceneKind::Drop, 4);
  XpbdSolver solver(scene.model, scene.options);
  const double rest = restVolume(scene.model);
  double lowest = 1e9, worst_volume = 0.0, min_center_y = 1e9;
  for (int f = 0; f < 90; ++f) {
    solver.step(1.0 / 60.0);
    const XpbdModel& m = solver.model();
    double cy = 0.0;
    for (const Vec3& x : m.x) lowest = std::min(lowest, x.y), cy += x.y;
    min_center_y = std::min(min_center_y, cy / m.particleCount());
    worst_volume = std::max(worst_volume, std::abs(totalVolume(m) / rest - 1.0));
  }
  EXPECT_GE(lowest, scene.options.ground_y - 1e-6);
  EXPECT_LT(worst_volume, 0.05);  // within 5% of the rest volume in every frame, impact included
  EXPECT_LT(min_center_y, 1.5);   // it reached the ground (dropped from 3)
}

TEST(Sim, TwistBarPinsItsEndAndDrivesTheOther) {
  const Scene scene = makeScene(SceneKind::TwistBar, 2);
  ASSERT_FALSE(scene.pinned.empty());
  ASSERT_EQ(scene.model.kinematic.size(), 1u);
  XpbdSolver solver(scene.model, scene.options);
  for (int f = 0; f < 200; ++f) solver.step(1.0 / 60.0);  // past the 3 s ramp
  const XpbdModel& m = solver.model();
  for (uint32_t p : scene.pinned) {
    EXPECT_EQ(m.x[p].x, scene.model.x[p].x);
    EXPECT_EQ(m.x[p].y, scene.model.x[p].y);
    EXPECT_EQ(m.x[p].z, scene.model.x[p].z);
  }
  // After the ramp the driven end is the rest end turned 360 degrees and moved 2.5 along x.
  const KinematicGroup& g = scene.model.kinematic[0];
  for (size_t k = 0; k < g.particles.size(); ++k) {
    const Vec3& x = m.x[g.particles[k]];
    EXPECT_NEAR(x.x, g.rest[k].x + 2.5, 1e-9);
    EXPECT_NEAR(x.y, g.rest[k].y, 1e-9);
    EXPECT_NEAR(x.z, g.rest[k].z, 1e-9);
  }
  // Stretched by 25% with its volume kept within 10%.
  EXPECT_LT(std::abs(totalVolume(m) / restVolume(scene.model) - 1.0), 0.10);
}

TEST(Sim, VolumeConstraintRestoresASquashedTet) {
  XpbdModel m;
  m.x = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.inv_mass = {1, 1, 1, 1};
  addVolume(&m, 0, 1, 2, 3, 0.0);
  m.x[3].z = 0.5;  // half the volume
  XpbdOptions o;
  o.gravity = {0, 0, 0};
  o.ground = false;
  o.substeps = 10;
  XpbdSolver s(m, o);
  s.step(0.1);
  const XpbdModel& r = s.model();
  EXPECT_NEAR(tetVolume(r.x[0], r.x[1], r.x[2], r.x[3]), 1.0 / 6.0, 1e-4 / 6.0);  // it started at 1/12
}

TEST(Sim, SimulatedClothEncodesWithinTheBoundOnEveryFrame) {
  SimulateOptions so;
  so.frames = 40;
  const SimulateResult sim = simulateScene(makeScene(SceneKind::Cloth, 10), so);
  EncodeOptions o;
  o.max_error = 1e-3;
  EncodeResult r;
  ASSERT_TRUE(encodeFile(sim.anim, o, "{}", &r).ok());
  ASSERT_EQ(r.stats.errors.frame_max.size(), sim.anim.frame_count);
  for (uint32_t f = 0; f < sim.anim.frame_count; ++f) EXPECT_LE(r.stats.errors.frame_max[f], r.stats.bound_abs) << f;
  EXPECT_GT(r.stats.bound_abs, 0.0);
}

TEST(Sim, FrameStrideStoresEveryKthFrame) {
  SimulateOptions o;
  o.frames = 17;
  o.frame_stride = 4;
  const SimulateResult r = simulateScene(makeScene(SceneKind::Cloth, 6), o);
  EXPECT_EQ(r.anim.frame_count, 5u);
  EXPECT_DOUBLE_EQ(r.anim.fps, 15.0);
}

}  // namespace
}  // namespace pdeanim::sim
