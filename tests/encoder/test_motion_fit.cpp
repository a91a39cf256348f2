// Motion frames on the encoder side (codec/parts): partitioning finds rigid parts, the
// local animation is what the quantized transforms leave, and encode() with parts meets
// its bound through the runtime path and pays off on articulated motion.
#include <gtest/gtest.h>

#include <cmath>

#include "codec/encode.h"
#include "runtime/motion.h"
#include "codec/grid.h"
#include "codec/parts.h"
#include "format/pdeanim_format.h"
#include "codec/encode_file.h"
#include "tools/sim/procedural.h"

namespace pdeanim {
namespace {

// Two tubes side by side, each moving rigidly with its own rotation and translation
// (an "arm" and a "leg"), plus an optional small smooth deformation.
Animation twoRigidTubes(uint32_t frames, double wobble = 0.0) {
  sim::BarOptions o;
  o.rings = 9;
  o.sides = 8;
  o.length = 4.0;
  o.radius = 0.5;
  o.frames = 1;
  o.motion = sim::Motion::Rigid;
  const Animation tube = sim::makeBar(o);
  Animation a;
  a.vertex_count = 2 * tube.vertex_count;
  a.frame_count = frames;
  a.fps = 12.0;
  a.triangles = tube.triangles;
  for (uint32_t t : tube.triangles) a.triangles.push_back(t + tube.vertex_count);
  a.positions.resize(static_cast<size_t>(a.frame_count) * a.vertex_count * 3);
  for (uint32_t f = 0; f < frames; ++f) {
    const double s = f / a.fps;
    for (int k = 0; k < 2; ++k) {
      const double ang = k == 0 ? 1.3 * s : -0.8 * s;  // about z resp. y
      const double c = std::cos(ang), sn = std::sin(ang);
      for (uint32_t v = 0; v < tube.vertex_count; ++v) {
        const float* p = tube.frame(0) + 3 * v;
        double x = p[0], y = p[1] + (k == 0 ? 0.0 : 3.0), z = p[2];
        x += wobble * std::sin(3.0 * s + 0.7 * x);
        double q[3];
        if (k == 0) {
          q[0] = c * x - sn * y + 0.5 * s;
          q[1] = sn * x + c * y;
          q[2] = z;
        } else {
          q[0] = c * x + sn * z;
          q[1] = y + 0.2 * s;
          q[2] = -sn * x + c * z;
        }
        float* out = a.frame(f) + 3 * (static_cast<size_t>(k) * tube.vertex_count + v);
        for (int i = 0; i < 3; ++i) out[i] = static_cast<float>(q[i]);
      }
    }
  }
  return a;
}

TEST(MotionFit, PartitionFindsTheRigidParts) {
  const Animation a = twoRigidTubes(24);
  MotionFitOptions o;
  o.parts = 2;
  o.bound = 1e-3;
  const std::vector<uint32_t> part = partitionVertices(a, o);
  ASSERT_EQ(part.size(), a.vertex_count);
  const uint32_t half = a.vertex_count / 2;
  for (uint32_t v = 0; v < half; ++v) EXPECT_EQ(part[v], part[0]) << v;
  for (uint32_t v = half; v < a.vertex_count; ++v) EXPECT_EQ(part[v], part[half]) << v;
  EXPECT_NE(part[0], part[half]);
}

TEST(MotionFit, LocalAnimationIsTheRestShapeForRigidParts) {
  const Animation a = twoRigidTubes(24);
  MotionFitOptions o;
  o.parts = 2;
  o.bound = 1e-3;
  Motion m;
  Animation local;
  ASSERT_TRUE(fitMotion(a, partitionVertices(a, o), o, &m, &local).ok());
  EXPECT_EQ(m.part_count, 2u);
  EXPECT_EQ(m.knot_count, a.frame_count);
  // The quantized transforms leave at most a quantization step's worth of motion.
  double worst = 0;
  for (uint32_t f = 0; f < a.frame_count; ++f)
    for (size_t i = 0; i < 3ull * a.vertex_count; ++i)
      worst = std::max(worst, std::fabs(double(local.frame(f)[i]) - a.frame(0)[i]));
  EXPECT_LT(worst, 2 * o.bound);
  // And applying the transforms to the local animation gives the source back.
  std::vector<PartTransform> tr;
  for (uint32_t f = 0; f < a.frame_count; ++f) {
    motionAt(m, 0.0, a.fps, a.frameTime(f), &tr);
    std::vector<float> x(local.frame(f), local.frame(f) + 3 * a.vertex_count);
    applyMotion(m, tr, x.data());
    for (size_t i = 0; i < x.size(); ++i) ASSERT_NEAR(x[i], a.frame(f)[i], 1e-5);
  }
}

TEST(MotionFit, EncodeWithPartsMeetsTheBoundAndIsSmaller) {
  const Animation a = twoRigidTubes(36, 0.02);
  const double diag = frameBounds(a, 0).diagonal();
  size_t bytes_with = 0, bytes_without = 0;
  for (int parts : {2, 0}) {
    EncodeOptions o;
    o.max_error = 1e-3;
    o.parts = parts;
    EncodeResult r;
    ASSERT_TRUE(encodeFile(a, o, "{}", &r).ok());
    EXPECT_LE(r.stats.errors.max, 1e-3 * diag);
    Encoded back;
    ASSERT_TRUE(readEncoded(r.bytes.data(), r.bytes.size(), &back).ok());
    EXPECT_EQ(back.motion.part_count, parts == 0 ? 0u : 2u);
    EXPECT_EQ((back.header.flags & kHeaderFlagMotion) != 0, parts != 0);
    // The header records the requested bound and the verified error.
    EXPECT_FLOAT_EQ(back.header.error_bound, static_cast<float>(1e-3 * diag));
    EXPECT_LE(back.header.max_error, back.header.error_bound);
    (parts ? bytes_with : bytes_without) = r.bytes.size();
  }
  EXPECT_LT(bytes_with, bytes_without);
}

TEST(MotionFit, EncodeItselfGuaranteesTheBound) {
  // A library user of encode() (no tools) gets a verified file.
  const Animation a = twoRigidTubes(20, 0.05);
  EncodeOptions o;
  o.max_error = 5e-4;
  o.parts = 3;
  Encoded e;
  EncodeStats st;
  ASSERT_TRUE(encode(a, o, &e, &st).ok());
  EXPECT_GT(st.parts, 0u);
  Evaluator ev;
  ASSERT_TRUE(ev.init(e).ok());
  ErrorStats err;
  ASSERT_TRUE(measureError(ev, a, &err).ok());
  EXPECT_LE(err.max, st.bound_abs);
  EXPECT_DOUBLE_EQ(err.max, st.errors.max);
}

}  // namespace
}  // namespace pdeanim

