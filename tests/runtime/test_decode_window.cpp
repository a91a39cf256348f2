// The Evaluator's bounded-memory paths: motion knots held per segment (setMotionKnots),
// grid segments held as two decoded frames (RandomAccessReader::loadGridSegment, setGridSegment,
// prepareGrid) and triangles given later (setTriangles). Each gives exactly the poses of
// the Evaluator holding everything.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>

#include "runtime/evaluate.h"
#include "runtime/evaluate_internal.h"
#include "format/grid_frame_reader.h"
#include "format/pdeanim_format.h"
#include "tests/test_decode_window.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using window_fixtures::probeTimes;
using window_fixtures::WindowFile;
using window_fixtures::windowBytes;
using window_fixtures::windowEncoded;

std::vector<float> pose(const Evaluator& ev, double t, Status* s = nullptr) {
  std::vector<float> p(3 * static_cast<size_t>(ev.vertexCount()), -1.0f);
  const Status st = ev.evaluate(t, p.data());
  if (s) *s = st;
  EXPECT_TRUE(s || st.ok()) << st.toString() << " at t = " << t;
  return p;
}

TEST(DecodeWindow, PackedKnotSliceHoldsTheSameValues) {
  const Encoded e = windowEncoded(WindowFile{});
  const Motion& m = e.motion;
  PackedKnots all, slice;
  all.pack(m.rot, m.part_count, m.knot_count);
  slice.pack(m.rot, m.part_count, m.knot_count, 7, 40);  // not block-aligned
  EXPECT_TRUE(slice.covers(7, 46));
  EXPECT_FALSE(slice.covers(6, 46));
  EXPECT_FALSE(slice.covers(7, 47));
  EXPECT_LT(slice.bytes(), all.bytes());
  for (uint32_t p = 0; p < m.part_count; ++p)
    for (uint32_t k = 7; k < 47; ++k)
      for (int a = 0; a < 3; ++a) EXPECT_EQ(slice.at(p, k, a), m.rot[m.at(p, k) + a]);
  // Offsets take the bits of their block's range: none for constant knots, 3 for 0..7.
  std::vector<int32_t> flat(3 * 64, -77), ramp(3 * 64);
  for (size_t i = 0; i < ramp.size(); ++i) ramp[i] = static_cast<int32_t>(i / 3 % 8) - 4;
  PackedKnots f, r;
  f.pack(flat, 1, 64);
  r.pack(ramp, 1, 64);
  static_assert(64 % PackedKnots::kBlockKnots == 0, "whole blocks");
  const size_t blocks = 3 * 64 / PackedKnots::kBlockKnots;
  EXPECT_EQ(f.bytes(), blocks * 8 + 8u);           // the blocks' (min, at), the padding
  EXPECT_EQ(r.bytes(), blocks * 8 + 3 * 24 + 8u);  // and 64 x 3 bits a channel
  for (uint32_t k = 0; k < 64; ++k) {
    EXPECT_EQ(f.at(0, k, 1), -77);
    EXPECT_EQ(r.at(0, k, 2), static_cast<int32_t>(k % 8) - 4);
  }
}

// The transforms themselves (motionAt over a slice of the knots, as the Evaluator holds
// them for one segment) equal those over the whole motion, at every probe time.
TEST(DecodeWindow, SlicedKnotsGiveTheSameTransforms) {
  for (uint32_t step : {1u, 2u, 7u}) {
    WindowFile w;
    w.segments = 4;
    w.knot_step = step;
    const Encoded e = windowEncoded(w);
    Evaluator ev;
    ASSERT_TRUE(ev.init(e).ok());
    for (size_t s = 0; s < e.segments.size(); ++s) {
      uint32_t first = 0, last = 0;
      ev.core().motionKnotsFor(e.segments[s].t0, e.segments[s].t1, &first, &last);
      PackedKnots rot, trans;
      rot.pack(e.motion.rot, e.motion.part_count, e.motion.knot_count, first, last - first + 1);
      trans.pack(e.motion.trans, e.motion.part_count, e.motion.knot_count, first, last - first + 1);
      std::vector<PartTransform> a, b;
      for (double t : probeTimes(e, s)) {
        motionAt(e.motion, e.header.t_start, e.header.fps, t, &a);
        motionAt(e.motion, rot, trans, e.header.t_start, e.header.fps, t, &b);
        ASSERT_EQ(a.size(), b.size());
        EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(PartTransform)), 0) << step << " " << t;
      }
    }
  }
}

