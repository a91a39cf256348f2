// A hostile pass on 2.2, end to end through the CLI: crafted files that validate must
// cost bounded time and memory in every command, inputs the format cannot represent are
// BadInput, a glTF reads nothing outside its folder and no accessor type its semantic
// forbids, and the smaller CLI checks (times, output sizes, chunk names).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "format/payloads.h"
#include "tests/cli_fixture.h"
#include "tests/test_patch_fixtures.h"
#include "tools/io/animation_io.h"

namespace pdeanim {
namespace {

using nlohmann::json;
using testing_cli::CmdResult;
using testing_cli::slurp;

void spit(const std::string& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }
void spit(const std::string& path, const std::vector<uint8_t>& bytes) {
  spit(path, std::string(bytes.begin(), bytes.end()));
}
std::vector<uint8_t> bytesOf(const std::string& path) {
  const std::string s = slurp(path);
  return std::vector<uint8_t>(s.begin(), s.end());
}

// Memory and CPU guards for a command that must stay small: the address space and CPU
// seconds a run may use (a runaway is killed and fails the test instead of hanging it).
const std::string kSmall = "ulimit -v 1500000; ulimit -t 120; ";

class Hostile : public testing_cli::CliFixture {
 protected:
  // The procedural twisted bar (the shared bar_twist's kind of file), encoded.
  std::string twistFile() {
    EXPECT_EQ(run("simulate --motion twist --rings 21 --sides 8 --frames 40 --out-dir " + dir_ + "/twist").code, 0);
    const CmdResult r = run("encode --mesh " + dir_ + "/twist/mesh.obj --cache " + dir_ + "/twist/anim.pc2 -o " + dir_ +
                            "/twist.pdeanim --quiet");
    EXPECT_EQ(r.code, 0) << r.err;
    return dir_ + "/twist.pdeanim";
  }
};

// --- 1. A crafted file that validates costs bounded time and memory ------------------

// One 'DETL' "Offset_Exps" set to 17 (checksums, seek table and footer repaired): the
// file is valid and decodes to large but finite positions; bench-decode (whose Draco and
// meshoptimizer comparisons quantize those positions) finishes within the guards.
TEST_F(Hostile, ALargeOffsetExponentKeepsBenchDecodeBounded) {
  const std::vector<uint8_t> file = bytesOf(twistFile());
  Encoded enc;
  ASSERT_TRUE(readEncoded(file.data(), file.size(), &enc).ok());
  size_t with_offsets = 0;
  for (const Curve& c : enc.curves) with_offsets += !c.offsets.empty();
  ASSERT_GT(with_offsets, 0u);
  const std::vector<uint8_t> patched = fixtures::patchChunk(file, kChunkDetl, 0, [&](std::vector<uint8_t>* p) {
    (*p)[enc.header.curve_count] = 17;  // the first "Offset_Exps" entry, after C "Offset_Flags"
  });
  ASSERT_FALSE(patched.empty());
  Encoded back;
  ASSERT_TRUE(readEncoded(patched.data(), patched.size(), &back).ok());
  spit(dir_ + "/x.pdeanim", patched);
  CmdResult r = run("decode " + dir_ + "/x.pdeanim -o " + dir_ + "/x.pc2", kSmall);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run("bench-decode " + dir_ + "/x.pdeanim --seconds 0.01 --json", kSmall);
  EXPECT_EQ(r.code, 0) << r.err;
  if (r.code == 0) {
    const json j = json::parse(r.out);
    EXPECT_GT(j["vertices_per_s"].get<double>(), 0.0);
  }
}

// The comparison frames bench-decode encodes with Draco and meshoptimizer (its fixed
// cost) shrink with --seconds: two at 1e-9 s, all 40 source frames at 0.05 s.
TEST_F(Hostile, BenchDecodeMinimumWorkIsSmall) {
  const std::string file = twistFile();
  CmdResult r = run("bench-decode " + file + " --seconds 1e-9 --json", kSmall);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["comparison_frames"].get<uint32_t>(), 2u);
  r = run("bench-decode " + file + " --seconds 0.05 --json", kSmall);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["comparison_frames"].get<uint32_t>(), 40u);
}

