// Positions between source frames (spec §12.13): the FrameSampler gives the evaluator's
// positions at source frames bit for bit, and between them the spec's Catmull-Rom blend
// of those frames (one-sided at the ends and next to a cut, linear across a cut).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "runtime/evaluate.h"
#include "runtime/frame_sampler.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

struct Scene {
  Encoded e = fixtures::interpolationEncoded();
  Evaluator ev;
  FrameSampler sampler;
  size_t n = 0;
  Scene() {
    EXPECT_TRUE(ev.init(e).ok());
    EXPECT_TRUE(sampler.init(&ev, e.header, e.cuts).ok());
    n = 3 * static_cast<size_t>(ev.vertexCount());
  }
  double frameTime(int64_t f) const { return e.header.t_start + static_cast<double>(f) / e.header.fps; }
  std::vector<float> frame(int64_t f) {
    std::vector<float> p(n);
    EXPECT_TRUE(ev.evaluate(frameTime(f), p.data()).ok());
    return p;
  }
};

// The spec's weights for frame interval k at u, written out from §12.13 step 3.
void specWeights(double u, int64_t k, int64_t frames, const std::vector<uint32_t>& cuts, double c[4]) {
  auto cut = [&](int64_t j) {
    for (uint32_t x : cuts)
      if (j >= 0 && x == j) return true;
    return false;
  };
  const double u2 = u * u, u3 = u2 * u;
  c[0] = 0.5 * (2.0 * u2 - u - u3);
  c[1] = 0.5 * (2.0 - 5.0 * u2 + 3.0 * u3);
  c[2] = 0.5 * (u + 4.0 * u2 - 3.0 * u3);
  c[3] = 0.5 * (u3 - u2);
  if (cut(k)) {
    c[0] = 0.0, c[1] = 1.0 - u, c[2] = u, c[3] = 0.0;
    return;
  }
  if (k == 0 || cut(k - 1)) c[1] += 2.0 * c[0], c[2] -= c[0], c[0] = 0.0;
  if (k + 2 == frames || cut(k + 1)) c[2] += 2.0 * c[3], c[1] -= c[3], c[3] = 0.0;
}

TEST(FrameSampler, SourceFramesAreTheEvaluatorsBitForBit) {
  Scene s;
  std::vector<float> got(s.n), normals(s.n), want_normals(s.n);
  for (int64_t f = 0; f < s.e.header.frame_count; ++f) {
    ASSERT_TRUE(s.sampler.evaluate(s.frameTime(f), got.data(), normals.data()).ok());
    const std::vector<float> want = s.frame(f);
    EXPECT_EQ(std::memcmp(got.data(), want.data(), s.n * sizeof(float)), 0) << "frame " << f;
    ASSERT_TRUE(s.ev.evaluate(s.frameTime(f), got.data(), want_normals.data()).ok());
    EXPECT_EQ(std::memcmp(normals.data(), want_normals.data(), s.n * sizeof(float)), 0) << "frame " << f;
  }
  // Within 1e-9 of a frame is the frame (snapped).
  ASSERT_TRUE(s.sampler.evaluate(s.frameTime(7) + 1e-12, got.data()).ok());
  const std::vector<float> want = s.frame(7);
  EXPECT_EQ(std::memcmp(got.data(), want.data(), s.n * sizeof(float)), 0);
}

