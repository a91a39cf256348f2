// 'TOPO' "Topology_Method" 1 (format 2.2, spec §8.2): the triangles coded with
// meshoptimizer's index-buffer codec. Round trips (random and grid meshes, T = 0, 1,
// many), the writer's choice between methods 0 and 1, the version label, and every
// truncation and corruption of a method-1 payload failing cleanly.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/payloads.h"
#include "format/pdeanim_format.h"
#include "format/validate.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using fixtures::meshEncoded;
using fixtures::splitFile;
using fixtures::joinFile;
using fixtures::writeBytes;

Header headerFor(uint32_t vertex_count, size_t index_count) {
  Header h;
  h.vertex_count = vertex_count;
  h.triangle_count = static_cast<uint32_t>(index_count / 3);
  return h;
}

std::vector<uint32_t> randomTriangles(uint32_t vertex_count, size_t triangle_count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<uint32_t> pick(0, vertex_count - 1);
  std::vector<uint32_t> t(3 * triangle_count);
  for (uint32_t& v : t) v = pick(rng);
  return t;
}

// Method-1 payload of `t` (rotated for the codec first); the test fails if the codec
// does not reproduce the rotated triangles.
std::vector<uint8_t> meshoptPayload(std::vector<uint32_t>* t, const std::string& what = "") {
  *t = rotateTrianglesForTopo(*t);
  std::vector<uint8_t> p;
  EXPECT_TRUE(encodeTopoMeshopt(*t, &p)) << what;
  return p;
}

// The n x n grid's triangles in rows with the vertex ids shuffled (as an irregular
// mesh's ids look to method 0), each rotated for the codec.
std::vector<uint32_t> shuffledGrid(uint32_t n, uint32_t seed) {
  std::vector<uint32_t> id(n * n);
  for (uint32_t i = 0; i < id.size(); ++i) id[i] = i;
  std::shuffle(id.begin(), id.end(), std::mt19937(seed));
  std::vector<uint32_t> t = fixtures::gridTriangles(n);
  for (uint32_t& v : t) v = id[v];
  return rotateTrianglesForTopo(t);
}

WriteOptions topoOptions(TopoCoding coding, int zstd_level = 0) {
  WriteOptions o;
  o.zstd_level = zstd_level;
  o.topo_coding = coding;
  // No other 2.2 coding, so that the version is TOPO's alone.
  o.chain_coding = ChainCoding::Deltas;
  o.segr_coding = SegrCoding::Never;
  o.motn_coding = MotionCodingChoice::Varints;
  return o;
}

uint8_t topoMethodOf(const std::vector<uint8_t>& file) {
  for (const fixtures::RawChunk& c : splitFile(file))
    if (c.type == kChunkTopo) return c.payload.empty() ? 0xff : c.payload[0];
  return 0xff;
}

