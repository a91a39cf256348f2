// StreamReader / StreamDecoder: any piece sizes give the same chunks and the same
// Encoded as whole-buffer reading; availability is reported as pieces arrive.
#include <gtest/gtest.h>

#include <random>

#include "format/pdeanim_format.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using fixtures::tinyEncoded;
using fixtures::writeBytes;

std::vector<size_t> pieceSizes(size_t total, uint32_t seed, size_t max_piece) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<size_t> dist(1, max_piece);
  std::vector<size_t> sizes;
  for (size_t done = 0; done < total;) {
    const size_t n = std::min(dist(rng), total - done);
    sizes.push_back(n);
    done += n;
  }
  return sizes;
}

TEST(FormatStream, ReaderYieldsTheSameChunksForAnyPieces) {
  for (int level : {0, 19}) {
    const std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), level);
    std::vector<ChunkInfo> expected;
    ASSERT_TRUE(listChunks(bytes.data(), bytes.size(), &expected).ok());
    for (uint32_t seed : {1u, 2u, 3u, 4u, 5u}) {
      for (size_t max_piece : {size_t(1), size_t(7), size_t(64), bytes.size()}) {
        StreamReader reader;
        std::vector<StreamChunk> got;
        size_t pos = 0;
        for (size_t n : pieceSizes(bytes.size(), seed, max_piece)) {
          ASSERT_TRUE(reader.feed(bytes.data() + pos, n).ok());
          pos += n;
          StreamChunk c;
          while (reader.nextChunk(&c)) {
            // A chunk is yielded as soon as its last byte (the checksum) has arrived.
            EXPECT_EQ(c.info.offset + c.info.totalSize(), std::min<uint64_t>(pos, c.info.offset + c.info.totalSize()));
            got.push_back(std::move(c));
          }
        }
        ASSERT_TRUE(reader.done());
        ASSERT_TRUE(reader.finish().ok());
        EXPECT_EQ(reader.bytesConsumed(), bytes.size());
        ASSERT_EQ(got.size(), expected.size());
        for (size_t i = 0; i < got.size(); ++i) {
          EXPECT_EQ(got[i].info.type, expected[i].type);
          EXPECT_EQ(got[i].info.offset, expected[i].offset);
          EXPECT_EQ(got[i].info.stored_size, expected[i].stored_size);
          EXPECT_EQ(got[i].payload.size(), expected[i].raw_size);
        }
      }
    }
  }
}

TEST(FormatStream, DecoderMatchesReadEncodedForAnyPieces) {
  const Encoded e = tinyEncoded();
  for (int level : {0, 19}) {
    const std::vector<uint8_t> bytes = writeBytes(e, level);
    Encoded whole;
    ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &whole).ok());
    for (uint32_t seed : {11u, 12u, 13u, 14u}) {
      for (size_t max_piece : {size_t(1), size_t(3), size_t(50), size_t(1000)}) {
        StreamDecoder d;
        size_t pos = 0;
        for (size_t n : pieceSizes(bytes.size(), seed, max_piece)) {
          ASSERT_TRUE(d.feed(bytes.data() + pos, n).ok());
          pos += n;
          EXPECT_EQ(d.done(), pos == bytes.size());
        }
        ASSERT_TRUE(d.finish().ok());
        EXPECT_TRUE(encodedEqual(d.encoded(), whole)) << "seed " << seed << " piece " << max_piece;
      }
    }
  }
}

