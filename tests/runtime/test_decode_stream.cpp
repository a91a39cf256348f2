// Decoding paths agree: whole file, stream fed in random pieces, and random access
// through the seek table (which must not need the segments it does not use).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "codec/encode.h"
#include "runtime/evaluate.h"
#include "format/pdeanim_format.h"

namespace pdeanim {
namespace {

// A 16x10 sheet with a travelling wave: small, made here, no tools/ needed.
Animation waveSheet(uint32_t frames = 50) {
  Animation a;
  const uint32_t nx = 16, ny = 10;
  a.vertex_count = nx * ny;
  a.frame_count = frames;
  a.fps = 30.0;
  for (uint32_t j = 0; j + 1 < ny; ++j)
    for (uint32_t i = 0; i + 1 < nx; ++i) {
      const uint32_t k = j * nx + i;
      a.triangles.insert(a.triangles.end(), {k, k + 1, k + nx, k + 1, k + nx + 1, k + nx});
    }
  for (uint32_t f = 0; f < frames; ++f) {
    const double t = f / a.fps;
    for (uint32_t j = 0; j < ny; ++j)
      for (uint32_t i = 0; i < nx; ++i) {
        const double x = 0.1 * i, y = 0.1 * j;
        a.positions.push_back(static_cast<float>(x));
        a.positions.push_back(static_cast<float>(0.2 * std::sin(4.0 * x - 3.0 * t) * (0.5 + y)));
        a.positions.push_back(static_cast<float>(y + 0.05 * std::cos(2.0 * t + x)));
      }
  }
  return a;
}

std::vector<uint8_t> encodeBytes(const Animation& anim) {
  EncodeOptions o;
  o.max_error = 1e-3;
  o.max_segment_frames = 10;  // several segments
  Encoded enc;
  EncodeStats stats;
  EXPECT_TRUE(encode(anim, o, &enc, &stats).ok());
  std::vector<uint8_t> bytes;
  EXPECT_TRUE(writeEncoded(enc, WriteOptions(), &bytes).ok());
  return bytes;
}

std::vector<float> poseAt(const Evaluator& ev, double t) {
  std::vector<float> p(3 * static_cast<size_t>(ev.vertexCount()));
  EXPECT_TRUE(ev.evaluate(t, p.data()).ok()) << t;
  return p;
}

TEST(DecodeStream, RandomPiecesGiveTheWholeFilePositions) {
  const Animation anim = waveSheet();
  const std::vector<uint8_t> bytes = encodeBytes(anim);
  Encoded whole;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &whole).ok());
  ASSERT_GE(whole.segments.size(), 4u);
  Evaluator reference;
  ASSERT_TRUE(reference.init(whole).ok());

  for (uint32_t seed = 1; seed <= 6; ++seed) {
    std::mt19937 rng(seed);
    StreamDecoder stream;
    Evaluator ev;
    bool static_done = false;
    size_t added = 0, off = 0;
    bool saw_not_available = false;
    while (off < bytes.size()) {
      const size_t piece = std::min<size_t>(bytes.size() - off, seed == 1 ? 1 : 1 + rng() % 300);
      ASSERT_TRUE(stream.feed(bytes.data() + off, piece).ok());
      off += piece;
      if (!static_done && stream.staticReady()) {
        const Encoded& e = stream.encoded();
        ASSERT_TRUE(ev.initStatic(e).ok());
        static_done = true;
      }
      if (!static_done) continue;
      while (added < stream.segmentsAvailable()) ASSERT_TRUE(ev.addSegment(stream.encoded().segments[added++]).ok());
      // A time in a segment that has not arrived: a clean NotAvailable.
      if (added < whole.segments.size()) {
        std::vector<float> p(3 * static_cast<size_t>(ev.vertexCount()));
        const double t = 0.5 * (whole.segments.back().t0 + whole.segments.back().t1);
        const Status st = ev.evaluate(t, p.data());
        EXPECT_EQ(st.code(), ErrorCode::NotAvailable);
        saw_not_available = true;
      }
      // Everything that has arrived evaluates exactly as the whole file does.
      if (added > 0) {
        const double t = whole.segments[added - 1].t0;
        EXPECT_EQ(poseAt(ev, t), poseAt(reference, t));
      }
    }
    ASSERT_TRUE(stream.finish().ok());
    EXPECT_TRUE(saw_not_available);
    ASSERT_EQ(added, whole.segments.size());
    for (uint32_t f = 0; f < anim.frame_count; ++f) EXPECT_EQ(poseAt(ev, f / anim.fps), poseAt(reference, f / anim.fps));
  }
}

