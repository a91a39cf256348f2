// The benchmark's pieces: the glTF morph-target writer/reader (float32, int16
// quantized, meshopt), the PCA and raw-zstd baselines, Draco's decoded point order,
// one scene through benchScene and its reports. Inputs are procedural bars.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "codec/animation.h"
#include "tools/bench/bench_run.h"
#include "tools/bench/draco_frames.h"
#include "tools/bench/pca.h"
#include "tools/io/gltf.h"
#include "tools/sim/procedural.h"

namespace pdeanim {
namespace {

Animation smallBar(sim::Motion motion = sim::Motion::Wave, uint32_t frames = 24) {
  sim::BarOptions o;
  o.rings = 15;
  o.sides = 6;
  o.frames = frames;
  o.motion = motion;
  return sim::makeBar(o);
}

// Triangles with each rotated to start at its smallest index (meshopt's index codec
// may rotate a triangle; orientation and order are kept).
std::vector<uint32_t> canonical(std::vector<uint32_t> t) {
  for (size_t i = 0; i + 2 < t.size(); i += 3)
    while (t[i] > t[i + 1] || t[i] > t[i + 2]) std::rotate(t.begin() + i, t.begin() + i + 1, t.begin() + i + 3);
  return t;
}

double maxError(const Animation& a, const Animation& b) {
  EXPECT_EQ(a.positions.size(), b.positions.size());
  double worst = 0;
  for (size_t i = 0; i + 2 < a.positions.size() && i + 2 < b.positions.size(); i += 3) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) d2 += std::pow(double(a.positions[i + k]) - b.positions[i + k], 2);
    worst = std::max(worst, std::sqrt(d2));
  }
  return worst;
}

std::string jsonChunk(const std::vector<uint8_t>& glb) {
  const uint32_t n = glb[12] | (glb[13] << 8) | (glb[14] << 16) | (uint32_t(glb[15]) << 24);
  return std::string(glb.begin() + 20, glb.begin() + 20 + n);
}

TEST(GltfMorph, Float32RoundTripsFramesTrianglesAndTimes) {
  const Animation a = smallBar();
  std::vector<uint8_t> glb;
  ASSERT_TRUE(io::writeGltfMorph(a, {}, io::GltfMorphOptions(), &glb).ok());
  // Positions: base + 23 targets of V float3; indices uint16.
  EXPECT_GT(glb.size(), 12u * a.vertex_count * a.frame_count + 2 * a.triangles.size());
  const std::string json = jsonChunk(glb);
  EXPECT_NE(json.find("\"STEP\""), std::string::npos);
  EXPECT_NE(json.find("\"weights\""), std::string::npos);
  EXPECT_EQ(json.find("KHR_mesh_quantization"), std::string::npos);
  Animation b;
  std::vector<double> times;
  ASSERT_TRUE(io::readGltfMorph(glb.data(), glb.size(), &b, &times).ok());
  EXPECT_EQ(b.vertex_count, a.vertex_count);
  EXPECT_EQ(b.frame_count, a.frame_count);
  EXPECT_EQ(b.triangles, a.triangles);
  ASSERT_EQ(times.size(), a.frame_count);
  EXPECT_NEAR(times[5], a.frameTime(5), 1e-6);
  EXPECT_NEAR(b.fps, a.fps, 1e-3);
  // base + (p - base) in float: exact up to one rounding.
  EXPECT_LT(maxError(a, b), 1e-5 * frameBounds(a, 0).diagonal());
}

