// tools/io: OBJ, PC2, loadAnimation and curve-list files. Every input is made here, in a
// per-test temporary directory, so the tests need no data files.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "tools/io/animation_io.h"

namespace pdeanim::io {
namespace {

std::string tempPath(const std::string& name) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return ::testing::TempDir() + "pdeanim_io_" + info->name() + "_" + name;
}

void writeBytes(const std::string& path, const std::string& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr) << path;
  ASSERT_EQ(std::fwrite(bytes.data(), 1, bytes.size(), f), bytes.size());
  ASSERT_EQ(std::fclose(f), 0);
}

std::string readBytes(const std::string& path) {
  std::string out;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return out;
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof(buffer), f)) > 0) out.append(buffer, n);
  std::fclose(f);
  return out;
}

void expectError(const Status& status, ErrorCode code, const std::vector<std::string>& fragments) {
  EXPECT_FALSE(status.ok());
  EXPECT_EQ(status.code(), code) << status.toString();
  for (const std::string& fragment : fragments)
    EXPECT_NE(status.message().find(fragment), std::string::npos)
        << "message '" << status.message() << "' lacks '" << fragment << "'";
}

Status readObjText(const std::string& text, ObjMesh* mesh, std::string* path_out = nullptr) {
  const std::string path = tempPath("mesh.obj");
  writeBytes(path, text);
  if (path_out) *path_out = path;
  return readObj(path, mesh);
}

void expectObjError(const std::string& text, int line, const std::string& fragment) {
  ObjMesh mesh;
  std::string path;
  const Status status = readObjText(text, &mesh, &path);
  expectError(status, ErrorCode::BadInput, {path + ":" + std::to_string(line) + ":", fragment});
}

// ---- OBJ ----------------------------------------------------------------------------

TEST(ObjTest, RoundTripIsExact) {
  // Values chosen to need all 9 significant digits, plus extremes of float32.
  const std::vector<float> positions = {0.1f, -1.0f / 3.0f, 123456.789f, std::numeric_limits<float>::min(),
                                        std::numeric_limits<float>::max(), -std::numeric_limits<float>::denorm_min(),
                                        1e-7f, 0.0f, -0.0f, 2.7182817f, 3.14159274f, 1e30f};
  const std::vector<uint32_t> triangles = {0, 1, 2, 1, 3, 2};
  const std::string path = tempPath("rt.obj");
  ASSERT_TRUE(writeObj(path, positions.data(), 4, triangles).ok());
  ObjMesh mesh;
  const Status status = readObj(path, &mesh);
  ASSERT_TRUE(status.ok()) << status.toString();
  ASSERT_EQ(mesh.positions.size(), positions.size());
  for (size_t i = 0; i < positions.size(); ++i)
    EXPECT_EQ(std::memcmp(&mesh.positions[i], &positions[i], 4), 0) << i << ": " << mesh.positions[i];
  EXPECT_EQ(mesh.triangles, triangles);
}

TEST(ObjTest, QuadsAndPolygonsAreFanned) {
  ObjMesh mesh;
  ASSERT_TRUE(readObjText("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 2 0\nf 1 2 3 4\nf 4 3 5\n"
                          "f 1 2 3 4 5\n",
                          &mesh)
                  .ok());
  const std::vector<uint32_t> expected = {0, 1, 2, 0, 2, 3, 3, 2, 4, 0, 1, 2, 0, 2, 3, 0, 3, 4};
  EXPECT_EQ(mesh.triangles, expected);
}

TEST(ObjTest, IndexFormsAndIgnoredLines) {
  ObjMesh mesh;
  const std::string text =
      "# comment\r\nmtllib a.mtl\r\no thing\r\ng group\r\ns 1\r\nusemtl m\r\n"
      "v 0 0 0 1\r\nv 1 0 0\r\nv\t1 1 0\r\nv 0 1 0 # trailing comment\r\n"
      "vt 0 0\r\nvt 1 0\r\nvn 0 0 1\r\nvp 0.5\r\n"
      "f 1/1 2/2 3/1\r\nf 1//1 3//1 4//1\r\nf 1/1/1 2/2/1 3/1/1\r\nf 2 3 4 # comment\r\n\r\n";
  const Status status = readObjText(text, &mesh);
  ASSERT_TRUE(status.ok()) << status.toString();
  EXPECT_EQ(mesh.positions.size(), 12u);
  EXPECT_EQ(mesh.positions[6], 1.0f);  // "v\t1 1 0": tab separator
  const std::vector<uint32_t> expected = {0, 1, 2, 0, 2, 3, 0, 1, 2, 1, 2, 3};
  EXPECT_EQ(mesh.triangles, expected);
}

