// Reliability, end to end through the CLI: never destroy an input, never
// leave a failed command's output behind, never trust a count or a value from a file,
// check every number, encode every valid mesh. One test per case (the
// format/codec halves are in tests/runtime/test_decode_value_bounds.cpp; the C API's t = NaN
// case in tests/runtime/capi/test_capi.c).
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "format/payloads.h"
#include "tests/cli_fixture.h"
#include "tests/fuzz/fuzz_entry.h"
#include "tests/test_format_fixtures.h"
#include "tools/io/animation_io.h"

namespace pdeanim {
namespace {

using testing_cli::CmdResult;
using testing_cli::slurp;
void spit(const std::string& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }
void spit(const std::string& path, const std::vector<uint8_t>& bytes) {
  spit(path, std::string(bytes.begin(), bytes.end()));
}

class Reliability : public testing_cli::CliFixture {
 protected:
  // Names in dir_ other than the fixture's own files (temporaries included).
  std::vector<std::string> listing() {
    std::vector<std::string> names;
    std::istringstream ls(
        (std::system(("ls -A " + dir_ + " > " + dir_ + "/.ls").c_str()), slurp(dir_ + "/.ls")));
    for (std::string n; std::getline(ls, n);)
      if (n[0] != '.' || n.find("tmp") != std::string::npos) names.push_back(n);
    return names;
  }
  std::string encodeFile(const std::string& name = "a.pdeanim") {
    const CmdResult r = run("encode " + src() + " -o " + dir_ + "/" + name + " --quiet");
    EXPECT_EQ(r.code, 0) << r.err;
    return dir_ + "/" + name;
  }
  // An edited copy of the simulated scene in dir_/name (OBJ text with extra faces,
  // a PC2 with extra vertices).
  void writeScene(const std::string& name, const std::vector<float>& frame0, const std::vector<std::vector<uint32_t>>& faces,
                  const io::PointCache& cache) {
    ASSERT_EQ(::mkdir((dir_ + "/" + name).c_str(), 0755), 0);
    std::string obj;
    char line[128];
    for (size_t i = 0; i < frame0.size(); i += 3) {
      std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", frame0[i], frame0[i + 1], frame0[i + 2]);
      obj += line;
    }
    for (const auto& f : faces) {
      obj += "f";
      for (uint32_t v : f) obj += " " + std::to_string(v + 1);
      obj += "\n";
    }
    spit(dir_ + "/" + name + "/mesh.obj", obj);
    ASSERT_TRUE(io::writePc2(dir_ + "/" + name + "/anim.pc2", cache).ok());
  }
};

// --- Nothing the user has is lost ---------------------------------------------------

TEST_F(Reliability, AnOutputThatIsAnInputIsRefusedAndTheInputKept) {
  const std::string file = encodeFile();
  const std::string mesh = slurp(dir_ + "/mesh.obj"), cache = slurp(dir_ + "/anim.pc2"), enc = slurp(file);
  // Other names for the same files: hard links and a different spelling.
  ASSERT_EQ(::link((dir_ + "/anim.pc2").c_str(), (dir_ + "/cache_link.pdeanim").c_str()), 0);
  ASSERT_EQ(::link(file.c_str(), (dir_ + "/enc_link.pc2").c_str()), 0);
  ASSERT_EQ(::link(file.c_str(), (dir_ + "/pose_0001.obj").c_str()), 0);
  const std::string cases[] = {
      "encode " + src() + " -o " + dir_ + "/mesh.obj --quiet",
      "encode " + src() + " -o " + dir_ + "/cache_link.pdeanim --quiet",
      "encode " + src() + " -o " + dir_ + "/b.pdeanim --json " + dir_ + "/mesh.obj --quiet",
      "encode " + src() + " -o " + dir_ + "/b.pdeanim --json " + dir_ + "/./b.pdeanim --quiet",
      "encode " + src() + " -o " + dir_ + "/b.pdeanim --json " + dir_ + "/anim.pc2 --quiet",
      "eval " + file + " --t 0.2 -o " + file,
      "decode " + file + " -o " + dir_ + "/enc_link.pc2",
      "decode " + file + " -o " + dir_ + "/pose_%04d.obj --times 0,0.1,0.2",
  };
  for (const std::string& cmd : cases) {
    const CmdResult r = run(cmd);
    EXPECT_EQ(r.code, 1) << cmd;
    EXPECT_EQ(r.lines(), 1u) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("same file"), std::string::npos) << cmd << ": " << r.err;
    EXPECT_EQ(slurp(dir_ + "/mesh.obj"), mesh) << cmd;
    EXPECT_EQ(slurp(dir_ + "/anim.pc2"), cache) << cmd;
    EXPECT_EQ(slurp(file), enc) << cmd;
    EXPECT_FALSE(exists(dir_ + "/b.pdeanim")) << cmd;
    EXPECT_FALSE(exists(dir_ + "/pose_0000.obj")) << cmd;
  }
}

TEST_F(Reliability, AFailedEncodeLeavesNothingItCreated) {
  // The report cannot be written: no .pdeanim either, and the reason is given.
  CmdResult r = run("encode " + src() + " -o " + dir_ + "/a.pdeanim --json " + dir_ + "/no/such/dir/r.json --quiet");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("No such file or directory"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(dir_ + "/a.pdeanim"));
  // An existing output stays as it was.
  const std::string file = encodeFile("keep.pdeanim");
  const std::string before = slurp(file);
  r = run("encode " + src() + " -o " + file + " --max-error 1e-2 --json " + dir_ + "/no/such/dir/r.json --quiet");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(slurp(file), before);
  // A report path that is a directory: the failure comes at the rename, after both
  // temporaries were written; still nothing left.
  ASSERT_EQ(::mkdir((dir_ + "/r.json").c_str(), 0755), 0);
  r = run("encode " + src() + " -o " + dir_ + "/b.pdeanim --json " + dir_ + "/r.json --quiet");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("Is a directory"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(dir_ + "/b.pdeanim"));
  for (const std::string& n : listing()) EXPECT_EQ(n.find("tmp"), std::string::npos) << n;
}

TEST_F(Reliability, AFailedObjDecodeRemovesTheFramesItWroteAndSaysWhy) {
  const std::string file = encodeFile();
  // Frame 2's name is taken by a directory: frames 0, 1 and 3 could be written.
  ASSERT_EQ(::mkdir((dir_ + "/pose_0002.obj").c_str(), 0755), 0);
  const CmdResult r = run("decode " + file + " -o " + dir_ + "/pose_%04d.obj --times 0,0.1,0.2,0.3");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("Is a directory"), std::string::npos) << r.err;  // strerror, not just "cannot open"
  for (const char* name : {"pose_0000.obj", "pose_0001.obj", "pose_0003.obj"}) EXPECT_FALSE(exists(dir_ + "/" + name)) << name;
  for (const std::string& n : listing()) EXPECT_EQ(n.find("tmp"), std::string::npos) << n;
  // A failed PC2 decode (directory as output) leaves nothing either.
  ASSERT_EQ(::mkdir((dir_ + "/d.pc2").c_str(), 0755), 0);
  const CmdResult p = run("decode " + file + " -o " + dir_ + "/d.pc2");
  EXPECT_EQ(p.code, 1);
  EXPECT_NE(p.err.find("Is a directory"), std::string::npos) << p.err;
  for (const std::string& n : listing()) EXPECT_EQ(n.find("tmp"), std::string::npos) << n;
}

