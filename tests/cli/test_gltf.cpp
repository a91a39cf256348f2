// glTF in and out, OBJ sequences and MDD caches: round trips through the
// CLI, the glTF reader on hand-made files (interpolations, sparse, resampling), files
// written by other tools (gltfpack, @gltf-transform/core), the Khronos validator on
// our output, and malformed inputs (one line, exit 1, nothing written).
//
// "The bound holds against the positions the file itself decodes to": encode --gltf,
// decode to PC2, compare every vertex of every frame with what io::readGltfAnimation
// samples from the input file.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "format/pdeanim_format.h"
#include "tests/cli_fixture.h"
#include "tools/io/animation_io.h"
#include "tools/io/gltf.h"

namespace pdeanim {
namespace {

using nlohmann::json;
using testing_cli::CmdResult;
using testing_cli::slurp;
class Gltf : public testing_cli::CliFixture {
 public:
  using CliFixture::run;
};

void spit(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f << bytes;
}


bool haveProgram(const std::string& name) { return std::system(("command -v " + name + " >/dev/null 2>&1").c_str()) == 0; }

std::string nodeTools() {
  const char* env = std::getenv("PDEANIM_NODE_TOOLS");
  return env ? env : PDEANIM_NODE_TOOLS_DIR;
}
// Why a node-based test cannot run, or empty.
std::string nodeMissing(const std::string& package) {
  if (!haveProgram("node")) return "node is not installed (scripts/deps.sh installs nodejs)";
  struct stat st;
  if (::stat((nodeTools() + "/node_modules/" + package).c_str(), &st) != 0)
    return "npm package " + package + " is not in " + nodeTools() + "/node_modules (scripts/deps.sh installs it)";
  return "";
}
std::string nodeCmd(const std::string& script) {
  return "PDEANIM_NODE_TOOLS='" + nodeTools() + "' node " + std::string(PDEANIM_SCRIPTS_DIR) + "/" + script;
}

// encode --gltf FILE, decode to PC2, compare with the reader's own sampling of FILE.
// Returns the report; *max_err the largest distance measured.
json encodeGltfAndCheckBound(Gltf* t, const std::string& file, double* max_err, io::GltfReadInfo* info = nullptr) {
  const std::string out = file + ".pdeanim", pc2 = file + ".pc2";
  CmdResult r = t->run("encode --gltf " + file + " -o " + out + " --max-error 1e-3 --quiet --json -");
  EXPECT_EQ(r.code, 0) << r.err;
  if (r.code != 0) return json();
  const json rep = json::parse(r.out);
  r = t->run("decode " + out + " -o " + pc2);
  EXPECT_EQ(r.code, 0) << r.err;
  Animation ref;
  EXPECT_TRUE(io::readGltfAnimationFile(file, io::GltfReadOptions(), &ref, nullptr, info).ok());
  io::PointCache dec;
  EXPECT_TRUE(io::readPc2(pc2, &dec).ok());
  EXPECT_EQ(dec.sample_count, ref.frame_count);
  EXPECT_EQ(dec.point_count, ref.vertex_count);
  *max_err = testing_cli::maxDistance(dec.positions, ref.positions);
  EXPECT_LE(*max_err, rep["bound_abs"].get<double>());
  return rep;
}

// --- round trips ------------------------------------------------------------------------

TEST_F(Gltf, DecodeToGlbAndGltfAndEncodeBack) {
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/a.pc2").code, 0);
  io::PointCache ref;
  ASSERT_TRUE(io::readPc2(dir_ + "/a.pc2", &ref).ok());
  for (const char* ext : {"glb", "gltf"}) {
    const std::string g = dir_ + "/a." + ext;
    CmdResult r = run("decode " + dir_ + "/a.pdeanim -o " + g);
    ASSERT_EQ(r.code, 0) << r.err;
    // Float32 glTF: the reader gives back exactly the decoded frames (up to the
    // float32 rounding of base + displacement).
    Animation back;
    std::vector<double> times;
    ASSERT_TRUE(io::readGltfAnimationFile(g, io::GltfReadOptions(), &back, &times).ok());
    ASSERT_EQ(back.frame_count, ref.sample_count);
    ASSERT_EQ(back.vertex_count, ref.point_count);
    EXPECT_LE(testing_cli::maxDistance(back.positions, ref.positions), 1e-5) << ext;
    EXPECT_NEAR(back.fps, 60.0, 1e-3);
    EXPECT_NEAR(times[1], 1.0 / 60.0, 1e-6);
    // The glTF has normals and LINEAR weights.
    std::string text = slurp(g);
    EXPECT_NE(text.find("NORMAL"), std::string::npos);
    EXPECT_NE(text.find("LINEAR"), std::string::npos);
    double err = 0;
    const json rep = encodeGltfAndCheckBound(this, g, &err);
    EXPECT_EQ(rep["frames"].get<uint32_t>(), ref.sample_count);
  }
  // --fps resamples the glTF on decode, and on encode.
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/b.glb --fps 30").code, 0);
  // 39 / 60 s at 30 fps: 20 frames, then the last source time (the tail is kept).
  Animation b;
  std::vector<double> bt;
  ASSERT_TRUE(io::readGltfMorphFile(dir_ + "/b.glb", &b, &bt).ok());
  EXPECT_EQ(b.frame_count, (ref.sample_count - 1) / 2 + 2);
  EXPECT_NEAR(bt.back(), (ref.sample_count - 1) / 60.0, 1e-6);
  CmdResult r = run("encode --gltf " + dir_ + "/a.glb --fps 120 -o " + dir_ + "/c.pdeanim --quiet --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["frames"].get<uint32_t>(), 2 * (ref.sample_count - 1) + 1);
}

TEST_F(Gltf, CompressedGlbRoundTripsWithinTheQuantizationStep) {
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/a.pc2").code, 0);
  CmdResult r = run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/c.glb --gltf-compress");
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/p.glb").code, 0);
  const std::string text = slurp(dir_ + "/c.glb");
  EXPECT_NE(text.find("EXT_meshopt_compression"), std::string::npos);
  EXPECT_NE(text.find("KHR_mesh_quantization"), std::string::npos);
  EXPECT_LT(text.size(), slurp(dir_ + "/p.glb").size());
  io::PointCache ref;
  ASSERT_TRUE(io::readPc2(dir_ + "/a.pc2", &ref).ok());
  Animation src_anim;
  src_anim.vertex_count = ref.point_count;
  src_anim.frame_count = ref.sample_count;
  src_anim.positions = ref.positions;
  const double step = io::gltfMinInt16Step(src_anim);
  Animation back;
  ASSERT_TRUE(io::readGltfAnimationFile(dir_ + "/c.glb", io::GltfReadOptions(), &back).ok());
  ASSERT_EQ(back.frame_count, ref.sample_count);
  // Base and displacement are each rounded to the grid: at most one step per axis.
  EXPECT_LE(testing_cli::maxDistance(back.positions, ref.positions), 1.01 * std::sqrt(3.0) * step);
  double err = 0;
  encodeGltfAndCheckBound(this, dir_ + "/c.glb", &err);
  // Also as .gltf text with the meshopt data embedded.
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/c.gltf --gltf-compress").code, 0);
  Animation back2;
  ASSERT_TRUE(io::readGltfAnimationFile(dir_ + "/c.gltf", io::GltfReadOptions(), &back2).ok());
  EXPECT_EQ(back2.positions, back.positions);
}

TEST_F(Gltf, ObjSequenceRoundTripAndConnectivityErrors) {
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/a.pc2").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/f_%04d.obj").code, 0);
  CmdResult r = run("encode --obj-sequence '" + dir_ + "/f_%04d.obj' --fps 60 -o " + dir_ + "/s.pdeanim --quiet --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  const json rep = json::parse(r.out);
  io::PointCache ref;
  ASSERT_TRUE(io::readPc2(dir_ + "/a.pc2", &ref).ok());
  EXPECT_EQ(rep["frames"].get<uint32_t>(), ref.sample_count);
  ASSERT_EQ(run("decode " + dir_ + "/s.pdeanim -o " + dir_ + "/s.pc2").code, 0);
  io::PointCache back;
  ASSERT_TRUE(io::readPc2(dir_ + "/s.pc2", &back).ok());
  // The OBJ text rounds positions; the bound holds against what the OBJs say.
  Animation seq;
  ASSERT_TRUE(io::loadObjSequence(dir_ + "/f_%04d.obj", 60, &seq).ok());
  EXPECT_LE(testing_cli::maxDistance(back.positions, seq.positions), rep["bound_abs"].get<double>());

  // Starting at 1: frames f_0001..; the sequence ends at the first missing index.
  std::system(("mkdir " + dir_ + "/one && for i in 1 2 3; do cp " + dir_ + "/f_000$i.obj " + dir_ +
               "/one/g_$i.obj; done; cp " + dir_ + "/f_0009.obj " + dir_ + "/one/g_5.obj").c_str());
  Animation one;
  std::vector<std::string> files;
  ASSERT_TRUE(io::loadObjSequence(dir_ + "/one/g_%d.obj", 24, &one, &files).ok());
  EXPECT_EQ(one.frame_count, 3u);
  EXPECT_EQ(files.front(), dir_ + "/one/g_1.obj");

  // Frame 5 with another face list: an error naming f_0005.obj, nothing written.
  {
    io::ObjMesh m;
    ASSERT_TRUE(io::readObj(dir_ + "/f_0005.obj", &m).ok());
    std::swap(m.triangles[0], m.triangles[1]);
    ASSERT_TRUE(io::writeObj(dir_ + "/f_0005.obj", m.positions.data(), uint32_t(m.positions.size() / 3), m.triangles).ok());
  }
  r = run("encode --obj-sequence '" + dir_ + "/f_%04d.obj' -o " + dir_ + "/bad.pdeanim --quiet");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("f_0005.obj"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("face list"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(dir_ + "/bad.pdeanim"));
  // A frame with another vertex count.
  {
    io::ObjMesh m;
    ASSERT_TRUE(io::readObj(dir_ + "/f_0004.obj", &m).ok());
    m.positions.resize(m.positions.size() - 3);
    for (uint32_t& i : m.triangles) i = std::min<uint32_t>(i, uint32_t(m.positions.size() / 3 - 1));
    ASSERT_TRUE(io::writeObj(dir_ + "/f_0004.obj", m.positions.data(), uint32_t(m.positions.size() / 3), m.triangles).ok());
  }
  r = run("encode --obj-sequence '" + dir_ + "/f_%04d.obj' -o " + dir_ + "/bad.pdeanim --quiet");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("f_0004.obj"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(dir_ + "/bad.pdeanim"));
  // Bad patterns and missing first frames.
  EXPECT_EQ(run("encode --obj-sequence '" + dir_ + "/f.obj' -o " + dir_ + "/bad.pdeanim").code, 2);
  r = run("encode --obj-sequence '" + dir_ + "/none_%d.obj' -o " + dir_ + "/bad.pdeanim");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.lines(), 1u) << r.err;
}

TEST_F(Gltf, AnOutputIsNeverAFileTheSourceRead) {
  // Files found while reading (an OBJ sequence's frames, a .gltf's buffer) are inputs
  // too: naming one as the output is refused, and the file stays as it was.
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/f_%04d.obj").code, 0);
  const std::string frame = slurp(dir_ + "/f_0001.obj");
  CmdResult r = run("encode --obj-sequence '" + dir_ + "/f_%04d.obj' -o " + dir_ + "/f_0001.obj --quiet");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("refusing to overwrite an input"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir_ + "/f_0001.obj"), frame);
  r = run("encode --obj-sequence '" + dir_ + "/f_%04d.obj' -o " + dir_ + "/x.pdeanim --quiet --json " + dir_ +
          "/f_0002.obj");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_FALSE(exists(dir_ + "/x.pdeanim"));
  // A .gltf whose buffer is a file beside it.
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/a.gltf").code, 0);
  json g = json::parse(slurp(dir_ + "/a.gltf"));
  // The same bytes as the .gltf's data URI: the BIN chunk of the .glb of the same frames.
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/a.glb").code, 0);
  const std::string glb = slurp(dir_ + "/a.glb");
  ASSERT_GT(glb.size(), 28u);
  uint32_t json_len = 0, bin_len = 0;
  std::memcpy(&json_len, glb.data() + 12, 4);
  ASSERT_LE(28u + json_len, glb.size());
  std::memcpy(&bin_len, glb.data() + 20 + json_len, 4);
  ASSERT_LE(28u + json_len + bin_len, glb.size());
  const std::string bin = glb.substr(28 + json_len, bin_len);
  spit(dir_ + "/buf.bin", bin);
  g["buffers"][0]["uri"] = "buf.bin";
  spit(dir_ + "/ext.gltf", g.dump());
  ASSERT_EQ(run("encode --gltf " + dir_ + "/ext.gltf -o " + dir_ + "/ok.pdeanim --quiet").code, 0);
  r = run("encode --gltf " + dir_ + "/ext.gltf -o " + dir_ + "/buf.bin --quiet");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("refusing to overwrite an input"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir_ + "/buf.bin"), bin);
}

