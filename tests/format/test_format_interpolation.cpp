// Format 2.3: Header_Flags bit 3 (frame interpolation, spec §12.13) and the 'CUTS' chunk
// (§8.14): round trips through every reader, and each rule of §3, §4 and §8.14 refused.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "format/bytes.h"
#include "format/pdeanim_format.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using fixtures::interpolationEncoded;
using fixtures::joinFile;
using fixtures::RawChunk;
using fixtures::splitFile;
using fixtures::writeBytes;

Status readStatus(const std::vector<uint8_t>& bytes) {
  Encoded e;
  return readEncoded(bytes.data(), bytes.size(), &e);
}

std::vector<uint8_t> relabel(std::vector<uint8_t> bytes, uint16_t minor) {
  storeLE16(bytes.data() + 10, minor);  // the file header is outside every checksum
  return bytes;
}

size_t indexOf(const std::vector<RawChunk>& chunks, uint32_t type) {
  for (size_t i = 0; i < chunks.size(); ++i)
    if (chunks[i].type == type) return i;
  return chunks.size();
}

TEST(FormatInterpolation, EveryReaderGetsTheFlagAndTheCuts) {
  const Encoded e = interpolationEncoded();
  for (int level : {0, 19}) {
    const std::vector<uint8_t> bytes = writeBytes(e, level);
    EXPECT_EQ(bytes[10], 3u) << "frame interpolation is 2.3";
    Encoded back;
    ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok());
    EXPECT_EQ(back.cuts, e.cuts);
    EXPECT_NE(back.header.flags & kHeaderFlagFrameInterpolation, 0u);
    RandomAccessReader index;
    ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok());
    EXPECT_EQ(index.staticPart().cuts, e.cuts);
    // A stream's static part is ready only once 'CUTS' has arrived (the header announces it).
    const std::vector<ChunkInfo> chunks = [&] {
      std::vector<ChunkInfo> c;
      EXPECT_TRUE(listChunks(bytes.data(), bytes.size(), &c).ok());
      return c;
    }();
    size_t cuts_end = 0;
    for (const ChunkInfo& c : chunks)
      if (c.type == kChunkCuts) cuts_end = static_cast<size_t>(c.offset + c.totalSize());
    ASSERT_GT(cuts_end, 0u);
    StreamDecoder stream;
    ASSERT_TRUE(stream.feed(bytes.data(), cuts_end - 1).ok());
    EXPECT_FALSE(stream.staticReady());
    ASSERT_TRUE(stream.feed(bytes.data() + cuts_end - 1, bytes.size() - (cuts_end - 1)).ok());
    EXPECT_TRUE(stream.staticReady());
    EXPECT_EQ(stream.encoded().cuts, e.cuts);
  }
}

TEST(FormatInterpolation, NoCutsIsAValidList) {
  Encoded e = interpolationEncoded();
  e.cuts.clear();
  const std::vector<uint8_t> bytes = writeBytes(e, 0);
  const std::vector<RawChunk> chunks = splitFile(bytes);
  ASSERT_LT(indexOf(chunks, kChunkCuts), chunks.size()) << "'CUTS' is present whenever bit 3 is";
  EXPECT_EQ(chunks[indexOf(chunks, kChunkCuts)].payload, std::vector<uint8_t>{0});
  Encoded back;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok());
  EXPECT_TRUE(back.cuts.empty());
}

TEST(FormatInterpolation, OlderVersionsCannotHoldIt) {
  const std::vector<uint8_t> bytes = writeBytes(interpolationEncoded(), 0);
  // Bit 3 is reserved before 2.3 (checked at 'HEAD', before 'CUTS' is seen).
  for (uint16_t minor : {0, 1, 2}) {
    const Status s = readStatus(relabel(bytes, minor));
    EXPECT_EQ(s.code(), ErrorCode::ReservedBitSet) << minor << ": " << s.toString();
  }
  // 'CUTS' in a 2.2 file whose header does not set bit 3 either.
  std::vector<RawChunk> chunks = splitFile(bytes);
  storeLE32(chunks[0].payload.data(), loadLE32(chunks[0].payload.data()) & ~kHeaderFlagFrameInterpolation);
  const Status s = readStatus(relabel(joinFile(chunks), 2));
  EXPECT_EQ(s.code(), ErrorCode::Corrupt) << s.toString();
  EXPECT_NE(s.message().find("2.3"), std::string::npos) << s.toString();
}

