// Damaged and hostile files: every prefix, every flipped byte, reserved bits, unknown
// chunks, trailing bytes, huge counts, bad magic, bad versions, chunk order.
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/pdeanim_format.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using fixtures::chunkOffset;
using fixtures::fixChecksum;
using fixtures::joinFile;
using fixtures::RawChunk;
using fixtures::splitFile;
using fixtures::tinyEncoded;
using fixtures::writeBytes;

Status readStatus(const std::vector<uint8_t>& bytes, const Limits& limits = Limits()) {
  Encoded e;
  return readEncoded(bytes.data(), bytes.size(), &e, limits);
}

// The whole-buffer reader, listChunks (framing) and the stream decoder must all reject.
void expectRejected(const std::vector<uint8_t>& bytes, ErrorCode code, const std::string& what) {
  const Status s = readStatus(bytes);
  EXPECT_EQ(s.code(), code) << what << ": " << s.toString();
  StreamDecoder d;
  d.feed(bytes.data(), bytes.size());
  EXPECT_EQ(d.finish().code(), code) << what << ": stream: " << d.finish().toString();
  // RandomAccessReader reads only the static part and the seek table, so it may accept a file
  // whose damage is elsewhere; it must not crash, and what it loads must be valid.
  RandomAccessReader index;
  if (index.open(bytes.data(), bytes.size()).ok()) {
    for (size_t i = 0; i < index.segmentCount(); ++i) {
      Segment seg;
      index.loadSegment(i, &seg);
    }
  }
}

TEST(FormatCorruption, EveryPrefixFails) {
  for (int level : {0, 19}) {
    const std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), level);
    ASSERT_FALSE(bytes.empty());
    for (size_t n = 0; n < bytes.size(); ++n) {
      const std::vector<uint8_t> prefix(bytes.begin(), bytes.begin() + n);
      const Status s = readStatus(prefix);
      ASSERT_EQ(s.code(), ErrorCode::Truncated) << "prefix " << n << ": " << s.toString();
      std::vector<ChunkInfo> chunks;
      ASSERT_FALSE(listChunks(prefix.data(), prefix.size(), &chunks).ok());
      RandomAccessReader index;
      ASSERT_FALSE(index.open(prefix.data(), prefix.size()).ok()) << "prefix " << n;
      StreamDecoder d;
      ASSERT_TRUE(d.feed(prefix.data(), prefix.size()).ok()) << "prefix " << n;
      ASSERT_EQ(d.finish().code(), ErrorCode::Truncated) << "prefix " << n;
    }
  }
}

TEST(FormatCorruption, EveryFlippedByteIsDetected) {
  for (int level : {0, 19}) {
    const std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), level);
    for (size_t i = 0; i < bytes.size(); ++i) {
      for (uint8_t mask : {0x01, 0x80}) {
        std::vector<uint8_t> damaged = bytes;
        damaged[i] ^= mask;
        const Status s = readStatus(damaged);
        ASSERT_FALSE(s.ok()) << "level " << level << " byte " << i << " ^ " << int(mask);
        // Version 2.1 -> 2.0 (byte 10 ^ 1) is a valid framing: only decoding finds the
        // range-coded 'SEGM' chunks a 2.0 file cannot hold.
        std::vector<ChunkInfo> chunks;
        if (!(i == 10 && mask == 0x01)) {
          ASSERT_FALSE(listChunks(damaged.data(), damaged.size(), &chunks).ok()) << "byte " << i;
        }
        StreamDecoder d;
        d.feed(damaged.data(), damaged.size());
        ASSERT_EQ(d.finish().code(), s.code()) << "byte " << i;
      }
    }
  }
}

TEST(FormatCorruption, ChecksumIsVerifiedBeforeDecompressing) {
  const std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), 19);
  const size_t segm = chunkOffset(bytes, kChunkSegm, 1);
  ASSERT_NE(segm, 0u);
  std::vector<uint8_t> damaged = bytes;
  damaged[segm + kChunkHeaderSize + 5] ^= 0xFF;  // inside the zstd frame
  const Status s = readStatus(damaged);
  EXPECT_EQ(s.code(), ErrorCode::ChecksumMismatch);
  EXPECT_EQ(s.message(), "chunk 'SEGM' at offset " + std::to_string(segm) + ": checksum mismatch");
}

