// Golden bytes: the bitstream pinned as a byte array (meshoptimizer's kVertexDataV1
// style) and as files per version in tests/data/v1.0/, v2.0/, v2.1/, v2.2/ and v2.3/. A 2.3 decoder
// reads the 1.0, 2.0 and 2.1 files unchanged (spec "Versions"); the writer's bytes are
// pinned against the 2.1 files (content without 2.2 features) and the 2.2 ones.
//
// If one of these fails, the bytes the writer produces changed: that is a format change
// and needs a new version (spec "Versions"), not an updated array. The files were
// written by DISABLED_RegenerateGoldenFiles (run with --gtest_also_run_disabled_tests).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "format/payloads.h"
#include "format/pdeanim_format.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using fixtures::minimalEncoded;
using fixtures::tinyEncoded;
using fixtures::writeBytes;

// minimalEncoded() written with zstd_level 0 (every chunk raw, so the bytes do not depend
// on the zstd version). The same bytes are annotated in spec/pdeanim-format.md, "Worked example".
const uint8_t kMinimalV1[] = {
    // file header: magic, version 1.0, reserved
    0x89, 0x50, 0x44, 0x41, 0x0d, 0x0a, 0x1a, 0x0a, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    // 'HEAD' chunk header: type, flags, stored size 84, raw size 84
    0x48, 0x45, 0x41, 0x44, 0x00, 0x00, 0x00, 0x00, 0x54, 0x00, 0x00, 0x00, 0x54, 0x00, 0x00, 0x00,
    // 'HEAD' payload: flags 0, counts: vertices 3, triangles 1, curves 1, segments 1, frames 2;
    //   fps 1.0, t_start 0.0, t_end 1.0, bbox (0,0,0)..(1,1,0), errors 0, u_bits 8, param 0, reserved
    0x00, 0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00,
    0x01, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf0, 0x3f,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf0, 0x3f,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0x3f,
    0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x08, 0x00, 0x00, 0x00,
    // checksum (XXH32)
    0x33, 0x46, 0x42, 0xf5,
    // 'TOPO' chunk header: type, flags, stored size 4, raw size 4
    0x54, 0x4f, 0x50, 0x4f, 0x00, 0x00, 0x00, 0x00, 0x04, 0x00, 0x00, 0x00, 0x04, 0x00, 0x00, 0x00,
    // 'TOPO' payload: method 0; a - 0 = 0, b - a = +1, c - a = +2
    0x00, 0x00, 0x02, 0x04,
    // checksum (XXH32)
    0xd0, 0x11, 0x21, 0x8c,
    // 'CRVS' chunk header: type, flags, stored size 10, raw size 10
    0x43, 0x52, 0x56, 0x53, 0x00, 0x00, 0x00, 0x00, 0x0a, 0x00, 0x00, 0x00, 0x0a, 0x00, 0x00, 0x00,
    // 'CRVS' payload: length 3; start 0; steps +1 +1; basis counts 1 1 1; kinds Poly Poly Poly
    0x03, 0x00, 0x02, 0x02, 0x01, 0x01, 0x01, 0x00, 0x00, 0x00,
    // checksum (XXH32)
    0x4e, 0x42, 0x29, 0x40,
    // 'PARM' chunk header: type, flags, stored size 6, raw size 6
    0x50, 0x41, 0x52, 0x4d, 0x00, 0x00, 0x00, 0x00, 0x06, 0x00, 0x00, 0x00, 0x06, 0x00, 0x00, 0x00,
    // 'PARM' payload: kind Chord; u deltas 0, +128, +127
    0x00, 0x00, 0x80, 0x02, 0xfe, 0x01,
    // checksum (XXH32)
    0x65, 0x36, 0x2e, 0xdf,
    // 'DETL' chunk header: type, flags, stored size 1, raw size 1
    0x44, 0x45, 0x54, 0x4c, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00,
    // 'DETL' payload: no offsets
    0x00,
    // checksum (XXH32)
    0xae, 0x0b, 0xd3, 0x53,
    // 'SEGM' chunk header: type, flags, stored size 61, raw size 61
    0x53, 0x45, 0x47, 0x4d, 0x00, 0x00, 0x00, 0x00, 0x3d, 0x00, 0x00, 0x00, 0x3d, 0x00, 0x00, 0x00,
    // 'SEGM' payload: t0 0.0, t1 1.0, frames 0..1; term counts 1 1 1; basis 0 0 0; time Poly01 x3;
    //   step_exp -1 0 0; Q_Bytes 1; one plane of zigzag(q), coefficient-major (q[j] of x, y, z
    //   for j = 0..7): x q = 0 2 0 0 1 0 0 0, y q = 0 0 1 0 0 0 0 0, z q = 0
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf0, 0x3f,
    0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x01, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0xff, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x04, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x00,
    0x00, 0x02, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    // checksum (XXH32)
    0x4b, 0xe9, 0xfb, 0x4e,
    // 'SEEK' chunk header: type, flags, stored size 32, raw size 32
    0x53, 0x45, 0x45, 0x4b, 0x00, 0x00, 0x00, 0x00, 0x20, 0x00, 0x00, 0x00, 0x20, 0x00, 0x00, 0x00,
    // 'SEEK' payload: 1 entry: t0 0.0, t1 1.0, offset, size
    0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0xf0, 0x3f, 0xdd, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x51, 0x00, 0x00, 0x00,
    // checksum (XXH32)
    0x74, 0x69, 0xb3, 0xed,
    // footer: 'SEEK' chunk offset 302, size 52, footer checksum, footer magic
    0x2e, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x34, 0x00, 0x00, 0x00, 0x67, 0xbe, 0xd2, 0x39,
    0x89, 0x50, 0x44, 0x41, 0x45, 0x4e, 0x44, 0x0a,
};