TEST(FormatInterpolation, AVersion23FileMustSetTheFlag) {
  // 2.2 content labelled 2.3 is Corrupt (the lowest version that defines the content).
  std::vector<uint8_t> bytes = writeBytes(fixtures::tinyEncoded(), 0);
  ASSERT_LT(bytes[10], 3u);
  const Status s = readStatus(relabel(bytes, 3));
  EXPECT_EQ(s.code(), ErrorCode::Corrupt) << s.toString();
  EXPECT_NE(s.message().find("bit 3"), std::string::npos) << s.toString();
}

TEST(FormatInterpolation, TheFlagNeedsItsChunkInPlace) {
  const std::vector<uint8_t> bytes = writeBytes(interpolationEncoded(), 0);
  const std::vector<RawChunk> chunks = splitFile(bytes);
  const size_t at = indexOf(chunks, kChunkCuts);
  ASSERT_LT(at, chunks.size());
  {  // missing: the first segment finds the static part incomplete
    std::vector<RawChunk> c = chunks;
    c.erase(c.begin() + static_cast<long>(at));
    const Status s = readStatus(joinFile(c));
    EXPECT_EQ(s.code(), ErrorCode::Corrupt) << s.toString();
    EXPECT_NE(s.message().find("'CUTS'"), std::string::npos) << s.toString();
  }
  {  // twice
    std::vector<RawChunk> c = chunks;
    c.insert(c.begin() + static_cast<long>(at), chunks[at]);
    EXPECT_EQ(readStatus(joinFile(c)).code(), ErrorCode::Corrupt);
  }
  {  // after 'meta'
    std::vector<RawChunk> c = chunks;
    const size_t meta = indexOf(c, kChunkMeta);
    ASSERT_EQ(meta, at + 1);
    std::swap(c[at], c[meta]);
    EXPECT_EQ(readStatus(joinFile(c)).code(), ErrorCode::Corrupt);
  }
  {  // before 'DETL'
    std::vector<RawChunk> c = chunks;
    const size_t detl = indexOf(c, kChunkDetl);
    RawChunk cuts = c[at];
    c.erase(c.begin() + static_cast<long>(at));
    c.insert(c.begin() + static_cast<long>(detl), cuts);
    EXPECT_EQ(readStatus(joinFile(c)).code(), ErrorCode::Corrupt);
  }
}

TEST(FormatInterpolation, CutPayloadRules) {
  const std::vector<uint8_t> bytes = writeBytes(interpolationEncoded(), 0);
  const std::vector<RawChunk> chunks = splitFile(bytes);
  const size_t at = indexOf(chunks, kChunkCuts);
  ASSERT_LT(at, chunks.size());
  auto with = [&](const std::vector<uint8_t>& payload) {
    std::vector<RawChunk> c = chunks;
    c[at].payload = payload;
    return readStatus(joinFile(c));
  };
  // tinyEncoded has 38 frames: cuts lie after frames 0 .. 36.
  EXPECT_TRUE(with({2, 0, 36}).ok());
  EXPECT_EQ(with({1, 37}).code(), ErrorCode::Corrupt) << "a cut after the last frame";
  EXPECT_EQ(with({2, 4, 0}).code(), ErrorCode::Corrupt) << "a repeated cut";
  EXPECT_EQ(with({38}).code(), ErrorCode::Corrupt) << "more cuts than frame intervals";
  EXPECT_NE(with({2, 4}).code(), ErrorCode::Ok) << "fewer deltas than the count";
  EXPECT_EQ(with({1, 4, 9}).code(), ErrorCode::Corrupt) << "bytes after the last delta";
  EXPECT_EQ(with({}).code(), ErrorCode::Truncated);
}

TEST(FormatInterpolation, TheWriterRefusesCutsItCannotStore) {
  Encoded e = interpolationEncoded();
  std::vector<uint8_t> out;
  e.cuts = {6, 5};
  EXPECT_EQ(writeEncoded(e, WriteOptions(), &out).code(), ErrorCode::InvalidArgument);
  e.cuts = {37};
  EXPECT_EQ(writeEncoded(e, WriteOptions(), &out).code(), ErrorCode::InvalidArgument);
  e = interpolationEncoded();
  e.header.flags &= ~kHeaderFlagFrameInterpolation;
  EXPECT_EQ(writeEncoded(e, WriteOptions(), &out).code(), ErrorCode::InvalidArgument) << "cuts without bit 3";
}

}  // namespace
}  // namespace pdeanim