TEST_F(Gltf, MddRoundTripAndBadFiles) {
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/a.pc2").code, 0);
  CmdResult r = run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/a.mdd");
  ASSERT_EQ(r.code, 0) << r.err;
  io::MddCache mdd;
  io::PointCache pc2;
  ASSERT_TRUE(io::readMdd(dir_ + "/a.mdd", &mdd).ok());
  ASSERT_TRUE(io::readPc2(dir_ + "/a.pc2", &pc2).ok());
  EXPECT_EQ(mdd.positions, pc2.positions);
  EXPECT_NEAR(mdd.times[1], 1.0 / 60.0, 1e-7);
  // Big-endian on disk: the frame count's most significant byte comes first.
  const std::string bytes = slurp(dir_ + "/a.mdd");
  EXPECT_EQ(uint8_t(bytes[3]), pc2.sample_count & 0xff);
  EXPECT_EQ(bytes[0], 0);
  // MDD in: the fps comes from the times.
  r = run("encode --mesh " + dir_ + "/mesh.obj --mdd " + dir_ + "/a.mdd -o " + dir_ + "/m.pdeanim --quiet --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  json rep = json::parse(r.out);
  EXPECT_EQ(rep["frames"].get<uint32_t>(), pc2.sample_count);
  ASSERT_EQ(run("info " + dir_ + "/m.pdeanim --json").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/m.pdeanim -o " + dir_ + "/m.pc2").code, 0);
  io::PointCache back;
  ASSERT_TRUE(io::readPc2(dir_ + "/m.pc2", &back).ok());
  EXPECT_LE(testing_cli::maxDistance(back.positions, mdd.positions), rep["bound_abs"].get<double>());
  // PC2 round trip of the same file (as before).
  r = run("encode --mesh " + dir_ + "/mesh.obj --cache " + dir_ + "/a.pc2 -o " + dir_ + "/p.pdeanim --quiet --json -");
  ASSERT_EQ(r.code, 0) << r.err;

  // Non-uniform times: an error that says so, unless --fps is given.
  io::MddCache odd = mdd;
  odd.times[2] += 0.004f;
  ASSERT_TRUE(io::writeMdd(dir_ + "/odd.mdd", odd).ok());
  r = run("encode --mesh " + dir_ + "/mesh.obj --mdd " + dir_ + "/odd.mdd -o " + dir_ + "/bad.pdeanim --quiet");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("not uniform"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(dir_ + "/bad.pdeanim"));
  EXPECT_EQ(run("encode --mesh " + dir_ + "/mesh.obj --mdd " + dir_ + "/odd.mdd --fps 60 -o " + dir_ + "/ok.pdeanim --quiet").code, 0);
  // Truncated, and a header that does not match the length.
  spit(dir_ + "/short.mdd", bytes.substr(0, bytes.size() - 5));
  r = run("encode --mesh " + dir_ + "/mesh.obj --mdd " + dir_ + "/short.mdd -o " + dir_ + "/bad.pdeanim --quiet");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("needs"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(dir_ + "/bad.pdeanim"));
  // One source only.
  EXPECT_EQ(run("encode --mesh " + dir_ + "/mesh.obj --mdd " + dir_ + "/a.mdd --cache " + dir_ + "/a.pc2 -o " + dir_ + "/bad.pdeanim").code, 2);
  EXPECT_EQ(run("encode --gltf " + dir_ + "/a.mdd " + src() + " -o " + dir_ + "/bad.pdeanim").code, 2);
}

// --- the reader on hand-made files -------------------------------------------------------

std::string base64(const std::vector<uint8_t>& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < in.size(); i += 3) {
    uint32_t n = uint32_t(in[i]) << 16 | (i + 1 < in.size() ? uint32_t(in[i + 1]) << 8 : 0) | (i + 2 < in.size() ? in[i + 2] : 0);
    out += k[n >> 18 & 63];
    out += k[n >> 12 & 63];
    out += i + 1 < in.size() ? k[n >> 6 & 63] : '=';
    out += i + 2 < in.size() ? k[n & 63] : '=';
  }
  return out;
}

// One triangle, one morph target (+1 in z on every vertex), weights keyed at `keys`
// with `values` (per key: 1 value, or in/value/out for CUBICSPLINE).
struct Handmade {
  std::vector<uint8_t> bin;
  json j;
  template <typename T>
  size_t add(const std::vector<T>& v) {
    while (bin.size() % 4) bin.push_back(0);
    const size_t at = bin.size();
    bin.resize(at + v.size() * sizeof(T));
    std::memcpy(bin.data() + at, v.data(), v.size() * sizeof(T));
    j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", at}, {"byteLength", v.size() * sizeof(T)}});
    return j["bufferViews"].size() - 1;
  }
  Handmade(const std::vector<float>& keys, const std::vector<float>& values, const std::string& interp) {
    j["asset"] = {{"version", "2.0"}};
    j["bufferViews"] = json::array();
    const size_t pos = add(std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0});
    const size_t tgt = add(std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0, 1});
    const size_t idx = add(std::vector<uint16_t>{0, 1, 2});
    const size_t in = add(keys), out = add(values);
    j["accessors"] = json::array({{{"bufferView", pos}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}, {"min", {0, 0, 0}}, {"max", {1, 1, 0}}},
                      {{"bufferView", tgt}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}, {"min", {0, 0, 1}}, {"max", {0, 0, 1}}},
                      {{"bufferView", idx}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}},
                      {{"bufferView", in}, {"componentType", 5126}, {"count", keys.size()}, {"type", "SCALAR"},
                       {"min", {keys.front()}}, {"max", {keys.back()}}},
                      {{"bufferView", out}, {"componentType", 5126}, {"count", values.size()}, {"type", "SCALAR"}}});
    json prim = {{"attributes", {{"POSITION", 0}}}, {"indices", 2}};
    prim["targets"] = json::array({json{{"POSITION", 1}}});
    json mesh = {{"name", "tri"}};
    mesh["primitives"] = json::array({prim});
    j["meshes"] = json::array({mesh});
    j["nodes"] = json::array({json{{"mesh", 0}}});
    j["scenes"] = json::array({json{{"nodes", json::array({0})}}});
    json sampler = {{"input", 3}, {"output", 4}, {"interpolation", interp}};
    json channel = {{"sampler", 0}, {"target", {{"node", 0}, {"path", "weights"}}}};
    json anim;
    anim["samplers"] = json::array({sampler});
    anim["channels"] = json::array({channel});
    j["animations"] = json::array({anim});
  }
  std::string text() {
    json k = j;
    k["buffers"] = {{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(bin)}}};
    return k.dump();
  }
  Status read(Animation* a, io::GltfReadInfo* info = nullptr, double fps = 0) {
    const std::string t = text();
    io::GltfReadOptions o;
    o.fps = fps;
    return io::readGltfAnimation(reinterpret_cast<const uint8_t*>(t.data()), t.size(), o, a, nullptr, info);
  }
};