TEST_F(Reliability, TwoFramesNeverMapToOneFileName) {
  const std::string file = encodeFile();
  for (const char* pattern : {"p_%999999999d.obj", "p_%99d.obj", "p_%0040d.obj"}) {
    const CmdResult r = run("decode " + file + " -o '" + dir_ + "/" + std::string(pattern) + "' --times 0,1");
    EXPECT_EQ(r.code, 2) << pattern;
    EXPECT_EQ(r.lines(), 1u) << r.err;
  }
  for (const std::string& n : listing()) EXPECT_NE(n.rfind("p_", 0), 0u) << n;
  // Widths up to 32 digits work, one file per frame.
  const CmdResult ok = run("decode " + file + " -o '" + dir_ + "/q_%32d.obj' --times 0,1");
  EXPECT_EQ(ok.code, 0) << ok.err;
  size_t q = 0;
  for (const std::string& n : listing()) q += n.rfind("q_", 0) == 0;
  EXPECT_EQ(q, 2u);
}

// --- Counts and values are not trusted ----------------------------------------------

// Frame_Count patched (checksum repaired): every command refuses the file in one line
// instead of sizing a buffer from it.
TEST_F(Reliability, APatchedFrameCountIsRejected) {
  const std::string file = encodeFile();
  std::vector<uint8_t> bytes;
  {
    const std::string s = slurp(file);
    bytes.assign(s.begin(), s.end());
  }
  const size_t head = fixtures::chunkOffset(bytes, kChunkHead);
  ASSERT_GT(head, 0u);
  for (uint32_t count : {0x7fffffffu, 41u * 1000u, 42u}) {
    std::vector<uint8_t> patched = bytes;
    storeLE32(patched.data() + head + kChunkHeaderSize + 20, count);  // HEAD "Frame_Count"
    fixtures::fixChecksum(&patched, head);
    spit(dir_ + "/patched.pdeanim", patched);
    for (const std::string& cmd : {"decode " + dir_ + "/patched.pdeanim -o " + dir_ + "/x.pc2",
                                  "bench-decode " + dir_ + "/patched.pdeanim --seconds 0.01",
                                  "info " + dir_ + "/patched.pdeanim",
                                  "eval " + dir_ + "/patched.pdeanim --t 0.1 -o " + dir_ + "/x.obj"}) {
      const CmdResult r = run(cmd);
      EXPECT_EQ(r.code, 1) << cmd << " count " << count;
      EXPECT_EQ(r.lines(), 1u) << cmd << ": " << r.err;
      EXPECT_NE(r.err.find("frame_count"), std::string::npos) << cmd << ": " << r.err;
    }
    EXPECT_FALSE(exists(dir_ + "/x.pc2"));
    EXPECT_FALSE(exists(dir_ + "/x.obj"));
  }
}

