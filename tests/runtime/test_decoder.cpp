// pdeanim::Decoder, the C++ class under the C API: a complete file decoded lazily and a
// stream give the whole-file Evaluator's poses bit for bit, hold one segment at a time,
// and account their memory as the C API reports it.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "codec/encode_file.h"
#include "format/pdeanim_format.h"
#include "runtime/decoder.h"
#include "tests/encode_fixtures.h"
#include "tests/reference_poses.h"
#include "tests/test_format_fixtures.h"
#include "runtime/evaluate.h"
#include "runtime/pdeanim.h"
#include "tools/sim/procedural.h"

namespace pdeanim {
namespace {

// A 21 x 8 bar in a wave, 90 frames in segments of 10 that continue their chains.
std::vector<uint8_t> waveFile() {
  return testing_fixtures::encodedBarBytes(sim::Motion::Wave, -1, 1e-3, 21, 90, 10);
}

TEST(Decoder, CompleteFileAndStreamMatchTheWholeFileEvaluator) {
  const std::vector<uint8_t> bytes = waveFile();
  Encoded whole;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &whole).ok());
  ReferencePoses full;
  ASSERT_TRUE(full.init(whole).ok());
  Decoder lazy, windowed, stream;
  ASSERT_TRUE(lazy.open(bytes.data(), bytes.size()).ok());
  ASSERT_TRUE(windowed.open(bytes.data(), bytes.size()).ok());
  windowed.setWindowFrames(4);
  stream.startStream();
  EXPECT_FALSE(stream.ready());
  for (size_t at = 0; at < bytes.size(); at += 997)
    ASSERT_TRUE(stream.feed(bytes.data() + at, std::min<size_t>(997, bytes.size() - at)).ok());
  EXPECT_TRUE(stream.streamDone());
  EXPECT_FALSE(lazy.streamDone());
  ASSERT_NE(lazy.header(), nullptr);
  EXPECT_EQ(lazy.header()->vertex_count, full.vertexCount());
  const size_t n = 3 * static_cast<size_t>(full.vertexCount());
  std::vector<float> want(n), want_n(n), got(n), got_n(n);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(full.timeStart(), full.timeEnd());
  for (int i = 0; i < 120; ++i) {
    const double t = u(rng);
    ASSERT_TRUE(full.evaluate(t, want.data(), want_n.data()).ok());
    for (const Decoder* d : {&lazy, &windowed, &stream}) {
      ASSERT_TRUE(d->evaluate(t, got.data(), i % 4 == 0 ? got_n.data() : nullptr).ok()) << t;
      ASSERT_EQ(got, want) << t;
      if (i % 4 == 0) {
        ASSERT_EQ(got_n, want_n) << t;
      }
    }
  }
  // The triangles, from the file or (once normals were asked for) from the evaluator.
  std::vector<uint32_t> tri(3 * static_cast<size_t>(whole.header.triangle_count));
  ASSERT_TRUE(lazy.triangles(tri.data()).ok());
  EXPECT_EQ(tri, whole.triangles);
  EXPECT_EQ(lazy.evaluate(std::nan(""), got.data(), nullptr).code(), ErrorCode::BadInput);
  EXPECT_EQ(lazy.evaluate(0.0, nullptr, nullptr).code(), ErrorCode::InvalidArgument);
  EXPECT_TRUE(lazy.available(1.0));
  EXPECT_FALSE(lazy.available(INFINITY));
}

TEST(Decoder, HoldsOneSegmentAndReportsWhatTheCApiReports) {
  const std::vector<uint8_t> bytes = waveFile();
  Encoded whole;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &whole).ok());
  ReferencePoses full;
  ASSERT_TRUE(full.init(whole).ok());
  Decoder d;
  ASSERT_TRUE(d.open(bytes.data(), bytes.size()).ok());
  pdeanim_decoder* c = nullptr;
  ASSERT_EQ(pdeanim_open_memory(bytes.data(), bytes.size(), &c), PDEANIM_OK);
  EXPECT_EQ(d.memoryBytes(), pdeanim_memory_bytes(c));
  std::vector<float> p(3 * static_cast<size_t>(full.vertexCount()));
  size_t single_most = 0;  // the most a Decoder holds after evaluating in one segment only
  for (const Segment& s : whole.segments) {
    Decoder one;
    ASSERT_TRUE(one.open(bytes.data(), bytes.size()).ok());
    ASSERT_TRUE(one.evaluate(0.5 * (s.t0 + s.t1), p.data(), nullptr).ok());
    single_most = std::max(single_most, one.memoryBytes());
  }
  for (double t = full.timeStart(); t <= full.timeEnd(); t += 1.0 / 60) {
    ASSERT_TRUE(d.evaluate(t, p.data(), nullptr).ok());
    ASSERT_EQ(pdeanim_evaluate(c, t, p.data(), nullptr), PDEANIM_OK);
    ASSERT_EQ(d.memoryBytes(), pdeanim_memory_bytes(c)) << t;
    ASSERT_EQ(d.peakMemoryBytes(), pdeanim_memory_peak_bytes(c)) << t;
    // The file, the static part and one segment.
    ASSERT_LE(d.memoryBytes(), single_most) << t;
  }
  EXPECT_GE(d.peakMemoryBytes(), d.memoryBytes());
  pdeanim_close(c);
}