// Knots held only for one segment at a time give the whole motion's transforms bit for
// bit at every probe time of that segment (its ends, just inside them, source frames,
// midpoints), for knot steps 1 and > 1; outside them evaluate() is NotAvailable.
TEST(DecodeWindow, MotionKnotsPerSegmentGiveTheSamePoses) {
  for (uint32_t step : {1u, 3u, 5u}) {
    WindowFile w;
    w.segments = 5;
    w.knot_step = step;
    const Encoded e = windowEncoded(w);
    ASSERT_TRUE(validateEncoded(e).ok()) << validateEncoded(e).toString();
    Evaluator full, sliced;
    ASSERT_TRUE(full.init(e).ok());
    ASSERT_TRUE(sliced.init(e).ok());
    uint32_t all_first = 0, all_last = 0;
    ASSERT_TRUE(sliced.core().motionKnotsHeld(&all_first, &all_last));
    EXPECT_EQ(all_last - all_first + 1, e.motion.knot_count);
    const size_t all_bytes = sliced.memoryBreakdown().motion;
    for (size_t s = 0; s < e.segments.size(); ++s) {
      uint32_t first = 0, last = 0;
      sliced.core().motionKnotsFor(e.segments[s].t0, e.segments[s].t1, &first, &last);
      ASSERT_LE(first, last);
      ASSERT_TRUE(sliced.core().setMotionKnots(e.motion, first, last).ok());
      EXPECT_LT(sliced.memoryBreakdown().motion, all_bytes) << step << " " << s;
      for (double t : probeTimes(e, s)) EXPECT_EQ(pose(sliced, t), pose(full, t)) << "step " << step << " t " << t;
      // A segment two away needs knots this one does not hold.
      const size_t far = s >= 2 ? 0 : e.segments.size() - 1;
      Status st;
      pose(sliced, 0.5 * (e.segments[far].t0 + e.segments[far].t1), &st);
      EXPECT_EQ(st.code(), ErrorCode::NotAvailable) << step << " " << s;
    }
    sliced.core().releaseMotionKnots();
    Status st;
    pose(sliced, e.segments[0].t0, &st);
    EXPECT_EQ(st.code(), ErrorCode::NotAvailable);
    // Knots that do not match the static part are refused.
    Motion other = e.motion;
    other.rot_exp[0] += 1;
    EXPECT_EQ(sliced.core().setMotionKnots(other, 0, 3).code(), ErrorCode::InvalidArgument);
    EXPECT_EQ(sliced.core().setMotionKnots(e.motion, 0, e.motion.knot_count).code(), ErrorCode::InvalidArgument);
  }
}

TEST(DecodeWindow, RandomAccessReaderDecodesTheMotionKnotsAndTrianglesAgain) {
  WindowFile w;
  w.knot_step = 2;
  const Encoded e = windowEncoded(w);
  for (int level : {0, 19}) {
    const std::vector<uint8_t> bytes = windowBytes(e, level);
    ASSERT_FALSE(bytes.empty());
    RandomAccessReader index;
    ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok());
    index.releaseStaticBulk();
    Motion m;
    ASSERT_TRUE(index.loadMotionKnots(&m).ok());
    EXPECT_EQ(m.rot, e.motion.rot);
    EXPECT_EQ(m.trans, e.motion.trans);
    EXPECT_EQ(m.knot_step, 2u);
    std::vector<uint32_t> tri;
    ASSERT_TRUE(index.loadTriangles(&tri).ok());
    EXPECT_EQ(tri, e.triangles);
  }
}

// Built without triangles, normals are NotAvailable (positions still evaluate); with
// setTriangles they equal the normals of an Evaluator that had them from the start.
TEST(DecodeWindow, TrianglesLater) {
  const Encoded e = windowEncoded(WindowFile{});
  Evaluator full, lazy;
  ASSERT_TRUE(full.init(e).ok());
  EvaluatorOptions o;
  o.triangles = false;
  ASSERT_TRUE(lazy.init(e, o).ok());
  EXPECT_FALSE(lazy.core().hasTriangles());
  EXPECT_EQ(lazy.memoryBreakdown().triangles, 0u);
  const size_t n = 3 * static_cast<size_t>(e.header.vertex_count);
  std::vector<float> p(n), q(n), np(n), nq(n);
  const double t = 0.5 * (e.header.t_start + e.header.t_end);
  EXPECT_EQ(lazy.evaluate(t, p.data(), np.data()).code(), ErrorCode::NotAvailable);
  ASSERT_TRUE(lazy.evaluate(t, p.data()).ok());
  std::vector<uint32_t> bad = e.triangles;
  bad.pop_back();
  EXPECT_EQ(lazy.core().setTriangles(bad).code(), ErrorCode::Corrupt);
  bad = e.triangles;
  bad[4] = e.header.vertex_count;
  EXPECT_EQ(lazy.core().setTriangles(bad).code(), ErrorCode::Corrupt);
  EXPECT_FALSE(lazy.core().hasTriangles());
  ASSERT_TRUE(lazy.core().setTriangles(e.triangles).ok());
  ASSERT_TRUE(lazy.evaluate(t, p.data(), np.data()).ok());
  ASSERT_TRUE(full.evaluate(t, q.data(), nq.data()).ok());
  EXPECT_EQ(p, q);
  EXPECT_EQ(np, nq);
}