// A segment coefficient of 0x7fffffff * 2^100 (checksums valid): rejected as Corrupt by
// the reader; never decoded to NaN or Inf with exit 0.
TEST_F(Reliability, AnOutOfBoundsCoefficientIsCorruptNotNaN) {
  std::vector<fixtures::RawChunk> chunks = fixtures::splitFile(fixtures::writeBytes(fixtures::tinyEncoded(), 0));
  Encoded e = fixtures::tinyEncoded();
  Segment s = e.segments[0];
  s.terms[0].q[0] = 0x7fffffff;
  s.terms[0].step_exp = 100;
  for (auto& c : chunks)
    if (c.type == kChunkSegm) {
      c.payload.clear();
      encodeSegment(s, &c.payload);
      break;
    }
  spit(dir_ + "/big.pdeanim", fixtures::joinFile(chunks));
  for (const std::string& cmd : {"decode " + dir_ + "/big.pdeanim -o " + dir_ + "/x.pc2",
                                "eval " + dir_ + "/big.pdeanim --t 0.1 -o " + dir_ + "/x.obj",
                                "info " + dir_ + "/big.pdeanim"}) {
    const CmdResult r = run(cmd);
    EXPECT_EQ(r.code, 1) << cmd;
    EXPECT_EQ(r.lines(), 1u) << r.err;
    EXPECT_NE(r.err.find("Corrupt"), std::string::npos) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("exceeds 2^64"), std::string::npos) << cmd << ": " << r.err;
  }
  EXPECT_FALSE(exists(dir_ + "/x.pc2"));
}

