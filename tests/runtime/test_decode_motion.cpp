// Motion frames (format 2.0, spec §8.10, §8.11, §12.11): evaluation against positions
// computed independently, and every way a 'PART' / 'MOTN' chunk can be wrong.
#include <gtest/gtest.h>

#include <cmath>

#include "runtime/evaluate.h"
#include "runtime/motion.h"
#include "format/bytes.h"
#include "format/pdeanim_format.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using fixtures::chunkOffset;
using fixtures::fixChecksum;
using fixtures::motionEncoded;
using fixtures::writeBytes;

std::vector<float> poseAt(const Evaluator& ev, double t) {
  std::vector<float> p(3 * static_cast<size_t>(ev.vertexCount()));
  EXPECT_TRUE(ev.evaluate(t, p.data()).ok());
  return p;
}

// minimalEncoded's curve: x = u + tau/2, y = u^2, z = 0 at u = 0, 128/255, 1.
void localAt(double tau, double l[3][3]) {
  const double u[3] = {0.0, 128.0 / 255.0, 1.0};
  for (int n = 0; n < 3; ++n) {
    l[n][0] = u[n] + tau / 2;
    l[n][1] = u[n] * u[n];
    l[n][2] = 0.0;
  }
}

TEST(DecodeMotion, PartsTurnAndMoveAsSpecified) {
  Evaluator ev;
  ASSERT_TRUE(ev.init(motionEncoded()).ok());
  const double theta_end = 1608.0 / 1024.0;
  for (double t : {0.0, 0.25, 0.5, 1.0}) {
    // K = 2: both tangents are v1 - v0, so the Catmull-Rom interpolant is linear.
    const double theta = theta_end * t;
    const double move = 1.0 * t, drop = -0.75 * t;
    double l[3][3];
    localAt(t, l);
    const std::vector<float> p = poseAt(ev, t);
    for (int n = 0; n < 2; ++n) {  // part 0: rotation about z through the origin, then (move, 0, 0)
      EXPECT_NEAR(p[3 * n + 0], std::cos(theta) * l[n][0] - std::sin(theta) * l[n][1] + move, 2e-6) << t;
      EXPECT_NEAR(p[3 * n + 1], std::sin(theta) * l[n][0] + std::cos(theta) * l[n][1], 2e-6) << t;
      EXPECT_NEAR(p[3 * n + 2], l[n][2], 2e-6) << t;
    }
    EXPECT_NEAR(p[6], l[2][0], 2e-6);  // part 1: translation only
    EXPECT_NEAR(p[7], l[2][1], 2e-6);
    EXPECT_NEAR(p[8], l[2][2] + drop, 2e-6);
  }
}

// evaluate() applies each vertex's part transform as it writes the vertex; that is
// exactly the local positions (evaluateSegment) followed by applyMotion, bit for bit.
TEST(DecodeMotion, FusedTransformEqualsLocalThenApplyMotion) {
  const Encoded e = motionEncoded();
  Evaluator ev;
  ASSERT_TRUE(ev.init(e).ok());
  for (double t : {0.0, 0.1, 0.37, 0.5, 0.99, 1.0}) {
    const std::vector<float> fused = poseAt(ev, t);
    std::vector<float> two_pass(fused.size());
    const double tau = (t - e.segments[0].t0) / (e.segments[0].t1 - e.segments[0].t0);
    ASSERT_TRUE(ev.evaluateSegment(0, tau, two_pass.data()).ok());
    std::vector<PartTransform> transforms;
    motionAt(e.motion, e.header.t_start, e.header.fps, t, &transforms);
    applyMotion(e.motion, transforms, two_pass.data());
    EXPECT_EQ(fused, two_pass) << t;
  }
}

TEST(DecodeMotion, KnotStepSpacesTheKnots) {
  // Knots every 2 frames: the knot coordinate is t * fps / 2, and frame 2's time lands
  // exactly on knot 1.
  Encoded e = motionEncoded();
  e.header.frame_count = 3;  // knots at frames 0 and 2 cover frames 0..2
  e.header.t_end = 1.0;
  e.header.fps = 2.0;
  e.segments[0].frame_end = 2;
  e.motion.knot_step = 2;
  ASSERT_TRUE(validateEncoded(e).ok()) << validateEncoded(e).toString();
  EXPECT_EQ(motionKnotCoordinate(e.motion, 0.0, 2.0, 1.0), 1.0);
  EXPECT_EQ(motionKnotCoordinate(e.motion, 0.0, 2.0, 0.5), 0.5);
  const std::vector<uint8_t> bytes = writeBytes(e, 0);
  Encoded back;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok());
  EXPECT_EQ(back.motion.knot_step, 2u);
  e.motion.knot_count = 3;  // one knot too many for 3 frames at step 2
  e.motion.rot.resize(18);
  e.motion.trans.resize(18);
  EXPECT_EQ(validateEncoded(e).code(), ErrorCode::Corrupt);
}