TEST(FormatTopo, Method1RoundTripsRandomGridAndEmptyMeshes) {
  struct Case {
    const char* name;
    uint32_t vertex_count;
    std::vector<uint32_t> triangles;
  };
  std::vector<Case> cases = {
      {"T = 0", 5, {}},
      {"T = 1", 3, {2, 0, 1}},
      {"degenerate among regular", 36, [] {
         std::vector<uint32_t> t = fixtures::gridTriangles(6);
         t.insert(t.end(), {7, 7, 8});  // a repeated corner sharing an edge
         return t;
       }()},
      {"grid 6", 36, fixtures::gridTriangles(6)},
      {"grid 40", 1600, fixtures::gridTriangles(40)},
      {"random 3000 on 500", 500, randomTriangles(500, 3000, 7)},
      {"random 200 on 70000", 70000, randomTriangles(70000, 200, 8)},  // large index deltas
  };
  for (Case& c : cases) {
    std::vector<uint32_t> t = c.triangles;
    const std::vector<uint8_t> payload = meshoptPayload(&t, c.name);
    ASSERT_GE(payload.size(), 2u + t.size() / 3 + kTopoMeshoptTail) << c.name;
    EXPECT_EQ(payload[0], kTopoMethodMeshopt) << c.name;
    EXPECT_EQ(payload[1], kTopoMeshoptHeader) << c.name;
    // The rotation keeps every triangle (its corners in cyclic order).
    ASSERT_EQ(t.size(), c.triangles.size());
    for (size_t i = 0; i < t.size(); i += 3) {
      const uint32_t* a = &c.triangles[i];
      const uint32_t* b = &t[i];
      const bool same = (b[0] == a[0] && b[1] == a[1] && b[2] == a[2]) ||
                        (b[0] == a[1] && b[1] == a[2] && b[2] == a[0]) ||
                        (b[0] == a[2] && b[1] == a[0] && b[2] == a[1]);
      ASSERT_TRUE(same) << c.name << " triangle " << i / 3;
    }
    std::vector<uint32_t> back;
    const Status s = decodeTopo(payload.data(), payload.size(), headerFor(c.vertex_count, t.size()), true, &back);
    ASSERT_TRUE(s.ok()) << c.name << ": " << s.toString();
    EXPECT_EQ(back, t) << c.name;
    // And through the whole file (writer forced to method 1, all three readers).
    const Encoded e = meshEncoded(c.vertex_count, t);
    std::vector<uint8_t> file;
    ASSERT_TRUE(writeEncoded(e, topoOptions(TopoCoding::Meshopt, 19), &file).ok()) << c.name;
    EXPECT_EQ(topoMethodOf(file), kTopoMethodMeshopt) << c.name;
    EXPECT_EQ(file[10], 2) << c.name << ": a file with method 1 is 2.2";
    Encoded read;
    ASSERT_TRUE(readEncoded(file.data(), file.size(), &read).ok()) << c.name;
    EXPECT_TRUE(encodedEqual(read, e)) << c.name;
    RandomAccessReader index;
    ASSERT_TRUE(index.open(file.data(), file.size()).ok()) << c.name;
    EXPECT_EQ(index.staticPart().triangles, t) << c.name;
    StreamDecoder stream;
    for (size_t at = 0; at < file.size(); at += 7)
      ASSERT_TRUE(stream.feed(file.data() + at, std::min<size_t>(7, file.size() - at)).ok()) << c.name;
    ASSERT_TRUE(stream.finish().ok()) << c.name;
    EXPECT_TRUE(encodedEqual(stream.encoded(), e)) << c.name;
  }
}

TEST(FormatTopo, EncoderRefusesTrianglesTheCodecWouldRotate) {
  // meshoptimizer's codec gives (1, 2, 0) back as (0, 1, 2) (it starts a new triangle at
  // the expected next vertex): not exact, so no method-1 payload, and the writer stores
  // method 0 even when asked for method 1.
  const std::vector<uint32_t> t = {1, 2, 0};
  std::vector<uint8_t> p = {0xaa};
  EXPECT_FALSE(encodeTopoMeshopt(t, &p));
  EXPECT_EQ(p, std::vector<uint8_t>{0xaa});
  EXPECT_EQ(rotateTrianglesForTopo(t), (std::vector<uint32_t>{0, 1, 2}));
  std::vector<uint8_t> file;
  ASSERT_TRUE(writeEncoded(meshEncoded(3, t), topoOptions(TopoCoding::Meshopt), &file).ok());
  EXPECT_EQ(topoMethodOf(file), kTopoMethodDelta);
  EXPECT_EQ(file[10], 0);
}

TEST(FormatTopo, DegenerateTrianglesStillRoundTrip) {
  // meshoptimizer's codec need not reproduce triangles with repeated corners (here it
  // does not); the writer then stores method 0 and the file reads back exactly.
  const std::vector<uint32_t> t = rotateTrianglesForTopo({0, 0, 1, 3, 3, 3, 1, 2, 1});
  const Encoded e = meshEncoded(4, t);
  for (TopoCoding coding : {TopoCoding::Auto, TopoCoding::Meshopt}) {
    std::vector<uint8_t> file;
    ASSERT_TRUE(writeEncoded(e, topoOptions(coding), &file).ok());
    std::vector<uint8_t> p;
    EXPECT_EQ(topoMethodOf(file), encodeTopoMeshopt(t, &p) ? kTopoMethodMeshopt : kTopoMethodDelta);
    Encoded back;
    ASSERT_TRUE(readEncoded(file.data(), file.size(), &back).ok());
    EXPECT_TRUE(encodedEqual(back, e));
  }
}