// decode streams: a 100 MB PC2 is written under a 60 MB address-space limit (holding
// the output would need more than that). The output is complete and correct.
TEST_F(Reliability, DecodeMemoryStaysBoundedHoweverLongTheOutput) {
  ASSERT_EQ(run("simulate --motion wave --rings 21 --sides 8 --frames 300 --out-dir " + dir_ + "/long").code, 0);
  ASSERT_EQ(run("encode --mesh " + dir_ + "/long/mesh.obj --cache " + dir_ + "/long/anim.pc2 -o " + dir_ +
                "/long.pdeanim --max-error 1e-2 --quiet").code, 0);
  const CmdResult r = run("decode " + dir_ + "/long.pdeanim -o " + dir_ + "/long.pc2 --fps 10000", "ulimit -v 60000; ");
  ASSERT_EQ(r.code, 0) << r.err;
  io::PointCache dec;
  ASSERT_TRUE(io::readPc2(dir_ + "/long.pc2", &dec).ok());
  // (299 / 60 s) * 10000 fps + 1, and the last source time (not a multiple of 1 / 10000 s).
  EXPECT_EQ(dec.sample_count, 299u * 10000 / 60 + 2);
  EXPECT_GT(dec.positions.size() * 4, 60u * 1024 * 1024);
  // The first sample is frame 0 (to within the bound).
  io::PointCache src;
  ASSERT_TRUE(io::readPc2(dir_ + "/long/anim.pc2", &src).ok());
  double worst = 0;
  for (size_t i = 0; i < 3 * size_t{src.point_count}; ++i) worst = std::max(worst, std::fabs(double(dec.positions[i]) - src.positions[i]));
  EXPECT_LT(worst, 0.5);
}

// The output frame count comes from the file's time range and fps (or --fps): a valid
// file of 1000 s at 10000 fps would be 10^7 frames; refused in one line before anything
// is written (at most 10^6 frames), while the source frames decode.
TEST_F(Reliability, TheOutputFrameCountIsCapped) {
  Encoded e = fixtures::minimalEncoded();  // 1 fps
  e.header.frame_count = 1001;
  e.header.t_end = 1000.0;
  e.segments[0].t1 = 1000.0;
  e.segments[0].frame_end = 1000;
  ASSERT_TRUE(validateEncoded(e).ok());
  spit(dir_ + "/long.pdeanim", fixtures::writeBytes(e, 3));
  CmdResult r = run("decode " + dir_ + "/long.pdeanim -o " + dir_ + "/x.pc2 --fps 10000");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("at most 1000000 frames"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(dir_ + "/x.pc2"));
  r = run("decode " + dir_ + "/long.pdeanim -o " + dir_ + "/x.pc2");
  EXPECT_EQ(r.code, 0) << r.err;
  io::PointCache dec;
  ASSERT_TRUE(io::readPc2(dir_ + "/x.pc2", &dec).ok());
  EXPECT_EQ(dec.sample_count, 1001u);
}

