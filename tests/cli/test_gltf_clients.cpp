// What users of real clients hit (Blender, three.js): glTF files with several
// animations (Blender's "Selected Objects" export writes a constant node transform
// first, then the morph weights), and the glTF that decode writes for them.
//
// The inputs are made here: a .glb with the structure of Blender's export (a 3 x 3 grid,
// one-hot shape keys, animation 0 'Grid' = the node's own constant translation,
// animation 1 'KeyAction' = the weights).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/cli_fixture.h"
#include "tools/io/animation_io.h"
#include "tools/io/gltf.h"

namespace pdeanim {
namespace {

using nlohmann::json;
using testing_cli::CmdResult;
class GltfClients : public testing_cli::CliFixture {
 public:
  using CliFixture::run;
};

// A .glb in memory: JSON + one BIN buffer, built view by view.
struct GlbBuilder {
  std::vector<uint8_t> bin;
  json j;
  GlbBuilder() {
    j["asset"] = {{"version", "2.0"}, {"generator", "pdeanim tests"}};
    j["bufferViews"] = json::array();
    j["accessors"] = json::array();
  }
  template <typename T>
  size_t accessor(const std::vector<T>& v, int component, const std::string& type, size_t count) {
    while (bin.size() % 4) bin.push_back(0);
    const size_t at = bin.size();
    bin.resize(at + v.size() * sizeof(T));
    std::memcpy(bin.data() + at, v.data(), v.size() * sizeof(T));
    j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", at}, {"byteLength", v.size() * sizeof(T)}});
    json a = {{"bufferView", j["bufferViews"].size() - 1}, {"componentType", component}, {"count", count}, {"type", type}};
    if (type == "VEC3" || type == "SCALAR") {
      const size_t w = type == "VEC3" ? 3 : 1;
      std::vector<double> lo(w, 1e30), hi(w, -1e30);
      for (size_t i = 0; i < v.size(); ++i) {
        lo[i % w] = std::min(lo[i % w], double(v[i]));
        hi[i % w] = std::max(hi[i % w], double(v[i]));
      }
      if (component == 5126 || type == "SCALAR") {
        a["min"] = lo;
        a["max"] = hi;
      }
    }
    j["accessors"].push_back(a);
    return j["accessors"].size() - 1;
  }
  std::vector<uint8_t> glb() const {
    json k = j;
    while (k.dump().size() % 4) k["asset"]["generator"] = k["asset"]["generator"].get<std::string>() + " ";
    std::vector<uint8_t> b = bin;
    while (b.size() % 4) b.push_back(0);
    k["buffers"] = json::array({{{"byteLength", b.size()}}});
    std::string text = k.dump();
    while (text.size() % 4) text += ' ';
    std::vector<uint8_t> out;
    auto le32 = [&](uint32_t v) {
      for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
    };
    le32(0x46546C67);
    le32(2);
    le32(static_cast<uint32_t>(12 + 8 + text.size() + 8 + b.size()));
    le32(static_cast<uint32_t>(text.size()));
    le32(0x4E4F534A);
    out.insert(out.end(), text.begin(), text.end());
    le32(static_cast<uint32_t>(b.size()));
    le32(0x004E4942);
    out.insert(out.end(), b.begin(), b.end());
    return out;
  }
  void write(const std::string& path) const {
    const std::vector<uint8_t> b = glb();
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), b.size());
  }
};