TEST(FormatCorruption, BadMagic) {
  std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), 0);
  bytes[1] = 'X';
  expectRejected(bytes, ErrorCode::BadMagic, "magic");
  // Text-mode damage: CRLF -> LF drops a byte of the magic.
  bytes = writeBytes(tinyEncoded(), 0);
  bytes.erase(bytes.begin() + 4);
  expectRejected(bytes, ErrorCode::BadMagic, "CRLF -> LF");
  // 7-bit transfer strips the high bit.
  bytes = writeBytes(tinyEncoded(), 0);
  bytes[0] &= 0x7F;
  expectRejected(bytes, ErrorCode::BadMagic, "7-bit");
  const std::vector<uint8_t> text = {'h', 'e', 'l', 'l', 'o'};
  expectRejected(text, ErrorCode::BadMagic, "short text");
  expectRejected({}, ErrorCode::Truncated, "empty");
}

TEST(FormatCorruption, UnsupportedVersions) {
  std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), 0);
  ASSERT_EQ(bytes[8], 2);  // writers write 2.1 here (no 2.2 feature)
  ASSERT_EQ(bytes[10], 1);
  bytes[8] = 3;  // major 3
  expectRejected(bytes, ErrorCode::UnsupportedVersion, "major 3");
  bytes = writeBytes(tinyEncoded(), 0);
  bytes[8] = 0;  // major 0
  expectRejected(bytes, ErrorCode::UnsupportedVersion, "major 0");
  bytes = writeBytes(tinyEncoded(), 0);
  bytes[10] = 5;  // minor 5 (newer than this decoder)
  expectRejected(bytes, ErrorCode::UnsupportedVersion, "minor 5");
  EXPECT_EQ(readStatus(bytes).message(),
            "file header at offset 0: format version 2.5, this decoder reads 1.0 and 2.0 to 2.4");
  // A 2.2 file must hold a 2.2 feature ('TOPO' "Topology_Method" 1): the lowest minor
  // version that defines the content (spec "Versions").
  bytes = writeBytes(tinyEncoded(), 0);
  bytes[10] = 2;
  expectRejected(bytes, ErrorCode::Corrupt, "2.2 without a 2.2 feature");
  // 1.0 and 2.0 are read (a 1.0 file is a 2.0 file without motion frames, a 2.0 file a
  // 2.1 file with byte planes only); 1.1 never existed.
  bytes = writeBytes(tinyEncoded(), 0, QCodingChoice::Planes);
  bytes[10] = 0;
  EXPECT_TRUE(readStatus(bytes).ok());
  bytes[8] = 1;
  EXPECT_TRUE(readStatus(bytes).ok());
  bytes[10] = 1;
  expectRejected(bytes, ErrorCode::UnsupportedVersion, "1.1");
  // Range-coded 'SEGM' q values ("Q_Bytes" 5) are defined from 2.1 only.
  bytes = writeBytes(tinyEncoded(), 0, QCodingChoice::Coded);
  EXPECT_TRUE(readStatus(bytes).ok());
  bytes[10] = 0;
  expectRejected(bytes, ErrorCode::Corrupt, "Q_Bytes 5 in a 2.0 file");
  EXPECT_NE(readStatus(bytes).message().find("defined from version 2.1"), std::string::npos) << readStatus(bytes).toString();
  bytes[8] = 1;
  expectRejected(bytes, ErrorCode::Corrupt, "Q_Bytes 5 in a 1.0 file");
}

TEST(FormatCorruption, ReservedBitsAreRejected) {
  const std::vector<uint8_t> good = writeBytes(tinyEncoded(), 0);
  // File header "Reserved".
  std::vector<uint8_t> bytes = good;
  bytes[15] = 0x40;
  expectRejected(bytes, ErrorCode::ReservedBitSet, "file header reserved");
  // Chunk flags bits 1..31, with a valid checksum.
  for (int bit : {1, 7, 31}) {
    bytes = good;
    const size_t topo = chunkOffset(bytes, kChunkTopo);
    storeLE32(bytes.data() + topo + 4, 1u << bit);
    fixChecksum(&bytes, topo);
    expectRejected(bytes, ErrorCode::ReservedBitSet, "chunk flag bit " + std::to_string(bit));
  }
  // 'HEAD' "Header_Flags" and the trailing reserved u16.
  for (size_t field : {size_t(0), size_t(82)}) {
    bytes = good;
    const size_t head = chunkOffset(bytes, kChunkHead);
    bytes[head + kChunkHeaderSize + field] = 2;  // bit 1 (bit 0 is the 2.0 motion flag)
    fixChecksum(&bytes, head);
    expectRejected(bytes, ErrorCode::ReservedBitSet, "HEAD field " + std::to_string(field));
  }
}

