// encodeFile's policy (codec/encode_file.h): the grid fallback's choice of segments and
// predictors equals a comparison of whole files, the part-count search keeps the
// smallest candidate, and the threads do not change the file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "codec/encode_file.h"
#include "codec/grid.h"
#include "codec/parts.h"
#include "codec/triangle_order.h"
#include "tests/encode_fixtures.h"

namespace pdeanim {
namespace {

// A bar that twists smoothly, then more and more with a random walk of every coordinate
// (on a 1/256 grid): the first segments are cheaper as curves, the last as a grid
// (with a predictor from the previous frames), and some are close.
Animation jitteryBar() {
  Animation a = testing_fixtures::smallBar(sim::Motion::Twist, 64);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> step(-1.0f, 1.0f);
  std::vector<float> walk(3 * static_cast<size_t>(a.vertex_count), 0.0f);
  for (uint32_t f = 16; f < a.frame_count; ++f) {
    const float amplitude = 0.06f * static_cast<float>(f - 16) / 48.0f;
    for (uint32_t i = 0; i < 3 * a.vertex_count; ++i) a.frame(f)[i] += walk[i] += amplitude * step(rng);
  }
  for (float& x : a.positions) x = std::round(x * 256.0f) / 256.0f;
  return a;
}

size_t sizeAtLevel3(const Encoded& e) {
  WriteOptions w;
  w.zstd_level = 3;
  std::vector<uint8_t> bytes;
  return writeEncoded(e, w, &bytes).ok() ? bytes.size() : SIZE_MAX;
}

TEST(EncodeFile, GridFallbackChoosesAsWholeFilesCompare) {
  const Animation a = jitteryBar();
  EncodeOptions o;
  o.max_error = 1e-3;
  o.parts = 0;
  o.max_segment_frames = 8;
  EncodeResult r;
  ASSERT_TRUE(encodeFile(a, o, "{}", &r).ok());
  Encoded got;
  ASSERT_TRUE(readEncoded(r.bytes.data(), r.bytes.size(), &got).ok());

  // The reference: from the last segment back, each segment and predictor tried by
  // writing the whole file (zstd level 3), a segment replaced where the file shrinks.
  Encoded e;
  EncodeStats st;
  ASSERT_TRUE(encode(a, o, &e, &st).ok());
  e.triangles = smallestTriangleOrder(e.triangles, e.header.vertex_count);
  e.metadata_json = "{}";
  const double step = gridStepForBound(st.bound_abs, detectSourceGrid(a));
  Encoded best = e;
  size_t best_size = sizeAtLevel3(best);
  for (size_t i = e.segments.size(); i-- > 0;) {
    if (i + 1 < best.segments.size() && !best.segments[i + 1].grid && segmentContinues(best.segments[i + 1])) continue;
    const Segment& s = best.segments[i];
    Segment grid;
    ASSERT_TRUE(makeGridSegment(a, s.frame_begin, s.frame_end, s.t0, s.t1, step, &grid).ok());
    Encoded trial;
    size_t trial_size = SIZE_MAX;
    for (uint8_t predictor = 1; predictor <= 4; ++predictor) {
      Encoded t = best;
      grid.grid_predictor = predictor;
      t.segments[i] = grid;
      const size_t n = sizeAtLevel3(t);
      if (n < trial_size) trial_size = n, trial = std::move(t);
    }
    if (trial_size < best_size) best = std::move(trial), best_size = trial_size;
  }
  uint32_t grids = 0;
  ASSERT_EQ(got.segments.size(), best.segments.size());
  for (size_t i = 0; i < best.segments.size(); ++i) {
    EXPECT_EQ(got.segments[i].grid, best.segments[i].grid) << "segment " << i;
    if (best.segments[i].grid) {
      EXPECT_EQ(got.segments[i].grid_predictor, best.segments[i].grid_predictor) << "segment " << i;
    }
    grids += best.segments[i].grid;
  }
  // Both kinds, or the comparison shows nothing.
  EXPECT_GT(grids, 0u);
  EXPECT_LT(grids, best.segments.size());
  EXPECT_EQ(r.stats.grid_segments, grids);
  EXPECT_LE(testing_fixtures::decodedMaxError(r.bytes, a), st.bound_abs);
}

TEST(EncodeFile, ThreadsDoNotChangeTheFile) {
  // A rigidly moving bar that jitters more and more: motion frames and grid segments.
  Animation a = testing_fixtures::smallBar(sim::Motion::Rigid, 96);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> step(-1.0f, 1.0f);
  for (uint32_t f = 48; f < a.frame_count; ++f)
    for (uint32_t i = 0; i < 3 * a.vertex_count; ++i) a.frame(f)[i] += 0.0005f * (f - 48) * step(rng);
  for (float& x : a.positions) x = std::round(x * 256.0f) / 256.0f;
  EncodeOptions o;
  o.max_error = 1e-3;
  o.max_segment_frames = 16;
  EncodeResult one, two;
  ASSERT_TRUE(encodeFile(a, o, "{}", &one).ok());
  o.threads = 2;
  ASSERT_TRUE(encodeFile(a, o, "{}", &two).ok());
  EXPECT_GT(one.stats.parts, 0u);
  EXPECT_GT(one.stats.grid_segments, 0u);
  EXPECT_EQ(one.bytes, two.bytes);
  EXPECT_EQ(one.stats.parts, two.stats.parts);
  EXPECT_EQ(one.stats.errors.max, two.stats.errors.max);
}

// The part-count search estimates on a subsample and encodes only the candidates close
// to the estimate's smallest: its file is one candidate's, and within 1 % of the smallest.
TEST(EncodeFile, AutomaticPartsKeepsTheSmallestCandidate) {
  for (sim::Motion motion : {sim::Motion::Rigid, sim::Motion::Wave}) {
    const Animation a = testing_fixtures::smallBar(motion, 96);
    EncodeOptions o;
    o.max_error = 1e-3;
    EncodeResult automatic;
    ASSERT_TRUE(encodeFile(a, o, "{}", &automatic).ok());
    size_t smallest = SIZE_MAX;
    bool one_of_them = false;
    for (int parts : partCandidates(a)) {
      o.parts = parts;
      EncodeResult r;
      ASSERT_TRUE(encodeFile(a, o, "{}", &r).ok());
      smallest = std::min(smallest, r.bytes.size());
      one_of_them = one_of_them || r.bytes == automatic.bytes;
    }
    EXPECT_TRUE(one_of_them) << static_cast<int>(motion);
    EXPECT_LE(static_cast<double>(automatic.bytes.size()), 1.01 * static_cast<double>(smallest)) << static_cast<int>(motion);
  }
}

}  // namespace
}  // namespace pdeanim
