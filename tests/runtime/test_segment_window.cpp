// Curve segments held for a window of time only (Evaluator::windowSegment, and the C API's
// pdeanim_set_window_frames): inside the window every pose is the whole segment's bit for
// bit, outside it is NotAvailable (the C API decodes the segment again), and a short
// window holds fewer knots and values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "codec/encode.h"
#include "runtime/evaluate.h"
#include "runtime/evaluate_internal.h"
#include "format/pdeanim_format.h"
#include "tests/reference_poses.h"
#include "tests/encode_fixtures.h"
#include "tests/test_decode_window.h"
#include "tests/test_format_fixtures.h"
#include "runtime/pdeanim.h"

namespace pdeanim {
namespace {

std::vector<float> pose(const Evaluator& ev, double t, Status* s) {
  std::vector<float> p(3 * static_cast<size_t>(ev.vertexCount()), -1.0f);
  *s = ev.evaluate(t, p.data());
  return p;
}

// A bar bending and waving over 120 frames, encoded with Value chains of many knots in
// segments of 40 frames (chains continue across them), with motion frames or without.
Encoded barEncoded(int parts, double max_error = 1e-3) {
  const Animation anim = testing_fixtures::smallBar(sim::Motion::Wave, 121, 0.0, 30.0);
  EncodeOptions o;
  o.max_error = max_error;
  o.max_segment_frames = 40;
  o.parts = parts;
  o.grid_fallback = false;
  Encoded enc;
  EncodeStats stats;
  EXPECT_TRUE(encode(anim, o, &enc, &stats).ok());
  return enc;
}

// Times to probe segment s over [a, b]: its ends, just inside them, and n between.
std::vector<double> timesIn(double a, double b, int n) {
  std::vector<double> t = {a, b};
  if (b > a) t.push_back(std::nextafter(a, b)), t.push_back(std::nextafter(b, a));
  for (int i = 1; i < n; ++i) t.push_back(a + (b - a) * i / n);
  return t;
}

// Forward over every source frame, backward between them (at frame + `between`), then
// `random` random times.
std::vector<double> playTimes(const Header& h, double between, uint32_t seed, int random) {
  std::vector<double> times;
  for (uint32_t f = 0; f < h.frame_count; ++f) times.push_back(h.t_start + f / h.fps);
  for (uint32_t f = h.frame_count; f-- > 0;) times.push_back(h.t_start + (f + between) / h.fps);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(h.t_start, h.t_end);
  for (int i = 0; i < random; ++i) times.push_back(u(rng));
  return times;
}

// Opens `bytes` with a window of `frames` and evaluates at `times`: the poses that differ
// from `full`'s (every evaluation must succeed). The handle stays open in *out.
size_t capiMismatches(const std::vector<uint8_t>& bytes, uint32_t frames, const ReferencePoses& full,
                      const std::vector<double>& times, pdeanim_decoder** out) {
  EXPECT_EQ(pdeanim_open_memory(bytes.data(), bytes.size(), out), PDEANIM_OK);
  EXPECT_EQ(pdeanim_set_window_frames(*out, frames), PDEANIM_OK);
  const size_t n = 3 * static_cast<size_t>(full.vertexCount());
  std::vector<float> a(n), b(n);
  size_t mismatches = 0;
  for (double t : times) {
    const int rc = pdeanim_evaluate(*out, t, a.data(), nullptr);
    EXPECT_EQ(rc, PDEANIM_OK) << pdeanim_evaluate_error() << " t " << t;
    EXPECT_TRUE(full.evaluate(t, b.data()).ok());
    mismatches += rc != PDEANIM_OK || a != b;
  }
  return mismatches;
}

size_t heldPieces(const Evaluator& ev) {
  const Evaluator::MemoryBreakdown m = ev.memoryBreakdown();
  return m.knots + m.pieces;
}

// Every file kind: Hermite chains with jumps and continued starts (cutsEncoded), Value
// chains continued across segments (valueEncoded), and the encoder's Value chains with
// and without motion frames.
std::vector<Encoded> windowFiles() { return {fixtures::cutsEncoded(), fixtures::valueEncoded(), barEncoded(0), barEncoded(-1)}; }

TEST(SegmentWindow, EvaluatorWindowsGiveTheWholeSegmentsPoses) {
  int file = 0;
  for (const Encoded& e : windowFiles()) {
    ++file;
    ASSERT_TRUE(validateEncoded(e).ok()) << file;
    Evaluator full;  // the windows of the closed form itself (spec §12.2-12.12)
    ASSERT_TRUE(full.init(e).ok());
    std::mt19937 rng(file);
    for (uint32_t s = 0; s < e.segments.size(); ++s) {
      const Segment& seg = e.segments[s];
      const double d = seg.t1 - seg.t0;
      std::uniform_real_distribution<double> u(seg.t0, seg.t1);
      // Windows: the whole segment, a point, its two ends, beyond it, and random ones.
      std::vector<std::pair<double, double>> windows = {{seg.t0, seg.t1}, {seg.t0 + 0.5 * d, seg.t0 + 0.5 * d},
                                                        {seg.t0, seg.t0 + 0.1 * d}, {seg.t1 - 0.1 * d, seg.t1},
                                                        {seg.t0 - 1.0, seg.t0 + 0.2 * d}};
      for (int i = 0; i < 6; ++i) {
        double a = u(rng), b = u(rng);
        if (a > b) std::swap(a, b);
        windows.emplace_back(a, b);
      }
      for (const auto& [a, b] : windows) {
        Evaluator w;
        ASSERT_TRUE(w.initStatic(e).ok());
        ASSERT_TRUE(w.setSegment(s, seg, s > 0 ? &e.segments[s - 1] : nullptr).ok());
        const size_t whole = heldPieces(w);
        ASSERT_TRUE(w.core().windowSegment(s, a, b).ok());
        EXPECT_LE(heldPieces(w), whole);
        const double lo = std::max(a, seg.t0), hi = std::min(b, seg.t1);
        for (double t : timesIn(lo, hi, 40)) {
          if (t >= seg.t1 && s + 1 < e.segments.size()) continue;  // the next segment's
          EXPECT_TRUE(w.core().segmentHolds(s, t)) << file << " s " << s << " t " << t;
          Status sw, sf;
          const std::vector<float> pw = pose(w, t, &sw), pf = pose(full, t, &sf);
          ASSERT_TRUE(sf.ok());
          ASSERT_TRUE(sw.ok()) << sw.toString() << " file " << file << " s " << s << " [" << a << ", " << b << "] t " << t;
          EXPECT_EQ(pw, pf) << "file " << file << " s " << s << " [" << a << ", " << b << "] t " << t;
        }
        // Well outside the window, in the segment: not held.
        for (double t : {lo - 0.2 * d, hi + 0.2 * d}) {
          if (t < seg.t0 || t >= seg.t1) continue;
          EXPECT_FALSE(w.core().segmentHolds(s, t));
          Status st;
          pose(w, t, &st);
          EXPECT_EQ(st.code(), ErrorCode::NotAvailable) << file << " s " << s << " t " << t;
        }
      }
    }
  }
}

TEST(SegmentWindow, ShortWindowsHoldLessAndMisuseIsRefused) {
  const Encoded e = barEncoded(-1, 1e-4);
  ASSERT_GE(e.segments.size(), 3u);
  Evaluator w;
  ASSERT_TRUE(w.initStatic(e).ok());
  ASSERT_TRUE(w.setSegment(1, e.segments[1], &e.segments[0]).ok());
  const size_t whole = heldPieces(w), whole_pieces = w.memoryBreakdown().pieces;
  const Segment& seg = e.segments[1];
  ASSERT_TRUE(w.core().windowSegment(1, seg.t0 + 0.4 * (seg.t1 - seg.t0), seg.t0 + 0.5 * (seg.t1 - seg.t0)).ok());
  // At 1e-4 its Value chains have a knot every few frames: a tenth of the segment keeps
  // the rows of its pieces and of their neighbours, under half of them.
  EXPECT_LT(w.memoryBreakdown().pieces, whole_pieces / 2) << whole_pieces;
  EXPECT_LT(heldPieces(w), whole);
  // Narrowed once only; a windowed segment cannot be the predecessor of a streamed one.
  EXPECT_EQ(w.core().windowSegment(1, seg.t0, seg.t1).code(), ErrorCode::InvalidArgument);
  EXPECT_EQ(w.core().windowSegment(2, seg.t0, seg.t1).code(), ErrorCode::InvalidArgument);  // not loaded
  Evaluator v;
  ASSERT_TRUE(v.initStatic(e).ok());
  ASSERT_TRUE(v.addSegment(e.segments[0]).ok());
  EXPECT_EQ(v.core().windowSegment(0, std::nan(""), 1.0).code(), ErrorCode::InvalidArgument);
  ASSERT_TRUE(v.core().windowSegment(0, e.segments[0].t0, e.segments[0].t0).ok());
  EXPECT_EQ(v.addSegment(e.segments[1]).code(), ErrorCode::InvalidArgument);
}

// The C API with windows of 1, 3 and 16 frames and whole segments (0): forward playback,
// backward, random t and a loop policy all give the whole-file Evaluator's poses, and a
// short window holds less.
TEST(SegmentWindow, CapiWindowsPlayForwardBackwardAndRandom) {
  for (int parts : {0, -1}) {
    const Encoded e = barEncoded(parts);
    std::vector<uint8_t> bytes;
    ASSERT_TRUE(writeEncoded(e, WriteOptions(), &bytes).ok());
    Encoded back;
    ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok());
    ReferencePoses full;
    ASSERT_TRUE(full.init(back).ok());
    const Header& h = e.header;
    const std::vector<double> times = playTimes(h, 0.5, 7 + parts, 150);
    size_t held_mid[2] = {};
    for (uint32_t frames : {1u, 3u, 16u, 0u}) {
      pdeanim_decoder* d = nullptr;
      EXPECT_EQ(capiMismatches(bytes, frames, full, times, &d), 0u) << "parts " << parts << " window " << frames;
      std::vector<float> a(3 * static_cast<size_t>(h.vertex_count)), b(a.size());
      ASSERT_EQ(pdeanim_evaluate(d, 0.5 * (h.t_start + h.t_end), a.data(), nullptr), PDEANIM_OK);
      if (frames == 3) held_mid[0] = pdeanim_memory_bytes(d);
      if (frames == 0) held_mid[1] = pdeanim_memory_bytes(d);
      // Looping past the end lands in windows of the first segment.
      ASSERT_EQ(pdeanim_set_time_policy(d, 1), PDEANIM_OK);
      for (double t : {h.t_end + 0.1, h.t_end + 0.7, 3 * h.t_end - 2 * h.t_start + 0.2}) {
        ASSERT_EQ(pdeanim_evaluate(d, t, a.data(), nullptr), PDEANIM_OK) << pdeanim_evaluate_error();
        full.setTimePolicy(TimePolicy::Loop);
        ASSERT_TRUE(full.evaluate(t, b.data()).ok());
        full.setTimePolicy(TimePolicy::Clamp);
        EXPECT_EQ(a, b) << "loop t " << t;
      }
      pdeanim_close(d);
    }
    EXPECT_LT(held_mid[0], held_mid[1]) << "parts " << parts;
  }
  EXPECT_EQ(pdeanim_set_window_frames(nullptr, 4), PDEANIM_INVALID_ARGUMENT);
}

// Grid segments of a compressed file (their residuals held packed) through the C API with
// windows of 1, 3 and 16 frames and none: every pose equals the whole-file Evaluator's,
// forward, backward and at random t, and a short window holds less mid-segment.
TEST(SegmentWindow, CapiGridWindows) {
  window_fixtures::WindowFile wf;
  wf.segments = 3;
  wf.frames_per_segment = 40;
  wf.grid = {true, false, true};
  wf.predictor = 2;
  const Encoded e = window_fixtures::windowEncoded(wf);
  const std::vector<uint8_t> bytes = window_fixtures::windowBytes(e, 19);
  ASSERT_FALSE(bytes.empty());
  ReferencePoses full;
  ASSERT_TRUE(full.init(e).ok());
  const Header& h = e.header;
  const std::vector<double> times = playTimes(h, 0.25, 3, 100);
  size_t held[2] = {};
  for (uint32_t frames : {1u, 3u, 16u, 0u}) {
    pdeanim_decoder* d = nullptr;
    EXPECT_EQ(capiMismatches(bytes, frames, full, times, &d), 0u) << "window " << frames;
    std::vector<float> a(3 * static_cast<size_t>(h.vertex_count));
    ASSERT_EQ(pdeanim_evaluate(d, h.t_start + 5.5 / h.fps, a.data(), nullptr), PDEANIM_OK);  // early in segment 0
    if (frames == 3) held[0] = pdeanim_memory_bytes(d);
    if (frames == 0) held[1] = pdeanim_memory_bytes(d);
    pdeanim_close(d);
  }
  EXPECT_LT(held[0], held[1]);
}

}  // namespace
}  // namespace pdeanim
