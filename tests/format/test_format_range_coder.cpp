// The 2.1 range coder (format/range_coder.h), the "Q_Stream" of 'SEGM' (format/q_coding.h)
// and the writer's choice between it and byte planes.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "format/payloads.h"
#include "format/pdeanim_format.h"
#include "format/q_coding.h"
#include "format/range_coder.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using fixtures::encodeValues;

Status decodeValues(const std::vector<uint8_t>& bytes, size_t count, std::vector<int32_t>* out) {
  std::vector<IntContext> ctx(3);
  RangeDecoder rc(bytes.data(), bytes.size());
  out->assign(count, 0);
  for (size_t i = 0; i < count && !rc.overrun(); ++i) (*out)[i] = decodeInt(&rc, &ctx[i % 3]);
  return rc.finish();
}

std::vector<std::vector<int32_t>> streams() {
  std::mt19937 rng(7);
  std::vector<std::vector<int32_t>> s;
  s.push_back({});                                   // no value at all
  s.push_back(std::vector<int32_t>(1000, 0));        // all zeros
  s.push_back({std::numeric_limits<int32_t>::min(), std::numeric_limits<int32_t>::max(), -1, 1, 0,
               std::numeric_limits<int32_t>::min() + 1, 1 << 30, -(1 << 30)});
  std::vector<int32_t> alternating, huge, small, random32, geometric;
  for (int i = 0; i < 2000; ++i) alternating.push_back(i % 2 ? 1000 : -1000);
  for (int i = 0; i < 500; ++i) huge.push_back(i % 2 ? std::numeric_limits<int32_t>::max() : std::numeric_limits<int32_t>::min());
  std::uniform_int_distribution<int32_t> any(std::numeric_limits<int32_t>::min(), std::numeric_limits<int32_t>::max());
  std::geometric_distribution<int> geo(0.05);
  for (int i = 0; i < 3000; ++i) {
    small.push_back(static_cast<int32_t>(rng() % 7) - 3);
    random32.push_back(any(rng));
    geometric.push_back(i % 3 ? geo(rng) : -geo(rng));
  }
  s.push_back(alternating);
  s.push_back(huge);
  s.push_back(small);
  s.push_back(random32);
  s.push_back(geometric);
  return s;
}

TEST(FormatRangeCoder, RoundTripsValueStreams) {
  for (const std::vector<int32_t>& values : streams()) {
    const std::vector<uint8_t> bytes = encodeValues(values);
    ASSERT_GE(bytes.size(), 4u);
    std::vector<int32_t> back;
    const Status s = decodeValues(bytes, values.size(), &back);
    ASSERT_TRUE(s.ok()) << s.toString();
    EXPECT_EQ(back, values);
  }
}

TEST(FormatRangeCoder, AdaptsToSkewedStreams) {
  // 10000 zeros cost far less than a bit each: the probabilities adapt.
  EXPECT_LT(encodeValues(std::vector<int32_t>(10000, 0)).size(), 40u);
  // Uniform 32-bit values cost about their 33 bits (zero flag, exponent, sign, mantissa).
  const std::vector<int32_t> random32 = streams()[6];
  EXPECT_LT(encodeValues(random32).size(), random32.size() * 4 + random32.size() / 4);
}

TEST(FormatRangeCoder, EveryTruncationAndTrailingByteIsCorrupt) {
  // The decoder must consume the stream exactly, so dropping any number of final bytes
  // (it then reads past the end) or appending one (left over) is always Corrupt.
  for (const std::vector<int32_t>& values : streams()) {
    const std::vector<uint8_t> bytes = encodeValues(values);
    std::vector<int32_t> back;
    for (size_t keep = 0; keep < bytes.size(); keep += (keep < 64 ? 1 : 97)) {
      const std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + keep);
      const Status s = decodeValues(cut, values.size(), &back);
      EXPECT_EQ(s.code(), ErrorCode::Corrupt) << "kept " << keep << " of " << bytes.size();
    }
    std::vector<uint8_t> longer = bytes;
    longer.push_back(0);
    EXPECT_EQ(decodeValues(longer, values.size(), &back).code(), ErrorCode::Corrupt);
  }
}

TEST(FormatRangeCoder, BadEndStateIsCorrupt) {
  std::vector<int32_t> back;
  // No values: an encoder writes 00 00 00 00; FF FF FF FF ends with code = range.
  EXPECT_TRUE(decodeValues({0, 0, 0, 0}, 0, &back).ok());
  EXPECT_EQ(decodeValues({0xFF, 0xFF, 0xFF, 0xFF}, 0, &back).code(), ErrorCode::Corrupt);
  // +2^31 (exponent 31 with sign 0) is not a coded value: INT32_MIN has sign 1.
  IntContext ctx;
  RangeEncoder rc;
  rc.bit(&ctx.zero, 1);
  for (int i = 0; i < 31; ++i) rc.bit(&ctx.exp[i], 1);
  rc.bit(&ctx.sign, 0);
  rc.bit(&ctx.mant[31][0], 0);
  rc.bit(&ctx.mant[31][1], 0);
  rc.direct(0, 29);
  std::vector<uint8_t> bytes;
  rc.finish(&bytes);
  IntContext dctx;
  RangeDecoder d(bytes.data(), bytes.size());
  decodeInt(&d, &dctx);
  EXPECT_EQ(d.finish().code(), ErrorCode::Corrupt);
}

