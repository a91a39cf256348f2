// Value bounds, format and codec half (these run under ASan/UBSan too): counts are checked
// against what they describe (Frame_Count against the time range and fps), stored
// values are bounded (spec invariants 11, 12), and the Evaluator never returns a
// non-finite position.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "runtime/evaluate.h"
#include "format/pdeanim_format.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using fixtures::minimalEncoded;
using fixtures::tinyEncoded;

bool allFinite(const std::vector<float>& v) {
  for (float x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

TEST(DecodeValueBounds, FrameCountMustMatchTheTimeRangeAndFps) {
  EXPECT_TRUE(validateEncoded(minimalEncoded()).ok());
  EXPECT_TRUE(validateEncoded(tinyEncoded()).ok());  // ends half a frame after its last frame: allowed
  for (uint32_t count : {3u, 1000u, 0x7fffffffu, 0xffffffffu}) {
    Encoded e = minimalEncoded();  // 2 frames at 1 fps over [0, 1]
    e.header.frame_count = count;
    e.segments[0].frame_end = 1;
    const Status s = validateEncoded(e);
    EXPECT_EQ(s.code(), ErrorCode::Corrupt) << count;
    EXPECT_NE(s.message().find("frame_count"), std::string::npos) << s.toString();
  }
  // fps patched instead: the count no longer matches either.
  Encoded e = minimalEncoded();
  e.header.fps = 1e9;
  EXPECT_EQ(validateEncoded(e).code(), ErrorCode::Corrupt);
  // A segment whose frames do not match its times.
  Encoded t = tinyEncoded();
  t.segments[1].frame_begin = 20;
  t.segments[0].frame_end = 20;
  EXPECT_EQ(validateEncoded(t).code(), ErrorCode::Corrupt);
}

TEST(DecodeValueBounds, CoefficientsAndOffsetsBeyondTwoToThe64AreCorrupt) {
  {
    Encoded e = tinyEncoded();
    e.segments[0].terms[0].q[0] = 0x7fffffff;  // 2^31 * 2^-12: fine
    EXPECT_TRUE(validateEncoded(e).ok());
    e.segments[0].terms[0].step_exp = 34;  // ~2^65
    const Status s = validateEncoded(e);
    EXPECT_EQ(s.code(), ErrorCode::Corrupt);
    EXPECT_NE(s.message().find("exceeds 2^64"), std::string::npos) << s.toString();
  }
  {
    Encoded e = tinyEncoded();
    e.segments[0].terms[0].q = {1, 0, 0, 0, 0, 0, 0, -1};
    e.segments[0].terms[0].step_exp = 64;  // exactly 2^64: the largest allowed
    EXPECT_TRUE(validateEncoded(e).ok());
    e.segments[0].terms[0].q[0] = 2;
    EXPECT_EQ(validateEncoded(e).code(), ErrorCode::Corrupt);
  }
  {
    Encoded e = tinyEncoded();
    e.curves[2].offset_exp = 127;
    EXPECT_EQ(validateEncoded(e).code(), ErrorCode::Corrupt);
  }
}

// The attack: a coefficient set to 0x7fffffff (with a large step), checksums
// repaired. Every reader refuses the bytes as Corrupt.
TEST(DecodeValueBounds, EveryReaderRejectsAnOutOfBoundsCoefficient) {
  std::vector<fixtures::RawChunk> chunks = fixtures::splitFile(fixtures::writeBytes(tinyEncoded(), 0));
  Segment s = tinyEncoded().segments[1];
  s.terms[1].q[3] = 0x7fffffff;
  s.terms[1].step_exp = 127;
  size_t nth = 0;
  for (auto& c : chunks)
    if (c.type == kChunkSegm && nth++ == 1) {
      c.payload.clear();
      encodeSegment(s, &c.payload);
    }
  const std::vector<uint8_t> bytes = fixtures::joinFile(chunks);
  Encoded out;
  EXPECT_EQ(readEncoded(bytes.data(), bytes.size(), &out).code(), ErrorCode::Corrupt);
  RandomAccessReader index;
  ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok());
  Segment seg;
  EXPECT_EQ(index.loadSegment(1, &seg).code(), ErrorCode::Corrupt);
  StreamDecoder stream;
  (void)stream.feed(bytes.data(), bytes.size());
  EXPECT_EQ(stream.finish().code(), ErrorCode::Corrupt);
}

// Bypassing the reader: the Evaluator itself refuses values that could give a
// non-finite position (when the segment is added), instead of writing NaN or Inf.
TEST(DecodeValueBounds, TheEvaluatorNeverReturnsANonFinitePosition) {
  for (int exp : {100, 127}) {
    Encoded e = tinyEncoded();
    e.segments[1].terms[0].q[0] = 0x7fffffff;
    e.segments[1].terms[0].step_exp = static_cast<int8_t>(exp);
    Evaluator ev;
    const Status st = ev.init(e);
    EXPECT_EQ(st.code(), ErrorCode::Corrupt) << st.toString();
    // Random access: only that segment is refused; the others evaluate, finitely.
    Evaluator ra;
    ASSERT_TRUE(ra.initStatic(e).ok());
    EXPECT_TRUE(ra.setSegment(0, e.segments[0], nullptr).ok());
    EXPECT_EQ(ra.setSegment(1, e.segments[1], &e.segments[0]).code(), ErrorCode::Corrupt);
    std::vector<float> pos(3 * size_t{ra.vertexCount()});
    ASSERT_TRUE(ra.evaluate(0.25, pos.data()).ok());
    EXPECT_TRUE(allFinite(pos));
    EXPECT_EQ(ra.evaluate(0.75, pos.data()).code(), ErrorCode::NotAvailable);
  }
  // 2^64 is still fine (the spec's bound), and finite everywhere.
  {
    Encoded e = tinyEncoded();
    e.segments[0].terms[0].q = {1, 0, 0, 0, 0, 0, 0, -1};
    e.segments[0].terms[0].step_exp = 64;
    Evaluator ev;
    ASSERT_TRUE(ev.init(e).ok());
    std::vector<float> pos(3 * size_t{ev.vertexCount()});
    for (double t : {0.0, 0.1, 0.49}) {
      ASSERT_TRUE(ev.evaluate(t, pos.data()).ok());
      EXPECT_TRUE(allFinite(pos));
    }
  }
  // An offset beyond the bound is refused when the static part is built.
  Encoded e = tinyEncoded();
  e.curves[2].offset_exp = 127;
  Evaluator ev;
  EXPECT_EQ(ev.init(e).code(), ErrorCode::Corrupt);
  // A valid file still evaluates everywhere.
  Evaluator ok;
  ASSERT_TRUE(ok.init(tinyEncoded()).ok());
  std::vector<float> pos(3 * size_t{ok.vertexCount()});
  for (double t : {0.0, 0.3, 0.75, 1.25}) {
    ASSERT_TRUE(ok.evaluate(t, pos.data()).ok());
    EXPECT_TRUE(allFinite(pos));
  }
}

}  // namespace
}  // namespace pdeanim