TEST(FormatTopo, WriterKeepsTheSmallerMethod) {
  // One triangle: method 0 is 4 bytes, method 1 at least 19: method 0, version 2.0.
  const Encoded one = meshEncoded(3, {0, 1, 2});
  std::vector<uint8_t> file;
  ASSERT_TRUE(writeEncoded(one, WriteOptions(), &file).ok());
  EXPECT_EQ(topoMethodOf(file), kTopoMethodDelta);
  EXPECT_EQ(file[10], 0);
  // A 40 x 40 grid in rows with shuffled vertex ids: method 1 is smaller (zstd on or off).
  const Encoded e = meshEncoded(1600, shuffledGrid(40, 3));
  for (int level : {0, 19}) {
    std::vector<uint8_t> chosen, delta, meshopt;
    ASSERT_TRUE(writeEncoded(e, topoOptions(TopoCoding::Auto, level), &chosen).ok());
    ASSERT_TRUE(writeEncoded(e, topoOptions(TopoCoding::Delta, level), &delta).ok());
    ASSERT_TRUE(writeEncoded(e, topoOptions(TopoCoding::Meshopt, level), &meshopt).ok());
    EXPECT_EQ(topoMethodOf(chosen), kTopoMethodMeshopt) << level;
    EXPECT_EQ(topoMethodOf(delta), kTopoMethodDelta) << level;
    EXPECT_EQ(chosen, meshopt) << level;
    EXPECT_LT(chosen.size(), delta.size()) << level;
    EXPECT_EQ(chosen[10], 2) << level;
    EXPECT_EQ(delta[10], 0) << level;
    Encoded back;
    ASSERT_TRUE(readEncoded(delta.data(), delta.size(), &back).ok());
    EXPECT_TRUE(encodedEqual(back, e));
  }
}

// The file of `e` with its 'TOPO' payload replaced (the version label recomputed as the
// writer would, checksums and seek table fixed).
std::vector<uint8_t> withTopo(const Encoded& e, const std::vector<uint8_t>& topo) {
  std::vector<uint8_t> file;
  EXPECT_TRUE(writeEncoded(e, topoOptions(TopoCoding::Delta), &file).ok());
  std::vector<fixtures::RawChunk> chunks = splitFile(file);
  for (fixtures::RawChunk& c : chunks)
    if (c.type == kChunkTopo) c.payload = topo;
  return joinFile(chunks);
}

Status readStatus(const std::vector<uint8_t>& file) {
  Encoded e;
  return readEncoded(file.data(), file.size(), &e);
}

TEST(FormatTopo, EveryTruncationIsACleanError) {
  std::vector<uint32_t> t = fixtures::gridTriangles(12);
  const std::vector<uint8_t> payload = meshoptPayload(&t);
  const Header h = headerFor(144, t.size());
  const Encoded e = meshEncoded(144, t);
  ASSERT_TRUE(readStatus(withTopo(e, payload)).ok());
  for (size_t n = 0; n < payload.size(); ++n) {
    std::vector<uint8_t> cut(payload.begin(), payload.begin() + static_cast<long>(n));
    std::vector<uint32_t> back;
    const Status s = decodeTopo(cut.data(), cut.size(), h, true, &back);
    EXPECT_FALSE(s.ok()) << "prefix " << n;
    const Status f = readStatus(withTopo(e, cut));
    EXPECT_FALSE(f.ok()) << "prefix " << n;
    if (n > 0 && n < 2 + t.size() / 3 + kTopoMeshoptTail) {
      EXPECT_EQ(s.code(), ErrorCode::Truncated) << "prefix " << n << ": " << s.toString();
    }
  }
  // A byte more than the stream holds: meshoptimizer's decoder wants its data to end
  // exactly at the codeaux table.
  std::vector<uint8_t> longer = payload;
  longer.insert(longer.end() - kTopoMeshoptTail, 0x00);
  std::vector<uint32_t> back;
  EXPECT_EQ(decodeTopo(longer.data(), longer.size(), h, true, &back).code(), ErrorCode::Corrupt);
  EXPECT_EQ(readStatus(withTopo(e, longer)).code(), ErrorCode::Corrupt);
}

TEST(FormatTopo, EveryCorruptionIsACleanStatus) {
  // Each byte of the payload replaced by a few values: the decoder returns a Status (the
  // file read either fails cleanly or gives valid triangles), never a crash; run under
  // ASan/UBSan by scripts/test.sh.
  std::vector<uint32_t> t = fixtures::gridTriangles(8);
  const std::vector<uint8_t> payload = meshoptPayload(&t);
  const Encoded e = meshEncoded(64, t);
  size_t failures = 0, tries = 0;
  for (size_t i = 0; i < payload.size(); ++i) {
    for (uint8_t x : {uint8_t{0x01}, uint8_t{0x80}, uint8_t{0xff}}) {
      std::vector<uint8_t> bad = payload;
      bad[i] ^= x;
      Encoded back;
      const std::vector<uint8_t> file = withTopo(e, bad);
      const Status s = readEncoded(file.data(), file.size(), &back);
      ++tries;
      if (!s.ok()) {
        ++failures;
        continue;
      }
      ASSERT_EQ(back.triangles.size(), t.size());
      for (uint32_t v : back.triangles) ASSERT_LT(v, 64u);
    }
  }
  EXPECT_GT(failures, tries / 4);  // most corruptions are caught (the rest decode to valid triangles)
}

