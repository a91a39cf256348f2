// The C API's lazy random access (pdeanim_open_memory): segments are decoded on demand
// into a small cache, in any order, and the poses equal a fully decoded Evaluator's.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "runtime/evaluate.h"
#include "format/pdeanim_format.h"
#include "tests/reference_poses.h"
#include "tests/test_capi_fixtures.h"
#include "runtime/pdeanim.h"
#include "codec/encode_file.h"
#include "tools/sim/procedural.h"

namespace pdeanim {
namespace {

std::vector<uint8_t> manySegmentFile(Animation* anim_out) {
  sim::BarOptions b;
  b.rings = 21;
  b.sides = 8;
  b.frames = 90;
  b.motion = sim::Motion::Wave;
  const Animation anim = sim::makeBar(b);
  EncodeOptions o;
  o.max_error = 1e-3;
  o.max_segment_frames = 10;  // 9 segments, more than the cache holds
  EncodeResult r;
  EXPECT_TRUE(encodeFile(anim, o, "{}", &r).ok());
  *anim_out = anim;
  return r.bytes;
}

TEST(CapiLazy, RandomOrderMatchesTheFullDecoderWithBoundedMemory) {
  Animation anim;
  const std::vector<uint8_t> bytes = manySegmentFile(&anim);
  Encoded whole;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &whole).ok());
  ASSERT_GT(whole.segments.size(), 5u);
  ReferencePoses full;
  ASSERT_TRUE(full.init(whole).ok());

  pdeanim_decoder* d = nullptr;
  ASSERT_EQ(pdeanim_open_memory(bytes.data(), bytes.size(), &d), PDEANIM_OK);
  const size_t n = 3 * static_cast<size_t>(anim.vertex_count);
  std::vector<float> a(n), b(n);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(full.timeStart(), full.timeEnd());
  size_t most = 0;
  for (int i = 0; i < 200; ++i) {
    const double t = i % 10 == 0 ? full.timeEnd() : u(rng);
    ASSERT_EQ(pdeanim_evaluate(d, t, a.data(), nullptr), PDEANIM_OK) << t;
    ASSERT_TRUE(full.evaluate(t, b.data()).ok());
    ASSERT_EQ(a, b) << t;
    most = std::max(most, pdeanim_memory_bytes(d));
  }
  // Never more than the file, the static part and a few segments: less than the full
  // decoder holds with every segment resolved.
  EXPECT_LT(most, bytes.size() + full.memoryBytes());
  EXPECT_LT(most - bytes.size(), full.memoryBytes());
  // Non-finite times are bad input, never "not available".
  EXPECT_EQ(pdeanim_evaluate(d, std::nan(""), a.data(), nullptr), PDEANIM_BAD_INPUT);
  EXPECT_EQ(pdeanim_evaluate(d, INFINITY, a.data(), nullptr), PDEANIM_BAD_INPUT);
  EXPECT_EQ(pdeanim_available(d, std::nan("")), 0);
  pdeanim_close(d);
}

// The handle keeps one resolved segment: after random evaluations over every segment it
// holds no more than after evaluating only in the segment that takes the most, and its
// count includes what the index still holds (only the bases and the seek table once
// the evaluator has the static part). The triangles come from the evaluator then.
TEST(CapiLazy, HoldsOneSegmentAtATime) {
  Animation anim;
  const std::vector<uint8_t> bytes = manySegmentFile(&anim);
  Encoded whole;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &whole).ok());
  const size_t n = 3 * static_cast<size_t>(anim.vertex_count);
  std::vector<float> a(n);
  size_t single_most = 0;
  for (const Segment& s : whole.segments) {
    pdeanim_decoder* d = nullptr;
    ASSERT_EQ(pdeanim_open_memory(bytes.data(), bytes.size(), &d), PDEANIM_OK);
    // Between two frames near the segment's middle: the frames around it are held too
    // (spec §12.13), as after a random evaluation.
    ASSERT_EQ(pdeanim_evaluate(d, 0.5 * (s.t0 + s.t1) + 0.3 / whole.header.fps, a.data(), nullptr), PDEANIM_OK);
    single_most = std::max(single_most, pdeanim_memory_bytes(d));
    pdeanim_close(d);
  }
  pdeanim_decoder* d = nullptr;
  ASSERT_EQ(pdeanim_open_memory(bytes.data(), bytes.size(), &d), PDEANIM_OK);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(whole.header.t_start, whole.header.t_end);
  for (int i = 0; i < 100; ++i) {
    ASSERT_EQ(pdeanim_evaluate(d, u(rng), a.data(), nullptr), PDEANIM_OK);
    EXPECT_LE(pdeanim_memory_bytes(d), single_most) << i;
  }
  std::vector<uint32_t> tri(3 * static_cast<size_t>(pdeanim_triangle_count(d)));
  ASSERT_EQ(pdeanim_triangles(d, tri.data()), PDEANIM_OK);
  EXPECT_EQ(tri, whole.triangles);
  // A policy change keeps the resolved segment and gives the same poses.
  const double t = 0.3 * whole.header.t_end;
  std::vector<float> b(n);
  ASSERT_EQ(pdeanim_evaluate(d, t, a.data(), nullptr), PDEANIM_OK);
  ASSERT_EQ(pdeanim_set_time_policy(d, 1), PDEANIM_OK);
  ASSERT_EQ(pdeanim_evaluate(d, t, b.data(), nullptr), PDEANIM_OK);
  EXPECT_EQ(a, b);
  ASSERT_EQ(pdeanim_evaluate(d, t + 3 * (whole.header.t_end - whole.header.t_start), b.data(), nullptr), PDEANIM_OK);
  for (size_t i = 0; i < n; ++i) EXPECT_NEAR(a[i], b[i], 1e-3) << i;  // looped
  pdeanim_close(d);
}

TEST(CapiLazy, ConcurrentEvaluationsAgree) {
  Animation anim;
  const std::vector<uint8_t> bytes = manySegmentFile(&anim);
  Encoded whole;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &whole).ok());
  ReferencePoses full;
  ASSERT_TRUE(full.init(whole).ok());
  pdeanim_decoder* d = nullptr;
  ASSERT_EQ(pdeanim_open_memory(bytes.data(), bytes.size(), &d), PDEANIM_OK);
  EXPECT_EQ(capi_fixtures::concurrentMismatches(d, full, 100), 0);
  pdeanim_close(d);
}

}  // namespace
}  // namespace pdeanim