// Blender's "Selected Objects" export in small: a 3 x 3 grid, K one-hot shape keys
// (key k lifts z by 0.2 k (i mod 3) / 2) keyed at 24 fps, and two animations: 'Grid'
// (a constant translation equal to the node's) first, then 'KeyAction' (the weights).
// With `same_channel`, the second animation moves the translation too.
GlbBuilder blenderLike(bool same_channel = false) {
  GlbBuilder g;
  const int K = 4;
  std::vector<float> pos;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) pos.insert(pos.end(), {float(c) * 0.5f, 0.0f, float(r) * 0.5f});
  std::vector<uint16_t> idx;
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c) {
      const uint16_t a = static_cast<uint16_t>(3 * r + c);
      idx.insert(idx.end(), {a, static_cast<uint16_t>(a + 3), static_cast<uint16_t>(a + 1), static_cast<uint16_t>(a + 1),
                             static_cast<uint16_t>(a + 3), static_cast<uint16_t>(a + 4)});
    }
  const size_t p = g.accessor(pos, 5126, "VEC3", 9);
  const size_t ix = g.accessor(idx, 5123, "SCALAR", idx.size());
  json targets = json::array();
  for (int k = 1; k <= K; ++k) {
    std::vector<float> d;
    for (int i = 0; i < 9; ++i) d.insert(d.end(), {0.0f, 0.2f * k * float(i % 3) / 2.0f, 0.0f});
    targets.push_back({{"POSITION", g.accessor(d, 5126, "VEC3", 9)}});
  }
  g.j["meshes"] = json::array({{{"name", "Grid"}, {"primitives", json::array({{{"attributes", {{"POSITION", p}}},
                                                                                {"indices", ix}, {"targets", targets}}})},
                                {"weights", std::vector<float>(K, 0.0f)}}});
  g.j["nodes"] = json::array({{{"name", "Grid"}, {"mesh", 0}, {"translation", {1.0, 0.0, 0.0}}}});
  g.j["scenes"] = json::array({{{"nodes", json::array({0})}}});
  g.j["scene"] = 0;
  // Frames 1..K at 24 fps; key k one-hot on shape key k (Blender keys frame 1 as time 0).
  std::vector<float> times, weights, trans;
  for (int f = 0; f < K; ++f) {
    times.push_back(float(f) / 24.0f);
    for (int k = 0; k < K; ++k) weights.push_back(k == f ? 1.0f : 0.0f);
    trans.insert(trans.end(), {1.0f, same_channel ? 0.1f * f : 0.0f, 0.0f});
  }
  const size_t in = g.accessor(times, 5126, "SCALAR", K);
  const size_t const_tr = g.accessor(std::vector<float>{1, 0, 0, 1, 0, 0}, 5126, "VEC3", 2);
  const size_t in2 = g.accessor(std::vector<float>{0.0f, float(K - 1) / 24.0f}, 5126, "SCALAR", 2);
  const size_t w = g.accessor(weights, 5126, "SCALAR", weights.size());
  json grid = {{"name", "Grid"},
               {"samplers", json::array({{{"input", in2}, {"output", const_tr}, {"interpolation", "LINEAR"}}})},
               {"channels", json::array({{{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}}})}};
  json key = {{"name", "KeyAction"},
              {"samplers", json::array({{{"input", in}, {"output", w}, {"interpolation", "LINEAR"}}})},
              {"channels", json::array({{{"sampler", 0}, {"target", {{"node", 0}, {"path", "weights"}}}}})}};
  if (same_channel) {
    const size_t tr = g.accessor(trans, 5126, "VEC3", K);
    key["samplers"].push_back({{"input", in}, {"output", tr}, {"interpolation", "LINEAR"}});
    key["channels"].push_back({{"sampler", 1}, {"target", {{"node", 0}, {"path", "translation"}}}});
    grid["samplers"][0]["output"] = g.accessor(std::vector<float>{1, 0, 0, 1, 0.5f, 0}, 5126, "VEC3", 2);
  }
  g.j["animations"] = json::array({grid, key});
  return g;
}

Status readGlb(const GlbBuilder& g, const std::string& animation, Animation* a, io::GltfReadInfo* info) {
  const std::vector<uint8_t> b = g.glb();
  io::GltfReadOptions o;
  o.animation = animation;
  return io::readGltfAnimation(b.data(), b.size(), o, a, nullptr, info);
}

// Largest distance of any vertex between frame f and frame 0.
double motion(const Animation& a) {
  double worst = 0;
  for (uint32_t f = 1; f < a.frame_count; ++f)
    for (uint32_t i = 0; i < a.vertex_count; ++i) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += std::pow(double(a.frame(f)[3 * i + k]) - a.frame(0)[3 * i + k], 2);
      worst = std::max(worst, std::sqrt(d2));
    }
  return worst;
}