std::string dataPath(const std::string& name, const char* version = "v1.0") {
  return std::string(PDEANIM_TEST_DATA_DIR) + "/" + version + "/" + name;
}
std::string dataPath2(const std::string& name) { return dataPath(name, "v2.0"); }
std::string dataPath21(const std::string& name) { return dataPath(name, "v2.1"); }
std::string dataPath22(const std::string& name) { return dataPath(name, "v2.2"); }
std::string dataPath23(const std::string& name) { return dataPath(name, "v2.3"); }

std::vector<uint8_t> readOrEmpty(const std::string& path) {
  std::vector<uint8_t> bytes;
  if (!readFile(path, &bytes).ok()) bytes.clear();
  return bytes;
}

TEST(FormatGolden, MinimalV1BytesStillDecode) {
  Encoded back;
  ASSERT_TRUE(readEncoded(kMinimalV1, sizeof(kMinimalV1), &back).ok());
  EXPECT_TRUE(encodedEqual(back, minimalEncoded()));
}

TEST(FormatGolden, MinimalBytesArePinned) {
  // With byte planes only, the writer writes version 2.0 (the lowest that defines what
  // the file holds): the 1.0 file with Version_Major 2 (the file header is outside every
  // checksum), equal to the 2.0 golden file.
  std::vector<uint8_t> expected(kMinimalV1, kMinimalV1 + sizeof(kMinimalV1));
  expected[8] = 0x02;
  const std::vector<uint8_t> bytes = writeBytes(minimalEncoded(), 0, QCodingChoice::Planes);
  ASSERT_EQ(bytes.size(), expected.size());
  for (size_t i = 0; i < bytes.size(); ++i) ASSERT_EQ(bytes[i], expected[i]) << "byte " << i;
  EXPECT_EQ(readOrEmpty(dataPath2("minimal.pdeanim")), expected);
  // The writer's own choice: 'SEGM' range coded (smaller than one byte plane here).
  const std::vector<uint8_t> chosen = writeBytes(minimalEncoded(), 0);
  EXPECT_LT(chosen.size(), bytes.size());
  EXPECT_EQ(readOrEmpty(dataPath21("minimal.pdeanim")), chosen);
  Encoded back;
  ASSERT_TRUE(readEncoded(chosen.data(), chosen.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, minimalEncoded()));
}