TEST(ObjTest, NegativeIndicesAreRelativeToVerticesSoFar) {
  ObjMesh mesh;
  const Status status = readObjText("v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3 -2 -1\nv 0 1 0\nf -4/-1 -2 -1//-1\n", &mesh);
  ASSERT_TRUE(status.ok()) << status.toString();
  const std::vector<uint32_t> expected = {0, 1, 2, 0, 2, 3};
  EXPECT_EQ(mesh.triangles, expected);
}

TEST(ObjTest, ForwardReferenceIsResolvedAtEnd) {
  ObjMesh mesh;
  ASSERT_TRUE(readObjText("v 0 0 0\nf 1 2 3\nv 1 0 0\nv 0 1 0\n", &mesh).ok());
  EXPECT_EQ(mesh.triangles, (std::vector<uint32_t>{0, 1, 2}));
}

TEST(ObjTest, ScientificNotationAndPlusSign) {
  ObjMesh mesh;
  ASSERT_TRUE(readObjText("v 1e-3 +2.5 -3E+2\nv 1e-45 0 0\n", &mesh).ok());
  EXPECT_EQ(mesh.positions[0], 1e-3f);
  EXPECT_EQ(mesh.positions[1], 2.5f);
  EXPECT_EQ(mesh.positions[2], -300.0f);
  EXPECT_GT(mesh.positions[3], 0.0f);  // a float32 denormal is a valid coordinate
}

TEST(ObjTest, MalformedInputsNameFileAndLine) {
  const std::string quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\n";
  expectObjError(quad + "v 1 x 0\n", 4, "cannot parse coordinate 'x'");
  expectObjError(quad + "v 1 2\n", 4, "3 coordinates");
  expectObjError(quad + "v 1.0.0 2 3\n", 4, "cannot parse");
  expectObjError(quad + "v nan 0 0\n", 4, "non-finite");
  expectObjError(quad + "v 0 inf 0\n", 4, "non-finite");
  expectObjError(quad + "v 0 0 1e60\n", 4, "non-finite");
  expectObjError(quad + "f 1 2\n", 4, "needs at least 3");
  expectObjError(quad + "f 1 2 0\n", 4, "index 0");
  expectObjError(quad + "f 1 2 4\n", 4, "face index 4 out of range (3 vertices)");
  expectObjError("v 0 0 0\nf 1 2 3\nv 1 0 0\n", 2, "face index 3 out of range (2 vertices)");
  expectObjError(quad + "f 1 2 -4\n", 4, "face index -4 out of range (3 vertices)");
  expectObjError(quad + "f 1 2 3x\n", 4, "cannot parse face index '3x'");
  expectObjError(quad + "f 1 2 3/a\n", 4, "cannot parse face index");
  expectObjError(quad + "f 1 2 3/1/1/1\n", 4, "cannot parse face index");
  expectObjError(quad + "f 1 2 99999999999999999999999\n", 4, "cannot parse face index");
}

TEST(ObjTest, NoVerticesIsAnError) {
  ObjMesh mesh;
  std::string path;
  expectError(readObjText("# nothing here\nvn 0 0 1\n", &mesh, &path), ErrorCode::BadInput, {path, "no vertices"});
  expectError(readObjText("", &mesh, &path), ErrorCode::BadInput, {path, "no vertices"});
}

TEST(ObjTest, MissingFileIsIo) {
  ObjMesh mesh;
  const std::string path = tempPath("does_not_exist.obj");
  expectError(readObj(path, &mesh), ErrorCode::Io, {path});
}

TEST(ObjTest, WriteRejectsBadTriangles) {
  const std::vector<float> positions(9, 0.0f);
  EXPECT_EQ(writeObj(tempPath("w.obj"), positions.data(), 3, {0, 1, 3}).code(), ErrorCode::InvalidArgument);
  EXPECT_EQ(writeObj(tempPath("w.obj"), positions.data(), 3, {0, 1}).code(), ErrorCode::InvalidArgument);
  EXPECT_EQ(writeObj("/nonexistent_dir_pdeanim/w.obj", positions.data(), 3, {0, 1, 2}).code(), ErrorCode::Io);
}