namespace pdeanim {
namespace {

TEST(GridFallback, ASourceOnAGridIsCodedExactlyAtATightBound) {
  // A game-style source: positions on a 1/64 grid, jittery (no smooth model pays).
  Animation a = twoRigidTubes(24, 0.05);
  for (float& x : a.positions) x = std::round(x * 64.0f) / 64.0f;
  EXPECT_EQ(detectSourceGrid(a), 1.0 / 64);
  EncodeOptions o;
  o.max_error = 1e-4;
  EncodeResult r;
  ASSERT_TRUE(encodeFile(a, o, "{}", &r).ok());
  EXPECT_GT(r.stats.grid_segments, 0u);
  EXPECT_EQ(r.stats.errors.max, 0.0);  // lossless on the source's own grid
  o.grid_fallback = false;
  EncodeResult no_grid;
  ASSERT_TRUE(encodeFile(a, o, "{}", &no_grid).ok());
  EXPECT_LT(r.bytes.size(), no_grid.bytes.size());
  EXPECT_EQ(no_grid.stats.grid_segments, 0u);
}

TEST(GridFallback, StepForBound) {
  EXPECT_EQ(gridStepForBound(1e-3, 0.0), 0x1p-10);  // 2^-10 * sqrt(3)/2 <= 1e-3 < 2^-9 * sqrt(3)/2
  // A source on a grid coarser than the bound's step is coded on its own grid: exactly.
  EXPECT_EQ(gridStepForBound(1e-3, 1.0 / 64), 1.0 / 64);
  // A source grid finer than the bound's step: the bound's step (lossy within the bound).
  EXPECT_EQ(gridStepForBound(1e-2, 0x1p-12), 0x1p-7);
}

}  // namespace
}  // namespace pdeanim