TEST(FormatGolden, OlderVersionFilesStillDecode) {
  // Every 2.0 golden file reads back to its fixture with the 2.1 decoder.
  const struct {
    const char* name;
    Encoded expected;
  } files[] = {{"minimal.pdeanim", minimalEncoded()},         {"tiny-raw.pdeanim", tinyEncoded()},
               {"tiny.pdeanim", tinyEncoded()},               {"grid-raw.pdeanim", fixtures::gridEncoded()},
               {"motion-raw.pdeanim", fixtures::motionEncoded()}, {"motion.pdeanim", fixtures::motionEncoded()}};
  for (const auto& f : files) {
    const std::vector<uint8_t> golden = readOrEmpty(dataPath2(f.name));
    ASSERT_FALSE(golden.empty()) << f.name;
    ASSERT_EQ(golden[10], 0) << f.name << " is a 2.0 file";
    Encoded back;
    const Status s = readEncoded(golden.data(), golden.size(), &back);
    ASSERT_TRUE(s.ok()) << f.name << ": " << s.toString();
    EXPECT_TRUE(encodedEqual(back, f.expected)) << f.name;
  }
}

TEST(FormatGolden, CodedSegmentFileIsPinned) {
  // tinyEncoded() with every 'SEGM' range coded, chunks raw: pins the 2.1 coder's bytes.
  const std::vector<uint8_t> golden = readOrEmpty(dataPath21("tiny-coded-raw.pdeanim"));
  ASSERT_FALSE(golden.empty()) << dataPath21("tiny-coded-raw.pdeanim");
  EXPECT_EQ(writeBytes(tinyEncoded(), 0, QCodingChoice::Coded), golden);
  std::vector<ChunkInfo> chunks;
  ASSERT_TRUE(listChunks(golden.data(), golden.size(), &chunks).ok());
  const Encoded tiny = tinyEncoded();
  size_t segment = 0;
  for (const ChunkInfo& c : chunks) {
    if (c.type != kChunkSegm) continue;
    ASSERT_LT(segment, tiny.segments.size());
    std::vector<uint8_t> coded;  // the 'SEGM' payload with "Q_Bytes" 5 and a "Q_Stream"
    encodeSegment(tiny.segments[segment++], QCoding::Coded, &coded);
    ASSERT_EQ(c.flags, 0u);
    const uint8_t* payload = golden.data() + c.offset + kChunkHeaderSize;
    EXPECT_EQ(std::vector<uint8_t>(payload, payload + c.raw_size), coded);
  }
  EXPECT_GT(segment, 0u);
  Encoded back;
  ASSERT_TRUE(readEncoded(golden.data(), golden.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, tinyEncoded()));
}

TEST(FormatGolden, TinyRawFileIsPinned) {
  // Every feature (both param kinds, all kinds, K and M fields, metadata), chunks raw.
  // The 1.0 file still reads back to the same content; the 2.0 writer's bytes are pinned.
  const std::vector<uint8_t> golden1 = readOrEmpty(dataPath("tiny-raw.pdeanim"));
  ASSERT_FALSE(golden1.empty()) << dataPath("tiny-raw.pdeanim");
  Encoded back;
  ASSERT_TRUE(readEncoded(golden1.data(), golden1.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, tinyEncoded()));
  const std::vector<uint8_t> golden2 = readOrEmpty(dataPath21("tiny-raw.pdeanim"));
  ASSERT_FALSE(golden2.empty()) << dataPath21("tiny-raw.pdeanim");
  EXPECT_EQ(writeBytes(tinyEncoded(), 0), golden2);
}

TEST(FormatGolden, GridRawFileIsPinned) {
  const std::vector<uint8_t> golden = readOrEmpty(dataPath21("grid-raw.pdeanim"));
  ASSERT_FALSE(golden.empty()) << dataPath21("grid-raw.pdeanim");
  EXPECT_EQ(writeBytes(fixtures::gridEncoded(), 0), golden);
  Encoded back;
  ASSERT_TRUE(readEncoded(golden.data(), golden.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, fixtures::gridEncoded()));
}