TEST(DecodeMotion, KnotsAreExactAtSourceFrames) {
  // At a knot the interpolant is the knot value itself, also when t * fps rounds.
  Motion m = motionEncoded().motion;
  std::vector<PartTransform> a, b;
  motionAt(m, 0.0, 1.0, 1.0, &a);
  motionAt(m, 0.0, 1.0, 1.0 - 1e-12, &b);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(a[0].m[i], b[0].m[i]);
  double r[9];
  const double v[3] = {0, 0, 1608.0 / 1024.0};
  rotationFromVector(v, r);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(a[0].m[i], static_cast<float>(r[i]));
  EXPECT_EQ(motionKnotCoordinate(m, 0.0, 1.0, -5.0), 0.0);
  EXPECT_EQ(motionKnotCoordinate(m, 0.0, 1.0, 7.0), 1.0);
}

TEST(DecodeMotion, RotationIsOrthonormalForLargeAndSmallAngles) {
  for (double scale : {0.0, 1e-9, 1e-5, 0.3, 3.0, 3.1415926, 7.0, 40.0}) {
    const double v[3] = {0.6 * scale, -0.48 * scale, 0.64 * scale};
    double r[9];
    rotationFromVector(v, r);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double d = 0;
        for (int k = 0; k < 3; ++k) d += r[3 * i + k] * r[3 * j + k];
        EXPECT_NEAR(d, i == j ? 1.0 : 0.0, 1e-12) << scale;
      }
    // The axis is fixed by the rotation.
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(r[3 * i] * v[0] + r[3 * i + 1] * v[1] + r[3 * i + 2] * v[2], v[i], 1e-9 * (1 + scale));
  }
}

TEST(DecodeMotion, RoundTripAndStreamWaitsForMotion) {
  const Encoded e = motionEncoded();
  for (int level : {0, 19}) {
    const std::vector<uint8_t> bytes = writeBytes(e, level);
    Encoded back;
    ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok());
    EXPECT_TRUE(encodedEqual(back, e));
    // A stream is not ready after 'DETL' when the header announces motion frames.
    std::vector<ChunkInfo> chunks;
    ASSERT_TRUE(listChunks(bytes.data(), bytes.size(), &chunks).ok());
    StreamDecoder d;
    size_t motn_end = 0, detl_end = 0;
    for (const ChunkInfo& c : chunks) {
      if (c.type == kChunkDetl) detl_end = c.offset + c.totalSize();
      if (c.type == kChunkMotn) motn_end = c.offset + c.totalSize();
    }
    ASSERT_GT(motn_end, detl_end);
    ASSERT_TRUE(d.feed(bytes.data(), detl_end).ok());
    EXPECT_FALSE(d.staticReady());
    ASSERT_TRUE(d.feed(bytes.data() + detl_end, motn_end - detl_end).ok());
    EXPECT_TRUE(d.staticReady());
    EXPECT_EQ(d.encoded().motion.part_count, 2u);
    // Random access gets the motion frames with the static part.
    RandomAccessReader index;
    ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok());
    Evaluator ev, whole;
    ASSERT_TRUE(ev.initStatic(index.staticPart()).ok());
    Segment s;
    ASSERT_TRUE(index.loadSegment(0, &s).ok());
    ASSERT_TRUE(ev.setSegment(0, s, nullptr).ok());
    ASSERT_TRUE(whole.init(e).ok());
    EXPECT_EQ(poseAt(ev, 0.7), poseAt(whole, 0.7));
  }
}

Status readStatus(const std::vector<uint8_t>& bytes) {
  Encoded back;
  return readEncoded(bytes.data(), bytes.size(), &back);
}