TEST(GltfReader, StepLinearCubicAndResampling) {
  Animation a;
  io::GltfReadInfo info;
  // LINEAR at uniform keys: the frames are the keys; z of vertex 0 = weight.
  Handmade lin({0, 0.5, 1.0}, {0, 1, 0.25}, "LINEAR");
  ASSERT_TRUE(lin.read(&a, &info).ok());
  ASSERT_EQ(a.frame_count, 3u);
  EXPECT_FLOAT_EQ(a.frame(1)[2], 1.0f);
  EXPECT_FLOAT_EQ(a.frame(2)[2], 0.25f);
  EXPECT_FALSE(info.resampled);
  EXPECT_DOUBLE_EQ(a.fps, 2.0);
  // --fps 4: in between, LINEAR blends and STEP holds.
  ASSERT_TRUE(lin.read(&a, &info, 4.0).ok());
  ASSERT_EQ(a.frame_count, 5u);
  EXPECT_FLOAT_EQ(a.frame(1)[2], 0.5f);
  Handmade step({0, 0.5, 1.0}, {0, 1, 0.25}, "STEP");
  ASSERT_TRUE(step.read(&a, &info, 4.0).ok());
  EXPECT_FLOAT_EQ(a.frame(1)[2], 0.0f);
  EXPECT_FLOAT_EQ(a.frame(3)[2], 1.0f);
  // Non-uniform keys (0, 0.25, 1): resampled at 1 / 0.25 = 4 fps, said in the info.
  Handmade odd({0, 0.25, 1.0}, {0, 1, 0}, "LINEAR");
  ASSERT_TRUE(odd.read(&a, &info).ok());
  EXPECT_TRUE(info.resampled);
  EXPECT_DOUBLE_EQ(a.fps, 4.0);
  ASSERT_EQ(a.frame_count, 5u);
  EXPECT_NEAR(a.frame(2)[2], 2.0 / 3.0, 1e-6);  // t = 0.5: a third of the way from 1 to 0
  // CUBICSPLINE: the values at the keys; between them the Hermite curve with the
  // tangents times the key interval. Keys 0, 1 with values 0, 1 and zero tangents:
  // 3u^2 - 2u^3; with both tangents 1: the straight line u.
  Handmade cubic({0, 1}, {0, 0, 0, 0, 1, 0}, "CUBICSPLINE");
  ASSERT_TRUE(cubic.read(&a, &info, 4.0).ok());
  ASSERT_EQ(a.frame_count, 5u);
  EXPECT_NEAR(a.frame(2)[2], 0.5, 1e-6);
  EXPECT_NEAR(a.frame(1)[2], 0.15625, 1e-6);  // 3u^2 - 2u^3 at u = 0.25
  Handmade cubic2({0, 1}, {0, 0, 1, 1, 1, 0}, "CUBICSPLINE");
  ASSERT_TRUE(cubic2.read(&a, &info, 4.0).ok());
  EXPECT_NEAR(a.frame(1)[2], 0.25, 1e-6);  // tangents 1 = the straight line
  EXPECT_EQ(info.interpolation, "CUBICSPLINE");
}