TEST(FrameSampler, BetweenFramesIsTheSpecBlend) {
  Scene s;
  const int64_t frames = s.e.header.frame_count;
  std::vector<float> got(s.n);
  size_t checked = 0, linear = 0, one_sided = 0;
  for (int64_t k = 0; k + 1 < frames; ++k)
    for (double u : {0.125, 0.5, 0.875}) {
      const double t = s.e.header.t_start + (static_cast<double>(k) + u) / s.e.header.fps;
      ASSERT_TRUE(s.sampler.evaluate(t, got.data()).ok()) << t;
      // u as the sampler computes it from t (the spec's s - k), not the u we asked for.
      const double us = (t - s.e.header.t_start) * s.e.header.fps - static_cast<double>(k);
      double c[4];
      specWeights(us, k, frames, s.e.cuts, c);
      linear += c[0] == 0.0 && c[3] == 0.0 && c[1] == 1.0 - us;
      one_sided += (c[0] == 0.0) != (c[3] == 0.0);
      std::vector<std::vector<float>> x(4);
      for (int j = 0; j < 4; ++j)
        if (c[j] != 0.0) x[j] = s.frame(k - 1 + j);
      for (size_t i = 0; i < s.n; ++i) {
        volatile float a[4];  // each product rounded on its own (no fused multiply-add)
        for (int j = 0; j < 4; ++j) a[j] = c[j] != 0.0 ? static_cast<float>(c[j]) * x[j][i] : 0.0f;
        volatile float sum = a[0] + a[1];  // binary32 at each step, as step 4 says
        sum = sum + a[2];
        sum = sum + a[3];
        ASSERT_EQ(got[i], sum) << "k " << k << " u " << u << " value " << i;
      }
      ++checked;
    }
  EXPECT_EQ(checked, 3u * (frames - 1));
  EXPECT_EQ(linear, 3u * 3u) << "the three cut intervals are straight lines";
  EXPECT_GT(one_sided, 0u);
}

TEST(FrameSampler, NeedsOnlyTheFramesWithWeight) {
  Scene s;
  double times[4];
  EXPECT_EQ(s.sampler.timesFor(s.frameTime(3), times), 1);
  EXPECT_EQ(times[0], s.frameTime(3));
  EXPECT_EQ(s.sampler.timesFor(s.frameTime(10) + 0.01, times), 4);
  EXPECT_EQ(times[0], s.frameTime(9));
  EXPECT_EQ(times[3], s.frameTime(12));
  EXPECT_EQ(s.sampler.timesFor(s.frameTime(5) + 0.01, times), 2) << "across the cut after frame 5";
  EXPECT_EQ(s.sampler.timesFor(s.frameTime(0) + 0.01, times), 3) << "one-sided at the start";
  EXPECT_EQ(s.sampler.timesFor(s.frameTime(7) + 0.01, times), 3) << "one-sided after the cut after frame 6";
  // An evaluator holding only those frames' segment evaluates t.
  Evaluator partial;
  ASSERT_TRUE(partial.initStatic(s.e).ok());
  FrameSampler sampler;
  ASSERT_TRUE(sampler.init(&partial, s.e.header, s.e.cuts).ok());
  const double t = s.frameTime(2) + 0.01;  // frames 1..4, all in segment 0
  ASSERT_TRUE(partial.setSegment(0, s.e.segments[0], nullptr).ok());
  std::vector<float> a(s.n), b(s.n);
  ASSERT_TRUE(sampler.evaluate(t, a.data()).ok());
  ASSERT_TRUE(s.sampler.evaluate(t, b.data()).ok());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), s.n * sizeof(float)), 0);
  EXPECT_EQ(sampler.evaluate(s.e.header.t_end - 0.01, a.data()).code(), ErrorCode::NotAvailable);
}

TEST(FrameSampler, WithoutTheFlagItIsTheClosedForm) {
  Encoded e = fixtures::tinyEncoded();
  Evaluator ev;
  ASSERT_TRUE(ev.init(e).ok());
  FrameSampler sampler;
  ASSERT_TRUE(sampler.init(&ev, e.header, e.cuts).ok());
  EXPECT_FALSE(sampler.interpolates());
  const size_t n = 3 * static_cast<size_t>(ev.vertexCount());
  std::vector<float> a(n), b(n);
  for (double t : {0.0, 0.0123, 0.5, 1.2}) {
    ASSERT_TRUE(sampler.evaluate(t, a.data()).ok());
    ASSERT_TRUE(ev.evaluate(t, b.data()).ok());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), n * sizeof(float)), 0) << t;
  }
}