// Rewrites the raw payload of the first chunk of `type` (the file must be written raw).
std::vector<uint8_t> patched(uint32_t type, size_t at, std::vector<uint8_t> bytes_to_put) {
  std::vector<uint8_t> bytes = writeBytes(motionEncoded(), 0);
  const size_t off = chunkOffset(bytes, type);
  for (size_t i = 0; i < bytes_to_put.size(); ++i) bytes[off + kChunkHeaderSize + at + i] = bytes_to_put[i];
  fixChecksum(&bytes, off);
  return bytes;
}

TEST(DecodeMotion, BadMotionChunksAreCorrupt) {
  EXPECT_TRUE(readStatus(writeBytes(motionEncoded(), 0)).ok());
  // 'PART': part count 0, a count above V, a vertex in part 2 of 2.
  EXPECT_EQ(readStatus(patched(kChunkPart, 0, {0, 0, 0, 0})).code(), ErrorCode::Corrupt);
  EXPECT_EQ(readStatus(patched(kChunkPart, 0, {4, 0, 0, 0})).code(), ErrorCode::Corrupt);
  EXPECT_EQ(readStatus(patched(kChunkPart, 4 + 24 + 2, {2})).code(), ErrorCode::Corrupt);
  // A pivot that is NaN.
  EXPECT_EQ(readStatus(patched(kChunkPart, 4, {0x00, 0x00, 0xc0, 0x7f})).code(), ErrorCode::Corrupt);
  // 'MOTN': knot count that does not cover the frames; knot step 0; exponent out of
  // range; predictor 3.
  EXPECT_EQ(readStatus(patched(kChunkMotn, 0, {3, 0, 0, 0})).code(), ErrorCode::Corrupt);
  EXPECT_EQ(readStatus(patched(kChunkMotn, 4, {0, 0, 0, 0})).code(), ErrorCode::Corrupt);
  EXPECT_EQ(readStatus(patched(kChunkMotn, 8, {100})).code(), ErrorCode::Corrupt);
  EXPECT_EQ(readStatus(patched(kChunkMotn, 8 + 1 + 2, {3})).code(), ErrorCode::Corrupt);
  // A knot step of 2 over 2 frames still needs 2 knots (frame 0, and one at or after 1).
  EXPECT_EQ(motionKnotCount(2, 2), 2u);
  EXPECT_EQ(motionKnotCount(241, 4), 61u);
  EXPECT_EQ(motionKnotCount(242, 4), 62u);
  EXPECT_EQ(motionKnotCount(1, 4), 1u);
  // A residual that takes a knot value past 2^24: the first channel's knot 0 as a
  // 5-byte varint would not fit, so patch the predictor to 0 and knot 0 to 2^25.
  {
    Encoded e = motionEncoded();
    e.motion.rot[0] = kMotionMaxQ;  // valid, the largest magnitude
    std::vector<uint8_t> bytes = writeBytes(e, 0);
    EXPECT_TRUE(readStatus(bytes).ok());
    e.motion.rot[0] = kMotionMaxQ + 1;
    std::vector<uint8_t> out;
    EXPECT_FALSE(writeEncoded(e, WriteOptions(), &out).ok());  // writers refuse it too
  }
  // The header's motion flag without the chunks, and the chunks without the flag.
  {
    std::vector<uint8_t> bytes = writeBytes(fixtures::minimalEncoded(), 0);
    const size_t head = chunkOffset(bytes, kChunkHead);
    bytes[head + kChunkHeaderSize] = 1;
    fixChecksum(&bytes, head);
    EXPECT_EQ(readStatus(bytes).code(), ErrorCode::Corrupt);
    bytes = writeBytes(motionEncoded(), 0);
    const size_t motion_head = chunkOffset(bytes, kChunkHead);  // before the damage: chunkOffset lists chunks
    bytes[motion_head + kChunkHeaderSize] = 0;
    fixChecksum(&bytes, motion_head);
    EXPECT_EQ(readStatus(bytes).code(), ErrorCode::Corrupt) << readStatus(bytes).toString();
  }
}

TEST(DecodeMotion, TruncatedMotionPayloadNeverAllocatesFromCounts) {
  // A 'MOTN' that claims far more knots than its bytes hold: Truncated or Corrupt, at once.
  std::vector<uint8_t> bytes = patched(kChunkMotn, 0, {0xff, 0xff, 0xff, 0x7f});
  const Status s = readStatus(bytes);
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(s.code() == ErrorCode::Corrupt || s.code() == ErrorCode::Truncated) << s.toString();
}

}  // namespace
}  // namespace pdeanim