// Random access with RandomAccessReader: the segment for t (and its predecessor).
std::vector<float> randomAccess(const std::vector<uint8_t>& bytes, double t, Status* status) {
  RandomAccessReader index;
  *status = index.open(bytes.data(), bytes.size());
  if (!status->ok()) return {};
  const Encoded& s = index.staticPart();
  Evaluator ev;
  *status = ev.initStatic(s);
  if (!status->ok()) return {};
  const size_t i = index.findSegment(t);
  Segment seg, prev;
  *status = index.loadSegment(i, &seg);
  if (!status->ok()) return {};
  if (i > 0) {
    *status = index.loadSegment(i - 1, &prev);
    if (!status->ok()) return {};
  }
  *status = ev.setSegment(static_cast<uint32_t>(i), seg, i > 0 ? &prev : nullptr);
  if (!status->ok()) return {};
  std::vector<float> p(3 * static_cast<size_t>(ev.vertexCount()));
  *status = ev.evaluate(t, p.data());
  return p;
}

TEST(DecodeStream, RandomAccessMatchesAndReadsOnlyWhatItNeeds) {
  const Animation anim = waveSheet();
  std::vector<uint8_t> bytes = encodeBytes(anim);
  Encoded whole;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &whole).ok());
  Evaluator reference;
  ASSERT_TRUE(reference.init(whole).ok());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(whole.header.t_start, whole.header.t_end);
  for (int k = 0; k < 30; ++k) {
    const double t = uni(rng);
    Status st;
    const std::vector<float> p = randomAccess(bytes, t, &st);
    ASSERT_TRUE(st.ok()) << st.toString();
    EXPECT_EQ(p, poseAt(reference, t)) << t;
  }
  // Corrupt the last segment's payload: the whole-file read fails, random access to an
  // early time still works because it never touches that chunk.
  RandomAccessReader index;
  ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok());
  const SeekEntry last = index.seekTable().back();
  bytes[last.offset + last.size / 2] ^= 0x5A;
  Encoded broken;
  EXPECT_FALSE(readEncoded(bytes.data(), bytes.size(), &broken).ok());
  Status st;
  const double early = 0.5 * (whole.segments[0].t0 + whole.segments[0].t1);
  const std::vector<float> p = randomAccess(bytes, early, &st);
  ASSERT_TRUE(st.ok()) << st.toString();
  EXPECT_EQ(p, poseAt(reference, early));
  // ... and a time inside the corrupted segment is a clean checksum error.
  randomAccess(bytes, whole.header.t_end, &st);
  EXPECT_EQ(st.code(), ErrorCode::ChecksumMismatch) << st.toString();
}

TEST(DecodeStream, BoundHoldsThroughTheBytes) {
  const Animation anim = waveSheet(40);
  const std::vector<uint8_t> bytes = encodeBytes(anim);
  Encoded enc;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &enc).ok());
  Evaluator ev;
  ASSERT_TRUE(ev.init(enc).ok());
  ErrorStats es;
  ASSERT_TRUE(measureError(ev, anim, &es).ok());
  EXPECT_LE(es.max, 1e-3 * frameBounds(anim, 0).diagonal());
  EXPECT_GT(es.max, 0.0);
}

}  // namespace
}  // namespace pdeanim