TEST(FormatCorruption, HeadAndSeekMustBeStoredRaw) {
  const std::vector<RawChunk> chunks = splitFile(writeBytes(tinyEncoded(), 19));
  const std::vector<uint8_t> all_compressed = joinFile(chunks, true, 19);
  std::vector<ChunkInfo> infos;
  ASSERT_TRUE(listChunks(all_compressed.data(), all_compressed.size(), &infos).ok());
  ASSERT_EQ(infos[0].flags, kChunkFlagZstd);  // 'HEAD' compresses, so the writer's rule matters
  expectRejected(all_compressed, ErrorCode::Corrupt, "compressed HEAD");
  std::vector<uint8_t> raw_head = joinFile(chunks, true, 0);
  // Only 'SEEK' compressed: recompose with the last chunk compressed.
  std::vector<RawChunk> seek_only(chunks.end() - 1, chunks.end());
  const std::vector<uint8_t> compressed_seek = joinFile(seek_only, false, 19);
  std::vector<ChunkInfo> seek_info;
  ASSERT_TRUE(listChunks(compressed_seek.data(), compressed_seek.size(), &seek_info).ok());
  if (seek_info[0].flags == kChunkFlagZstd) {
    const size_t seek = chunkOffset(raw_head, kChunkSeek);
    raw_head.resize(seek);
    raw_head.insert(raw_head.end(), compressed_seek.begin() + kFileHeaderSize, compressed_seek.end() - kFooterSize);
    appendFooter(&raw_head, seek, static_cast<uint32_t>(raw_head.size() - seek));
    expectRejected(raw_head, ErrorCode::Corrupt, "compressed SEEK");
    RandomAccessReader index;
    EXPECT_EQ(index.open(raw_head.data(), raw_head.size()).code(), ErrorCode::Corrupt);
  }
}

TEST(FormatCorruption, UnknownCriticalChunkIsAnError) {
  std::vector<RawChunk> chunks = splitFile(writeBytes(tinyEncoded(), 19));
  ASSERT_EQ(chunks.size(), 10u);
  chunks.insert(chunks.begin() + 5, RawChunk{chunkTypeFromChars('X', 'T', 'R', 'A'), {1, 2, 3}});
  expectRejected(joinFile(chunks), ErrorCode::UnknownCriticalChunk, "XTRA");
}

TEST(FormatCorruption, UnknownSkippableChunkIsSkipped) {
  const Encoded e = tinyEncoded();
  const std::vector<RawChunk> base = splitFile(writeBytes(e, 19));
  // Anywhere after 'HEAD' and before 'SEEK'.
  for (size_t at = 1; at + 1 < base.size(); ++at) {
    std::vector<RawChunk> chunks = base;
    chunks.insert(chunks.begin() + at, RawChunk{chunkTypeFromChars('x', 't', 'R', 'A'), {9, 9, 9, 9}});
    const std::vector<uint8_t> bytes = joinFile(chunks);
    Encoded back;
    const Status s = readEncoded(bytes.data(), bytes.size(), &back);
    ASSERT_TRUE(s.ok()) << "at " << at << ": " << s.toString();
    EXPECT_TRUE(encodedEqual(back, e));
    StreamDecoder d;
    ASSERT_TRUE(d.feed(bytes.data(), bytes.size()).ok());
    ASSERT_TRUE(d.finish().ok());
    EXPECT_TRUE(encodedEqual(d.encoded(), e));
    RandomAccessReader index;
    ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok()) << "at " << at;
    Segment seg;
    ASSERT_TRUE(index.loadSegment(2, &seg).ok());
    FileBytes fb;
    ASSERT_TRUE(measureFile(bytes.data(), bytes.size(), &fb).ok());
    EXPECT_EQ(fb.other, kChunkHeaderSize + 4 + kChunkTrailerSize);
  }
  // Not before 'HEAD'.
  std::vector<RawChunk> chunks = base;
  chunks.insert(chunks.begin(), RawChunk{chunkTypeFromChars('x', 't', 'R', 'A'), {}});
  expectRejected(joinFile(chunks), ErrorCode::Corrupt, "skippable before HEAD");
}