TEST(FormatStream, ReportsWhatHasArrived) {
  const Encoded e = tinyEncoded();  // segments [0, .5) [.5, 1) [1, 1.25]
  const std::vector<uint8_t> bytes = writeBytes(e, 19);
  std::vector<ChunkInfo> chunks;
  ASSERT_TRUE(listChunks(bytes.data(), bytes.size(), &chunks).ok());
  auto endOf = [&](uint32_t type, size_t nth) {
    for (const ChunkInfo& c : chunks)
      if (c.type == type && nth-- == 0) return static_cast<size_t>(c.offset + c.totalSize());
    return size_t(0);
  };

  StreamDecoder d;
  size_t index = 99;
  EXPECT_FALSE(d.staticReady());
  EXPECT_EQ(d.segmentForTime(0.0, &index).code(), ErrorCode::NotAvailable);
  // Everything up to the last byte of 'DETL': the static part is not complete yet.
  const size_t parm_end = endOf(kChunkDetl, 0);
  ASSERT_TRUE(d.feed(bytes.data(), parm_end - 1).ok());
  EXPECT_FALSE(d.staticReady());
  ASSERT_TRUE(d.feed(bytes.data() + parm_end - 1, 1).ok());
  EXPECT_TRUE(d.staticReady());
  EXPECT_EQ(d.segmentsAvailable(), 0u);
  EXPECT_EQ(d.encoded().triangles, e.triangles);
  EXPECT_EQ(d.segmentForTime(0.0, &index).code(), ErrorCode::NotAvailable);

  // The first segment.
  size_t pos = parm_end;
  const size_t seg0_end = endOf(kChunkSegm, 0);
  ASSERT_TRUE(d.feed(bytes.data() + pos, seg0_end - pos).ok());
  pos = seg0_end;
  EXPECT_EQ(d.segmentsAvailable(), 1u);
  EXPECT_EQ(d.encoded().metadata_json, e.metadata_json);
  ASSERT_TRUE(d.segmentForTime(0.25, &index).ok());
  EXPECT_EQ(index, 0u);
  ASSERT_TRUE(d.segmentForTime(-3.0, &index).ok());  // clamps into segment 0
  EXPECT_EQ(index, 0u);
  EXPECT_EQ(d.segmentForTime(0.5, &index).code(), ErrorCode::NotAvailable);  // belongs to segment 1
  EXPECT_EQ(d.segmentForTime(1.25, &index).code(), ErrorCode::NotAvailable);
  EXPECT_EQ(d.segmentForTime(7.0, &index).code(), ErrorCode::NotAvailable);

  // The second one.
  const size_t seg1_end = endOf(kChunkSegm, 1);
  ASSERT_TRUE(d.feed(bytes.data() + pos, seg1_end - pos).ok());
  pos = seg1_end;
  EXPECT_EQ(d.segmentsAvailable(), 2u);
  ASSERT_TRUE(d.segmentForTime(0.5, &index).ok());
  EXPECT_EQ(index, 1u);
  EXPECT_EQ(d.segmentForTime(1.0, &index).code(), ErrorCode::NotAvailable);

  // The rest; the result equals readEncoded's.
  ASSERT_TRUE(d.feed(bytes.data() + pos, bytes.size() - pos).ok());
  EXPECT_EQ(d.segmentsAvailable(), 3u);
  ASSERT_TRUE(d.segmentForTime(1.25, &index).ok());
  EXPECT_EQ(index, 2u);
  ASSERT_TRUE(d.segmentForTime(99.0, &index).ok());
  EXPECT_EQ(index, 2u);
  EXPECT_TRUE(d.done());
  ASSERT_TRUE(d.finish().ok());
  EXPECT_TRUE(encodedEqual(d.encoded(), e));
}

TEST(FormatStream, ErrorsAreStickyAndTrailingBytesRejected) {
  std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), 19);
  StreamDecoder d;
  ASSERT_TRUE(d.feed(bytes.data(), bytes.size()).ok());
  const uint8_t extra = 0;
  const Status s = d.feed(&extra, 1);
  EXPECT_EQ(s.code(), ErrorCode::Corrupt);
  EXPECT_EQ(d.feed(bytes.data(), 1).code(), ErrorCode::Corrupt);  // sticky
  EXPECT_EQ(d.finish().code(), ErrorCode::Corrupt);

  // A damaged byte in the middle: later feeds keep returning the first error.
  bytes[bytes.size() / 2] ^= 0x10;
  StreamDecoder d2;
  Status first;
  for (size_t i = 0; i < bytes.size(); ++i) {
    Status f = d2.feed(bytes.data() + i, 1);
    if (!f.ok() && first.ok()) first = f;
    if (!first.ok()) {
      EXPECT_EQ(f.toString(), first.toString());
    }
  }
  EXPECT_FALSE(first.ok());
  Encoded whole;
  EXPECT_EQ(readEncoded(bytes.data(), bytes.size(), &whole).toString(), first.toString());
}

TEST(FormatStream, MovedDecoderKeepsItsState) {
  const std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), 19);
  StreamDecoder a;
  ASSERT_TRUE(a.feed(bytes.data(), bytes.size() / 2).ok());
  StreamDecoder b = std::move(a);
  ASSERT_TRUE(b.feed(bytes.data() + bytes.size() / 2, bytes.size() - bytes.size() / 2).ok());
  ASSERT_TRUE(b.finish().ok());
  EXPECT_TRUE(encodedEqual(b.encoded(), tinyEncoded()));
}

}  // namespace
}  // namespace pdeanim