// The grid frame reader gives the rows of decodeGridSegment, for every predictor, in
// compressed and uncompressed chunks.
TEST(DecodeWindow, GridFrameReaderGivesTheWholeSegmentsRows) {
  for (uint8_t predictor = 1; predictor <= 4; ++predictor)
    for (int level : {0, 19}) {
      WindowFile w;
      w.grid = {true, false, true, true};
      w.predictor = predictor;
      const Encoded e = windowEncoded(w);
      ASSERT_TRUE(validateEncoded(e).ok()) << validateEncoded(e).toString();
      const std::vector<uint8_t> bytes = windowBytes(e, level);
      RandomAccessReader index;
      ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok());
      EXPECT_FALSE(index.segmentIsGrid(1));
      GridFrameReader none;
      EXPECT_EQ(index.loadGridSegment(1, &none).code(), ErrorCode::Corrupt);
      for (size_t s : {0u, 2u, 3u}) {
        ASSERT_TRUE(index.segmentIsGrid(s));
        GridFrameReader r;
        ASSERT_TRUE(index.loadGridSegment(s, &r).ok());
        EXPECT_EQ(r.heldBytes() > 0, level > 0);  // the residuals are read in the file when stored raw
        const size_t n = r.valuesPerFrame();
        std::vector<int32_t> a(n), b(n), c(n);  // frames f-2, f-1, f
        for (uint32_t f = 0; f < r.frameCount(); ++f) {
          ASSERT_TRUE(r.decodeNext(f >= 1 ? b.data() : nullptr, f >= 2 ? a.data() : nullptr, a.data()).ok());
          std::swap(a, b);  // b: frame f, a: frame f-1
          EXPECT_TRUE(std::equal(b.begin(), b.end(), e.segments[s].grid_q.begin() + f * n)) << int(predictor) << " " << f;
        }
        EXPECT_EQ(r.decodeNext(b.data(), a.data(), c.data()).code(), ErrorCode::InvalidArgument);  // past the end
      }
    }
}

// A grid segment held as two frames: forward playback, backward playback and random t
// give the whole segment's poses bit for bit; forward playback decodes each frame once;
// what it holds is two frames (and the residuals of a compressed chunk).
TEST(DecodeWindow, GridWindowForwardBackwardRandom) {
  for (uint8_t predictor : {1, 2, 3, 4})
    for (int level : {0, 19}) {
      WindowFile w;
      w.segments = 3;
      w.frames_per_segment = 20;
      w.grid = {false, true, true};
      w.predictor = predictor;
      const Encoded e = windowEncoded(w);
      const std::vector<uint8_t> bytes = windowBytes(e, level);
      RandomAccessReader index;
      ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok());
      Evaluator full, win;
      ASSERT_TRUE(full.init(e).ok());
      ASSERT_TRUE(win.initStatic(index.staticPart()).ok());
      const size_t s = 1;
      GridFrameReader r;
      ASSERT_TRUE(index.loadGridSegment(s, &r).ok());
      const size_t residuals = r.heldBytes();
      const uint32_t frames = r.frameCount();
      ASSERT_TRUE(win.core().setGridSegment(s, r).ok());
      const std::vector<double> times = probeTimes(e, s);
      // Not prepared: NotAvailable, nothing written.
      Status st;
      const std::vector<float> unprepared = pose(win, times[3], &st);
      EXPECT_EQ(st.code(), ErrorCode::NotAvailable);
      EXPECT_TRUE(std::all_of(unprepared.begin(), unprepared.end(), [](float x) { return x == -1.0f; }));
      std::vector<double> forward = times;
      std::sort(forward.begin(), forward.end());
      uint32_t decoded_total = 0;
      for (double t : forward) {
        uint32_t decoded = 0;
        ASSERT_TRUE(win.core().prepareGrid(t, &decoded).ok());
        decoded_total += decoded;
        EXPECT_EQ(pose(win, t), pose(full, t)) << int(predictor) << " " << level << " forward t " << t;
      }
      EXPECT_EQ(decoded_total, frames);
      const Evaluator::MemoryBreakdown mb = win.memoryBreakdown();
      EXPECT_EQ(mb.grid, 2 * 3 * sizeof(int32_t) * e.header.vertex_count);
      EXPECT_EQ(mb.grid_stream, residuals);
      for (auto it = forward.rbegin(); it != forward.rend(); ++it) {
        ASSERT_TRUE(win.core().prepareGrid(*it).ok());
        EXPECT_EQ(pose(win, *it), pose(full, *it)) << "backward t " << *it;
      }
      std::mt19937 rng(predictor * 10 + level);
      std::uniform_real_distribution<double> u(e.segments[s].t0, e.segments[s].t1);
      for (int i = 0; i < 40; ++i) {
        const double t = i % 2 ? u(rng) : times[rng() % times.size()];
        ASSERT_TRUE(win.core().prepareGrid(t).ok());
        EXPECT_EQ(pose(win, t), pose(full, t)) << "random t " << t;
      }
      EXPECT_EQ(win.memoryBreakdown().grid, mb.grid);  // bounded: still two frames
      // Another segment is not loaded: prepareGrid is NotAvailable there.
      EXPECT_EQ(win.core().prepareGrid(e.segments[0].t0).code(), ErrorCode::NotAvailable);
    }
}