TEST(Decoder, LoopPolicyWrapsOnBothModes) {
  const std::vector<uint8_t> bytes = waveFile();
  Decoder lazy, stream;
  ASSERT_TRUE(lazy.open(bytes.data(), bytes.size()).ok());
  stream.startStream();
  ASSERT_TRUE(stream.feed(bytes.data(), bytes.size()).ok());
  const double t0 = lazy.header()->t_start, dur = lazy.header()->t_end - t0;
  std::vector<float> a(3 * static_cast<size_t>(lazy.header()->vertex_count)), b(a.size()), c(a.size());
  for (Decoder* d : {&lazy, &stream}) {
    ASSERT_TRUE(d->evaluate(t0 + 0.3 * dur, a.data(), nullptr).ok());
    ASSERT_TRUE(d->evaluate(t0 + 1.3 * dur, b.data(), nullptr).ok());
    EXPECT_NE(a, b);  // clamped to the end
    ASSERT_TRUE(d->setTimePolicy(TimePolicy::Loop).ok());
    ASSERT_TRUE(d->evaluate(t0 + 1.3 * dur, c.data(), nullptr).ok());
    Decoder ref;
    ASSERT_TRUE(ref.open(bytes.data(), bytes.size()).ok());
    ASSERT_TRUE(ref.setTimePolicy(TimePolicy::Loop).ok());
    ASSERT_TRUE(ref.evaluate(t0 + 1.3 * dur, b.data(), nullptr).ok());
    EXPECT_EQ(c, b);
  }
}

TEST(Decoder, BadBytesAreAStatus) {
  std::vector<uint8_t> bytes = waveFile();
  bytes[bytes.size() / 2] ^= 0x40;
  Decoder d;
  EXPECT_FALSE(d.open(bytes.data(), bytes.size()).ok());
  EXPECT_FALSE(d.ready());
  Decoder s;
  s.startStream();
  const Status first = s.feed(bytes.data(), bytes.size());
  EXPECT_FALSE(first.ok());
  EXPECT_EQ(s.feed(bytes.data(), 1).code(), first.code());  // sticky
}

// A 2.3 file gives, at a time snapped to a source frame or past the last frame (its range
// ends less than a frame after it), the position at that frame (spec §12.13 steps 1-2),
// not the closed form at t: complete files, ranges after prepare, and streams.
TEST(Decoder, TimesAtAndAfterTheLastFrameAreThatFrame) {
  const Encoded e = fixtures::interpolationEncoded();  // 38 frames at 30 fps, t_end 1.25
  const std::vector<uint8_t> bytes = fixtures::writeBytes(e, 0);
  ReferencePoses full;
  ASSERT_TRUE(full.init(e).ok());
  Decoder lazy, stream;
  ASSERT_TRUE(lazy.open(bytes.data(), bytes.size()).ok());
  stream.startStream();
  ASSERT_TRUE(stream.feed(bytes.data(), bytes.size()).ok());
  const size_t n = 3 * static_cast<size_t>(e.header.vertex_count);
  std::vector<float> want(n), got(n), ranged(n);
  const double last = 37.0 / e.header.fps;
  for (double t : {e.header.t_end, 0.5 * (last + e.header.t_end), 7.0 / e.header.fps + 1e-12}) {
    ASSERT_TRUE(full.evaluate(t, want.data()).ok());
    for (Decoder* d : {&lazy, &stream}) {
      ASSERT_TRUE(d->evaluate(t, got.data(), nullptr).ok()) << t;
      EXPECT_EQ(got, want) << "t " << t << (d == &stream ? " stream" : "");
      ASSERT_TRUE(d->prepare(t).ok());
      ASSERT_TRUE(d->evaluateRange(t, 0, e.header.vertex_count, ranged.data()).ok());
      EXPECT_EQ(ranged, want) << "range, t " << t;
    }
  }
}

}  // namespace
}  // namespace pdeanim