TEST(GltfAnimationChoice, TheAnimationThatMovesTheMeshIsReadNotTheFirst) {
  Animation a;
  io::GltfReadInfo info;
  ASSERT_TRUE(readGlb(blenderLike(), "", &a, &info).ok());
  EXPECT_EQ(info.animations, "1 'KeyAction'");
  EXPECT_EQ(info.animation_count, 2u);
  EXPECT_TRUE(info.warnings.empty());
  ASSERT_EQ(a.frame_count, 4u);
  // Frame 3 (key 4 at weight 1): vertex 2 (i mod 3 = 2) is lifted by 0.8 in y, at x = 1 + 1;
  // frame 0 has key 1 (0.2), so the largest motion from frame 0 is 0.6.
  EXPECT_NEAR(a.frame(3)[3 * 2 + 1], 0.8, 1e-6);
  EXPECT_NEAR(a.frame(3)[3 * 2 + 0], 2.0, 1e-6);
  EXPECT_NEAR(motion(a), 0.6, 1e-6);
}

TEST(GltfAnimationChoice, AnimationByNameOrIndexAndAStaticResultIsAWarning) {
  Animation a;
  io::GltfReadInfo info;
  ASSERT_TRUE(readGlb(blenderLike(), "1", &a, &info).ok());
  EXPECT_NEAR(motion(a), 0.6, 1e-6);
  ASSERT_TRUE(readGlb(blenderLike(), "Grid", &a, &info).ok());
  EXPECT_EQ(motion(a), 0.0);
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_NE(info.warnings[0].find("does not move"), std::string::npos) << info.warnings[0];
  EXPECT_NE(info.warnings[0].find("1 'KeyAction' moves it"), std::string::npos) << info.warnings[0];
  // An unknown animation: the error lists them all.
  const Status st = readGlb(blenderLike(), "Walk", &a, &info);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("0 'Grid', 1 'KeyAction'"), std::string::npos) << st.message();
  EXPECT_FALSE(readGlb(blenderLike(), "2", &a, &info).ok());
}

TEST(GltfAnimationChoice, TwoAnimationsMovingOneChannelAreAnErrorThatListsThem) {
  Animation a;
  io::GltfReadInfo info;
  const Status st = readGlb(blenderLike(true), "", &a, &info);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("--animation"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("0 'Grid', 1 'KeyAction'"), std::string::npos) << st.message();
  ASSERT_TRUE(readGlb(blenderLike(true), "KeyAction", &a, &info).ok());
  EXPECT_GT(motion(a), 0.6);
}