// A grid segment held forward only (setGridSegment's forward_only, loadGridSegment's
// until): forward playback gives the whole segment's poses and holds the residuals of the
// frames ahead only; a t before the frames held or beyond `until` is NotAvailable, and
// after a new load with a later `until` it plays on.
TEST(DecodeWindow, GridForwardOnlyHoldsTheFramesAhead) {
  for (uint8_t predictor : {1, 4}) {
    WindowFile w;
    w.segments = 2;
    w.frames_per_segment = 40;
    w.grid = {true, true};
    w.predictor = predictor;
    const Encoded e = windowEncoded(w);
    const std::vector<uint8_t> bytes = windowBytes(e, 19);
    RandomAccessReader index;
    ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok());
    Evaluator full, win;
    ASSERT_TRUE(full.init(e).ok());
    ASSERT_TRUE(win.initStatic(index.staticPart()).ok());
    const Segment& seg = e.segments[0];
    const double fps = e.header.fps, t_start = e.header.t_start;
    GridFrameReader all, part;
    ASSERT_TRUE(index.loadGridSegment(0, &all).ok());
    const double until = t_start + 10.5 / fps;
    ASSERT_TRUE(index.loadGridSegment(0, &part, until).ok());
    EXPECT_EQ(all.framesHeld(), all.frameCount());
    EXPECT_GE(part.framesHeld(), 12u);  // frames 10 and 11 for t up to until
    EXPECT_LT(part.framesHeld(), 16u);
    EXPECT_LT(part.heldBytes(), all.heldBytes() / 2);
    ASSERT_TRUE(win.core().setGridSegment(0, part, true).ok());
    size_t most = 0, first_held = 0;
    for (uint32_t f = 0; f <= 10; ++f) {
      const double t = t_start + (f + 0.5) / fps;
      ASSERT_TRUE(win.core().segmentHolds(0, t)) << f;
      ASSERT_TRUE(win.core().prepareGrid(t).ok()) << f;
      EXPECT_EQ(pose(win, t), pose(full, t)) << int(predictor) << " frame " << f;
      const size_t held = win.memoryBreakdown().grid_stream;
      if (f == 0) first_held = held;
      most = std::max(most, held);
    }
    EXPECT_LT(win.memoryBreakdown().grid_stream, first_held);  // what was decoded is freed
    EXPECT_LE(most, part.heldBytes());
    // Beyond `until`, and back before the frames held: not held, NotAvailable.
    const double beyond = t_start + 20.5 / fps, before = t_start + 2.5 / fps;
    EXPECT_FALSE(win.core().segmentHolds(0, beyond));
    EXPECT_EQ(win.core().prepareGrid(beyond).code(), ErrorCode::NotAvailable);
    EXPECT_FALSE(win.core().segmentHolds(0, before));
    EXPECT_EQ(win.core().prepareGrid(before).code(), ErrorCode::NotAvailable);
    EXPECT_TRUE(win.core().segmentHolds(0, t_start + 10.5 / fps));  // still there
    // A new load from t = before with a later until plays on from there.
    GridFrameReader again;
    ASSERT_TRUE(index.loadGridSegment(0, &again, beyond).ok());
    ASSERT_TRUE(win.core().setGridSegment(0, again, true).ok());
    for (double t : {before, t_start + 12.0 / fps, beyond}) {
      ASSERT_TRUE(win.core().prepareGrid(t).ok());
      EXPECT_EQ(pose(win, t), pose(full, t)) << t;
    }
    EXPECT_GE(seg.frame_end, 21u);
  }
}