TEST(FormatCorruption, CorrectionChunkIsReservedForLaterVersions) {
  std::vector<RawChunk> chunks = splitFile(writeBytes(tinyEncoded(), 19));
  chunks.insert(chunks.begin() + 6, RawChunk{kChunkCorr, {0}});
  expectRejected(joinFile(chunks), ErrorCode::UnsupportedVersion, "CORR");
}

TEST(FormatCorruption, ChunkOrderIsEnforced) {
  const std::vector<RawChunk> base = splitFile(writeBytes(tinyEncoded(), 19));
  // Swap each adjacent pair of distinct known chunks (SEGM pairs excepted: they differ
  // in time, which is caught as non-contiguous).
  for (size_t i = 0; i + 1 < base.size(); ++i) {
    std::vector<RawChunk> chunks = base;
    std::swap(chunks[i], chunks[i + 1]);
    expectRejected(joinFile(chunks), ErrorCode::Corrupt, "swap " + std::to_string(i));
  }
  // Duplicates.
  for (size_t i = 0; i + 1 < base.size(); ++i) {
    std::vector<RawChunk> chunks = base;
    chunks.insert(chunks.begin() + i + 1, base[i]);
    expectRejected(joinFile(chunks), ErrorCode::Corrupt, "duplicate " + std::to_string(i));
  }
  // A missing segment.
  std::vector<RawChunk> chunks = base;
  chunks.erase(chunks.begin() + 7);
  expectRejected(joinFile(chunks), ErrorCode::Corrupt, "missing segment");
  // No 'SEEK' (the footer then follows the last 'SEGM').
  chunks = base;
  chunks.pop_back();
  expectRejected(joinFile(chunks), ErrorCode::Corrupt, "no SEEK");
}

TEST(FormatCorruption, TrailingBytesAfterTheFooter) {
  for (size_t extra : {1, 7, 24, 100}) {
    std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), 19);
    bytes.insert(bytes.end(), extra, 0);
    expectRejected(bytes, ErrorCode::Corrupt, "trailing " + std::to_string(extra));
  }
  // A second copy of the file appended.
  std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), 19);
  const std::vector<uint8_t> copy = bytes;
  bytes.insert(bytes.end(), copy.begin(), copy.end());
  const Status s = readStatus(bytes);
  EXPECT_EQ(s.code(), ErrorCode::Corrupt);
  EXPECT_NE(s.message().find("trailing bytes after the footer"), std::string::npos) << s.toString();
  std::vector<ChunkInfo> chunks;
  EXPECT_EQ(listChunks(bytes.data(), bytes.size(), &chunks).code(), ErrorCode::Corrupt);
}