TEST(FrameSampler, RangesAfterPrepareAreTheWholeBlend) {
  Scene s;
  const double t = s.frameTime(11) + 0.3 / s.e.header.fps;
  ASSERT_TRUE(s.sampler.between(t));
  EXPECT_FALSE(s.sampler.between(s.frameTime(11)));
  std::vector<float> whole(s.n), parts(s.n, -1.0f);
  ASSERT_TRUE(s.sampler.evaluate(t, whole.data()).ok());
  FrameSampler fresh;
  ASSERT_TRUE(fresh.init(&s.ev, s.e.header, s.e.cuts).ok());
  EXPECT_EQ(fresh.evaluateRange(t, 0, 1, parts.data()).code(), ErrorCode::NotAvailable) << "frames not held yet";
  ASSERT_TRUE(fresh.prepare(t).ok());
  const uint32_t v = s.ev.vertexCount();
  for (uint32_t first = 0; first < v; first += 3)
    ASSERT_TRUE(fresh.evaluateRange(t, first, std::min(3u, v - first), parts.data()).ok());
  EXPECT_EQ(std::memcmp(whole.data(), parts.data(), s.n * sizeof(float)), 0);
  EXPECT_EQ(fresh.evaluateRange(t, v - 1, 2, parts.data()).code(), ErrorCode::InvalidArgument);
}

TEST(FrameSampler, AFrameSourceGivesTheFrames) {
  // A runtime that loads segments itself supplies the frames; the blend is the same.
  Scene s;
  FrameSampler sampler;
  ASSERT_TRUE(sampler.init(&s.ev, s.e.header, s.e.cuts).ok());
  int calls = 0;
  sampler.setFrameSource([&](double t, float* p) {
    ++calls;
    return s.ev.evaluate(t, p);
  });
  const double t = s.frameTime(14) + 0.5 / s.e.header.fps;
  std::vector<float> a(s.n), b(s.n);
  ASSERT_TRUE(sampler.evaluate(t, a.data()).ok());
  ASSERT_TRUE(s.sampler.evaluate(t, b.data()).ok());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), s.n * sizeof(float)), 0);
  EXPECT_EQ(calls, 4);
}

TEST(FrameSampler, HoldingNoFramesGivesTheSameBits) {
  Scene s;
  FrameSampler lean;
  ASSERT_TRUE(lean.init(&s.ev, s.e.header, s.e.cuts).ok());
  lean.setHoldFrames(false);
  std::vector<float> a(s.n), b(s.n), na(s.n), nb(s.n);
  for (int64_t k = 0; k + 1 < s.e.header.frame_count; ++k)
    for (double u : {0.2, 0.7}) {
      const double t = s.frameTime(k) + u / s.e.header.fps;
      ASSERT_TRUE(lean.evaluate(t, a.data(), na.data()).ok());
      ASSERT_TRUE(s.sampler.evaluate(t, b.data(), nb.data()).ok());
      ASSERT_EQ(std::memcmp(a.data(), b.data(), s.n * sizeof(float)), 0) << "k " << k << " u " << u;
      ASSERT_EQ(std::memcmp(na.data(), nb.data(), s.n * sizeof(float)), 0) << "k " << k << " u " << u;
    }
  EXPECT_EQ(lean.memoryBytes(), 0u);
}

TEST(FrameSampler, MovingForwardEvaluatesEachFrameOnce) {
  // Forward playback at twice the source rate: each new interval needs one new frame.
  Scene s;
  std::vector<float> got(s.n);
  for (int64_t k = 8; k < 18; ++k)
    for (double u : {0.25, 0.75}) ASSERT_TRUE(s.sampler.evaluate(s.frameTime(k) + u / s.e.header.fps, got.data()).ok());
  EXPECT_EQ(s.sampler.memoryBytes(), 4 * s.n * sizeof(float));
}

}  // namespace
}  // namespace pdeanim
