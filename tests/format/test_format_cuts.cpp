// Format 2.2 knots with a jump (HermiteJump, spec §8.7 / §12.6): round trip, the version
// label (2.2 exactly when a 'SEGM' holds one; a file labelled 2.1 cannot hold one, a file
// labelled 2.2 must), misplaced jump terms are Corrupt in the writer, the reader and the
// Evaluator, and the Evaluator takes the piece's start from the jump term.
#include <gtest/gtest.h>

#include <cmath>

#include "runtime/evaluate.h"
#include "format/bytes.h"
#include "format/pdeanim_format.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using fixtures::cutsEncoded;

// Term k of the Hermite chain on curve 2 axis y in segment s (see tinyEncoded).
Term* hermite(Encoded* e, size_t s, size_t k) {
  Segment& seg = e->segments[s];
  return &seg.terms[seg.term_offsets[3 * 2 + 1] + k];
}

TEST(FormatCuts, RoundTripsAsVersion22) {
  for (int level : {0, 19})
    for (QCodingChoice coding : {QCodingChoice::Auto, QCodingChoice::Planes, QCodingChoice::Coded}) {
      const std::vector<uint8_t> bytes = fixtures::writeBytes(cutsEncoded(), level, coding);
      ASSERT_FALSE(bytes.empty());
      EXPECT_EQ(bytes[8], 2);
      EXPECT_EQ(bytes[10], 2) << "HermiteJump is defined from 2.2";
      Encoded back;
      ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok());
      EXPECT_TRUE(encodedEqual(back, cutsEncoded()));
      // Streaming and random access accept exactly the same file.
      StreamDecoder stream;
      ASSERT_TRUE(stream.feed(bytes.data(), bytes.size()).ok());
      ASSERT_TRUE(stream.finish().ok());
      RandomAccessReader index;
      ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok());
      for (size_t s = 0; s < index.segmentCount(); ++s) {
        Segment seg;
        ASSERT_TRUE(index.loadSegment(s, &seg).ok()) << s;
      }
    }
  // Without the jumps the same content is not 2.2.
  EXPECT_LT(fixtures::writeBytes(fixtures::tinyEncoded(), 0)[10], 2);
}

// The file with its version label changed (the file header is outside every checksum).
std::vector<uint8_t> relabel(std::vector<uint8_t> bytes, uint16_t minor) {
  storeLE16(bytes.data() + 10, minor);
  return bytes;
}

TEST(FormatCuts, OlderVersionCannotHoldAJump) {
  const std::vector<uint8_t> bytes = fixtures::writeBytes(cutsEncoded(), 0, QCodingChoice::Coded);
  for (uint16_t minor : {0, 1}) {
    const std::vector<uint8_t> old = relabel(bytes, minor);
    Encoded back;
    const Status s = readEncoded(old.data(), old.size(), &back);
    EXPECT_EQ(s.code(), ErrorCode::Corrupt) << s.toString();
    EXPECT_NE(s.message().find("2.2"), std::string::npos) << s.toString();
    StreamDecoder stream;
    EXPECT_FALSE(stream.feed(old.data(), old.size()).ok() && stream.finish().ok());
    RandomAccessReader index;
    ASSERT_TRUE(index.open(old.data(), old.size()).ok());  // the static part is unchanged
    Segment seg;
    EXPECT_EQ(index.loadSegment(0, &seg).code(), ErrorCode::Corrupt);
  }
  // A 2.5 file is beyond this decoder.
  const std::vector<uint8_t> newer = relabel(bytes, 5);
  Encoded back;
  EXPECT_EQ(readEncoded(newer.data(), newer.size(), &back).code(), ErrorCode::UnsupportedVersion);
}

TEST(FormatCuts, Version22WithoutAJumpIsCorrupt) {
  // The lowest minor version that defines the content: 2.1 content labelled 2.2 is Corrupt.
  const std::vector<uint8_t> bytes = relabel(fixtures::writeBytes(fixtures::tinyEncoded(), 0, QCodingChoice::Coded), 2);
  Encoded back;
  const Status s = readEncoded(bytes.data(), bytes.size(), &back);
  EXPECT_EQ(s.code(), ErrorCode::Corrupt) << s.toString();
}