TEST(FormatGolden, MotionRawFileIsPinned) {
  // Motion frames: 'PART' and 'MOTN' after 'DETL', the header's motion flag.
  const std::vector<uint8_t> golden = readOrEmpty(dataPath21("motion-raw.pdeanim"));
  ASSERT_FALSE(golden.empty()) << dataPath21("motion-raw.pdeanim");
  EXPECT_EQ(writeBytes(fixtures::motionEncoded(), 0), golden);
  Encoded back;
  ASSERT_TRUE(readEncoded(golden.data(), golden.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, fixtures::motionEncoded()));
  std::vector<ChunkInfo> chunks;
  ASSERT_TRUE(listChunks(golden.data(), golden.size(), &chunks).ok());
  ASSERT_GE(chunks.size(), 7u);
  EXPECT_EQ(chunks[5].type, kChunkPart);
  EXPECT_EQ(chunks[6].type, kChunkMotn);
}

TEST(FormatGolden, NeighbourChainsFileIsPinned) {
  // 2.2: 'CRVS' chain steps as neighbour ranks (header flag bit 1), chunks raw.
  const std::vector<uint8_t> golden = readOrEmpty(dataPath22("chains-raw.pdeanim"));
  ASSERT_FALSE(golden.empty()) << dataPath22("chains-raw.pdeanim");
  EXPECT_EQ(writeBytes(tinyEncoded(), 0, QCodingChoice::Auto, ChainCoding::Neighbours), golden);
  ASSERT_GE(golden.size(), 40u);
  EXPECT_EQ(golden[10], 2);  // version 2.2
  EXPECT_EQ(loadLE32(golden.data() + 16 + kChunkHeaderSize) & kHeaderFlagNeighbourChains, kHeaderFlagNeighbourChains);
  Encoded back;
  ASSERT_TRUE(readEncoded(golden.data(), golden.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, tinyEncoded()));
}

std::vector<uint8_t> chainOrderPartsBytes() {
  WriteOptions o;
  o.zstd_level = 0;
  o.part_order = PartOrder::Chains;
  o.rans_coding = RansCoding::Never;  // the 2.2 file
  std::vector<uint8_t> bytes;
  if (!writeEncoded(fixtures::motionEncoded(), o, &bytes).ok()) bytes.clear();
  return bytes;
}

TEST(FormatGolden, ChainOrderPartsFileIsPinned) {
  // 2.2: 'PART' with "Vertex_Parts" in chain order (header flag bit 2), chunks raw.
  const std::vector<uint8_t> golden = readOrEmpty(dataPath22("parts-raw.pdeanim"));
  ASSERT_FALSE(golden.empty()) << dataPath22("parts-raw.pdeanim");
  EXPECT_EQ(chainOrderPartsBytes(), golden);
  ASSERT_GE(golden.size(), 40u);
  EXPECT_EQ(golden[10], 2);
  EXPECT_EQ(loadLE32(golden.data() + 16 + kChunkHeaderSize) & kHeaderFlagChainOrderParts, kHeaderFlagChainOrderParts);
  Encoded back;
  ASSERT_TRUE(readEncoded(golden.data(), golden.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, fixtures::motionEncoded()));
}

TEST(FormatGolden, CutsRawFileIsPinned) {
  // 2.2: a Hermite chain with knots with a jump (HermiteJump terms), chunks raw.
  const std::vector<uint8_t> golden = readOrEmpty(dataPath22("cuts-raw.pdeanim"));
  ASSERT_FALSE(golden.empty()) << dataPath22("cuts-raw.pdeanim");
  ASSERT_EQ(golden[10], 2) << "a file with HermiteJump terms is version 2.2";
  EXPECT_EQ(writeBytes(fixtures::cutsEncoded(), 0), golden);
  Encoded back;
  ASSERT_TRUE(readEncoded(golden.data(), golden.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, fixtures::cutsEncoded()));
}