// ---- PC2 ----------------------------------------------------------------------------

std::string le32(uint32_t v) {
  std::string s(4, '\0');
  for (int i = 0; i < 4; ++i) s[i] = static_cast<char>((v >> (8 * i)) & 0xff);
  return s;
}
std::string leFloat(float f) {
  uint32_t bits;
  std::memcpy(&bits, &f, 4);
  return le32(bits);
}
std::string pc2Header(int32_t version, int32_t points, int32_t samples) {
  return std::string("POINTCACHE2\0", 12) + le32(static_cast<uint32_t>(version)) +
         le32(static_cast<uint32_t>(points)) + leFloat(0.0f) + leFloat(1.0f) + le32(static_cast<uint32_t>(samples));
}
std::string pc2Body(size_t floats) {
  std::string s;
  for (size_t i = 0; i < floats; ++i) s += leFloat(static_cast<float>(i) * 0.25f);
  return s;
}

void expectPc2Error(const std::string& bytes, const std::vector<std::string>& fragments) {
  const std::string path = tempPath("anim.pc2");
  writeBytes(path, bytes);
  PointCache cache;
  std::vector<std::string> all = fragments;
  all.push_back(path);
  expectError(readPc2(path, &cache), ErrorCode::BadInput, all);
}

TEST(Pc2Test, RoundTripIsExact) {
  PointCache cache;
  cache.point_count = 5;
  cache.sample_count = 3;
  cache.start_frame = 2.0f;
  cache.sample_rate = 0.5f;
  for (int i = 0; i < 45; ++i) cache.positions.push_back(std::ldexp(static_cast<float>(i) - 20.3f, i % 7 - 3));
  const std::string path = tempPath("rt.pc2");
  ASSERT_TRUE(writePc2(path, cache).ok());
  EXPECT_EQ(readBytes(path).size(), 32u + 45u * 4u);
  PointCache back;
  const Status status = readPc2(path, &back);
  ASSERT_TRUE(status.ok()) << status.toString();
  EXPECT_EQ(back.point_count, 5u);
  EXPECT_EQ(back.sample_count, 3u);
  EXPECT_EQ(back.start_frame, 2.0f);
  EXPECT_EQ(back.sample_rate, 0.5f);
  EXPECT_EQ(back.positions, cache.positions);
}

TEST(Pc2Test, ByteLayoutIsLittleEndian) {
  // Golden bytes: pins the layout independently of the writer.
  const std::string path = tempPath("golden.pc2");
  writeBytes(path, pc2Header(1, 2, 1) + pc2Body(6));
  PointCache cache;
  ASSERT_TRUE(readPc2(path, &cache).ok());
  EXPECT_EQ(cache.positions, (std::vector<float>{0.0f, 0.25f, 0.5f, 0.75f, 1.0f, 1.25f}));
  PointCache out = cache;
  const std::string path2 = tempPath("golden2.pc2");
  ASSERT_TRUE(writePc2(path2, out).ok());
  EXPECT_EQ(readBytes(path2), readBytes(path));
}

TEST(Pc2Test, MissingFileIsIo) {
  PointCache cache;
  const std::string path = tempPath("missing.pc2");
  expectError(readPc2(path, &cache), ErrorCode::Io, {path});
}

TEST(Pc2Test, MalformedHeaders) {
  std::string bad_magic = pc2Header(1, 2, 1) + pc2Body(6);
  bad_magic[0] = 'Q';
  expectPc2Error(bad_magic, {"signature"});
  std::string no_nul = pc2Header(1, 2, 1) + pc2Body(6);
  no_nul[11] = ' ';
  expectPc2Error(no_nul, {"signature"});
  expectPc2Error(pc2Header(2, 2, 1) + pc2Body(6), {"fileVersion 2"});
  expectPc2Error(pc2Header(1, 0, 1), {"numPoints is 0"});
  expectPc2Error(pc2Header(1, -5, 1) + pc2Body(6), {"numPoints is -5"});
  expectPc2Error(pc2Header(1, 2, 0), {"numSamples is 0"});
  expectPc2Error(pc2Header(1, 2, 1).substr(0, 20), {"truncated", "20 bytes"});
  expectPc2Error("", {"truncated"});
}

