// What a Decoder decodes as it plays: forward playback decodes each segment chunk once (a
// continued segment resolves against the segment loaded before it), a seek into a
// continued segment decodes its predecessor too, a prefetched segment is taken over
// without decoding (also while another thread prefetches during playback), and all give
// the whole-file poses bit for bit.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "format/pdeanim_format.h"
#include "runtime/decoder.h"
#include "runtime/pdeanim.h"
#include "tests/encode_fixtures.h"
#include "tests/reference_poses.h"
#include "tests/test_decode_window.h"
#include "tools/sim/procedural.h"

namespace pdeanim {
namespace {

// A 21 x 8 bar in a wave, 90 frames in segments of 10 that continue their chains.
std::vector<uint8_t> continuedWave() {
  return testing_fixtures::encodedBarBytes(sim::Motion::Wave, -1, 1e-3, 21, 90, 10);
}

// A file, read whole, its whole-file poses, and a Decoder of it.
struct Opened {
  Encoded whole;
  ReferencePoses full;
  Decoder d;
};
void open(const std::vector<uint8_t>& bytes, Opened* o) {
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &o->whole).ok());
  ASSERT_TRUE(o->full.init(o->whole).ok());
  ASSERT_TRUE(o->d.open(bytes.data(), bytes.size()).ok());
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


TEST(DecoderLoads, APrefetchedSegmentIsTakenOverWithoutDecoding) {
  Opened o;
  ASSERT_NO_FATAL_FAILURE(open(continuedWave(), &o));
  const Encoded& whole = o.whole;
  const ReferencePoses& full = o.full;
  Decoder& d = o.d;
  const size_t n = 3 * static_cast<size_t>(full.vertexCount());
  std::vector<float> want(n), got(n);
  for (size_t k = 0; k + 1 < whole.segments.size(); ++k) {
    const double t = 0.5 * (whole.segments[k].t0 + whole.segments[k].t1);
    const double next = 0.5 * (whole.segments[k + 1].t0 + whole.segments[k + 1].t1);
    ASSERT_TRUE(d.evaluate(t, got.data(), nullptr).ok());
    const uint64_t before = d.segmentChunkDecodes();
    const size_t held = d.memoryBytes();
    ASSERT_TRUE(d.prefetch(next).ok());
    EXPECT_GT(d.memoryBytes(), held) << "the prefetched segment is counted";
    ASSERT_TRUE(d.prefetch(next).ok());  // already prefetched: nothing more
    const uint64_t prefetched = d.segmentChunkDecodes();
    EXPECT_GE(prefetched, before + 1);
    ASSERT_TRUE(full.evaluate(next, want.data(), nullptr).ok());
    ASSERT_TRUE(d.evaluate(next, got.data(), nullptr).ok());
    EXPECT_EQ(d.segmentChunkDecodes(), prefetched) << "segment " << k + 1 << " was decoded again";
    ASSERT_EQ(got, want) << k + 1;
    ASSERT_TRUE(d.prefetch(next).ok());  // loaded: nothing to do
    EXPECT_EQ(d.segmentChunkDecodes(), prefetched);
  }
  std::vector<float> unused(n);
  EXPECT_EQ(d.prefetch(std::nan("")).code(), ErrorCode::BadInput);
}

TEST(DecoderLoads, PrefetchOnAnotherThreadDuringPlayback) {
  // Grid segments (their frame readers) and motion knots (taken with the segment) too.
  window_fixtures::WindowFile w;
  w.segments = 6;
  w.grid = {false, true, false, false, true, false};
  const Encoded file = window_fixtures::windowEncoded(w);
  for (const std::vector<uint8_t>& bytes : {continuedWave(), window_fixtures::windowBytes(file, 0)}) {
    Opened o;
    ASSERT_NO_FATAL_FAILURE(open(bytes, &o));
    const Encoded& whole = o.whole;
    const ReferencePoses& full = o.full;
    Decoder& d = o.d;
    const double seg = (whole.header.t_end - whole.header.t_start) / whole.segments.size();
    std::atomic<double> now{whole.header.t_start};
    std::atomic<bool> done{false}, failed{false};
    std::thread worker([&] {
      while (!done.load())
        if (!d.prefetch(now.load() + seg).ok()) failed = true;
    });
    const size_t n = 3 * static_cast<size_t>(full.vertexCount());
    std::vector<float> want(n), got(n);
    for (uint32_t f = 0; f < whole.header.frame_count; ++f) {
      const double t = whole.header.t_start + f / whole.header.fps;
      now = t;
      ASSERT_TRUE(full.evaluate(t, want.data(), nullptr).ok());
      const Status s = d.evaluate(t, got.data(), nullptr);
      if (!s.ok()) done = true;
      ASSERT_TRUE(s.ok()) << s.message();
      if (got != want) done = true;
      ASSERT_EQ(got, want) << f;
    }
    done = true;
    worker.join();
    EXPECT_FALSE(failed.load());
  }
}

TEST(DecoderLoads, APrefetchThatDoesNotHoldTIsNotTaken) {
  // A windowed grid segment prefetched at its start holds only the frames near it; an
  // evaluation near its end (or under another window) loads the segment itself.
  window_fixtures::WindowFile w;
  w.grid = {true, true, true, true};
  w.frames_per_segment = 40;
  const Encoded file = window_fixtures::windowEncoded(w);
  const std::vector<uint8_t> bytes = window_fixtures::windowBytes(file, 3);
  ReferencePoses full;
  ASSERT_TRUE(full.init(file).ok());
  const size_t n = 3 * static_cast<size_t>(full.vertexCount());
  std::vector<float> want(n), got(n);
  for (uint32_t later_window : {2u, 0u}) {
    Decoder d;
    ASSERT_TRUE(d.open(bytes.data(), bytes.size()).ok());
    d.setWindowFrames(2);
    const Segment& s = file.segments[1];
    ASSERT_TRUE(d.prefetch(s.t0 + 1e-3).ok());
    d.setWindowFrames(later_window);
    const double t = s.t1 - 1e-3;
    ASSERT_TRUE(full.evaluate(t, want.data(), nullptr).ok());
    const Status st = d.evaluate(t, got.data(), nullptr);
    ASSERT_TRUE(st.ok()) << st.message();
    EXPECT_EQ(got, want);
  }
}

TEST(DecoderLoads, CApiPrefetch) {
  const std::vector<uint8_t> bytes = continuedWave();
  EXPECT_EQ(pdeanim_prefetch(nullptr, 0.0), PDEANIM_INVALID_ARGUMENT);
  pdeanim_decoder* s = nullptr;  // a stream holds what arrives: nothing to prefetch, even before its static part
  ASSERT_EQ(pdeanim_stream_create(&s), PDEANIM_OK);
  EXPECT_EQ(pdeanim_prefetch(s, 0.0), PDEANIM_OK);
  pdeanim_close(s);
  pdeanim_decoder* d = nullptr;
  ASSERT_EQ(pdeanim_open_memory(bytes.data(), bytes.size(), &d), PDEANIM_OK);
  EXPECT_EQ(pdeanim_prefetch(d, INFINITY), PDEANIM_BAD_INPUT);
  EXPECT_EQ(pdeanim_prefetch(d, 1.0), PDEANIM_OK);
  const size_t held = pdeanim_memory_bytes(d);
  std::vector<float> p(3 * static_cast<size_t>(pdeanim_vertex_count(d)));
  EXPECT_EQ(pdeanim_evaluate(d, 1.0, p.data(), nullptr), PDEANIM_OK);
  EXPECT_LE(pdeanim_memory_bytes(d), held) << "the prefetched segment became the loaded one";
  pdeanim_close(d);
}

}  // namespace
}  // namespace pdeanim