TEST(FormatGolden, V21FilesStillDecodeAndKeepTheirVersion) {
  // The 2.2 writer labels files without HermiteJump terms as before (2.1 or 2.0), so it
  // still produces the 2.1 golden files byte for byte (checked above), and every 2.1
  // golden file reads back with the 2.2 decoder.
  const struct {
    const char* name;
    Encoded expected;
  } files[] = {{"minimal.pdeanim", minimalEncoded()}, {"tiny-raw.pdeanim", tinyEncoded()},
               {"tiny-coded-raw.pdeanim", tinyEncoded()}, {"grid-raw.pdeanim", fixtures::gridEncoded()},
               {"motion-raw.pdeanim", fixtures::motionEncoded()}};
  for (const auto& f : files) {
    const std::vector<uint8_t> golden = readOrEmpty(dataPath21(f.name));
    ASSERT_FALSE(golden.empty()) << f.name;
    EXPECT_LE(golden[10], 1) << f.name;
    Encoded back;
    const Status s = readEncoded(golden.data(), golden.size(), &back);
    ASSERT_TRUE(s.ok()) << f.name << ": " << s.toString();
    EXPECT_TRUE(encodedEqual(back, f.expected)) << f.name;
  }
}

TEST(FormatGolden, CompressedFilesReadBack) {
  // Written at level 19: their zstd bytes may differ with another zstd version, so only
  // the decoded content is compared, which must never change.
  const struct {
    std::string path;
    Encoded expected;
  } files[] = {{dataPath("tiny.pdeanim"), tinyEncoded()},
               {dataPath2("tiny.pdeanim"), tinyEncoded()},
               {dataPath2("motion.pdeanim"), fixtures::motionEncoded()},
               {dataPath21("tiny.pdeanim"), tinyEncoded()},
               {dataPath21("motion.pdeanim"), fixtures::motionEncoded()}};
  for (const auto& f : files) {
    const std::vector<uint8_t> golden = readOrEmpty(f.path);
    ASSERT_FALSE(golden.empty()) << f.path;
    std::vector<ChunkInfo> chunks;
    ASSERT_TRUE(listChunks(golden.data(), golden.size(), &chunks).ok()) << f.path;
    bool any_compressed = false;
    for (const ChunkInfo& c : chunks) any_compressed |= (c.flags & kChunkFlagZstd) != 0;
    EXPECT_TRUE(any_compressed) << f.path;
    Encoded back;
    const Status s = readEncoded(golden.data(), golden.size(), &back);
    ASSERT_TRUE(s.ok()) << f.path << ": " << s.toString();
    EXPECT_TRUE(encodedEqual(back, f.expected)) << f.path;
  }
}

TEST(FormatGolden, TopoMeshoptFileIsPinned) {
  // 2.2: 'TOPO' "Topology_Method" 1 (meshoptimizer's index codec), chunks raw. The
  // writer's bytes depend on meshoptimizer's encoder (0.18 wrote this file); the decoded
  // content must never change.
  const std::vector<uint8_t> golden = readOrEmpty(dataPath22("topo-raw.pdeanim"));
  ASSERT_FALSE(golden.empty()) << dataPath22("topo-raw.pdeanim");
  EXPECT_EQ(golden[8], 2);
  EXPECT_EQ(golden[10], 2);
  Encoded back;
  const Status s = readEncoded(golden.data(), golden.size(), &back);
  ASSERT_TRUE(s.ok()) << s.toString();
  EXPECT_TRUE(encodedEqual(back, fixtures::topoEncoded()));
  std::vector<ChunkInfo> chunks;
  ASSERT_TRUE(listChunks(golden.data(), golden.size(), &chunks).ok());
  ASSERT_GE(chunks.size(), 2u);
  ASSERT_EQ(chunks[1].type, kChunkTopo);
  EXPECT_EQ(golden[chunks[1].offset + kChunkHeaderSize], kTopoMethodMeshopt);
  EXPECT_EQ(golden[chunks[1].offset + kChunkHeaderSize + 1], kTopoMeshoptHeader);
  EXPECT_EQ(writeBytes(fixtures::topoEncoded(), 0), golden);
}

