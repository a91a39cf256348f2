// The inflate limit (spec §6: a compressed chunk's Raw_Size is at most kMaxInflateRatio
// times its Stored_Size) and skipped skippable chunks (spec §4: an unknown skippable
// chunk is never decompressed), for every reader and the writer.
#include <gtest/gtest.h>
#include <zstd.h>

#include <string>
#include <vector>

#include "format/chunks.h"
#include "tests/test_patch_fixtures.h"

namespace pdeanim {
namespace {

using namespace fixtures;

// Every reader's verdict on one file: readEncoded, RandomAccessReader::open and StreamDecoder
// (fed in one piece).
struct Verdicts {
  Status read, index, stream;
};
Verdicts readAll(const std::vector<uint8_t>& f) {
  Verdicts v;
  Encoded e;
  v.read = readEncoded(f.data(), f.size(), &e);
  RandomAccessReader index;
  v.index = index.open(f.data(), f.size());
  StreamDecoder d;
  v.stream = d.feed(f.data(), f.size());
  if (v.stream.ok()) v.stream = d.finish();
  return v;
}

const uint32_t kXtra = chunkTypeFromChars('x', 't', 'R', 'a');  // an unknown skippable type

// A skippable chunk that claims 2^30 raw bytes (within the ratio: its stored payload is
// 2^30 / kMaxInflateRatio bytes, which are not even a zstd frame): every reader skips it
// without inflating it, so the file reads.
TEST(FormatInflate, AnUnknownSkippableChunkIsNotInflated) {
  const std::vector<uint8_t> base = writeBytes(tinyEncoded(), 19);
  const uint32_t raw = 1u << 30;
  std::vector<uint8_t> stored(raw / kMaxInflateRatio, 0xA5);
  const std::vector<uint8_t> f = insertChunk(base, 5, kXtra, kChunkFlagZstd, raw, stored);
  ASSERT_FALSE(f.empty());
  const Verdicts v = readAll(f);
  EXPECT_TRUE(v.read.ok()) << v.read.toString();
  EXPECT_TRUE(v.index.ok()) << v.index.toString();
  EXPECT_TRUE(v.stream.ok()) << v.stream.toString();
  Encoded a, b;
  ASSERT_TRUE(readEncoded(base.data(), base.size(), &a).ok());
  ASSERT_TRUE(readEncoded(f.data(), f.size(), &b).ok());
  EXPECT_TRUE(encodedEqual(a, b));
}

// A real zstd frame of 4 MiB of zeros (a few hundred bytes stored, far beyond the ratio):
// Corrupt from the chunk header, before anything is allocated, in every reader, whether
// the chunk is skippable, 'meta' or critical.
TEST(FormatInflate, AChunkBeyondTheInflateRatioIsCorrupt) {
  const std::vector<uint8_t> zeros(4u << 20, 0);
  std::vector<uint8_t> frame(ZSTD_compressBound(zeros.size()));
  frame.resize(ZSTD_compress(frame.data(), frame.size(), zeros.data(), zeros.size(), 3));
  ASSERT_GT(zeros.size(), uint64_t{kMaxInflateRatio} * frame.size());
  const std::vector<uint8_t> base = writeBytes(tinyEncoded(), 19);
  for (uint32_t type : {kXtra, kChunkMeta, kChunkCorr}) {
    const std::vector<uint8_t> f = insertChunk(base, 5, type, kChunkFlagZstd, static_cast<uint32_t>(zeros.size()), frame);
    ASSERT_FALSE(f.empty());
    const Verdicts v = readAll(f);
    for (const Status& s : {v.read, v.index, v.stream}) {
      EXPECT_EQ(s.code(), ErrorCode::Corrupt) << chunkTypeName(type) << ": " << s.toString();
      EXPECT_NE(s.message().find("times the stored size"), std::string::npos) << s.toString();
      EXPECT_NE(s.message().find("'" + chunkTypeName(type) + "'"), std::string::npos) << s.toString();
    }
  }
  // Just within the ratio, the same kind of chunk reads (skippable: skipped).
  const std::vector<uint8_t> small(uint64_t{kMaxInflateRatio} * frame.size() - 1, 0);
  std::vector<uint8_t> f2(ZSTD_compressBound(small.size()));
  f2.resize(ZSTD_compress(f2.data(), f2.size(), small.data(), small.size(), 3));
  if (small.size() <= uint64_t{kMaxInflateRatio} * f2.size()) {
    const std::vector<uint8_t> f = insertChunk(base, 5, kXtra, kChunkFlagZstd, static_cast<uint32_t>(small.size()), f2);
    const Verdicts v = readAll(f);
    EXPECT_TRUE(v.read.ok()) << v.read.toString();
  }
}

// A 'meta' chunk claiming more than the metadata limit (within the ratio; its bytes are
// not a zstd frame) is LimitExceeded from its header, before it is inflated.
TEST(FormatInflate, OversizedMetadataIsRefusedBeforeInflating) {
  Encoded no_meta = tinyEncoded();
  no_meta.metadata_json.clear();
  const uint32_t raw = Limits().max_metadata_bytes + 1;
  const std::vector<uint8_t> f = insertChunk(writeBytes(no_meta, 19), 5, kChunkMeta, kChunkFlagZstd, raw,
                                             std::vector<uint8_t>(raw / kMaxInflateRatio + 1, 0xA5));
  ASSERT_FALSE(f.empty());
  const Verdicts v = readAll(f);
  for (const Status& s : {v.read, v.index, v.stream}) {
    EXPECT_EQ(s.code(), ErrorCode::LimitExceeded) << s.toString();
    EXPECT_NE(s.message().find("metadata of"), std::string::npos) << s.toString();
  }
}

// The writer never writes a chunk beyond the ratio: metadata that zstd shrinks ~10^4
// times is stored raw (or within the ratio), so the file reads back.
TEST(FormatInflate, TheWriterStaysWithinTheRatio) {
  Encoded e = tinyEncoded();
  e.metadata_json = "{\"pad\":\"" + std::string(1000000, 'a') + "\"}";
  std::vector<uint8_t> f;
  WriteOptions o;
  o.zstd_level = 19;
  ASSERT_TRUE(writeEncoded(e, o, &f).ok());
  std::vector<ChunkInfo> chunks;
  ASSERT_TRUE(listChunks(f.data(), f.size(), &chunks).ok());
  for (const ChunkInfo& c : chunks) {
    if (c.flags & kChunkFlagZstd) {
      EXPECT_LE(c.raw_size, uint64_t{kMaxInflateRatio} * c.stored_size) << chunkTypeName(c.type);
    }
  }
  Encoded back;
  const Status s = readEncoded(f.data(), f.size(), &back);
  ASSERT_TRUE(s.ok()) << s.toString();
  EXPECT_EQ(back.metadata_json, e.metadata_json);
}

}  // namespace
}  // namespace pdeanim