TEST_F(GltfClients, EncodeReadsTheMovingAnimationAndSaysWhich) {
  const std::string in = dir_ + "/selected.glb", out = dir_ + "/selected.pdeanim", pc2 = dir_ + "/selected.pc2";
  blenderLike().write(in);
  CmdResult r = run("encode --gltf " + in + " -o " + out + " --max-error 1e-3");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("read animation 1 'KeyAction' of the 2"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  ASSERT_EQ(run("decode " + out + " -o " + pc2).code, 0);
  io::PointCache c;
  ASSERT_TRUE(io::readPc2(pc2, &c).ok());
  ASSERT_EQ(c.sample_count, 4u);
  Animation dec;
  dec.vertex_count = c.point_count;
  dec.frame_count = c.sample_count;
  dec.positions = c.positions;
  EXPECT_NEAR(motion(dec), 0.6, 2e-3);
  // --animation Grid: a static file, with one warning line that names the moving one.
  r = run("encode --gltf " + in + " -o " + out + " --animation Grid --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("warning: mesh 'Grid' does not move"), std::string::npos) << r.err;
  r = run("encode --gltf " + in + " -o " + dir_ + "/x.pdeanim --animation Walk");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("0 'Grid', 1 'KeyAction'"), std::string::npos) << r.err;
}

// --- what decode writes ------------------------------------------------------------------

// The JSON and BIN chunks of a .glb.
bool splitGlb(const std::string& bytes, json* j, std::string* bin) {
  if (bytes.size() < 20) return false;
  auto le32 = [&](size_t at) {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t(uint8_t(bytes[at + i])) << (8 * i);
    return v;
  };
  const size_t jn = le32(12);
  *j = json::parse(bytes.substr(20, jn));
  if (20 + jn + 8 <= bytes.size()) *bin = bytes.substr(20 + jn + 8, le32(20 + jn));
  return true;
}

// Positions as a glTF viewer computes them from a .glb decode wrote without
// EXT_meshopt_compression: at key time k the one-hot weights select target k, so frame k
// = node.scale x (POSITION + target_k) + node.translation, each value float32 (FLOAT) or
// a normalized SHORT n / 32767 (KHR_mesh_quantization), the sum in float32.
std::vector<float> viewerFrames(const std::string& path, uint32_t* frames, uint32_t* vertices) {
  json j;
  std::string bin;
  EXPECT_TRUE(splitGlb(testing_cli::slurp(path), &j, &bin));
  const json& prim = j["meshes"][0]["primitives"][0];
  auto read = [&](size_t acc) {
    const json& a = j["accessors"][acc];
    const json& v = j["bufferViews"][a["bufferView"].get<size_t>()];
    const size_t count = a["count"], ct = a["componentType"];
    const size_t size = ct == 5126 ? 4 : 2, stride = v.value("byteStride", size_t(3 * size));
    const size_t base = v.value("byteOffset", size_t(0)) + a.value("byteOffset", size_t(0));
    std::vector<float> out(3 * count);
    for (size_t i = 0; i < count; ++i)
      for (size_t c = 0; c < 3; ++c) {
        const char* p = bin.data() + base + i * stride + c * size;
        if (ct == 5126) {
          std::memcpy(&out[3 * i + c], p, 4);
        } else {
          int16_t n;
          std::memcpy(&n, p, 2);
          out[3 * i + c] = std::max(float(n) / 32767.0f, -1.0f);
        }
      }
    return out;
  };
  const json& node = j["nodes"][0];
  float scale[3] = {1, 1, 1}, offset[3] = {0, 0, 0};
  for (int c = 0; c < 3; ++c) {
    if (node.contains("scale")) scale[c] = node["scale"][c].get<float>();
    if (node.contains("translation")) offset[c] = node["translation"][c].get<float>();
  }
  const std::vector<float> base = read(prim["attributes"]["POSITION"]);
  const size_t V = base.size() / 3, T = prim.contains("targets") ? prim["targets"].size() : 0;
  *frames = static_cast<uint32_t>(T + 1);
  *vertices = static_cast<uint32_t>(V);
  std::vector<float> out;
  for (size_t k = 0; k <= T; ++k) {
    const std::vector<float> d = k == 0 ? std::vector<float>(base.size(), 0.0f) : read(prim["targets"][k - 1]["POSITION"]);
    for (size_t i = 0; i < base.size(); ++i) out.push_back(scale[i % 3] * (base[i] + d[i]) + offset[i % 3]);
  }
  return out;
}


// "... at most X from the source ..." in decode's line.
double printedTotal(const std::string& out) {
  const std::string key = "at most ";
  const size_t at = out.rfind(key, out.find(" from the source"));
  return at == std::string::npos ? 1e30 : std::atof(out.c_str() + at + key.size());
}

TEST_F(GltfClients, CompressedGlbKeepsTheFilesBoundAgainstTheSource) {
  // A loose encode leaves room for int16 steps, a tight one does not (float32 then).
  for (const char* bound : {"1e-5", "1e-3", "2e-2"}) {
    CmdResult r = run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet --json - --max-error " + bound);
    ASSERT_EQ(r.code, 0) << r.err;
    const double bound_abs = json::parse(r.out)["bound_abs"].get<double>();
    io::PointCache source;
    ASSERT_TRUE(io::readPc2(dir_ + "/anim.pc2", &source).ok());
    for (const std::string mode : {"quant", "meshopt"}) {
      const std::string glb = dir_ + "/c_" + mode + ".glb";
      r = run("decode " + dir_ + "/a.pdeanim -o " + glb + " --gltf-compress=" + mode);
      ASSERT_EQ(r.code, 0) << r.err;
      EXPECT_LE(printedTotal(r.out), bound_abs) << r.out;
      Animation back;
      ASSERT_TRUE(io::readGltfMorphFile(glb, &back).ok());
      EXPECT_LE(testing_cli::maxDistance(back.positions, source.positions), bound_abs) << mode << " " << bound;
      const std::string text = testing_cli::slurp(glb);
      EXPECT_EQ(text.find("EXT_meshopt_compression") != std::string::npos, mode == "meshopt");
      if (mode == "quant") {
        uint32_t F = 0, V = 0;
        const std::vector<float> view = viewerFrames(glb, &F, &V);
        EXPECT_EQ(F, source.sample_count);
        EXPECT_LE(testing_cli::maxDistance(view, source.positions), bound_abs) << bound;
        // At 2e-2 the bound leaves room for int16 steps.
        if (std::string(bound) == "2e-2") {
          EXPECT_NE(text.find("KHR_mesh_quantization"), std::string::npos);
        }
      }
    }
  }
  CmdResult r = run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/x.glb --gltf-compress=draco");
  EXPECT_EQ(r.code, 2);
}

TEST_F(GltfClients, EncodeReserveLeavesRoomForInt16StepsWithinTheUsersBound) {
  // --reserve 0.3 encodes to 0.7 x the bound and leaves the rest to decode's int16 steps:
  // a coarser step than without it, the total still within the user's bound.
  io::PointCache source;
  ASSERT_TRUE(io::readPc2(dir_ + "/anim.pc2", &source).ok());
  auto step = [](const std::string& out) {
    const size_t at = out.find("(step ");
    return at == std::string::npos ? 0.0 : std::atof(out.c_str() + at + 6);
  };
  double steps[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    CmdResult r = run("encode " + src() + " -o " + dir_ + "/r.pdeanim --quiet --json - --max-error 1e-4" +
                      (k ? " --reserve 0.3" : ""));
    ASSERT_EQ(r.code, 0) << r.err;
    const json rep = json::parse(r.out);
    const double user = k ? rep["output_bound_abs"].get<double>() : rep["bound_abs"].get<double>();
    if (k) {
      EXPECT_NEAR(rep["bound_abs"].get<double>(), 0.7 * user, 1e-6 * user);
    }
    r = run("decode " + dir_ + "/r.pdeanim -o " + dir_ + "/r.glb --gltf-compress=quant");
    ASSERT_EQ(r.code, 0) << r.err;
    steps[k] = step(r.out);
    EXPECT_GT(steps[k], 0.0) << r.out;
    EXPECT_LE(printedTotal(r.out), user) << r.out;
    uint32_t F = 0, V = 0;
    EXPECT_LE(testing_cli::maxDistance(viewerFrames(dir_ + "/r.glb", &F, &V), source.positions), user);
  }
  EXPECT_GT(steps[1], 1.5 * steps[0]);
  EXPECT_EQ(run("encode " + src() + " -o " + dir_ + "/x.pdeanim --reserve 0.6").code, 2);
}

TEST_F(GltfClients, UpAxisIsRecordedAndAZUpFileIsTurnedYUpInGltfOnly) {
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/z.pdeanim --quiet --up z").code, 0);
  CmdResult r = run("info " + dir_ + "/z.pdeanim --json");
  ASSERT_EQ(r.code, 0);
  EXPECT_EQ(json::parse(r.out)["metadata"]["up"], "z") << r.out;
  ASSERT_EQ(run("decode " + dir_ + "/z.pdeanim -o " + dir_ + "/z.pc2").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/z.pdeanim -o " + dir_ + "/z.glb").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/z.pdeanim -o " + dir_ + "/y.glb --up y").code, 0);
  io::PointCache pc2;
  ASSERT_TRUE(io::readPc2(dir_ + "/z.pc2", &pc2).ok());
  Animation z, y;
  ASSERT_TRUE(io::readGltfMorphFile(dir_ + "/z.glb", &z).ok());
  ASSERT_TRUE(io::readGltfMorphFile(dir_ + "/y.glb", &y).ok());
  // PC2 keeps the source's axes; --up y writes them as they are; Z-up (x, y, z) is
  // glTF's (x, z, -y).
  EXPECT_LE(testing_cli::maxDistance(y.positions, pc2.positions), 1e-5);
  std::vector<float> turned = pc2.positions;
  for (size_t i = 0; i < turned.size(); i += 3) {
    turned[i + 1] = pc2.positions[i + 2];
    turned[i + 2] = -pc2.positions[i + 1];
  }
  EXPECT_LE(testing_cli::maxDistance(z.positions, turned), 1e-5);
  EXPECT_GT(testing_cli::maxDistance(z.positions, pc2.positions), 1e-2);
  // A glTF source is Y-up: recorded without asking.
  const std::string in = dir_ + "/selected.glb";
  blenderLike().write(in);
  ASSERT_EQ(run("encode --gltf " + in + " -o " + dir_ + "/g.pdeanim --quiet").code, 0);
  r = run("info " + dir_ + "/g.pdeanim --json");
  EXPECT_EQ(json::parse(r.out)["metadata"]["up"], "y") << r.out;
  EXPECT_EQ(run("decode " + dir_ + "/z.pdeanim -o " + dir_ + "/z2.pc2 --up z").code, 2);
}