// --- 2. A small file never costs gigabytes ------------------------------------------

// A skippable chunk claiming 2^30 raw bytes (stored 2^30 / kMaxInflateRatio bytes, within
// the ratio): info, decode and eval skip it instead of inflating it, under an
// address-space limit of 400 MB.
TEST_F(Hostile, ASkippableChunkIsSkippedNotInflated) {
  const std::vector<uint8_t> file = bytesOf(twistFile());
  const std::vector<uint8_t> f = fixtures::insertChunk(file, 5, chunkTypeFromChars('x', 't', 'R', 'a'), kChunkFlagZstd,
                                                       1u << 30, std::vector<uint8_t>((1u << 30) / kMaxInflateRatio, 7));
  ASSERT_FALSE(f.empty());
  spit(dir_ + "/s.pdeanim", f);
  for (const std::string& cmd : {"info " + dir_ + "/s.pdeanim", "decode " + dir_ + "/s.pdeanim -o " + dir_ + "/s.pc2",
                                "eval " + dir_ + "/s.pdeanim --t 0.2 -o " + dir_ + "/s.obj"}) {
    const CmdResult r = run(cmd, "ulimit -v 400000; ");
    EXPECT_EQ(r.code, 0) << cmd << ": " << r.err;
  }
}

// --- 3. Coordinates beyond what the format stores are BadInput -----------------------