TEST(FormatRangeCoder, GarbageNeverCrashesAndMostlyFails) {
  // Random bytes decode with bounded work and no UB (ASan/UBSan builds run this); a
  // stream is accepted only if it happens to end in a valid state.
  std::mt19937 rng(11);
  int accepted = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::vector<uint8_t> bytes(rng() % 64);
    for (uint8_t& b : bytes) b = static_cast<uint8_t>(rng());
    std::vector<int32_t> back;
    accepted += decodeValues(bytes, 1 + rng() % 100, &back).ok();
  }
  EXPECT_LT(accepted, 40);
}

TEST(FormatRangeCoder, QStreamRoundTripsWithNeighbours) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const size_t n = 1 + rng() % 50;
    std::vector<QTermInfo> info(n);
    for (size_t k = 0; k < n; ++k) {
      info[k].neighbour = k > 0 && rng() % 4 ? static_cast<int64_t>(rng() % k) : -1;
      info[k].step = static_cast<int8_t>(static_cast<int>(rng() % 256) - 128);  // any i8, as a file may hold
      info[k].group = static_cast<uint8_t>(rng() % 3);
    }
    std::vector<int32_t> res(8 * n);
    for (int32_t& v : res) v = trial % 5 == 0 ? static_cast<int32_t>(rng()) : static_cast<int32_t>(rng() % 2001) - 1000;
    std::vector<uint8_t> bytes;
    encodeQStream(res, info, &bytes);
    std::vector<int32_t> back;
    const Status s = decodeQStream(bytes.data(), bytes.size(), info, &back);
    ASSERT_TRUE(s.ok()) << s.toString();
    EXPECT_EQ(back, res);
    bytes.pop_back();
    EXPECT_EQ(decodeQStream(bytes.data(), bytes.size(), info, &back).code(), ErrorCode::Corrupt);
  }
}

TEST(FormatRangeCoder, CodedSegmentsRoundTripAndCorruptionsAreSafe) {
  const Encoded tiny = fixtures::tinyEncoded();
  const Limits limits;
  for (const Segment& s : tiny.segments) {
    if (s.grid) continue;
    std::vector<uint8_t> payload;
    encodeSegment(s, QCoding::Coded, &payload);
    Segment back;
    ASSERT_TRUE(decodeSegment(payload.data(), payload.size(), tiny.header.curve_count, limits, true, &back).ok());
    for (size_t i = 0; i < s.terms.size(); ++i) EXPECT_EQ(back.terms[i].q, s.terms[i].q) << "term " << i;
    // Every truncation is refused; every single-byte change decodes safely (the chunk
    // checksum catches those the payload cannot).
    for (size_t keep = 0; keep < payload.size(); ++keep)
      EXPECT_FALSE(decodeSegment(payload.data(), keep, tiny.header.curve_count, limits, true, &back).ok()) << keep;
    for (size_t i = 0; i < payload.size(); ++i) {
      std::vector<uint8_t> bad = payload;
      bad[i] ^= 0x5A;
      decodeSegment(bad.data(), bad.size(), tiny.header.curve_count, limits, true, &back);
    }
  }
}

TEST(FormatRangeCoder, WriterKeepsTheSmallerCoding) {
  for (const Encoded& e : {fixtures::tinyEncoded(), fixtures::minimalEncoded(), fixtures::motionEncoded()}) {
    for (int level : {0, 19}) {
      const std::vector<uint8_t> automatic = fixtures::writeBytes(e, level);
      const std::vector<uint8_t> planes = fixtures::writeBytes(e, level, QCodingChoice::Planes);
      const std::vector<uint8_t> coded = fixtures::writeBytes(e, level, QCodingChoice::Coded);
      ASSERT_FALSE(automatic.empty());
      EXPECT_LE(automatic.size(), planes.size());
      EXPECT_LE(automatic.size(), coded.size());
      for (const auto* bytes : {&automatic, &planes, &coded}) {
        Encoded back;
        ASSERT_TRUE(readEncoded(bytes->data(), bytes->size(), &back).ok());
        EXPECT_TRUE(encodedEqual(back, e));
      }
    }
  }
  // All q zero: byte planes take one byte ("Q_Bytes" 0), the stream at least 4, so the
  // writer keeps byte planes.
  Encoded zero = fixtures::minimalEncoded();
  for (Segment& s : zero.segments)
    for (Term& t : s.terms) t.q = {};
  EXPECT_EQ(fixtures::writeBytes(zero, 0), fixtures::writeBytes(zero, 0, QCodingChoice::Planes));
  EXPECT_NE(fixtures::writeBytes(zero, 0), fixtures::writeBytes(zero, 0, QCodingChoice::Coded));
}

}  // namespace
}  // namespace pdeanim