TEST(Pc2Test, SizeMismatchNamesExpectedAndActual) {
  // 2 points x 2 samples = 32 + 48 = 80 bytes; give 76.
  expectPc2Error(pc2Header(1, 2, 2) + pc2Body(11), {"truncated", "80 bytes", "76 bytes"});
  // One extra byte.
  expectPc2Error(pc2Header(1, 2, 2) + pc2Body(12) + "x", {"trailing", "80 bytes", "81 bytes"});
  // Counts that disagree with the length although the length is a multiple of 12.
  expectPc2Error(pc2Header(1, 3, 2) + pc2Body(12), {"104 bytes", "80 bytes"});
}

TEST(Pc2Test, EveryTruncationFailsCleanly) {
  const std::string full = pc2Header(1, 2, 2) + pc2Body(12);
  for (size_t length = 0; length < full.size(); ++length) {
    const std::string path = tempPath("prefix.pc2");
    writeBytes(path, full.substr(0, length));
    PointCache cache;
    const Status status = readPc2(path, &cache);
    EXPECT_EQ(status.code(), ErrorCode::BadInput) << length << ": " << status.toString();
    EXPECT_NE(status.message().find("truncated"), std::string::npos) << status.message();
  }
}

TEST(Pc2Test, HugeCountsDoNotAllocate) {
  // 2^31-1 points x 2^31-1 samples would be ~55 EB; must be a size error, not bad_alloc.
  const std::string path = tempPath("huge.pc2");
  writeBytes(path, pc2Header(1, INT32_MAX, INT32_MAX) + pc2Body(3));
  PointCache cache;
  const Status status = readPc2(path, &cache);
  expectError(status, ErrorCode::BadInput, {path, "truncated", "44 bytes"});
  // 2^31 as int32 is negative: rejected as a count.
  expectPc2Error(pc2Header(1, static_cast<int32_t>(0x80000000u), 1) + pc2Body(3), {"numPoints"});
  expectPc2Error(pc2Header(1, 1 << 30, 1) + pc2Body(3), {"truncated", "12884901920 bytes"});
}

TEST(Pc2Test, NonFiniteNamesSampleAndPoint) {
  std::string body = pc2Body(3 * 3 * 2);  // 3 points, 2 samples
  const std::string nan_bits = leFloat(std::numeric_limits<float>::quiet_NaN());
  body.replace(4 * (3 * 3 + 2 * 3 + 1), 4, nan_bits);  // sample 1, point 2, y
  expectPc2Error(pc2Header(1, 3, 2) + body, {"non-finite", "sample 1", "point 2"});
  std::string body2 = pc2Body(3 * 3 * 2);
  body2.replace(0, 4, leFloat(-std::numeric_limits<float>::infinity()));
  expectPc2Error(pc2Header(1, 3, 2) + body2, {"non-finite", "sample 0", "point 0"});
}

TEST(Pc2Test, WriteRejectsInconsistentCache) {
  PointCache cache;
  cache.point_count = 2;
  cache.sample_count = 2;
  cache.positions.assign(11, 0.0f);
  EXPECT_EQ(writePc2(tempPath("w.pc2"), cache).code(), ErrorCode::InvalidArgument);
  cache.point_count = 0;
  cache.positions.clear();
  EXPECT_EQ(writePc2(tempPath("w.pc2"), cache).code(), ErrorCode::InvalidArgument);
}

// ---- loadAnimation ------------------------------------------------------------------