TEST(GltfReader, SparseQuantizedAndNodeTransforms) {
  Animation a;
  // The target as a sparse accessor with no bufferView: only vertex 2 moves, by 2 in y.
  Handmade h({0, 1}, {0, 1}, "LINEAR");
  const size_t si = h.add(std::vector<uint8_t>{2, 0, 0, 0});
  const size_t sv = h.add(std::vector<float>{0, 2, 0});
  h.j["accessors"][1] = {{"componentType", 5126}, {"count", 3}, {"type", "VEC3"},
                         {"sparse", {{"count", 1}, {"indices", {{"bufferView", si}, {"componentType", 5121}}},
                                     {"values", {{"bufferView", sv}}}}}};
  // Positions as normalized SHORT (KHR_mesh_quantization), vertex 1 at x = 32767 -> 1.
  const size_t q = h.add(std::vector<int16_t>{0, 0, 0, 0, 32767, 0, 0, 0, 0, 32767, 0, 0});
  h.j["bufferViews"][q]["byteStride"] = 8;
  h.j["accessors"][0] = {{"bufferView", q}, {"componentType", 5122}, {"normalized", true}, {"count", 3}, {"type", "VEC3"}};
  h.j["extensionsUsed"] = {"KHR_mesh_quantization"};  // SHORT positions are valid only with it
  // A parent translation and a node scale + 90 degree rotation about z.
  h.j["nodes"] = json::array({json{{"mesh", 0}, {"scale", {2, 2, 2}}, {"rotation", {0, 0, 0.70710678, 0.70710678}}},
                               json{{"translation", {10, 0, 0}}, {"children", json::array({1 - 1})}}});
  ASSERT_TRUE(h.read(&a).ok());
  // Vertex 1: local (1,0,0) -> scaled (2,0,0) -> rotated (0,2,0) -> (10,2,0).
  EXPECT_NEAR(a.frame(0)[3], 10.0, 1e-5);
  EXPECT_NEAR(a.frame(0)[4], 2.0, 1e-5);
  // Vertex 2 in frame 1: local (0,1+2,0) -> (0,6,0) -> (-6,0,0) -> (4,0,0).
  EXPECT_NEAR(a.frame(1)[6], 4.0, 1e-5);
  EXPECT_NEAR(a.frame(1)[7], 0.0, 1e-5);
  // Vertex 0 does not move.
  EXPECT_NEAR(a.frame(1)[0], 10.0, 1e-5);
}

