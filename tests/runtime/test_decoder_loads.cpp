// What a Decoder decodes as it plays: forward playback decodes each segment chunk once (a
// continued segment resolves against the segment loaded before it), a seek into a
// continued segment decodes its predecessor too, and both give the whole-file poses bit
// for bit.
#include <gtest/gtest.h>

#include <vector>

#include "codec/encode_file.h"
#include "format/pdeanim_format.h"
#include "runtime/decoder.h"
#include "tests/reference_poses.h"
#include "tools/sim/procedural.h"

namespace pdeanim {
namespace {

std::vector<uint8_t> continuedWave() {
  sim::BarOptions b;
  b.rings = 21;
  b.sides = 8;
  b.frames = 90;
  b.motion = sim::Motion::Wave;
  EncodeOptions o;
  o.max_error = 1e-3;
  o.max_segment_frames = 10;
  EncodeResult r;
  EXPECT_TRUE(encodeFile(sim::makeBar(b), o, "{}", &r).ok());
  return r.bytes;
}

TEST(DecoderLoads, ForwardPlaybackDecodesEachSegmentOnce) {
  const std::vector<uint8_t> bytes = continuedWave();
  Encoded whole;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &whole).ok());
  size_t continued = 0;
  for (const Segment& s : whole.segments) continued += segmentContinues(s) ? 1 : 0;
  ASSERT_GE(continued, 3u) << "the fixture must continue chains across segments";
  ReferencePoses full;
  ASSERT_TRUE(full.init(whole).ok());
  Decoder d;
  ASSERT_TRUE(d.open(bytes.data(), bytes.size()).ok());
  EXPECT_EQ(d.segmentChunkDecodes(), 0u);
  const size_t n = 3 * static_cast<size_t>(full.vertexCount());
  std::vector<float> want(n), got(n);
  const uint32_t frames = whole.header.frame_count;
  for (uint32_t f = 0; f < frames; ++f) {
    const double t = f / whole.header.fps;
    ASSERT_TRUE(full.evaluate(t, want.data(), nullptr).ok());
    ASSERT_TRUE(d.evaluate(t, got.data(), nullptr).ok()) << f;
    ASSERT_EQ(got, want) << f;
  }
  EXPECT_EQ(d.segmentChunkDecodes(), whole.segments.size());

  // A jump back into a continued segment: its predecessor is not the one loaded.
  size_t k = whole.segments.size() - 2;
  while (k > 0 && !segmentContinues(whole.segments[k])) --k;
  ASSERT_GT(k, 0u);
  const double t = 0.5 * (whole.segments[k].t0 + whole.segments[k].t1);
  const uint64_t before = d.segmentChunkDecodes();
  ASSERT_TRUE(full.evaluate(t, want.data(), nullptr).ok());
  ASSERT_TRUE(d.evaluate(t, got.data(), nullptr).ok());
  EXPECT_EQ(got, want);
  EXPECT_EQ(d.segmentChunkDecodes() - before, 2u);
}

}  // namespace
}  // namespace pdeanim