TEST_F(Reliability, EveryNumericOptionIsCheckedWithOneLineStatingTheRange) {
  const std::string file = encodeFile();
  struct Case {
    std::string args, range;
  };
  const std::string enc = "encode " + src() + " -o " + dir_ + "/b.pdeanim --quiet ";
  const Case cases[] = {
      {"decode " + file + " -o " + dir_ + "/x.pc2 --fps 0", "0.001 to 10000"},
      {"decode " + file + " -o " + dir_ + "/x.pc2 --fps -1", "0.001 to 10000"},
      {"decode " + file + " -o " + dir_ + "/x.pc2 --fps nan", "0.001 to 10000"},
      {"decode " + file + " -o " + dir_ + "/x.pc2 --fps 1e7", "0.001 to 10000"},
      {"decode " + file + " -o " + dir_ + "/x.pc2 --fps 1e5", "0.001 to 10000"},
      {"decode " + file + " -o " + dir_ + "/x.pc2 --fps inf", "0.001 to 10000"},
      {"decode " + file + " -o " + dir_ + "/x.pc2 --times 0,nan", "finite"},
      {"eval " + file + " --t nan -o " + dir_ + "/x.obj", "-1e9 to 1e9"},
      {"eval " + file + " --t 1e400 -o " + dir_ + "/x.obj", "-1e9 to 1e9"},
      {enc + "--max-error-abs nan", "greater than 0 and at most 1e30"},
      {enc + "--max-error-abs 1e308", "greater than 0 and at most 1e30"},
      {enc + "--max-error nan", "greater than 0 and at most 1"},
      {enc + "--max-error 0", "greater than 0 and at most 1"},
      {enc + "--max-error -1e-3", "greater than 0 and at most 1"},
      {enc + "--fps nan", "0.001 to 10000"},
      {enc + "--threads 0", "1 to 256"},
      {enc + "--threads -1", "1 to 256"},
      {enc + "--max-segment 0", "1 to 1000000"},
      {enc + "--curve-length -3", "0 to 1000000"},
      {enc + "--mode paper --keyframes 1e9,2", "0 to 100000000"},
      {enc + "--mode paper --keyframes 99999999999,2", "0 to 100000000"},
      {"bench-decode " + file + " --seconds nan", "greater than 0 and at most 3600"},
      {"bench --mesh " + dir_ + "/mesh.obj --cache " + dir_ + "/anim.pc2 --bounds 1e-3,nan", "greater than 0"},
      {"bench --mesh " + dir_ + "/mesh.obj --cache " + dir_ + "/anim.pc2 --fps 0", "0.001 to 10000"},
      {"simulate --fps nan --out-dir " + dir_ + "/s", "0.001 to 10000"},
      {"simulate --noise nan --out-dir " + dir_ + "/s", "0 to 1e6"},
      {"demo --max-error nan --out-dir " + dir_ + "/s", "greater than 0"},
  };
  for (const Case& c : cases) {
    const CmdResult r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args << ": " << r.err;
    EXPECT_EQ(r.lines(), 1u) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.range), std::string::npos) << c.args << ": " << r.err;
    EXPECT_LT(r.err.size(), 200u) << c.args << ": " << r.err;  // words, not a 309-digit number
  }
  EXPECT_FALSE(exists(dir_ + "/b.pdeanim"));
  EXPECT_FALSE(exists(dir_ + "/x.pc2"));
}

// --- Every valid mesh encodes ---------------------------------------------------------