TEST(GltfMorph, Int16MeetsItsStepAndMeshoptDecodesToTheSameFrames) {
  sim::BarOptions bo;  // the default bar: 494 vertices (on tiny meshes the JSON dominates)
  bo.frames = 24;
  const Animation a = sim::makeBar(bo);
  const double diag = frameBounds(a, 0).diagonal();
  io::GltfMorphOptions o;
  o.positions = io::GltfPositions::Int16;
  o.step = 1e-3 * diag;
  io::GltfMorphInfo info;
  std::vector<uint8_t> quant, meshopt;
  ASSERT_TRUE(io::writeGltfMorph(a, {}, o, &quant, &info).ok());
  EXPECT_DOUBLE_EQ(info.step, o.step);
  EXPECT_NE(jsonChunk(quant).find("KHR_mesh_quantization"), std::string::npos);
  {  // POSITION min/max hold the stored int16 values of the (centred) base frame.
    const auto j = nlohmann::json::parse(jsonChunk(quant));
    const auto& acc = j["accessors"][j["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<int>()];
    EXPECT_TRUE(acc["normalized"].get<bool>());
    EXPECT_GT(acc["max"][0].get<double>(), 100.0);
    EXPECT_LT(acc["min"][0].get<double>(), -100.0);
    EXPECT_LE(acc["max"][0].get<double>(), 32767.0);
  }
  o.meshopt = true;
  ASSERT_TRUE(io::writeGltfMorph(a, {}, o, &meshopt).ok());
  const std::string mj = jsonChunk(meshopt);
  EXPECT_NE(mj.find("EXT_meshopt_compression"), std::string::npos);
  EXPECT_NE(mj.find("\"fallback\":true"), std::string::npos);
  EXPECT_LT(meshopt.size(), quant.size() * 3 / 4);
  Animation q, m;
  ASSERT_TRUE(io::readGltfMorph(quant.data(), quant.size(), &q).ok());
  ASSERT_TRUE(io::readGltfMorph(meshopt.data(), meshopt.size(), &m).ok());
  EXPECT_EQ(q.positions, m.positions);  // meshopt is lossless over the int16 data
  EXPECT_EQ(canonical(m.triangles), canonical(a.triangles));
  const double err = maxError(a, q);
  EXPECT_LE(err, o.step * std::sqrt(3.0) / 2 * 1.001);
  EXPECT_GT(err, o.step * 0.3);  // really quantized
  // A step below what int16 can hold is raised to the minimum.
  o.step = 1e-12;
  ASSERT_TRUE(io::writeGltfMorph(a, {}, o, &quant, &info).ok());
  EXPECT_DOUBLE_EQ(info.step, io::gltfMinInt16Step(a));
}

TEST(GltfMorph, MeshoptFloat32WithExponentialFilter) {
  const Animation a = smallBar();
  io::GltfMorphOptions o;
  o.meshopt = true;
  o.exp_bits = 16;
  std::vector<uint8_t> glb;
  ASSERT_TRUE(io::writeGltfMorph(a, {}, o, &glb).ok());
  EXPECT_NE(jsonChunk(glb).find("EXPONENTIAL"), std::string::npos);
  Animation b;
  ASSERT_TRUE(io::readGltfMorph(glb.data(), glb.size(), &b).ok());
  const double err = maxError(a, b);
  EXPECT_LT(err, 1e-3 * frameBounds(a, 0).diagonal());
}

TEST(GltfMorph, ReaderRejectsDamagedFiles) {
  const Animation a = smallBar(sim::Motion::Bend, 6);
  io::GltfMorphOptions o;
  o.positions = io::GltfPositions::Int16;
  o.meshopt = true;
  std::vector<uint8_t> glb;
  ASSERT_TRUE(io::writeGltfMorph(a, {}, o, &glb).ok());
  Animation b;
  for (size_t n : {size_t(0), size_t(7), size_t(19), glb.size() / 3, glb.size() / 2, glb.size() - 9})
    EXPECT_FALSE(io::readGltfMorph(glb.data(), n, &b).ok()) << n;
  std::vector<uint8_t> bad = glb;
  bad[0] = 'x';
  EXPECT_EQ(io::readGltfMorph(bad.data(), bad.size(), &b).code(), ErrorCode::BadMagic);
  // Flip bytes in the compressed BIN data: an error or some frames, never a crash.
  bad = glb;
  for (size_t i = bad.size() - 200; i < bad.size(); i += 7) bad[i] ^= 0x5A;
  (void)io::readGltfMorph(bad.data(), bad.size(), &b);
}

TEST(Pca, SmallestKMeetsTheBoundAndDecodesFromItsBytes) {
  const Animation a = smallBar(sim::Motion::Twist, 30);  // a travelling wave has rank 2
  const double diag = frameBounds(a, 0).diagonal();
  bench::PcaModel m;
  ASSERT_TRUE(bench::pcaAnalyze(a, &m).ok());
  EXPECT_GT(m.kmax, 2u);
  EXPECT_LE(m.kmax, a.frame_count - 1);
  bench::PcaResult coarse, fine;
  ASSERT_TRUE(bench::pcaEncodeForBound(m, a, 1e-2 * diag, &coarse).ok());
  ASSERT_TRUE(bench::pcaEncodeForBound(m, a, 1e-4 * diag, &fine).ok());
  EXPECT_TRUE(coarse.meets);
  EXPECT_LE(coarse.k, fine.k);
  EXPECT_LT(coarse.bytes.size(), fine.bytes.size());
  Animation back;
  ASSERT_TRUE(bench::pcaDecode(coarse.bytes.data(), coarse.bytes.size(), &back).ok());
  EXPECT_EQ(back.triangles, a.triangles);
  EXPECT_NEAR(maxError(a, back), coarse.max_error, 1e-9 * diag);
  EXPECT_LE(coarse.max_error, 1e-2 * diag);
  if (coarse.k > 0) {  // k - 1 would not have met it
    std::vector<uint8_t> fewer;
    ASSERT_TRUE(bench::pcaEncode(m, a.triangles, coarse.k - 1, &fewer).ok());
    ASSERT_TRUE(bench::pcaDecode(fewer.data(), fewer.size(), &back).ok());
    EXPECT_GT(maxError(a, back), 1e-2 * diag);
  }
  std::vector<uint8_t> bad = coarse.bytes;
  bad.resize(bad.size() / 2);
  EXPECT_FALSE(bench::pcaDecode(bad.data(), bad.size(), &back).ok());
}

TEST(RawZstd, IsLossless) {
  const Animation a = smallBar();
  std::vector<uint8_t> bytes;
  ASSERT_TRUE(bench::rawZstdEncode(a, &bytes).ok());
  EXPECT_LT(bytes.size(), 12 * a.positions.size() / 3);
  Animation b;
  ASSERT_TRUE(bench::rawZstdDecode(bytes.data(), bytes.size(), &b).ok());
  EXPECT_EQ(b.positions, a.positions);
  EXPECT_EQ(b.triangles, a.triangles);
  bytes[bytes.size() / 2] ^= 0xFF;
  (void)bench::rawZstdDecode(bytes.data(), bytes.size(), &b);  // no crash
}

TEST(Draco, WeldMergesVerticesEqualOnEveryFrameOnly) {
  Animation a = smallBar(sim::Motion::Twist, 3);
  const uint32_t V = a.vertex_count;
  // Duplicate vertices 0 and 1 as a texture seam would (same position every frame), and a
  // copy of vertex 2 that differs on the last frame only: that one must stay separate.
  Animation s;
  s.vertex_count = V + 3;
  s.frame_count = a.frame_count;
  s.fps = a.fps;
  s.triangles = a.triangles;
  s.triangles.insert(s.triangles.end(), {V, V + 1, V + 2});
  for (uint32_t f = 0; f < a.frame_count; ++f) {
    const float* p = a.frame(f);
    s.positions.insert(s.positions.end(), p, p + 3 * V);
    s.positions.insert(s.positions.end(), p, p + 6);
    s.positions.insert(s.positions.end(), p + 6, p + 9);
  }
  s.frame(2)[3 * (V + 2)] += 1e-3f;
  Animation w;
  std::vector<uint32_t> map;
  bench::weldIdenticalVertices(s, &w, &map);
  ASSERT_EQ(w.vertex_count, V + 1);
  EXPECT_EQ(map[V], map[0]);
  EXPECT_EQ(map[V + 1], map[1]);
  EXPECT_NE(map[V + 2], map[2]);
  for (uint32_t f = 0; f < s.frame_count; ++f)
    for (uint32_t v = 0; v < s.vertex_count; ++v)
      for (int k = 0; k < 3; ++k) ASSERT_EQ(w.frame(f)[3 * map[v] + k], s.frame(f)[3 * v + k]);
  ASSERT_EQ(w.triangles.size(), s.triangles.size());
  for (size_t t = 0; t < s.triangles.size(); ++t) EXPECT_EQ(w.triangles[t], map[s.triangles[t]]);
  // Without duplicates nothing changes.
  bench::weldIdenticalVertices(a, &w, &map);
  EXPECT_EQ(w.vertex_count, V);
  EXPECT_EQ(w.positions, a.positions);
}

TEST(Draco, PointOrderMapsDecodedPointsToSourceVertices) {
  const Animation a = smallBar(sim::Motion::Twist, 3);
  std::vector<uint32_t> order;
  ASSERT_TRUE(bench::dracoPointOrder(a, bench::kDracoSpeed, &order).ok());
  ASSERT_EQ(order.size(), a.vertex_count);
  std::vector<uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (uint32_t i = 0; i < a.vertex_count; ++i) ASSERT_EQ(sorted[i], i);
  bench::DracoFrames d;
  const double bound = 1e-3 * frameBounds(a, 0).diagonal();
  ASSERT_TRUE(bench::dracoEncodeFrames(a, bound, bench::kDracoSpeed, &d).ok());
  std::vector<float> p;
  uint32_t n = 0;
  ASSERT_TRUE(bench::dracoDecodeFrame(d.frames[2], &p, &n).ok());
  ASSERT_EQ(n, a.vertex_count);
  double worst = 0;
  for (uint32_t i = 0; i < n; ++i) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) d2 += std::pow(double(p[3 * i + k]) - a.frame(2)[3 * order[i] + k], 2);
    worst = std::max(worst, std::sqrt(d2));
  }
  EXPECT_LE(worst, bound);
  EXPECT_GT(worst, 0.0);
}