// Without curve data (options.curves false) grid segments evaluate as before and model
// segments are refused cleanly.
TEST(DecodeWindow, WithoutCurvesOnlyGridSegments) {
  WindowFile w;
  w.segments = 2;
  w.grid = {true, false};
  const Encoded e = windowEncoded(w);
  Evaluator full, bare;
  ASSERT_TRUE(full.init(e).ok());
  EvaluatorOptions o;
  o.curves = false;
  ASSERT_TRUE(bare.initStatic(e, o).ok());
  const Evaluator::MemoryBreakdown mb = bare.memoryBreakdown();
  EXPECT_EQ(mb.space_blocks + mb.vertex_index + mb.curve_table + mb.offsets, 0u);
  EXPECT_GT(full.memoryBreakdown().space_blocks, 0u);
  ASSERT_TRUE(bare.setSegment(0, e.segments[0], nullptr).ok());
  EXPECT_EQ(bare.setSegment(1, e.segments[1], nullptr).code(), ErrorCode::InvalidArgument);
  for (double t : probeTimes(e, 0)) EXPECT_EQ(pose(bare, t), pose(full, t)) << t;
}

// A damaged residual stream (in a file whose framing and checksums are valid, so that
// RandomAccessReader::open accepts it; the chunk keeps its size) fails cleanly when the frame is
// decoded, and nothing half decoded is evaluated.
TEST(DecodeWindow, GridWindowCorruptResidualsFailCleanly) {
  WindowFile w;
  w.segments = 2;
  w.grid = {true, true};
  w.predictor = 2;
  const Encoded e = windowEncoded(w);
  const std::vector<uint8_t> good = windowBytes(e, 0);  // stored raw: the residuals are in the file
  const size_t chunk = fixtures::chunkOffset(good, kChunkSegg);
  ASSERT_GT(chunk, 0u);
  const size_t payload = chunk + kChunkHeaderSize, size = loadLE32(good.data() + chunk + 8);
  const size_t residuals = payload + 29;
  const size_t frame_values = 3 * e.header.vertex_count;
  for (int damage = 0; damage < 3; ++damage) {
    std::vector<uint8_t> bytes = good;
    if (damage == 0) bytes[payload + size - 1] |= 0x80;  // the last varint runs off the end
    if (damage == 1)  // a varint beyond 32 bits in frame 2
      std::fill(bytes.begin() + residuals + 2 * frame_values, bytes.begin() + residuals + 2 * frame_values + 6, 0xFF);
    if (damage == 2) {  // the first value (predicted 0) becomes 2^31 - 1, beyond 2^30
      const uint8_t big[] = {0xFE, 0xFF, 0xFF, 0xFF, 0x0F};
      std::copy(std::begin(big), std::end(big), bytes.begin() + residuals);
    }
    fixtures::fixChecksum(&bytes, chunk);
    Encoded whole;
    EXPECT_FALSE(readEncoded(bytes.data(), bytes.size(), &whole).ok()) << damage;
    RandomAccessReader index;
    ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok()) << damage;
    GridFrameReader r;
    ASSERT_TRUE(index.loadGridSegment(0, &r).ok()) << damage;
    Evaluator win;
    ASSERT_TRUE(win.initStatic(index.staticPart()).ok());
    ASSERT_TRUE(win.core().setGridSegment(0, r).ok());
    Status st;
    for (double t : probeTimes(e, 0)) {
      st = win.core().prepareGrid(t);
      if (!st.ok()) break;
    }
    EXPECT_TRUE(st.code() == ErrorCode::Truncated || st.code() == ErrorCode::Corrupt) << damage << " " << st.toString();
    Status again;
    pose(win, e.segments[0].t1 - 1e-6, &again);
    EXPECT_EQ(again.code(), ErrorCode::NotAvailable) << damage;
  }
}

}  // namespace
}  // namespace pdeanim
