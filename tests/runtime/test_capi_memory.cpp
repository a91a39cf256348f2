// The C API's lazy handle holds little beyond the file: the motion knots of the loaded
// segment only, the triangles only once normals are asked for, a grid segment as two
// frames. Every pose equals the fully decoded Evaluator's bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "runtime/evaluate.h"
#include "format/pdeanim_format.h"
#include "tests/reference_poses.h"
#include "tests/test_capi_fixtures.h"
#include "tests/test_decode_window.h"
#include "runtime/pdeanim.h"

namespace pdeanim {
namespace {

using window_fixtures::probeTimes;
using window_fixtures::WindowFile;
using window_fixtures::windowBytes;
using window_fixtures::windowEncoded;

struct Handle {
  pdeanim_decoder* d = nullptr;
  explicit Handle(const std::vector<uint8_t>& bytes) {
    EXPECT_EQ(pdeanim_open_memory(bytes.data(), bytes.size(), &d), PDEANIM_OK);
  }
  ~Handle() { pdeanim_close(d); }
};

// Static bytes of an Evaluator with everything resolved, as the handle held them before:
// all motion knots and the triangles.
size_t oldStaticBytes(const ReferencePoses& full) {
  const Evaluator::MemoryBreakdown m = full.memoryBreakdown();
  return m.space_blocks + m.vertex_index + m.curve_table + m.triangles + m.offsets + m.motion;
}

TEST(CapiMemory, MotionKnotsPerSegmentSamePosesLessMemory) {
  for (uint32_t step : {1u, 4u}) {
    WindowFile w;
    w.segments = 6;
    w.frames_per_segment = 30;
    w.knot_step = step;
    const Encoded e = windowEncoded(w);
    const std::vector<uint8_t> bytes = windowBytes(e, 19);
    ASSERT_FALSE(bytes.empty());
    ReferencePoses full;
    ASSERT_TRUE(full.init(e).ok());
    const size_t n = 3 * static_cast<size_t>(e.header.vertex_count);
    std::vector<float> a(n), b(n);
    Handle h(bytes);
    const size_t opened = pdeanim_memory_bytes(h.d);
    size_t most = 0;
    // Forward over every segment's probe times, then random t.
    std::vector<double> times;
    for (size_t s = 0; s < e.segments.size(); ++s)
      for (double t : probeTimes(e, s)) times.push_back(t);
    std::mt19937 rng(step);
    std::uniform_real_distribution<double> u(e.header.t_start, e.header.t_end);
    for (int i = 0; i < 100; ++i) times.push_back(u(rng));
    for (double t : times) {
      ASSERT_EQ(pdeanim_evaluate(h.d, t, a.data(), nullptr), PDEANIM_OK) << pdeanim_evaluate_error();
      ASSERT_TRUE(full.evaluate(t, b.data()).ok());
      ASSERT_EQ(a, b) << "step " << step << " t " << t;
      most = std::max(most, pdeanim_memory_bytes(h.d));
    }
    // The old handle held every knot and the triangles: this one holds less than that
    // with one segment resolved on top.
    const Evaluator::MemoryBreakdown fm = full.memoryBreakdown();
    const size_t one_segment = (fm.axes + fm.chains + fm.knots + fm.pieces + fm.extras) / e.segments.size();
    // Less than without triangles and with every knot; with a knot per frame (181 knots,
    // 30 frames a segment) less than half the knots.
    EXPECT_LT(most - bytes.size(), oldStaticBytes(full) - fm.triangles + one_segment) << step;
    if (step == 1) {
      EXPECT_LT(most - bytes.size(), oldStaticBytes(full) - fm.triangles - fm.motion / 2 + one_segment);
    }
    EXPECT_LT(opened - bytes.size(), oldStaticBytes(full) - fm.motion / 2);  // no knots held before the first evaluation
    EXPECT_GE(pdeanim_memory_peak_bytes(h.d), most);
  }
}

// Positions only: no triangles held (pdeanim_triangles decodes them without keeping
// them); the first evaluation with normals decodes and keeps them, and the normals equal
// the full Evaluator's.
TEST(CapiMemory, TrianglesOnlyOnceNormalsAreAskedFor) {
  const Encoded e = windowEncoded(WindowFile{});
  const std::vector<uint8_t> bytes = windowBytes(e, 19);
  ReferencePoses full;
  ASSERT_TRUE(full.init(e).ok());
  const size_t n = 3 * static_cast<size_t>(e.header.vertex_count);
  std::vector<float> a(n), b(n), na(n), nb(n);
  Handle h(bytes);
  const double t = e.segments[1].t0 + 0.01;
  ASSERT_EQ(pdeanim_evaluate(h.d, t, a.data(), nullptr), PDEANIM_OK);
  const size_t positions_only = pdeanim_memory_bytes(h.d);
  std::vector<uint32_t> tri(3 * static_cast<size_t>(pdeanim_triangle_count(h.d)));
  ASSERT_EQ(pdeanim_triangles(h.d, tri.data()), PDEANIM_OK);
  EXPECT_EQ(tri, e.triangles);
  EXPECT_EQ(pdeanim_memory_bytes(h.d), positions_only);
  ASSERT_EQ(pdeanim_evaluate(h.d, t, a.data(), na.data()), PDEANIM_OK) << pdeanim_evaluate_error();
  ASSERT_TRUE(full.evaluate(t, b.data(), nb.data()).ok());
  EXPECT_EQ(a, b);
  EXPECT_EQ(na, nb);
  const size_t with_normals = pdeanim_memory_bytes(h.d);
  EXPECT_EQ(with_normals, positions_only + e.triangles.size() * sizeof(uint16_t));
  ASSERT_EQ(pdeanim_evaluate(h.d, t, a.data(), nullptr), PDEANIM_OK);
  EXPECT_EQ(pdeanim_memory_bytes(h.d), with_normals);  // kept from then on
  std::fill(tri.begin(), tri.end(), 0u);
  ASSERT_EQ(pdeanim_triangles(h.d, tri.data()), PDEANIM_OK);
  EXPECT_EQ(tri, e.triangles);
}

// A file of model and grid segments, with motion: forward playback over the source
// frames, backward, and random t equal the full Evaluator; the handle holds two grid
// frames (plus the residuals of a compressed chunk), not the segment.
TEST(CapiMemory, GridSegmentsAsTwoFrames) {
  for (int level : {0, 19}) {
    WindowFile w;
    w.segments = 3;
    w.frames_per_segment = 40;
    w.grid = {true, false, true};
    w.predictor = 4;
    const Encoded e = windowEncoded(w);
    const std::vector<uint8_t> bytes = windowBytes(e, level);
    ReferencePoses full;
    ASSERT_TRUE(full.init(e).ok());
    const size_t n = 3 * static_cast<size_t>(e.header.vertex_count);
    std::vector<float> a(n), b(n);
    Handle h(bytes);
    const size_t opened = pdeanim_memory_bytes(h.d);
    std::vector<double> forward;
    for (uint32_t f = 0; f < e.header.frame_count; ++f) forward.push_back(e.header.t_start + f / e.header.fps);
    std::vector<double> backward(forward.rbegin(), forward.rend());
    std::vector<double> random;
    std::mt19937 rng(level);
    std::uniform_real_distribution<double> u(e.header.t_start, e.header.t_end);
    for (int i = 0; i < 150; ++i) random.push_back(u(rng));
    size_t most = 0;
    for (const std::vector<double>* ts : {&forward, &backward, &random})
      for (double t : *ts) {
        ASSERT_EQ(pdeanim_evaluate(h.d, t, a.data(), nullptr), PDEANIM_OK) << pdeanim_evaluate_error();
        ASSERT_TRUE(full.evaluate(t, b.data()).ok());
        ASSERT_EQ(a, b) << level << " t " << t;
        most = std::max(most, pdeanim_memory_bytes(h.d));
      }
    // Grid segment 2 (41 frames) resolved whole would be 41 frames of 16-bit offsets
    // plus a base per value; the handle holds two int32 frames on top of what it held at
    // open, plus the largest segment's residuals when compressed (bounded by the file)
    // and the knots of the model segment.
    const size_t two_frames = 2 * n * sizeof(int32_t);
    const size_t whole_grid = 41 * n * sizeof(uint16_t) + n * sizeof(int32_t);
    const Evaluator::MemoryBreakdown fm = full.memoryBreakdown();
    std::vector<ChunkInfo> chunks;
    ASSERT_TRUE(listChunks(bytes.data(), bytes.size(), &chunks).ok());
    size_t residuals = 0;  // the largest decompressed 'SEGG' payload
    for (const ChunkInfo& c : chunks)
      if (c.type == kChunkSegg && (c.flags & kChunkFlagZstd)) residuals = std::max<size_t>(residuals, c.raw_size);
    EXPECT_EQ(residuals > 0, level > 0);
    residuals += residuals / 16 + 8;  // held bit-packed: at most a width byte per 32 values more
    EXPECT_LE(most - opened, std::max(two_frames + residuals,
                                      fm.pieces + fm.axes + fm.chains + fm.knots + fm.extras + fm.motion));
    EXPECT_LT(most - opened, whole_grid) << level;
  }
}

TEST(CapiMemory, GridConcurrentEvaluationsAgree) {
  WindowFile w;
  w.segments = 2;
  w.frames_per_segment = 30;
  w.grid = {true, true};
  w.motion = false;
  const Encoded e = windowEncoded(w);
  const std::vector<uint8_t> bytes = windowBytes(e, 19);
  ReferencePoses full;
  ASSERT_TRUE(full.init(e).ok());
  Handle h(bytes);
  EXPECT_EQ(capi_fixtures::concurrentMismatches(h.d, full, 150), 0);
}

// Any one flipped byte: open fails cleanly, or every evaluation (with and without
// normals) returns a result code, never crashes.
TEST(CapiMemory, FlippedBytesFailCleanly) {
  WindowFile w;
  w.segments = 2;
  w.frames_per_segment = 4;
  w.grid = {true, false};
  w.predictor = 3;
  const Encoded e = windowEncoded(w);
  const std::vector<uint8_t> good = windowBytes(e, 0);
  const size_t n = 3 * static_cast<size_t>(e.header.vertex_count);
  std::vector<float> a(n), na(n);
  int opened = 0;
  for (size_t i = 0; i < good.size(); i += 3) {
    std::vector<uint8_t> bad = good;
    bad[i] ^= 0x5A;
    pdeanim_decoder* d = nullptr;
    if (pdeanim_open_memory(bad.data(), bad.size(), &d) != PDEANIM_OK) continue;
    ++opened;  // e.g. a byte of 'meta' or a flipped byte the checksum does not cover
    for (double t : {e.header.t_start, 0.5 * (e.header.t_start + e.header.t_end), e.header.t_end}) {
      (void)pdeanim_evaluate(d, t, a.data(), nullptr);
      (void)pdeanim_evaluate(d, t, a.data(), na.data());
    }
    pdeanim_close(d);
  }
  EXPECT_LT(opened, static_cast<int>(good.size() / 3 / 2));
}

}  // namespace
}  // namespace pdeanim