// The wave scaled so that its largest coordinate is 2^57 (twice the limit), 1e30 and
// 3e38: BadInput naming the limit and how far over; at 2^55 it encodes.
TEST_F(Hostile, CoordinatesBeyondTheFormatAreBadInput) {
  io::PointCache cache;
  ASSERT_TRUE(io::readPc2(dir_ + "/anim.pc2", &cache).ok());
  double largest = 0;
  for (float v : cache.positions) largest = std::max(largest, std::fabs(double(v)));
  const std::string obj = slurp(dir_ + "/mesh.obj");
  auto scaled = [&](const std::string& name, double target) {
    const double k = target / largest;
    ASSERT_EQ(::mkdir((dir_ + "/" + name).c_str(), 0755), 0);
    io::PointCache c = cache;
    for (float& v : c.positions) v = static_cast<float>(v * k);
    ASSERT_TRUE(io::writePc2(dir_ + "/" + name + "/anim.pc2", c).ok());
    std::string out;
    std::istringstream in(obj);
    char buf[160];
    for (std::string line; std::getline(in, line);) {
      double x, y, z;
      if (std::sscanf(line.c_str(), "v %lf %lf %lf", &x, &y, &z) == 3) {
        std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g", float(x * k), float(y * k), float(z * k));
        line = buf;
      }
      out += line + "\n";
    }
    spit(dir_ + "/" + name + "/mesh.obj", out);
  };
  auto encodeScaled = [&](const std::string& name) {
    return run("encode --mesh " + dir_ + "/" + name + "/mesh.obj --cache " + dir_ + "/" + name + "/anim.pc2 -o " + dir_ +
               "/" + name + ".pdeanim --fps 60 --quiet");
  };
  scaled("over", std::ldexp(1.0, 57));
  CmdResult r = encodeScaled("over");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("BadInput"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("2^56"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(" 2 times over"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(dir_ + "/over.pdeanim"));
  for (double big : {1e30, 3e38}) {
    const std::string name = big > 1e31 ? "huge" : "big";
    scaled(name, big);
    r = encodeScaled(name);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("BadInput"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("Internal"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("Corrupt"), std::string::npos) << r.err;
  }
  scaled("under", std::ldexp(1.0, 55));
  r = encodeScaled("under");
  EXPECT_EQ(r.code, 0) << r.err;
}

// --- 4. A glTF reads nothing outside its folder ---------------------------------------

class HostileGltf : public Hostile {
 protected:
  // The JSON and BIN chunk of a decoded .glb, from which each test writes a .gltf in
  // dir_/g/ with an external buffer.
  void SetUp() override {
    Hostile::SetUp();
    ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
    ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/a.glb --times 0,0.1,0.2").code, 0);
    const std::string glb = slurp(dir_ + "/a.glb");
    auto le32 = [&](size_t at) {
      return uint32_t(uint8_t(glb[at])) | uint32_t(uint8_t(glb[at + 1])) << 8 | uint32_t(uint8_t(glb[at + 2])) << 16 |
             uint32_t(uint8_t(glb[at + 3])) << 24;
    };
    const uint32_t json_len = le32(12);
    doc_ = json::parse(glb.substr(20, json_len));
    const size_t bin_at = 20 + json_len;
    bin_ = glb.substr(bin_at + 8, le32(bin_at));
    ASSERT_EQ(::mkdir((dir_ + "/g").c_str(), 0755), 0);
    ASSERT_EQ(::mkdir((dir_ + "/outside").c_str(), 0755), 0);
  }
  // Writes dir_/g/a.gltf with buffer 0's uri set, and the buffer bytes at dir_/bin_path.
  std::string gltfWithUri(const std::string& uri, const std::string& bin_path, json doc = json()) {
    if (doc.is_null()) doc = doc_;
    doc["buffers"][0]["uri"] = uri;
    if (!bin_path.empty()) spit(dir_ + "/" + bin_path, bin_);
    spit(dir_ + "/g/a.gltf", doc.dump());
    return dir_ + "/g/a.gltf";
  }
  CmdResult encodeGltf(const std::string& path, const std::string& extra = "") {
    return run("encode --gltf " + path + " -o " + dir_ + "/g.pdeanim --quiet " + extra);
  }
  json doc_;
  std::string bin_;
};

TEST_F(HostileGltf, BufferUrisOutsideTheFolderAreRefused) {
  // Inside the folder (also through "sub/.."): read.
  ASSERT_EQ(::mkdir((dir_ + "/g/sub").c_str(), 0755), 0);
  CmdResult r = encodeGltf(gltfWithUri("buf.bin", "g/buf.bin"));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(encodeGltf(gltfWithUri("sub/../buf.bin", "g/buf.bin")).code, 0);
  EXPECT_EQ(encodeGltf(gltfWithUri("./sub/%2e%2e/buf.bin", "g/buf.bin")).code, 0);
  std::remove((dir_ + "/g.pdeanim").c_str());
  // Outside: refused in one line naming the buffer, unless --allow-external-uris.
  ASSERT_EQ(::symlink((dir_ + "/outside/buf.bin").c_str(), (dir_ + "/g/link.bin").c_str()), 0);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"../outside/buf.bin", "leads out of"},
      {"sub/../../outside/buf.bin", "leads out of"},
      {"%2e%2e/outside/buf.bin", "leads out of"},
      {dir_ + "/outside/buf.bin", "absolute path"},
      {"file://" + dir_ + "/outside/buf.bin", "scheme 'file:'"},
      {"http://example.com/buf.bin", "scheme 'http:'"},
      {"link.bin", "link to a file outside"}};
  for (const auto& [uri, why] : cases) {
    const std::string path = gltfWithUri(uri, "outside/buf.bin");
    r = encodeGltf(path);
    EXPECT_NE(r.code, 0) << uri;
    EXPECT_EQ(r.lines(), 1u) << r.err;
    EXPECT_NE(r.err.find(why), std::string::npos) << uri << ": " << r.err;
    EXPECT_NE(r.err.find("buffer 0"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--allow-external-uris"), std::string::npos) << r.err;
    EXPECT_FALSE(exists(dir_ + "/g.pdeanim"));
    if (uri.rfind("http", 0) == 0 || uri.rfind("file", 0) == 0) continue;  // not files
    r = encodeGltf(path, "--allow-external-uris");
    EXPECT_EQ(r.code, 0) << uri << ": " << r.err;
    std::remove((dir_ + "/g.pdeanim").c_str());
  }
}

// --- 5. Accessor types the glTF spec forbids for their semantic -----------------------

TEST_F(HostileGltf, ForbiddenComponentTypesAreRefusedNamingTheAccessor) {
  const std::string bin = "buf.bin";
  auto expectRefused = [&](json doc, const std::string& what, const std::string& because) {
    const CmdResult r = encodeGltf(gltfWithUri(bin, "g/" + bin, doc));
    EXPECT_EQ(r.code, 1) << what;
    EXPECT_EQ(r.lines(), 1u) << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(because), std::string::npos) << r.err;
  };
  const CmdResult ok = encodeGltf(gltfWithUri(bin, "g/" + bin));
  ASSERT_EQ(ok.code, 0) << ok.err;
  const json& prim = doc_["meshes"][0]["primitives"][0];
  const size_t target = prim["targets"][0]["POSITION"].get<size_t>();
  const size_t position = prim["attributes"]["POSITION"].get<size_t>();
  const size_t input = doc_["animations"][0]["samplers"][0]["input"].get<size_t>();
  const size_t output = doc_["animations"][0]["samplers"][0]["output"].get<size_t>();
  // A morph target POSITION of unsigned bytes: never valid (KHR_mesh_quantization allows
  // only signed types for morph targets).
  json d = doc_;
  d["accessors"][target]["componentType"] = 5121;
  expectRefused(d, "accessor " + std::to_string(target), "not allowed for morph target POSITION");
  d["extensionsUsed"] = {"KHR_mesh_quantization"};
  expectRefused(d, "accessor " + std::to_string(target), "with KHR_mesh_quantization");
  // A SHORT base POSITION without the extension.
  d = doc_;
  d["accessors"][position]["componentType"] = 5122;
  expectRefused(d, "accessor " + std::to_string(position), "more with KHR_mesh_quantization");
  // Key times of unsigned shorts; a weights output of unnormalized bytes; a normalized FLOAT.
  d = doc_;
  d["accessors"][input]["componentType"] = 5123;
  expectRefused(d, "accessor " + std::to_string(input), "not allowed for animation sampler input");
  d = doc_;
  d["accessors"][output]["componentType"] = 5121;
  expectRefused(d, "accessor " + std::to_string(output), "not allowed for weights sampler output");
  d = doc_;
  d["accessors"][position]["normalized"] = true;
  expectRefused(d, "accessor " + std::to_string(position), "normalized is true for componentType FLOAT");
}

// --- 6. A NaN MDD frame time ---------------------------------------------------------

TEST_F(Hostile, ANanMddFrameTimeIsRefused) {
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/a.mdd").code, 0);
  io::MddCache mdd;
  ASSERT_TRUE(io::readMdd(dir_ + "/a.mdd", &mdd).ok());
  mdd.times[3] = std::nanf("");
  ASSERT_TRUE(io::writeMdd(dir_ + "/nan.mdd", mdd).ok());
  for (const std::string& fps : {std::string(), std::string(" --fps 60")}) {
    const CmdResult r =
        run("encode --mesh " + dir_ + "/mesh.obj --mdd " + dir_ + "/nan.mdd -o " + dir_ + "/n.pdeanim --quiet" + fps);
    EXPECT_EQ(r.code, 1) << fps;
    EXPECT_EQ(r.lines(), 1u) << r.err;
    EXPECT_NE(r.err.find("frame time 3 is not finite"), std::string::npos) << r.err;
    EXPECT_FALSE(exists(dir_ + "/n.pdeanim"));
  }
}

// --- 7. Smaller things ---------------------------------------------------------------

// A damaged 'SEGR' or 'SEGQ' (its t0 differs from the seek table; checksums valid): every
// command names the chunk by its type.
TEST_F(Hostile, ReaderErrorsNameTheRealChunkType) {
  for (const RansCoding q : {RansCoding::Never, RansCoding::Auto}) {
    const uint32_t type = q == RansCoding::Never ? kChunkSegr : kChunkSegq;
    const std::string name = q == RansCoding::Never ? "'SEGR'" : "'SEGQ'";
    WriteOptions o;
    o.zstd_level = 0;
    o.segr_coding = SegrCoding::Always;
    o.rans_coding = q;
    std::vector<uint8_t> f;
    ASSERT_TRUE(writeEncoded(fixtures::streamsEncoded(), o, &f).ok());
    const size_t at = fixtures::chunkOffset(f, type);
    ASSERT_GT(at, 0u) << name;
    f[at + kChunkHeaderSize] ^= 1;  // the lowest mantissa bit of t0
    fixtures::fixChecksum(&f, at);
    spit(dir_ + "/r.pdeanim", f);
    for (const std::string& cmd : {"eval " + dir_ + "/r.pdeanim --t 0.1 -o " + dir_ + "/r.obj",
                                  "decode " + dir_ + "/r.pdeanim -o " + dir_ + "/r.pc2", "info " + dir_ + "/r.pdeanim"}) {
      const CmdResult r = run(cmd);
      EXPECT_EQ(r.code, 1) << cmd;
      EXPECT_NE(r.err.find(name), std::string::npos) << cmd << ": " << r.err;
      EXPECT_EQ(r.err.find("'SEGM'"), std::string::npos) << cmd << ": " << r.err;
    }
  }
}

TEST_F(Hostile, EmptyAndHexTimesAreRefused) {
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  for (const char* times : {"''", "0x10", "0.1,0x10", "' 1'", "inf", "nan", "1e", "."}) {
    const CmdResult r = run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/t.pc2 --times " + std::string(times));
    EXPECT_EQ(r.code, 2) << times;
    EXPECT_EQ(r.lines(), 1u) << r.err;
    EXPECT_FALSE(exists(dir_ + "/t.pc2")) << times;
  }
  // Numeric options take decimal numbers only.
  EXPECT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/t.pc2 --fps 0x10").code, 2);
  const CmdResult r = run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/t.pc2 --times 0.1,+.2,3e-1");
  EXPECT_EQ(r.code, 0) << r.err;
}

// decode says what it will write first, and refuses more than --max-output-size (default
// 1 GiB) before writing anything.
TEST_F(Hostile, DecodeStatesAndLimitsTheOutputSize) {
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  io::PointCache src;
  ASSERT_TRUE(io::readPc2(dir_ + "/anim.pc2", &src).ok());
  CmdResult r = run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/a.pc2");
  ASSERT_EQ(r.code, 0) << r.err;
  struct stat st;
  ASSERT_EQ(::stat((dir_ + "/a.pc2").c_str(), &st), 0);
  const size_t bytes = 32 + size_t{src.sample_count} * src.point_count * 12;
  char said[64];
  std::snprintf(said, sizeof said, "(%.3g kB)", bytes / 1e3);
  EXPECT_NE(r.out.find("decode: " + std::to_string(src.sample_count) + " frames x " + std::to_string(src.point_count) +
                       " vertices to " + dir_ + "/a.pc2 " + said),
            std::string::npos)
      << r.out;
  EXPECT_EQ(size_t(st.st_size), bytes);
  r = run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/b.pc2 --fps 10000 --max-output-size 1000000");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("more than --max-output-size 1000000 bytes"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(dir_ + "/b.pc2"));
  // The default limit: 1000 s of 20000 vertices is 240 MB at its own 1 fps, 24 GB at 100.
  Encoded e = fixtures::meshEncoded(20000, fixtures::gridTriangles(8));
  e.header.frame_count = 1001;
  e.header.t_end = 1000.0;
  e.segments[0].t1 = 1000.0;
  e.segments[0].frame_end = 1000;
  ASSERT_TRUE(validateEncoded(e).ok()) << validateEncoded(e).toString();
  spit(dir_ + "/long.pdeanim", fixtures::writeBytes(e, 3));
  r = run("decode " + dir_ + "/long.pdeanim -o " + dir_ + "/c.pc2 --fps 100");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("more than --max-output-size 1073741824 bytes"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("24 GB"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(dir_ + "/c.pc2"));
}

}  // namespace
}  // namespace pdeanim