TEST(GltfReader, AnimatedNodeTransformIsSampledAtTheUnionOfTheKeys) {
  // Weights keyed at 0 and 1; the node's translation at 0, 0.5 and 1 (x: 0, 4, 8).
  Handmade h({0, 1}, {0, 1}, "LINEAR");
  const size_t tk = h.add(std::vector<float>{0, 0.5f, 1});
  const size_t tv = h.add(std::vector<float>{0, 0, 0, 4, 0, 0, 8, 0, 0});
  h.j["accessors"].push_back({{"bufferView", tk}, {"componentType", 5126}, {"count", 3}, {"type", "SCALAR"}});
  h.j["accessors"].push_back({{"bufferView", tv}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}});
  h.j["animations"][0]["samplers"].push_back({{"input", 5}, {"output", 6}, {"interpolation", "LINEAR"}});
  h.j["animations"][0]["channels"].push_back({{"sampler", 1}, {"target", {{"node", 0}, {"path", "translation"}}}});
  Animation a;
  io::GltfReadInfo info;
  ASSERT_TRUE(h.read(&a, &info).ok());
  EXPECT_EQ(info.moving_nodes, 1u);
  ASSERT_EQ(a.frame_count, 3u);
  EXPECT_NEAR(a.frame(1)[0], 4.0, 1e-6);   // vertex 0 x at t = 0.5
  EXPECT_NEAR(a.frame(1)[2], 0.5, 1e-6);   // its z: weight 0.5
  EXPECT_NEAR(a.frame(2)[3], 9.0, 1e-6);   // vertex 1 (x = 1) at t = 1
}