TEST(FormatTopo, RejectsWhatTheSpecForbids) {
  std::vector<uint32_t> t = fixtures::gridTriangles(6);
  const std::vector<uint8_t> payload = meshoptPayload(&t);
  const Encoded e = meshEncoded(36, t);
  const Header h = headerFor(36, t.size());
  std::vector<uint32_t> back;
  // An index >= vertex_count: the codec decodes it, validation refuses it (Corrupt).
  {
    std::vector<uint32_t> big = t;
    big[7] = 36;
    big = rotateTrianglesForTopo(big);
    std::vector<uint8_t> p;
    ASSERT_TRUE(encodeTopoMeshopt(big, &p));
    ASSERT_TRUE(decodeTopo(p.data(), p.size(), h, true, &back).ok());
    EXPECT_EQ(validateTriangles(h, back).code(), ErrorCode::Corrupt);
    const Status s = readStatus(withTopo(e, p));
    EXPECT_EQ(s.code(), ErrorCode::Corrupt) << s.toString();
    EXPECT_NE(s.message().find(">= vertex_count 36"), std::string::npos) << s.toString();
  }
  // Header byte: only 0xe1 (index codec version 1); 0xe0 (version 0) and others Corrupt.
  for (uint8_t header : {uint8_t{0xe0}, uint8_t{0xe2}, uint8_t{0xd1}, uint8_t{0x00}}) {
    std::vector<uint8_t> p = payload;
    p[1] = header;
    EXPECT_EQ(decodeTopo(p.data(), p.size(), h, true, &back).code(), ErrorCode::Corrupt) << int(header);
  }
  // codeaux: the last two bytes 0, no nibble 0xf.
  for (size_t i : {size_t{0}, size_t{13}, size_t{14}, size_t{15}}) {
    std::vector<uint8_t> p = payload;
    uint8_t& b = p[p.size() - kTopoMeshoptTail + i];
    b = i >= 14 ? 0x01 : 0x0f;
    EXPECT_EQ(decodeTopo(p.data(), p.size(), h, true, &back).code(), ErrorCode::Corrupt) << i;
  }
  // Method 1 is defined from 2.2: Corrupt in a file labelled 2.1, 2.0 or 1.0.
  EXPECT_EQ(decodeTopo(payload.data(), payload.size(), h, false, &back).code(), ErrorCode::Corrupt);
  std::vector<uint8_t> file = withTopo(e, payload);
  ASSERT_EQ(file[10], 2);
  ASSERT_TRUE(readStatus(file).ok());
  for (int minor : {1, 0}) {
    file[10] = static_cast<uint8_t>(minor);
    EXPECT_EQ(readStatus(file).code(), ErrorCode::Corrupt) << minor;
  }
  file[8] = 1;
  EXPECT_EQ(readStatus(file).code(), ErrorCode::Corrupt);
  // Methods 2..255 are not defined.
  std::vector<uint8_t> p = payload;
  p[0] = 2;
  EXPECT_EQ(decodeTopo(p.data(), p.size(), h, true, &back).code(), ErrorCode::UnsupportedVersion);
  EXPECT_EQ(readStatus(withTopo(e, p)).code(), ErrorCode::UnsupportedVersion);
}

TEST(FormatTopo, SizeIsCheckedBeforeAllocating) {
  // A header that announces 2^24 triangles with a 20-byte stream: Truncated, nothing
  // allocated for 50 M indices.
  Header h = headerFor(1000, 0);
  h.triangle_count = 1u << 24;
  std::vector<uint8_t> p(20, 0);
  p[0] = kTopoMethodMeshopt;
  p[1] = kTopoMeshoptHeader;
  std::vector<uint32_t> back;
  EXPECT_EQ(decodeTopo(p.data(), p.size(), h, true, &back).code(), ErrorCode::Truncated);
  EXPECT_TRUE(back.empty());
}

}  // namespace
}  // namespace pdeanim