TEST(FormatCorruption, CountsAskingForTerabytesAreRefusedWithoutAllocating) {
  const std::vector<uint8_t> good = writeBytes(tinyEncoded(), 0);
  const size_t head = chunkOffset(good, kChunkHead) + kChunkHeaderSize;
  // Header counts (vertex, triangle, curve, segment) at 0xFFFFFFFF: over the limits.
  for (size_t field : {4, 8, 12, 16}) {
    std::vector<uint8_t> bytes = good;
    storeLE32(bytes.data() + head + field, 0xFFFFFFFFu);
    fixChecksum(&bytes, head - kChunkHeaderSize);
    expectRejected(bytes, ErrorCode::LimitExceeded, "HEAD field " + std::to_string(field));
  }
  // Within the limits but far beyond the bytes: 2^25 triangles in a 16-byte 'TOPO'.
  {
    std::vector<uint8_t> bytes = good;
    storeLE32(bytes.data() + head + 8, 1u << 25);
    fixChecksum(&bytes, head - kChunkHeaderSize);
    expectRejected(bytes, ErrorCode::Truncated, "2^25 triangles");
  }
  // A chunk that declares 4 GiB of stored payload, and one that declares 4 GiB raw.
  for (size_t field : {8, 12}) {
    std::vector<uint8_t> bytes = good;
    const size_t topo = chunkOffset(good, kChunkTopo);
    storeLE32(bytes.data() + topo + field, 0xFFFFFFF0u);
    expectRejected(bytes, ErrorCode::LimitExceeded, "chunk size field " + std::to_string(field));
  }
  // A term count of 2^32-1 in a 'SEGM' (varint ff ff ff ff 0f), with a valid checksum.
  {
    std::vector<RawChunk> chunks = splitFile(good);
    RawChunk& segm = chunks[6];
    ASSERT_EQ(segm.type, kChunkSegm);
    std::vector<uint8_t> p(segm.payload.begin(), segm.payload.begin() + 24);
    p.insert(p.end(), {0xff, 0xff, 0xff, 0xff, 0x0f});
    p.insert(p.end(), segm.payload.begin() + 25, segm.payload.end());
    segm.payload = p;
    expectRejected(joinFile(chunks), ErrorCode::LimitExceeded, "term count 2^32-1");
    Limits big;
    big.max_terms_per_curve_axis = 0xFFFFFFFFu;
    EXPECT_EQ(readStatus(joinFile(chunks), big).code(), ErrorCode::Truncated);
  }
  // A zstd frame that claims far more content than the chunk's raw size.
  {
    std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), 19);
    const size_t segm = chunkOffset(bytes, kChunkSegm);
    ASSERT_EQ(loadLE32(bytes.data() + segm + 4), kChunkFlagZstd);
    storeLE32(bytes.data() + segm + 12, loadLE32(bytes.data() + segm + 12) + 1);
    fixChecksum(&bytes, segm);
    expectRejected(bytes, ErrorCode::Corrupt, "raw size mismatch");
  }
  // Total decoded bytes over the limit.
  Limits small;
  small.max_total_decoded_bytes = 200;
  EXPECT_EQ(readStatus(good, small).code(), ErrorCode::LimitExceeded);
  small = Limits();
  small.max_chunk_size = 64;
  EXPECT_EQ(readStatus(good, small).code(), ErrorCode::LimitExceeded);
}