TEST_F(Gltf, NonUniformKeysAreResampledWithAWarning) {
  Handmade odd({0, 0.25, 1.0}, {0, 1, 0}, "LINEAR");
  spit(dir_ + "/odd.gltf", odd.text());
  CmdResult r = run("encode --gltf " + dir_ + "/odd.gltf -o " + dir_ + "/odd.pdeanim --quiet --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("not uniform: resampled at 4 fps"), std::string::npos) << r.err;
  EXPECT_EQ(json::parse(r.out)["frames"].get<uint32_t>(), 5u);
  // --fps: no warning.
  r = run("encode --gltf " + dir_ + "/odd.gltf --fps 8 -o " + dir_ + "/odd8.pdeanim --quiet --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(json::parse(r.out)["frames"].get<uint32_t>(), 9u);
}

TEST(GltfReader, CountsAreCheckedBeforeAllocating) {
  Animation a;
  // An accessor of 10^8 zeros (no bufferView) in a file of a few hundred bytes.
  Handmade h({0, 1}, {0, 1}, "LINEAR");
  h.j["accessors"][0] = {{"componentType", 5126}, {"count", 100000000}, {"type", "VEC3"}};
  EXPECT_EQ(h.read(&a).code(), ErrorCode::LimitExceeded);
  // A meshopt view that claims a terabyte when decoded.
  Handmade m({0, 1}, {0, 1}, "LINEAR");
  m.j["bufferViews"][0]["byteLength"] = uint64_t(1) << 40;
  m.j["bufferViews"][0]["extensions"]["EXT_meshopt_compression"] = {
      {"buffer", 0}, {"byteOffset", 0}, {"byteLength", 8}, {"byteStride", 12}, {"count", 3}, {"mode", "ATTRIBUTES"}};
  const Status st = m.read(&a);
  EXPECT_EQ(st.code(), ErrorCode::LimitExceeded) << st.toString();
}

TEST(GltfReader, SeveralPrimitivesAreMergedWithOffsetIndices) {
  Handmade h({0, 1}, {0, 1}, "LINEAR");
  json prim = h.j["meshes"][0]["primitives"][0];
  h.j["meshes"][0]["primitives"].push_back(prim);
  Animation a;
  ASSERT_TRUE(h.read(&a).ok());
  EXPECT_EQ(a.vertex_count, 6u);
  EXPECT_EQ(a.triangles, (std::vector<uint32_t>{0, 1, 2, 3, 4, 5}));
  // A primitive with another number of targets is an error.
  h.j["meshes"][0]["primitives"][1].erase("targets");
  EXPECT_FALSE(h.read(&a).ok());
}

// --- malformed and unsupported inputs ----------------------------------------------------

TEST_F(Gltf, MalformedAndUnsupportedFilesFailInOneLine) {
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/a.glb").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/a.gltf").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/z.glb --gltf-compress").code, 0);
  const std::string out = dir_ + "/bad.pdeanim";
  auto expectFail = [&](const std::string& file, const std::string& words, int code = 1) {
    CmdResult r = run("encode --gltf " + file + " -o " + out + " --quiet");
    EXPECT_EQ(r.code, code) << file << ": " << r.err;
    EXPECT_EQ(r.lines(), 1u) << r.err;
    EXPECT_NE(r.err.find(words), std::string::npos) << "expected '" << words << "' in: " << r.err;
    EXPECT_FALSE(exists(out));
  };
  // Truncated .glb files, plain and compressed.
  for (const char* name : {"a.glb", "z.glb"}) {
    const std::string glb = slurp(dir_ + "/" + name);
    for (size_t n : {size_t(10), size_t(30), glb.size() / 2, glb.size() - 4}) {
      spit(dir_ + "/cut.glb", glb.substr(0, n));
      expectFail(dir_ + "/cut.glb", "glTF");
    }
  }
  // Edits of the .gltf JSON.
  const json base = json::parse(slurp(dir_ + "/a.gltf"));
  auto edited = [&](const std::function<void(json&)>& edit) {
    json j = base;
    edit(j);
    spit(dir_ + "/e.gltf", j.dump());
    return dir_ + "/e.gltf";
  };
  const int pos = base["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<int>();
  expectFail(edited([&](json& j) { j["accessors"][pos]["count"] = 1000000; }), "run past the end");
  expectFail(edited([&](json& j) { j["accessors"][pos]["byteOffset"] = 1 << 30; }), "run past the end");
  expectFail(edited([&](json& j) { j["bufferViews"][0]["byteOffset"] = 1 << 30; }), "runs past the end");
  expectFail(edited([&](json& j) { j["accessors"][pos]["componentType"] = 5124; }), "not a glTF component type");
  const int input = base["animations"][0]["samplers"][0]["input"].get<int>();
  expectFail(edited([&](json& j) { j["accessors"][input]["componentType"] = 5123; }), "where FLOAT (5126) is expected");
  expectFail(edited([&](json& j) { j["accessors"][pos]["type"] = "VEC2"; }), "expected VEC3");
  expectFail(edited([&](json& j) { j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 999; }), "does not exist");
  // Out-of-range index: every VEC3 accessor shortened to 3 elements.
  expectFail(edited([&](json& j) {
               for (auto& a : j["accessors"])
                 if (a["type"] == "VEC3") a["count"] = 3;
             }),
             "out of range");
  // Missing buffer.
  expectFail(edited([&](json& j) { j["buffers"][0]["uri"] = "nothere.bin"; }), "cannot read 'nothere.bin'");
  expectFail(edited([&](json& j) { j["buffers"][0].erase("uri"); }), "has no uri");
  expectFail(edited([&](json& j) { j["buffers"][0]["byteLength"] = j["buffers"][0]["byteLength"].get<size_t>() + 100; }),
             "byteLength says");
  // Unsupported content, named.
  expectFail(edited([&](json& j) { j["meshes"][0]["primitives"][0]["mode"] = 5; }), "TRIANGLE_STRIP");
  expectFail(edited([&](json& j) {
               j["nodes"][0]["skin"] = 0;
               j["skins"] = json::array({json{{"joints", json::array({0})}}});
             }),
             "skin");
  // A rotation channel whose output is the weights' SCALAR accessor.
  expectFail(edited([&](json& j) { j["animations"][0]["channels"][0]["target"]["path"] = "rotation"; }), "expected VEC4");
  expectFail(edited([&](json& j) { j["animations"][0]["channels"][0]["target"]["path"] = "pointer"; }),
             "channel path 'pointer' is not supported");
  expectFail(edited([&](json& j) { j["meshes"][0]["primitives"][0].erase("targets"); }),
             "animates the weights of a mesh without morph targets");
  expectFail(edited([&](json& j) {
               j["meshes"][0]["primitives"][0].erase("targets");
               j.erase("animations");
             }),
             "no mesh instanced by a node has morph targets, a skin or an animation");
  expectFail(edited([&](json& j) { j.erase("animations"); }), "no animation drives its weights");
  // Two animated meshes: an error listing them; --mesh-name picks one.
  const std::string two = edited([&](json& j) {
    json m = j["meshes"][0];
    m["name"] = "second";
    j["meshes"].push_back(m);
    j["nodes"].push_back({{"mesh", 1}});
    j["scenes"][0]["nodes"].push_back(1);
    json ch = j["animations"][0]["channels"][0];
    ch["target"]["node"] = 1;
    j["animations"][0]["channels"].push_back(ch);
  });
  expectFail(two, "several animated meshes ('pdeanim', 'second'): choose one with --mesh-name");
  CmdResult r = run("encode --gltf " + two + " --mesh-name second -o " + out + " --quiet");
  EXPECT_EQ(r.code, 0) << r.err;
  std::remove(out.c_str());
  r = run("encode --gltf " + two + " --mesh-name third -o " + out + " --quiet");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("no mesh or node named 'third'"), std::string::npos) << r.err;
  // Not glTF at all.
  expectFail(dir_ + "/mesh.obj", "neither a .glb");
  // decode: glTF times must increase from 0; --gltf-compress only for glTF outputs.
  EXPECT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/t.glb --times 0.1,0.05").code, 2);
  EXPECT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/t.glb --times -0.1,0.05").code, 2);
  EXPECT_FALSE(exists(dir_ + "/t.glb"));
  EXPECT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/t.glb --times 0,0.05,0.2").code, 0);
  EXPECT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/x.pc2 --gltf-compress").code, 2);
}

// --- the Khronos validator on our output ---------------------------------------------------

TEST_F(Gltf, DecodedGlbAndGltfPassTheKhronosValidator) {
  const std::string missing = nodeMissing("gltf-validator");
  if (!missing.empty()) {
    GTEST_SKIP() << "glTF-Validator not run: " << missing;
  }
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  const std::vector<std::string> outputs = {"p.glb", "p.gltf", "c.glb --gltf-compress", "c.gltf --gltf-compress"};
  std::string files;
  for (const std::string& args : outputs) {
    ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/" + args).code, 0);
    files += " " + dir_ + "/" + args.substr(0, args.find(' '));
  }
  const std::string report = dir_ + "/validator.json";
  ASSERT_EQ(std::system((nodeCmd("gltf_validate.cjs") + files + " > " + report).c_str()), 0);
  std::ifstream lines(report);
  std::string line;
  size_t n = 0;
  for (; std::getline(lines, line) && n < outputs.size(); ++n) {
    const json j = json::parse(line);
    EXPECT_EQ(j["errors"].get<int>(), 0) << outputs[n] << ": " << j.dump();
    std::printf("glTF-Validator %s: %d errors, %d warnings, %d infos, %d hints\n", outputs[n].c_str(),
                j["errors"].get<int>(), j["warnings"].get<int>(), j["infos"].get<int>(), j["hints"].get<int>());
  }
  EXPECT_EQ(n, outputs.size());
}

// --- files written by other tools -----------------------------------------------------------

TEST_F(Gltf, GltfpackCompressedFilesEncodeWithinTheBound) {
  if (!haveProgram("gltfpack")) {
    GTEST_SKIP() << "gltfpack is not installed (Debian package gltfpack; scripts/deps.sh)";
  }
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/in.glb").code, 0);
  for (const std::string& flags : {std::string("-cc"), std::string("-c"), std::string("")}) {
    const std::string packed = dir_ + "/packed" + (flags.empty() ? "_q" : flags) + ".glb";
    ASSERT_EQ(std::system(("gltfpack -i " + dir_ + "/in.glb -o " + packed + " " + flags + " > /dev/null 2>&1").c_str()), 0)
        << "gltfpack " << flags;
    double err = 0;
    io::GltfReadInfo info;
    const json rep = encodeGltfAndCheckBound(this, packed, &err, &info);
    ASSERT_FALSE(rep.is_null());
    if (flags == "-cc") {
      EXPECT_NE(slurp(packed).find("EXT_meshopt_compression"), std::string::npos);
    }
    EXPECT_NE(slurp(packed).find("KHR_mesh_quantization"), std::string::npos);
    std::printf("gltfpack %s: %u vertices, %u frames (%u keys, %s), max error %.4g <= bound %.4g; %zu bytes .glb -> "
                "%zu bytes .pdeanim\n",
                flags.empty() ? "(quantized)" : flags.c_str(), rep["vertices"].get<uint32_t>(), rep["frames"].get<uint32_t>(),
                info.keys, info.interpolation.c_str(), err, rep["bound_abs"].get<double>(), slurp(packed).size(),
                rep["bytes"].get<size_t>());
  }
}

TEST_F(Gltf, GltfTransformAuthoredFileEncodesWithinTheBound) {
  const std::string missing = nodeMissing("@gltf-transform/core");
  if (!missing.empty()) {
    GTEST_SKIP() << "@gltf-transform/core file not made: " << missing;
  }
  const std::string file = dir_ + "/authored.glb";
  ASSERT_EQ(std::system((nodeCmd("gltf_author.cjs") + " " + file).c_str()), 0);
  double err = 0;
  io::GltfReadInfo info;
  const json rep = encodeGltfAndCheckBound(this, file, &err, &info);
  ASSERT_FALSE(rep.is_null());
  EXPECT_EQ(info.primitives, 2u);
  EXPECT_EQ(info.targets, 3u);
  EXPECT_EQ(info.interpolation, "CUBICSPLINE");
  EXPECT_EQ(rep["vertices"].get<uint32_t>(), 72u + 84u);
  EXPECT_EQ(rep["frames"].get<uint32_t>(), 13u);
  // Vertex 0 of frame 0 is the local origin: the parent's and the node's translation.
  Animation a;
  ASSERT_TRUE(io::readGltfAnimationFile(file, io::GltfReadOptions(), &a).ok());
  EXPECT_NEAR(a.frame(0)[0], 10.5, 1e-5);
  EXPECT_NEAR(a.frame(0)[1], -1.0, 1e-5);
  EXPECT_NEAR(a.frame(0)[2], 2.0, 1e-5);
  EXPECT_NEAR(a.fps, 24.0, 1e-3);
  std::printf("@gltf-transform/core: %u vertices, %u frames, max error %.4g <= bound %.4g; %zu bytes .glb -> %zu bytes "
              ".pdeanim\n",
              rep["vertices"].get<uint32_t>(), rep["frames"].get<uint32_t>(), err, rep["bound_abs"].get<double>(),
              slurp(file).size(), rep["bytes"].get<size_t>());
}

TEST_F(Gltf, SkinnedAndNodeAnimatedFileFromGltfTransformIsSampledWithLinearBlendSkinning) {
  const std::string missing = nodeMissing("@gltf-transform/core");
  if (!missing.empty()) {
    GTEST_SKIP() << "@gltf-transform/core file not made: " << missing;
  }
  const std::string file = dir_ + "/skinned.glb";
  ASSERT_EQ(std::system((nodeCmd("gltf_author.cjs") + " " + file + " --skin").c_str()), 0);
  Animation a;
  io::GltfReadInfo info;
  ASSERT_TRUE(io::readGltfAnimationFile(file, io::GltfReadOptions(), &a, nullptr, &info).ok());
  EXPECT_TRUE(info.skinned);
  EXPECT_EQ(info.moving_nodes, 2u);
  ASSERT_EQ(a.frame_count, 9u);
  ASSERT_EQ(a.vertex_count, 22u);
  EXPECT_NEAR(a.fps, 30.0, 1e-3);
  // Frame 0 is the bind pose: vertex 20 at (0, 1, 0).
  EXPECT_NEAR(a.frame(0)[60], 0.0, 1e-5);
  EXPECT_NEAR(a.frame(0)[61], 1.0, 1e-5);
  // Last frame: the upper joint turned 90 degrees about z around (0, 0.5, 0), the
  // skeleton moved 0.25 in x: (0, 1, 0) -> (-0.5, 0.5, 0) -> (-0.25, 0.5, 0). Vertex 0
  // (weight 1 on the lower joint) only moves with the skeleton.
  EXPECT_NEAR(a.frame(8)[60], -0.25, 1e-5);
  EXPECT_NEAR(a.frame(8)[61], 0.5, 1e-5);
  EXPECT_NEAR(a.frame(8)[0], 0.25, 1e-5);
  EXPECT_NEAR(a.frame(8)[1], 0.0, 1e-5);
  double err = 0;
  const json rep = encodeGltfAndCheckBound(this, file, &err);
  ASSERT_FALSE(rep.is_null());
  std::printf("@gltf-transform/core skinned: %u vertices, %u frames, max error %.4g <= bound %.4g; %zu bytes .glb -> "
              "%zu bytes .pdeanim\n",
              rep["vertices"].get<uint32_t>(), rep["frames"].get<uint32_t>(), err, rep["bound_abs"].get<double>(),
              slurp(file).size(), rep["bytes"].get<size_t>());
}

}  // namespace
}  // namespace pdeanim