TEST(BenchRun, OneSceneEveryMethodAndTheReports) {
  const Animation a = smallBar(sim::Motion::Bend, 20);
  bench::BenchOptions o;
  o.bounds = {1e-2, 1e-3};
  bench::SceneResult r;
  ASSERT_TRUE(bench::benchScene("bar", a, o, &r).ok());
  // 3 bound-free rows + 5 methods x 2 bounds.
  ASSERT_EQ(r.rows.size(), 3u + 5u * 2u);
  ASSERT_EQ(r.speeds.size(), 2u);
  for (const auto& s : r.speeds) {
    EXPECT_GT(s.pdeanim, 0);
    EXPECT_GT(s.draco, 0);
    EXPECT_GT(s.meshopt, 0);
  }
  std::vector<uint8_t> f32;
  ASSERT_TRUE(io::writeGltfMorph(a, {}, io::GltfMorphOptions(), &f32).ok());
  for (const auto& row : r.rows) {
    EXPECT_EQ(row.vertices, a.vertex_count);
    EXPECT_NEAR(row.bpvf, 8.0 * row.bytes / (double(a.vertex_count) * a.frame_count), 1e-9);
    if (row.method == "gltf-f32") { EXPECT_EQ(row.bytes, f32.size()); }
    if (row.method == "raw-zstd") { EXPECT_EQ(row.max_error, 0.0); }
    if (row.bound > 0 && row.method != "pca") { EXPECT_TRUE(row.meets) << row.method << " " << row.setting; }
    if (row.bound > 0) { EXPECT_EQ(row.meets, row.max_error <= row.bound); }
    if (row.method == "draco") { EXPECT_GT(row.max_error, 0.2 * row.bound); }  // measured, not assumed
  }
  const std::string md = bench::markdownReport(r.rows, o.bounds, r.speeds);
  EXPECT_NE(md.find("### max error <= 1e-02"), std::string::npos);
  EXPECT_NE(md.find("### max error <= 1e-03"), std::string::npos);
  EXPECT_NE(md.find("**geomean**"), std::string::npos);
  EXPECT_NE(md.find("pdeanim / draco"), std::string::npos);
  const std::string csv = bench::csvReport(r.rows);
  EXPECT_EQ(csv.rfind("scene,method,setting,bound,vertices,frames,bytes,bpvf,max_error,mean_error,rms_error,"
                      "kg_error,encode_s,decode_s", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), static_cast<long>(r.rows.size() + 1));
  // The CSV reads back into the same rows (to the printed precision) and speeds.
  std::vector<bench::BenchRow> back;
  ASSERT_TRUE(bench::parseCsvReport(csv, &back).ok());
  ASSERT_EQ(back.size(), r.rows.size());
  for (size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].method, r.rows[i].method);
    EXPECT_EQ(back[i].setting, r.rows[i].setting);
    EXPECT_EQ(back[i].bytes, r.rows[i].bytes);
    EXPECT_EQ(back[i].meets, r.rows[i].meets);
    EXPECT_NEAR(back[i].max_error, r.rows[i].max_error, 1e-5 * r.rows[i].max_error);
  }
  const auto speeds = bench::speedsFromRows(back, o.bounds);
  ASSERT_EQ(speeds.size(), r.speeds.size());
  EXPECT_NEAR(speeds[1].draco, r.speeds[1].draco, 1e-3 * r.speeds[1].draco);
  EXPECT_FALSE(bench::parseCsvReport("h\nbar,pca,x\n", &back).ok());
  const std::string svg = bench::svgPlot(r.rows, o.bounds);
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("geometric mean"), std::string::npos);
  EXPECT_NE(svg.find("max error / bbox diagonal"), std::string::npos);
  EXPECT_NE(svg.find(">gltf-meshopt<"), std::string::npos);
}

TEST(BenchRun, AFailingRowIsLeftOutOfTheGeomean) {
  bench::BenchRow ok, bad;
  ok.scene = "a";
  bad.scene = "b";
  ok.method = bad.method = "pca";
  ok.bound = bad.bound = 1e-3;
  ok.bpvf = 2.0;
  bad.bpvf = 50.0;
  ok.max_error = 5e-4;
  bad.max_error = 2e-3;
  bad.meets = false;
  const std::string md = bench::markdownTable({ok, bad}, 1e-3);
  EXPECT_NE(md.find("fails (50.00)"), std::string::npos);
  EXPECT_NE(md.find("**2.000** (fails on 1)"), std::string::npos);
}

}  // namespace
}  // namespace pdeanim