TEST(FormatCuts, MisplacedJumpsAreCorrupt) {
  // Chain on c2 y, segment 0: Start, End(0.5), Jump, End(1); segment 2: Cont, End(0.25), Jump, End(1).
  Encoded fixture = cutsEncoded();
  ASSERT_EQ(hermite(&fixture, 0, 2)->time, TimeKind::HermiteJump);
  ASSERT_EQ(hermite(&fixture, 2, 2)->time, TimeKind::HermiteJump);
  const struct {
    const char* name;
    std::function<void(Encoded*)> apply;
  } cases[] = {
      {"jump first in the chain", [](Encoded* e) { std::swap(*hermite(e, 0, 0), *hermite(e, 0, 2)); }},
      {"jump last in the chain", [](Encoded* e) { std::swap(*hermite(e, 0, 2), *hermite(e, 0, 3)); }},
      {"jump before the first end", [](Encoded* e) { std::swap(*hermite(e, 0, 1), *hermite(e, 0, 2)); }},
      {"two jumps in a row", [](Encoded* e) { *hermite(e, 0, 1) = *hermite(e, 0, 2); hermite(e, 0, 1)->time = TimeKind::HermiteJump; }},
      {"jump on a basis the axis does not have", [](Encoded* e) { hermite(e, 0, 2)->basis = 1; }},
      {"jump after the continuation", [](Encoded* e) { std::swap(*hermite(e, 2, 1), *hermite(e, 2, 2)); }},
      {"jump as a plain term", [](Encoded* e) { e->segments[1].terms[0].time = TimeKind::HermiteJump; }},
      {"jump with a coefficient out of bounds", [](Encoded* e) { hermite(e, 0, 2)->step_exp = 100; hermite(e, 0, 2)->q[0] = 1 << 20; }},
  };
  for (const auto& c : cases) {
    Encoded e = cutsEncoded();
    c.apply(&e);
    EXPECT_EQ(validateEncoded(e).code(), ErrorCode::Corrupt) << c.name;
    std::vector<uint8_t> bytes;
    EXPECT_FALSE(writeEncoded(e, WriteOptions(), &bytes).ok()) << c.name;
    Evaluator ev;
    EXPECT_FALSE(ev.init(e).ok()) << c.name;
  }
  // The same, as bytes: a valid file whose 'SEGM' term kinds were edited is Corrupt for
  // the reader (the chunk is re-framed with a correct checksum).
  Encoded bad = cutsEncoded();
  std::swap(*hermite(&bad, 0, 2), *hermite(&bad, 0, 3));  // a jump at the end of the chain
  std::vector<uint8_t> payload;
  encodeSegment(bad.segments[0], &payload);
  std::vector<fixtures::RawChunk> chunks = fixtures::splitFile(fixtures::writeBytes(cutsEncoded(), 0, QCodingChoice::Planes));
  for (fixtures::RawChunk& c : chunks)
    if (c.type == kChunkSegm) {
      c.payload = payload;
      break;
    }
  const std::vector<uint8_t> file = fixtures::joinFile(chunks);
  ASSERT_EQ(file[10], 2);
  Encoded back;
  EXPECT_EQ(readEncoded(file.data(), file.size(), &back).code(), ErrorCode::Corrupt);
}

TEST(FormatCuts, EvaluatorStartsThePieceFromTheJump) {
  // c2 is a one-point curve with Poly basis: its y is sum_b kappa_b S_b(0) = kappa_0 plus
  // its offset 2 * 2^5; in segment 0 the chain is Start, End(0.5), Jump, End(1).
  const Encoded e = cutsEncoded();
  Evaluator ev;
  ASSERT_TRUE(ev.init(e).ok());
  std::vector<float> pos(3 * e.header.vertex_count);
  const Segment& s0 = e.segments[0];
  const double d = s0.t1 - s0.t0;
  const Term* jump = &s0.terms[s0.term_offsets[7] + 2];
  const Term* end = &s0.terms[s0.term_offsets[7] + 3];
  const Term* before = &s0.terms[s0.term_offsets[7] + 1];
  for (double s : {0.0, 0.25, 0.5, 0.75, 0.999}) {
    const double tau = 0.5 + 0.5 * s;
    ASSERT_TRUE(ev.evaluate(s0.t0 + tau * d, pos.data()).ok());
    const double h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s);
    const double h01 = s * s * (3 - 2 * s), h11 = s * s * (s - 1);
    const double expect = 64.0 + jump->coef(0) * h00 + jump->coef(4) * h10 + end->coef(0) * h01 + end->coef(4) * h11;
    EXPECT_NEAR(pos[3 * 6 + 1], expect, 1e-5) << "s " << s;
  }
  // Just before the knot, the first piece ends at its own end value: the jump is real.
  ASSERT_TRUE(ev.evaluate(s0.t0 + 0.4999999 * d, pos.data()).ok());
  EXPECT_NEAR(pos[3 * 6 + 1], 64.0 + before->coef(0), 1e-4);
  EXPECT_GT(std::fabs(before->coef(0) - jump->coef(0)), 0.01);
  // Segment 2 after its jump, then the HermiteCont of nothing (the file ends): the last
  // piece starts from the jump.
  const Segment& s2 = e.segments[2];
  const Term* jump2 = &s2.terms[s2.term_offsets[7] + 2];
  ASSERT_TRUE(ev.evaluate(s2.t0 + 0.25 * (s2.t1 - s2.t0), pos.data()).ok());
  EXPECT_NEAR(pos[3 * 6 + 1], 64.0 + jump2->coef(0), 1e-5);
}

}  // namespace
}  // namespace pdeanim