// The scene plus one awkward shape; each encodes at 1e-3 and 1e-4
// with the bound met and the header's error_bound equal to the requested bound.
// The first two catch a curve that cannot meet the bound: points a hair apart on
// frame 0 share a quantized chord u, so no cubic in u fits a short curve holding both.
TEST_F(Reliability, MeshesWithDegenerateSpanningAndSliverTrianglesEncode) {
  io::ObjMesh mesh;
  io::PointCache cache;
  ASSERT_TRUE(io::readObj(dir_ + "/mesh.obj", &mesh).ok());
  ASSERT_TRUE(io::readPc2(dir_ + "/anim.pc2", &cache).ok());
  const uint32_t n = cache.point_count, frames = cache.sample_count;
  std::vector<std::vector<uint32_t>> faces;
  for (size_t t = 0; t < mesh.triangles.size(); t += 3)
    faces.push_back({mesh.triangles[t], mesh.triangles[t + 1], mesh.triangles[t + 2]});
  const uint32_t a = faces[0][0], b = faces[0][1];  // an edge of the mesh
  // New points on the line from a towards b, at a distance that grows from offset(0)
  // (a hair, 1e-6) to 0.03 (3e-3 of the bbox diagonal) over the animation.
  auto withPoints = [&](const std::vector<std::function<double(double)>>& offsets) {
    io::PointCache c = cache;
    c.point_count = n + static_cast<uint32_t>(offsets.size());
    c.positions.clear();
    for (uint32_t f = 0; f < frames; ++f) {
      const float* p = cache.positions.data() + size_t{f} * n * 3;
      c.positions.insert(c.positions.end(), p, p + size_t{n} * 3);
      double d[3], len = 0;
      for (int k = 0; k < 3; ++k) {
        d[k] = double(p[3 * b + k]) - p[3 * a + k];
        len += d[k] * d[k];
      }
      len = std::sqrt(len);
      for (const auto& off : offsets)
        for (int k = 0; k < 3; ++k)
          c.positions.push_back(static_cast<float>(p[3 * a + k] + d[k] / len * off(f / double(frames - 1))));
    }
    return c;
  };
  struct Shape {
    std::string name;
    io::PointCache cache;
    std::vector<std::vector<uint32_t>> faces;
  };
  std::vector<Shape> shapes;
  {  // one collinear triangle (a, m, b), m next to a on frame 0
    Shape s{"degenerate", withPoints({[](double x) { return 1e-6 + 0.03 * x; }}), faces};
    s.faces.push_back({a, n, b});
    shapes.push_back(s);
  }
  {  // a pentagon a, p1, p2, p3, b with p_j clustered next to a, fanned from a into slivers
    std::vector<std::function<double(double)>> offsets;
    for (int j = 1; j <= 3; ++j) offsets.push_back([j](double x) { return 1e-6 * j + 0.01 * j * x; });
    Shape s{"sliver", withPoints(offsets), faces};
    s.faces.push_back({a, n, n + 1, n + 2, b});
    shapes.push_back(s);
  }
  {  // a triangle from one end of the bar to the other
    Shape s{"spanning", cache, faces};
    s.faces.push_back({0, n / 2, n - 1});
    shapes.push_back(s);
  }
  for (const Shape& s : shapes) {
    std::vector<float> frame0(s.cache.positions.begin(), s.cache.positions.begin() + 3 * size_t{s.cache.point_count});
    writeScene(s.name, frame0, s.faces, s.cache);
    for (const char* bound : {"1e-3", "1e-4"}) {
      const std::string out = dir_ + "/" + s.name + "/x.pdeanim";
      const CmdResult r = run("encode --mesh " + dir_ + "/" + s.name + "/mesh.obj --cache " + dir_ + "/" + s.name +
                              "/anim.pc2 -o " + out + " --max-error " + bound + " --json - --quiet");
      ASSERT_EQ(r.code, 0) << s.name << " at " << bound << ": " << r.err;
      const nlohmann::json rep = nlohmann::json::parse(r.out);
      EXPECT_LE(rep["max_error_rel"].get<double>(), std::atof(bound)) << s.name;
      const CmdResult info = run("info " + out + " --json");
      ASSERT_EQ(info.code, 0) << info.err;
      const nlohmann::json h = nlohmann::json::parse(info.out);
      EXPECT_EQ(h["header"]["error_bound"].get<double>(), static_cast<float>(rep["bound_abs"].get<double>())) << s.name;
    }
  }
}

