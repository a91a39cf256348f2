// RandomAccessReader: random access through the footer and the seek table.
#include <gtest/gtest.h>

#include <cmath>

#include "format/bytes.h"
#include "format/pdeanim_format.h"
#include "format/validate.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using fixtures::chunkOffset;
using fixtures::tinyEncoded;
using fixtures::writeBytes;

TEST(FormatIndex, LoadsEachSegmentEqualToReadEncoded) {
  for (int level : {0, 19}) {
    const std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), level);
    Encoded whole;
    ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &whole).ok());
    RandomAccessReader index;
    const Status s = index.open(bytes.data(), bytes.size());
    ASSERT_TRUE(s.ok()) << s.toString();
    ASSERT_EQ(index.segmentCount(), whole.segments.size());
    EXPECT_TRUE(index.staticPart().segments.empty());
    Encoded assembled = index.staticPart();
    for (size_t i = 0; i < index.segmentCount(); ++i) {
      const SeekEntry& e = index.seekTable()[i];
      EXPECT_EQ(e.t0, whole.segments[i].t0);
      EXPECT_EQ(e.t1, whole.segments[i].t1);
      EXPECT_EQ(e.offset, chunkOffset(bytes, kChunkSegm, i));
      Segment seg;
      ASSERT_TRUE(index.loadSegment(i, &seg).ok());
      assembled.segments.push_back(seg);
    }
    EXPECT_TRUE(encodedEqual(assembled, whole));
    Segment seg;
    EXPECT_EQ(index.loadSegment(3, &seg).code(), ErrorCode::InvalidArgument);
  }
}

TEST(FormatIndex, FindsTheSegmentForAnyTime) {
  const std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), 19);  // [0, .5) [.5, 1) [1, 1.25]
  RandomAccessReader index;
  ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok());
  const struct { double t; size_t segment; } cases[] = {
      {0.0, 0}, {0.25, 0}, {std::nextafter(0.5, 0.0), 0}, {0.5, 1}, {0.75, 1}, {std::nextafter(1.0, 0.0), 1},
      {1.0, 2}, {1.125, 2}, {1.25, 2}, {-1.0, 0}, {-1e300, 0}, {2.0, 2}, {INFINITY, 2}, {-INFINITY, 0}, {NAN, 0},
  };
  for (const auto& c : cases) EXPECT_EQ(index.findSegment(c.t), c.segment) << "t = " << c.t;
}

TEST(FormatIndex, TouchesOnlyTheSegmentItLoads) {
  // Damage segment 1's payload: opening and loading segments 0 and 2 still work,
  // loading segment 1 reports the checksum.
  std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), 19);
  const size_t segm1 = chunkOffset(bytes, kChunkSegm, 1);
  bytes[segm1 + kChunkHeaderSize + 3] ^= 0x55;
  RandomAccessReader index;
  ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok());
  Segment seg;
  EXPECT_TRUE(index.loadSegment(0, &seg).ok());
  EXPECT_TRUE(index.loadSegment(2, &seg).ok());
  const Status s = index.loadSegment(1, &seg);
  EXPECT_EQ(s.code(), ErrorCode::ChecksumMismatch);
  EXPECT_NE(s.message().find("offset " + std::to_string(segm1)), std::string::npos) << s.toString();
  Encoded whole;
  EXPECT_EQ(readEncoded(bytes.data(), bytes.size(), &whole).code(), ErrorCode::ChecksumMismatch);
}

TEST(FormatIndex, RejectsBrokenFooterAndSeekTable) {
  const std::vector<uint8_t> good = writeBytes(tinyEncoded(), 0);
  RandomAccessReader index;
  // Trailing bytes: the footer is no longer at the end.
  std::vector<uint8_t> bytes = good;
  bytes.push_back(0);
  EXPECT_EQ(index.open(bytes.data(), bytes.size()).code(), ErrorCode::Corrupt);
  // Footer offset off by one, with a valid footer checksum.
  bytes = good;
  const uint64_t seek_offset = loadLE64(bytes.data() + bytes.size() - kFooterSize);
  bytes.resize(bytes.size() - kFooterSize);
  appendFooter(&bytes, seek_offset + 1, static_cast<uint32_t>(good.size() - kFooterSize - seek_offset - 1));
  EXPECT_FALSE(index.open(bytes.data(), bytes.size()).ok());
  // Seek entries out of time order.
  bytes = good;
  const size_t seek = chunkOffset(bytes, kChunkSeek);
  storeLE64(bytes.data() + seek + kChunkHeaderSize + 4 + 28 + 0, doubleBits(0.75));  // entry 1 t0
  fixtures::fixChecksum(&bytes, seek);
  EXPECT_EQ(index.open(bytes.data(), bytes.size()).code(), ErrorCode::Corrupt);
  // A seek entry whose size makes it overlap the next chunk.
  bytes = good;
  storeLE32(bytes.data() + seek + kChunkHeaderSize + 4 + 24, 1000);  // entry 0 size
  fixtures::fixChecksum(&bytes, seek);
  EXPECT_EQ(index.open(bytes.data(), bytes.size()).code(), ErrorCode::Corrupt);
  // loadSegment before a successful open.
  RandomAccessReader closed;
  Segment seg;
  EXPECT_EQ(closed.loadSegment(0, &seg).code(), ErrorCode::InvalidArgument);
}

// releaseStaticBulk (the C API's lazy handle, once its Evaluator holds the static part):
// the index keeps only the header, the basis counts and the seek table, holds fewer
// bytes, and loads and validates every segment exactly as before.
TEST(FormatIndex, ReleasedStaticPartLoadsTheSameSegments) {
  const std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), 0);
  RandomAccessReader full, released;
  ASSERT_TRUE(full.open(bytes.data(), bytes.size()).ok());
  ASSERT_TRUE(released.open(bytes.data(), bytes.size()).ok());
  released.releaseStaticBulk();
  EXPECT_LT(released.heldBytes(), full.heldBytes());
  EXPECT_TRUE(released.staticPart().curves.empty());
  EXPECT_EQ(released.staticPart().header.vertex_count, full.staticPart().header.vertex_count);
  for (size_t i = 0; i < full.segmentCount(); ++i) {
    Segment a, b;
    ASSERT_TRUE(full.loadSegment(i, &a).ok());
    ASSERT_TRUE(released.loadSegment(i, &b).ok());
    Encoded ea = full.staticPart(), eb = full.staticPart();
    ea.segments = {a};
    eb.segments = {b};
    EXPECT_TRUE(encodedEqual(ea, eb)) << i;
  }
  // The basis-count form of validateSegment refuses what the Encoded form refuses.
  const Encoded e = tinyEncoded();
  std::vector<uint16_t> counts;
  for (const Curve& c : e.curves)
    for (int a = 0; a < 3; ++a) counts.push_back(static_cast<uint16_t>(c.bases[a].size()));
  Segment bad = e.segments[0];
  ASSERT_FALSE(bad.terms.empty());
  EXPECT_TRUE(validateSegment(e.header, counts, bad, 0, nullptr, Limits()).ok());
  bad.terms[0].basis = static_cast<uint8_t>(e.curves[0].bases[0].size() + 3);
  EXPECT_EQ(validateSegment(e, bad, 0, nullptr, Limits()).code(), ErrorCode::Corrupt);
  EXPECT_EQ(validateSegment(e.header, counts, bad, 0, nullptr, Limits()).code(), ErrorCode::Corrupt);
}

}  // namespace
}  // namespace pdeanim
