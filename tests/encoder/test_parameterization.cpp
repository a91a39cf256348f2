// Tests of codec/params: chord-length u and the paper's per-axis u (Eqs. 9-10).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "codec/parameterization.h"

namespace pdeanim {
namespace {

Animation makeAnimation(const std::vector<std::vector<float>>& frames) {
  Animation anim;
  anim.vertex_count = static_cast<uint32_t>(frames[0].size() / 3);
  anim.frame_count = static_cast<uint32_t>(frames.size());
  for (const auto& f : frames) anim.positions.insert(anim.positions.end(), f.begin(), f.end());
  return anim;
}

TEST(ChordParam, KnownLengthsAndVertexOrder) {
  // Vertex v at index; the chain visits 2 -> 0 -> 3 -> 1 with segment lengths 3, 4, 12.
  const std::vector<float> p = {3, 0, 0,    // v0
                                3, 4, 12,   // v1
                                0, 0, 0,    // v2
                                3, 4, 0};   // v3
  const std::vector<double> u = chordParam({2, 0, 3, 1}, p.data());
  ASSERT_EQ(u.size(), 4u);
  EXPECT_EQ(u[0], 0.0);
  EXPECT_NEAR(u[1], 3.0 / 19.0, 1e-15);
  EXPECT_NEAR(u[2], 7.0 / 19.0, 1e-15);
  EXPECT_EQ(u[3], 1.0);
}

TEST(ChordParam, MonotoneInUnitIntervalWithExactEndpoints) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> d(-5, 5);
  std::vector<float> p(300);
  for (float& x : p) x = d(rng);
  Chain chain;
  for (uint32_t v = 0; v < 100; ++v) chain.push_back((v * 37) % 100);
  const std::vector<double> u = chordParam(chain, p.data());
  ASSERT_EQ(u.size(), 100u);
  EXPECT_EQ(u.front(), 0.0);
  EXPECT_EQ(u.back(), 1.0);
  for (size_t i = 1; i < u.size(); ++i) {
    EXPECT_GE(u[i], u[i - 1]);
    EXPECT_GT(u[i], u[i - 1]);  // random points are never coincident
    EXPECT_LE(u[i], 1.0);
  }
}

TEST(ChordParam, DegenerateChains) {
  const std::vector<float> p = {1, 2, 3, 1, 2, 3, 1, 2, 3, 1, 2, 3, 5, 5, 5};
  EXPECT_TRUE(chordParam({}, p.data()).empty());
  EXPECT_EQ(chordParam({4}, p.data()), std::vector<double>({0.0}));
  // All points coincide: uniform spacing.
  const std::vector<double> flat = chordParam({0, 1, 2, 3}, p.data());
  ASSERT_EQ(flat.size(), 4u);
  EXPECT_EQ(flat[0], 0.0);
  EXPECT_NEAR(flat[1], 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(flat[2], 2.0 / 3.0, 1e-15);
  EXPECT_EQ(flat[3], 1.0);
  // A repeated point gets the same u as its twin (non-decreasing, not uniform).
  const std::vector<double> rep = chordParam({0, 1, 4}, p.data());
  EXPECT_EQ(rep, std::vector<double>({0.0, 0.0, 1.0}));
}

TEST(PaperParam, HandComputedTwoKeyframes) {
  // Three points. Frame A: x = 0, 1, 4; y = 3, 2, 1; z = 7, 7, 7 (flat).
  // Frame B: x = 0, 2, 4; y = 3, 2, 1; z = 0, 1, 0.
  const std::vector<float> a = {0, 3, 7, 1, 2, 7, 4, 1, 7};
  const std::vector<float> b = {0, 3, 0, 2, 2, 1, 4, 1, 0};
  const Animation anim = makeAnimation({a, b, a});
  const std::vector<double> u = paperParam({0, 1, 2}, anim, {0, 1});
  ASSERT_EQ(u.size(), 9u);
  // x: (0 + 0)/2, (0.25 + 0.5)/2, (1 + 1)/2.
  EXPECT_NEAR(u[0], 0.0, 1e-15);
  EXPECT_NEAR(u[1], 0.375, 1e-15);
  EXPECT_NEAR(u[2], 1.0, 1e-15);
  // y: (w - 1)/2 on both frames: 1, 0.5, 0.
  EXPECT_NEAR(u[3], 1.0, 1e-15);
  EXPECT_NEAR(u[4], 0.5, 1e-15);
  EXPECT_NEAR(u[5], 0.0, 1e-15);
  // z: frame A is flat -> chord u of frame A: lengths |(1,-1,0)| = |(3,-1,0)|/sqrt(5)...
  const double l1 = std::sqrt(2.0), l2 = std::sqrt(10.0);
  const double chord_a = l1 / (l1 + l2);
  // frame B: z = 0, 1, 0 -> 0, 1, 0.
  EXPECT_NEAR(u[6], 0.0, 1e-15);
  EXPECT_NEAR(u[7], (chord_a + 1.0) / 2.0, 1e-12);
  EXPECT_NEAR(u[8], (1.0 + 0.0) / 2.0, 1e-15);
}

TEST(PaperParam, PerAxisValuesInUnitInterval) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> d(-3, 3);
  std::vector<std::vector<float>> frames(4, std::vector<float>(60));
  for (auto& f : frames)
    for (float& x : f) x = d(rng);
  const Animation anim = makeAnimation(frames);
  Chain chain;
  for (uint32_t v = 0; v < 20; ++v) chain.push_back(19 - v);
  const std::vector<double> u = paperParam(chain, anim, {0, 2, 3});
  ASSERT_EQ(u.size(), 60u);
  for (int axis = 0; axis < 3; ++axis) {
    double lo = 1.0, hi = 0.0;
    for (int i = 0; i < 20; ++i) {
      const double v = u[axis * 20 + i];
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, 1.0);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    EXPECT_LT(lo, 0.5);  // averages of three keyframes still spread over the interval
    EXPECT_GT(hi, 0.5);
  }
  // One keyframe: exactly Eq. 9 on that frame.
  const std::vector<double> one = paperParam(chain, anim, {2});
  for (int axis = 0; axis < 3; ++axis) {
    double lo = 1e30, hi = -1e30;
    for (uint32_t v : chain) lo = std::min<double>(lo, frames[2][3 * v + axis]), hi = std::max<double>(hi, frames[2][3 * v + axis]);
    for (int i = 0; i < 20; ++i)
      EXPECT_NEAR(one[axis * 20 + i], (frames[2][3 * chain[i] + axis] - lo) / (hi - lo), 1e-12);
  }
}

TEST(PaperParam, DegenerateCases) {
  const Animation anim = makeAnimation({{0, 0, 0, 1, 2, 3}, {0, 0, 0, 2, 4, 6}});
  EXPECT_TRUE(paperParam({}, anim, {0, 1}).empty());
  EXPECT_EQ(paperParam({1}, anim, {0, 1}), std::vector<double>({0.0, 0.0, 0.0}));
  // Empty frame list -> frame 0.
  EXPECT_EQ(paperParam({1, 0}, anim, {}), paperParam({1, 0}, anim, {0}));
  EXPECT_EQ(paperParam({1, 0}, anim, {0}), std::vector<double>({1.0, 0.0, 1.0, 0.0, 1.0, 0.0}));
  // Two coincident points on every frame: every axis flat -> uniform chord u.
  const Animation same = makeAnimation({{1, 1, 1, 1, 1, 1}});
  EXPECT_EQ(paperParam({0, 1}, same, {0}), std::vector<double>({0.0, 1.0, 0.0, 1.0, 0.0, 1.0}));
}

}  // namespace
}  // namespace pdeanim