TEST_F(GltfClients, PcTwoFrameRateIsReadOrSaidToBeAssumed) {
  auto fpsOf = [&](const std::string& file) {
    const CmdResult r = run("info " + file + " --json");
    return r.code == 0 ? json::parse(r.out)["header"]["fps"].get<double>() : -1.0;
  };
  // The fixture's meta.json (written by simulate) gives the rate: no warning.
  CmdResult r = run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  std::ofstream(dir_ + "/meta.json") << "{\"fps\": 50}";
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  EXPECT_DOUBLE_EQ(fpsOf(dir_ + "/a.pdeanim"), 50.0);
  // Without it: assumed 60, one warning line saying how to set it.
  ASSERT_EQ(std::system(("mkdir -p " + dir_ + "/bare && cp " + dir_ + "/mesh.obj " + dir_ + "/anim.pc2 " + dir_ + "/bare/").c_str()), 0);
  const std::string bare = "encode --mesh " + dir_ + "/bare/mesh.obj --cache " + dir_ + "/bare/anim.pc2 -o " + dir_ + "/b.pdeanim --quiet";
  r = run(bare);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("no frame rate: assumed 60 fps"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--fps"), std::string::npos) << r.err;
  EXPECT_DOUBLE_EQ(fpsOf(dir_ + "/b.pdeanim"), 60.0);
  r = run(bare + " --fps 24");
  EXPECT_EQ(r.err, "");
  EXPECT_DOUBLE_EQ(fpsOf(dir_ + "/b.pdeanim"), 24.0);
  // sampleRate 2 (a sample every other frame): at 24 fps, 12 samples a second.
  io::PointCache c;
  ASSERT_TRUE(io::readPc2(dir_ + "/bare/anim.pc2", &c).ok());
  c.sample_rate = 2.0f;
  c.start_frame = 1.0f;
  ASSERT_TRUE(io::writePc2(dir_ + "/bare/anim.pc2", c).ok());
  r = run(bare + " --fps 24");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_DOUBLE_EQ(fpsOf(dir_ + "/b.pdeanim"), 12.0);
  r = run("info " + dir_ + "/b.pdeanim --json");
  EXPECT_EQ(json::parse(r.out)["metadata"]["source"]["start_frame"], 1.0);
}

TEST_F(GltfClients, DecodeAtAnotherFpsEndsOnTheLastSourceTime) {
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  // 40 frames at 60 fps: 0.65 s; at 24 fps 0.65 s is not a whole frame (15.6).
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/r.mdd --fps 24").code, 0);
  io::MddCache m;
  ASSERT_TRUE(io::readMdd(dir_ + "/r.mdd", &m).ok());
  ASSERT_EQ(m.frame_count, 17u);
  EXPECT_NEAR(m.times[15], 15.0 / 24.0, 1e-6);
  EXPECT_NEAR(m.times.back(), 39.0 / 60.0, 1e-6);
  // A duration that is a whole number of output frames gets no extra frame.
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/s.mdd --fps 120").code, 0);
  ASSERT_TRUE(io::readMdd(dir_ + "/s.mdd", &m).ok());
  EXPECT_EQ(m.frame_count, 79u);
}

TEST_F(GltfClients, DecodedGltfHasNamesAndNormalsOnlyUnlessTurnedOff) {
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/walk.glb").code, 0);
  ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/thin.glb --no-normals").code, 0);
  json j, k;
  std::string bin;
  ASSERT_TRUE(splitGlb(testing_cli::slurp(dir_ + "/walk.glb"), &j, &bin));
  const std::string walk_bin = bin;
  ASSERT_TRUE(splitGlb(testing_cli::slurp(dir_ + "/thin.glb"), &k, &bin));
  EXPECT_EQ(j["animations"][0]["name"], "walk");
  EXPECT_EQ(k["animations"][0]["name"], "thin");
  const json& names = j["meshes"][0]["extras"]["targetNames"];
  ASSERT_EQ(names.size(), j["meshes"][0]["primitives"][0]["targets"].size());
  EXPECT_EQ(names[0], "frame_0001");
  EXPECT_TRUE(j["meshes"][0]["primitives"][0]["attributes"].contains("NORMAL"));
  EXPECT_FALSE(k["meshes"][0]["primitives"][0]["attributes"].contains("NORMAL"));
  EXPECT_FALSE(k["meshes"][0]["primitives"][0]["targets"][0].contains("NORMAL"));
  EXPECT_LT(bin.size() * 10, walk_bin.size() * 6);  // positions only: about half
  EXPECT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/x.pc2 --no-normals").code, 2);
}

TEST_F(GltfClients, EveryNewGltfOutputPassesTheKhronosValidator) {
  const char* tools = std::getenv("PDEANIM_NODE_TOOLS");
  const std::string dir = tools ? tools : PDEANIM_NODE_TOOLS_DIR;
  ASSERT_EQ(std::system(("test -d " + dir + "/node_modules/gltf-validator").c_str()), 0)
      << "the glTF-Validator is not in " << dir << " (scripts/deps.sh installs it)";
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet --up z --max-error 2e-2").code, 0);
  const std::vector<std::string> outputs = {"n.glb --no-normals", "q.glb --gltf-compress=quant", "m.glb --gltf-compress",
                                            "u.gltf --up z --no-normals", "r.glb --fps 24 --gltf-compress=quant"};
  std::string files;
  for (const std::string& args : outputs) {
    ASSERT_EQ(run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/" + args).code, 0) << args;
    files += " " + dir_ + "/" + args.substr(0, args.find(' '));
  }
  const std::string report = dir_ + "/validator.json";
  ASSERT_EQ(std::system(("PDEANIM_NODE_TOOLS='" + dir + "' node " + std::string(PDEANIM_SCRIPTS_DIR) +
                         "/gltf_validate.cjs" + files + " > " + report).c_str()),
            0);
  std::ifstream lines(report);
  std::string line;
  size_t n = 0;
  for (; std::getline(lines, line) && n < outputs.size(); ++n) {
    const json v = json::parse(line);
    EXPECT_EQ(v["errors"].get<int>(), 0) << outputs[n] << ": " << v.dump();
    EXPECT_EQ(v["warnings"].get<int>(), 0) << outputs[n] << ": " << v.dump();
    std::printf("glTF-Validator %s: %d errors, %d warnings, %d infos\n", outputs[n].c_str(), v["errors"].get<int>(),
                v["warnings"].get<int>(), v["infos"].get<int>());
  }
  EXPECT_EQ(n, outputs.size());
}

}  // namespace
}  // namespace pdeanim