TEST_F(Reliability, AnImpossibleBoundIsABadInputThatSaysWhy) {
  const CmdResult r = run("encode " + src() + " -o " + dir_ + "/a.pdeanim --max-error 1e-12 --quiet");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("cannot be met"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("float32"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("smallest bound"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("Internal"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(dir_ + "/a.pdeanim"));
}

// Every vertex of frame 0 at one point: the bound refers to the bbox of all frames,
// and the summary and report say so (not "bbox diagonal 1").
TEST_F(Reliability, ADegenerateFirstFrameReportsTheReferenceLengthUsed) {
  io::ObjMesh mesh;
  io::PointCache cache;
  ASSERT_TRUE(io::readObj(dir_ + "/mesh.obj", &mesh).ok());
  ASSERT_TRUE(io::readPc2(dir_ + "/anim.pc2", &cache).ok());
  for (size_t i = 0; i < 3 * size_t{cache.point_count}; ++i) cache.positions[i] = cache.positions[i % 3];
  std::vector<std::vector<uint32_t>> faces;
  for (size_t t = 0; t < mesh.triangles.size(); t += 3)
    faces.push_back({mesh.triangles[t], mesh.triangles[t + 1], mesh.triangles[t + 2]});
  writeScene("point", std::vector<float>(cache.positions.begin(), cache.positions.begin() + 3 * size_t{cache.point_count}),
             faces, cache);
  double lo[3] = {1e30, 1e30, 1e30}, hi[3] = {-1e30, -1e30, -1e30};
  for (size_t i = 0; i < cache.positions.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], double(cache.positions[i]));
    hi[i % 3] = std::max(hi[i % 3], double(cache.positions[i]));
  }
  const double all = std::sqrt(std::pow(hi[0] - lo[0], 2) + std::pow(hi[1] - lo[1], 2) + std::pow(hi[2] - lo[2], 2));
  const std::string in = "--mesh " + dir_ + "/point/mesh.obj --cache " + dir_ + "/point/anim.pc2 -o " + dir_ + "/p.pdeanim";
  CmdResult r = run("encode " + in);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("bbox diagonal of all frames"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("bbox diagonal 1)"), std::string::npos) << r.out;
  r = run("encode " + in + " --json - --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json rep = nlohmann::json::parse(r.out);
  EXPECT_NEAR(rep["reference_length"].get<double>(), all, 1e-5 * all);
  EXPECT_NEAR(rep["bound_abs"].get<double>(), 1e-3 * all, 1e-8 * all);
  EXPECT_LE(rep["max_error_abs"].get<double>(), 1e-3 * all);
  const CmdResult help = run("encode --help");
  EXPECT_NE(help.out.find("single point"), std::string::npos);
}

TEST_F(Reliability, AnObjWithAByteOrderMarkKeepsItsFirstVertex) {
  const std::string text = slurp(dir_ + "/mesh.obj");
  spit(dir_ + "/bom.obj", "\xEF\xBB\xBF" + text);
  io::ObjMesh plain, bom;
  ASSERT_TRUE(io::readObj(dir_ + "/mesh.obj", &plain).ok());
  ASSERT_TRUE(io::readObj(dir_ + "/bom.obj", &bom).ok());
  EXPECT_EQ(bom.positions, plain.positions);
  EXPECT_EQ(bom.triangles, plain.triangles);
  const CmdResult r = run("encode --mesh " + dir_ + "/bom.obj --cache " + dir_ + "/anim.pc2 -o " + dir_ + "/a.pdeanim --quiet");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
}

TEST_F(Reliability, AnObjThatDiffersFromTheCacheWarns) {
  CmdResult r = run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet");
  ASSERT_EQ(r.code, 0);
  EXPECT_EQ(r.err, "");  // the simulated OBJ is exactly frame 0
  io::ObjMesh mesh;
  ASSERT_TRUE(io::readObj(dir_ + "/mesh.obj", &mesh).ok());
  mesh.positions[3 * 5 + 1] += 0.5f;  // vertex 5 moved
  ASSERT_TRUE(io::writeObj(dir_ + "/moved.obj", mesh.positions.data(), uint32_t(mesh.positions.size() / 3), mesh.triangles).ok());
  r = run("encode --mesh " + dir_ + "/moved.obj --cache " + dir_ + "/anim.pc2 -o " + dir_ + "/b.pdeanim --quiet");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("vertex 5"), std::string::npos) << r.err;
}

// --- Fuzzing ----------------------------------------------------------------------------

// The fuzz body evaluates what it accepts: an encoder-made file passes it (Evaluator
// included), and a file the reader accepted but whose evaluation is non-finite would be
// reported (the reader now refuses such files first, so the check is on fuzzEvaluate).
TEST_F(Reliability, TheFuzzBodyReachesTheEvaluator) {
  const std::string s = slurp(encodeFile());
  const std::vector<uint8_t> bytes(s.begin(), s.end());
  EXPECT_EQ(fuzz::fuzzReaderOne(bytes.data(), bytes.size()), nullptr);
  Encoded e;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &e).ok());
  EXPECT_EQ(fuzz::fuzzEvaluate(e), nullptr);
  EXPECT_GE(fuzz::probeTimes(e).size(), 6u);
  // Outside the value bounds (bypassing the reader): the Evaluator reports Corrupt,
  // which the fuzz body accepts as a clean refusal -- never a non-finite success.
  Encoded big = e;
  big.segments[0].terms[0].q[0] = 0x7fffffff;
  big.segments[0].terms[0].step_exp = 127;
  EXPECT_EQ(fuzz::fuzzEvaluate(big), nullptr);
}

}  // namespace
}  // namespace pdeanim