TEST(LoadAnimationTest, CombinesMeshAndCache) {
  const std::string mesh_path = tempPath("mesh.obj");
  const std::string cache_path = tempPath("anim.pc2");
  writeBytes(mesh_path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\n");
  PointCache cache;
  cache.point_count = 4;
  cache.sample_count = 3;
  for (int i = 0; i < 36; ++i) cache.positions.push_back(static_cast<float>(i));
  ASSERT_TRUE(writePc2(cache_path, cache).ok());
  Animation anim;
  const Status status = loadAnimation(mesh_path, cache_path, 30.0, &anim);
  ASSERT_TRUE(status.ok()) << status.toString();
  EXPECT_EQ(anim.vertex_count, 4u);
  EXPECT_EQ(anim.frame_count, 3u);
  EXPECT_EQ(anim.fps, 30.0);
  EXPECT_EQ(anim.triangles, (std::vector<uint32_t>{0, 1, 3, 0, 3, 2}));
  EXPECT_EQ(anim.positions, cache.positions);
  EXPECT_EQ(anim.frame(2)[0], 24.0f);  // frame-major
}

TEST(LoadAnimationTest, VertexCountMismatchNamesBoth) {
  const std::string mesh_path = tempPath("mesh.obj");
  const std::string cache_path = tempPath("anim.pc2");
  writeBytes(mesh_path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  writeBytes(cache_path, pc2Header(1, 4, 1) + pc2Body(12));
  Animation anim;
  expectError(loadAnimation(mesh_path, cache_path, 60.0, &anim), ErrorCode::BadInput,
              {mesh_path, cache_path, "4 points", "3 vertices"});
}

TEST(LoadAnimationTest, ErrorsPropagateAndFpsIsValidated) {
  const std::string mesh_path = tempPath("mesh.obj");
  const std::string cache_path = tempPath("anim.pc2");
  writeBytes(mesh_path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  writeBytes(cache_path, pc2Header(1, 3, 1) + pc2Body(9));
  Animation anim;
  EXPECT_TRUE(loadAnimation(mesh_path, cache_path, 60.0, &anim).ok());
  expectError(loadAnimation(mesh_path, cache_path, 0.0, &anim), ErrorCode::BadInput, {"frame rate"});
  expectError(loadAnimation(tempPath("nope.obj"), cache_path, 60.0, &anim), ErrorCode::Io, {"nope.obj"});
  expectError(loadAnimation(mesh_path, tempPath("nope.pc2"), 60.0, &anim), ErrorCode::Io, {"nope.pc2"});
}

// ---- curve files --------------------------------------------------------------------

TEST(CurvesFileTest, RoundTrip) {
  const std::vector<std::vector<uint32_t>> curves = {{0, 1, 2}, {5}, {4, 3}, {4000000000u}};
  const std::string path = tempPath("c.txt");
  ASSERT_TRUE(writeCurvesFile(path, curves).ok());
  std::vector<std::vector<uint32_t>> back;
  const Status status = readCurvesFile(path, 4000000001u, &back);
  ASSERT_TRUE(status.ok()) << status.toString();
  EXPECT_EQ(back, curves);
}

TEST(CurvesFileTest, CommentsBlankLinesAndCrlf) {
  const std::string path = tempPath("c.txt");
  writeBytes(path, "# header\r\n0 1\t2  # tail\r\n\r\n   \r\n# only comment\r\n3\r\n4 5");
  std::vector<std::vector<uint32_t>> curves;
  ASSERT_TRUE(readCurvesFile(path, 6, &curves).ok());
  EXPECT_EQ(curves, (std::vector<std::vector<uint32_t>>{{0, 1, 2}, {3}, {4, 5}}));
}

TEST(CurvesFileTest, BadTokenAndOutOfRange) {
  const std::string path = tempPath("c.txt");
  std::vector<std::vector<uint32_t>> curves;
  writeBytes(path, "0 1\n2 x3 4\n");
  expectError(readCurvesFile(path, 10, &curves), ErrorCode::BadInput, {path + ":2:", "'x3'"});
  writeBytes(path, "0 1\n\n2 -1\n");
  expectError(readCurvesFile(path, 10, &curves), ErrorCode::BadInput, {path + ":3:", "'-1'"});
  writeBytes(path, "0 1 2.5\n");
  expectError(readCurvesFile(path, 10, &curves), ErrorCode::BadInput, {path + ":1:", "'2.5'"});
  writeBytes(path, "0 1\n9 10\n");
  expectError(readCurvesFile(path, 10, &curves), ErrorCode::BadInput,
              {path + ":2:", "vertex index 10 out of range (10 vertices)"});
  writeBytes(path, "99999999999999999999999\n");
  expectError(readCurvesFile(path, 10, &curves), ErrorCode::BadInput, {path + ":1:"});
  expectError(readCurvesFile(tempPath("missing.txt"), 10, &curves), ErrorCode::Io, {"missing.txt"});
}

TEST(CurvesFileTest, WriteRejectsEmptyCurve) {
  EXPECT_EQ(writeCurvesFile(tempPath("c.txt"), {{0, 1}, {}}).code(), ErrorCode::InvalidArgument);
}

}  // namespace
}  // namespace pdeanim::io