namespace pdeanim {
namespace {

// Grid segments (2.0 'SEGG'): positions on the grid at the frames, linear between.
TEST(DecodeGrid, PositionsAtAndBetweenFrames) {
  const Encoded e = fixtures::gridEncoded();
  Evaluator ev;
  ASSERT_TRUE(ev.init(e).ok());
  const std::vector<float> p0 = poseAt(ev, 0.0), p1 = poseAt(ev, 1.0), ph = poseAt(ev, 0.25);
  const float want0[9] = {0, 0, 0, 0.5f, 0.25f, 0, 1, 1, 0};
  const float want1[9] = {0.5f, 0, 0, 1, 0.25f, 0, 1.5f, 1, -0.125f};
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(p0[i], want0[i]) << i;
    EXPECT_EQ(p1[i], want1[i]) << i;
    EXPECT_FLOAT_EQ(ph[i], 0.75f * want0[i] + 0.25f * want1[i]) << i;
  }
}

TEST(DecodeGrid, BadGridSegmentsAreCorrupt) {
  std::vector<uint8_t> bytes = writeBytes(fixtures::gridEncoded(), 0);
  EXPECT_TRUE(readStatus(bytes).ok());
  const size_t off = chunkOffset(bytes, kChunkSegg);
  auto with = [&](size_t at, std::vector<uint8_t> put) {
    std::vector<uint8_t> b = bytes;
    for (size_t i = 0; i < put.size(); ++i) b[off + kChunkHeaderSize + at + i] = put[i];
    fixChecksum(&b, off);
    return readStatus(b).code();
  };
  // Layout: t0 (8), t1 (8), frame_begin (4), frame_end (4), step (4), predictor (1).
  EXPECT_EQ(with(20, {2, 0, 0, 0}), ErrorCode::Corrupt);           // frame_end beyond frame_count
  EXPECT_EQ(with(24, {0x00, 0x00, 0xc0, 0x7f}), ErrorCode::Corrupt);  // step NaN
  EXPECT_EQ(with(24, {0, 0, 0, 0}), ErrorCode::Corrupt);           // step 0
  EXPECT_EQ(with(28, {5}), ErrorCode::Corrupt);                    // predictor 5
  EXPECT_EQ(with(28, {0}), ErrorCode::Corrupt);                    // predictor 0
  // A value past 2^30: the writer refuses it, so a reader never sees one from it.
  Encoded e = fixtures::gridEncoded();
  e.segments[0].grid_q[0] = kGridMaxQ + 1;
  std::vector<uint8_t> out;
  EXPECT_FALSE(writeEncoded(e, WriteOptions(), &out).ok());
  // A grid segment with too few values for the vertices.
  e = fixtures::gridEncoded();
  e.segments[0].grid_q.pop_back();
  EXPECT_EQ(validateEncoded(e).code(), ErrorCode::Corrupt);
}

TEST(DecodeGrid, EveryPredictorRoundTrips) {
  for (uint8_t predictor = 1; predictor <= 4; ++predictor) {
    Encoded e = fixtures::gridEncoded();
    e.segments[0].grid_predictor = predictor;
    const std::vector<uint8_t> bytes = writeBytes(e, 0);
    Encoded back;
    ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok()) << int(predictor);
    EXPECT_TRUE(encodedEqual(back, e)) << int(predictor);
  }
  // A predictor whose residuals would not fit 32 bits is refused by the writer.
  Encoded e = fixtures::gridEncoded();
  e.segments[0].grid_predictor = 2;
  e.segments[0].grid_q[0] = -kGridMaxQ;
  e.segments[0].grid_q[9] = kGridMaxQ;  // frame 1: residual vs frame 0 under predictor 1 = 2^31
  std::vector<uint8_t> out;
  EXPECT_FALSE(writeEncoded(e, WriteOptions(), &out).ok());
}

TEST(DecodeGrid, RandomAccessReadsGridSegments) {
  const std::vector<uint8_t> bytes = writeBytes(fixtures::gridEncoded(), 19);
  RandomAccessReader index;
  ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok());
  Segment s;
  ASSERT_TRUE(index.loadSegment(0, &s).ok());
  EXPECT_TRUE(s.grid);
  EXPECT_EQ(s.grid_q, fixtures::gridEncoded().segments[0].grid_q);
}

}  // namespace
}  // namespace pdeanim