TEST(FormatGolden, Version21FilesStillDecode) {
  // Every 2.1 golden file reads back to its fixture with the 2.2 decoder, and the 2.2
  // writer still writes the same bytes for them (none of them gains from method 1).
  const struct {
    const char* name;
    Encoded expected;
    int level;
  } files[] = {{"minimal.pdeanim", minimalEncoded(), 0},          {"tiny-raw.pdeanim", tinyEncoded(), 0},
               {"grid-raw.pdeanim", fixtures::gridEncoded(), 0},   {"motion-raw.pdeanim", fixtures::motionEncoded(), 0},
               {"tiny.pdeanim", tinyEncoded(), -1},                {"motion.pdeanim", fixtures::motionEncoded(), -1},
               {"tiny-coded-raw.pdeanim", tinyEncoded(), -1}};
  for (const auto& f : files) {
    const std::vector<uint8_t> golden = readOrEmpty(dataPath21(f.name));
    ASSERT_FALSE(golden.empty()) << f.name;
    Encoded back;
    const Status s = readEncoded(golden.data(), golden.size(), &back);
    ASSERT_TRUE(s.ok()) << f.name << ": " << s.toString();
    EXPECT_TRUE(encodedEqual(back, f.expected)) << f.name;
    if (f.level >= 0) {
      EXPECT_EQ(writeBytes(f.expected, f.level), golden) << f.name;
    }
  }
}

TEST(FormatGolden, ValueRawFileIsPinned) {
  // (2.2) Value-only chains (time kinds 8-10) next to a Hermite chain, chunks raw.
  const std::vector<uint8_t> golden = readOrEmpty(dataPath22("value-raw.pdeanim"));
  ASSERT_FALSE(golden.empty()) << dataPath22("value-raw.pdeanim");
  EXPECT_EQ(golden[10], 2u);
  EXPECT_EQ(writeBytes(fixtures::valueEncoded(), 0), golden);
  Encoded back;
  ASSERT_TRUE(readEncoded(golden.data(), golden.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, fixtures::valueEncoded()));
}

TEST(FormatGolden, InterpolationRawFileIsPinned) {
  // (2.3) Header_Flags bit 3 and 'CUTS', chunks raw; the rest is the 2.1 tinyEncoded.
  const std::vector<uint8_t> golden = readOrEmpty(dataPath23("interpolation-raw.pdeanim"));
  ASSERT_FALSE(golden.empty()) << dataPath23("interpolation-raw.pdeanim");
  EXPECT_EQ(golden[10], 3u);
  EXPECT_EQ(writeBytes(fixtures::interpolationEncoded(), 0), golden);
  Encoded back;
  ASSERT_TRUE(readEncoded(golden.data(), golden.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, fixtures::interpolationEncoded()));
  EXPECT_EQ(back.cuts, (std::vector<uint32_t>{5, 6, 20}));
  EXPECT_NE(back.header.flags & kHeaderFlagFrameInterpolation, 0u);
}

void writeOut(const std::string& path, const std::vector<uint8_t>& bytes) {
  ASSERT_TRUE(fixtures::writeFileForTest(path, bytes)) << path;
}

TEST(FormatGolden, DISABLED_RegenerateGoldenFiles) {
  // Writes the 2.2 and 2.3 files; tests/data/v1.0/, v2.0/ and v2.1/ stay as those
  // versions wrote them (the 2.1 files' bytes are still pinned above).
  writeOut(dataPath22("cuts-raw.pdeanim"), writeBytes(fixtures::cutsEncoded(), 0));
  writeOut(dataPath22("chains-raw.pdeanim"), writeBytes(tinyEncoded(), 0, QCodingChoice::Auto, ChainCoding::Neighbours));
  writeOut(dataPath22("parts-raw.pdeanim"), chainOrderPartsBytes());
  // Writes the current version's files only; tests/data/v1.0/, v2.0/ and v2.1/ stay as
  // those versions wrote them (the 2.1 ones are still what the writer writes for their
  // fixtures: Version21FilesStillDecode).
  writeOut(dataPath22("topo-raw.pdeanim"), writeBytes(fixtures::topoEncoded(), 0));
  writeOut(dataPath22("value-raw.pdeanim"), writeBytes(fixtures::valueEncoded(), 0));
  writeOut(dataPath23("interpolation-raw.pdeanim"), writeBytes(fixtures::interpolationEncoded(), 0));
  const std::vector<uint8_t> m = writeBytes(minimalEncoded(), 0);
  for (size_t i = 0; i < m.size(); ++i) std::printf("0x%02x,%s", m[i], i % 16 == 15 ? "\n" : " ");
  std::printf("\n");
}

}  // namespace
}  // namespace pdeanim