namespace pdeanim {
namespace {

TEST_F(Reliability, BenchReportsNeverReplaceAScene) {
  const std::string mesh_before = slurp(dir_ + "/mesh.obj");
  const CmdResult r = run("bench --mesh " + dir_ + "/mesh.obj --cache " + dir_ + "/anim.pc2 --methods raw-zstd " +
                          "--max-errors 1e-2 --json " + dir_ + "/mesh.obj");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_EQ(slurp(dir_ + "/mesh.obj"), mesh_before);
}

TEST_F(Reliability, DiffNeverReplacesAnInputAndLeavesNothingOnFailure) {
  const std::string file = encodeFile();
  const std::string mesh_before = slurp(dir_ + "/mesh.obj");
  CmdResult r = run("diff " + file + " " + src() + " -o " + dir_ + "/mesh.obj");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(slurp(dir_ + "/mesh.obj"), mesh_before);
  // One output cannot be written (no such directory): the other is not written either.
  r = run("diff " + file + " " + src() + " -o " + dir_ + "/e.glb --svg " + dir_ + "/no/such/e.svg");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_FALSE(exists(dir_ + "/e.glb"));
  r = run("diff " + file + " " + src() + " --fps nan");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("0 to 10000"), std::string::npos) << r.err;
}

TEST_F(Reliability, AFailedDemoLeavesNoneOfItsOutputs) {
  // --json in a directory that does not exist: the demo fails at its last write, after
  // every other output was made, and must leave none of them.
  const std::string out = dir_ + "/demo";
  CmdResult r = run("demo --scene cloth --resolution 4 --frames 5 -o " + out + " --json " + dir_ + "/no/such/d.json");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(r.lines(), 1u) << r.err;
  for (const char* f : {"mesh.obj", "anim.pc2", "meta.json", "demo.pdeanim", "decoded.pc2", "decoded.glb",
                        "pose_between_frames.obj", "error.svg"})
    EXPECT_FALSE(exists(out + "/" + f)) << f;
  // --json that names one of the demo's own outputs is refused before anything is written.
  r = run("demo --scene cloth --resolution 4 --frames 5 -o " + out + " --json " + out + "/demo.pdeanim");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_FALSE(exists(out + "/demo.pdeanim"));
  EXPECT_FALSE(exists(out + "/mesh.obj"));
  // And the same command with a good --json writes everything.
  r = run("demo --scene cloth --resolution 4 --frames 5 -o " + out + " --json " + dir_ + "/d.json");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(exists(out + "/decoded.glb"));
  EXPECT_TRUE(exists(dir_ + "/d.json"));
}

}  // namespace
}  // namespace pdeanim