TEST(FormatCorruption, StructurallyInvalidPayloads) {
  const std::vector<RawChunk> base = splitFile(writeBytes(tinyEncoded(), 0, QCodingChoice::Planes));
  auto withPayload = [&](size_t index, std::vector<uint8_t> payload) {
    std::vector<RawChunk> chunks = base;
    chunks[index].payload = std::move(payload);
    return joinFile(chunks, /*fix_seek=*/chunks[index].type != kChunkSeek);
  };
  // 'TOPO' index out of range: the first delta made huge.
  {
    std::vector<uint8_t> p = base[1].payload;
    p[1] = 0x7e;  // zigzag 126 -> +63
    const std::vector<uint8_t> bytes = withPayload(1, p);
    const Status s = readStatus(bytes);
    EXPECT_EQ(s.code(), ErrorCode::Corrupt);
    EXPECT_NE(s.message().find("chunk 'TOPO' at offset "), std::string::npos) << s.toString();
  }
  // 'TOPO' unknown method (2.2 defines 0 and 1; method 1 with a method-0 body is a
  // too-short meshoptimizer stream).
  {
    std::vector<uint8_t> p = base[1].payload;
    p[0] = 2;
    expectRejected(withPayload(1, p), ErrorCode::UnsupportedVersion, "topology method 2");
    p[0] = 1;
    expectRejected(withPayload(1, p), ErrorCode::Truncated, "topology method 1, method-0 body");
  }
  // Payloads with a byte too many or too few.
  for (size_t index : {0, 1, 2, 3, 4, 6, 9}) {
    std::vector<uint8_t> p = base[index].payload;
    p.push_back(0);
    expectRejected(withPayload(index, p), ErrorCode::Corrupt, "extra byte in chunk " + std::to_string(index));
    p = base[index].payload;
    p.pop_back();
    const Status s = readStatus(withPayload(index, p));
    EXPECT_FALSE(s.ok()) << "missing byte in chunk " << index;
  }
  // An overlong varint (0x80 0x00 for 0) in 'CRVS'.
  {
    std::vector<uint8_t> p = base[2].payload;
    p.insert(p.begin() + 3, 0x80);  // chain start 0 -> 0x80 0x00
    const Status s = readStatus(withPayload(2, p));
    EXPECT_EQ(s.code(), ErrorCode::Corrupt) << s.toString();
  }
  // A term basis index out of range: message names chunk, segment and place.
  {
    std::vector<uint8_t> p = base[7].payload;
    const size_t basis0 = 24 + 9;  // after the fixed fields and the 9 term counts (1 byte each)
    p[basis0] = 5;
    const std::vector<uint8_t> bytes = withPayload(7, p);
    const Status s = readStatus(bytes);
    EXPECT_EQ(s.toString(), "Corrupt: chunk 'SEGM' #1 at offset " + std::to_string(chunkOffset(bytes, kChunkSegm, 1)) +
                                ": curve 0 axis x term 0: term basis index 5 >= 2");
  }
  // "Q_Bytes": over 4, and not minimal (a zero high plane).
  {
    std::vector<uint8_t> p = base[7].payload;  // segment 1: 11 terms with q, Q_Bytes 4
    const size_t q_bytes = p.size() - 1 - 4 * 88;
    ASSERT_EQ(p[q_bytes], 4);
    p[q_bytes] = 6;
    const Status s = readStatus(withPayload(7, p));
    EXPECT_EQ(s.code(), ErrorCode::Corrupt);
    EXPECT_NE(s.message().find("Q_Bytes 6"), std::string::npos) << s.toString();
    p[q_bytes] = 5;  // a range-coded stream, in a file that is 2.0 (joinFile: none decodes)
    const Status c = readStatus(withPayload(7, p));
    EXPECT_EQ(c.code(), ErrorCode::Corrupt);
    EXPECT_NE(c.message().find("defined from version 2.1"), std::string::npos) << c.toString();
    const std::vector<RawChunk> minimal = splitFile(writeBytes(fixtures::minimalEncoded(), 0, QCodingChoice::Planes));
    std::vector<RawChunk> chunks = minimal;
    std::vector<uint8_t>& m = chunks[5].payload;
    ASSERT_EQ(chunks[5].type, kChunkSegm);
    ASSERT_EQ(m[m.size() - 25], 1);  // Q_Bytes 1, 24 values
    m[m.size() - 25] = 2;
    m.insert(m.end(), 24, 0);
    const Status t = readStatus(joinFile(chunks));
    EXPECT_EQ(t.code(), ErrorCode::Corrupt);
    EXPECT_NE(t.message().find("not minimal"), std::string::npos) << t.toString();
  }
  // Invalid UTF-8 in 'meta'.
  expectRejected(withPayload(5, {'{', 0xff, '}'}), ErrorCode::Corrupt, "meta utf8");
  // 'DETL' flag 2.
  {
    std::vector<uint8_t> p = base[4].payload;
    p[0] = 2;
    expectRejected(withPayload(4, p), ErrorCode::Corrupt, "DETL flag");
  }
  // 'SEEK' entry that disagrees with the segment.
  {
    std::vector<RawChunk> chunks = base;
    std::vector<uint8_t> bytes = joinFile(chunks);
    const size_t seek = chunkOffset(bytes, kChunkSeek);
    storeLE64(bytes.data() + seek + kChunkHeaderSize + 4 + 16, 17);  // entry 0 offset
    fixChecksum(&bytes, seek);
    const Status s = readStatus(bytes);
    EXPECT_EQ(s.code(), ErrorCode::Corrupt) << s.toString();
    RandomAccessReader index;
    EXPECT_EQ(index.open(bytes.data(), bytes.size()).code(), ErrorCode::Corrupt);
  }
  // Footer pointing elsewhere (with a valid footer checksum).
  {
    std::vector<RawChunk> chunks = base;
    std::vector<uint8_t> bytes = joinFile(chunks);
    const size_t footer = bytes.size() - kFooterSize;
    bytes.resize(footer);
    appendFooter(&bytes, 16, 100);
    expectRejected(bytes, ErrorCode::Corrupt, "footer offset");
  }
}

}  // namespace
}  // namespace pdeanim
