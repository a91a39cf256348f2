// The CLI end to end: simulate -> encode -> info -> decode / eval, and the error paths
// users hit (bad input, unwritable output, corrupted files): one line, non-zero exit,
// no partial files.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <array>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/cli_fixture.h"
#include "tools/io/animation_io.h"

namespace pdeanim {
namespace {

using testing_cli::CmdResult;
using testing_cli::slurp;
using Cli = testing_cli::CliFixture;

TEST_F(Cli, EncodeInfoDecodeEval) {
  CmdResult r = run("encode " + src() + " -o " + dir_ + "/a.pdeanim --max-error 1e-3 --json " + dir_ + "/report.json --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json rep = nlohmann::json::parse(slurp(dir_ + "/report.json"));
  EXPECT_LE(rep["max_error_rel"].get<double>(), 1e-3);
  EXPECT_GT(rep["bpvf"].get<double>(), 0.0);
  EXPECT_GT(rep["ratio_to_float32"].get<double>(), 1.0);
  for (const char* key : {"bytes", "mean_error_rel", "rms_error_rel", "karni_gotsman", "encode_seconds", "bytes_per_kind"})
    EXPECT_TRUE(rep.contains(key)) << key;
  const std::string file = slurp(dir_ + "/a.pdeanim");
  EXPECT_EQ(rep["bytes"].get<size_t>(), file.size());

  r = run("info " + dir_ + "/a.pdeanim --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json info = nlohmann::json::parse(r.out);
  EXPECT_FALSE(info.dump().empty());
  EXPECT_NE(r.out.find("SEGM"), std::string::npos);

  r = run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/d.pc2");
  ASSERT_EQ(r.code, 0) << r.err;
  io::PointCache src_cache, dec;
  ASSERT_TRUE(io::readPc2(dir_ + "/anim.pc2", &src_cache).ok());
  ASSERT_TRUE(io::readPc2(dir_ + "/d.pc2", &dec).ok());
  ASSERT_EQ(dec.sample_count, src_cache.sample_count);
  ASSERT_EQ(dec.point_count, src_cache.point_count);
  double worst = 0;
  for (size_t i = 0; i < dec.positions.size(); i += 3) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) d2 += std::pow(double(dec.positions[i + a]) - src_cache.positions[i + a], 2);
    worst = std::max(worst, std::sqrt(d2));
  }
  EXPECT_LE(worst, rep["bound_abs"].get<double>());

  r = run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/pose_%03d.obj --times 0,0.0125,0.5");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(exists(dir_ + "/pose_000.obj") && exists(dir_ + "/pose_001.obj") && exists(dir_ + "/pose_002.obj"));
  r = run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/r.pc2 --fps 120");
  ASSERT_EQ(r.code, 0) << r.err;
  io::PointCache resampled;
  ASSERT_TRUE(io::readPc2(dir_ + "/r.pc2", &resampled).ok());
  EXPECT_EQ(resampled.sample_count, 2 * (src_cache.sample_count - 1) + 1);

  r = run("eval " + dir_ + "/a.pdeanim --t 0.3333 -o " + dir_ + "/pose.obj");
  ASSERT_EQ(r.code, 0) << r.err;
  io::ObjMesh pose;
  ASSERT_TRUE(io::readObj(dir_ + "/pose.obj", &pose).ok());
  EXPECT_EQ(pose.positions.size(), 3u * src_cache.point_count);

  r = run("bench-decode " + dir_ + "/a.pdeanim --seconds 0.05 --json --prefetch");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json bd = nlohmann::json::parse(r.out);
  for (const char* key : {"vertices_per_s", "ratio_to_memcpy", "ratio_to_draco"}) EXPECT_GT(bd[key].get<double>(), 0.0) << key;
  // What a player sees: a call per 1/60 s over the whole file, then random seeks, each timed.
  const double duration = info["header"]["t_end"].get<double>() - info["header"]["t_start"].get<double>();
  const nlohmann::json& pb = bd["playback_60fps"];
  EXPECT_EQ(pb["calls"].get<uint64_t>(), static_cast<uint64_t>(std::floor(duration * 60.0 + 1e-9)) + 1);
  // --prefetch: the same calls in real time, a worker prefetching ahead.
  EXPECT_EQ(bd["playback_60fps_prefetch"]["calls"].get<uint64_t>(), pb["calls"].get<uint64_t>());
  // Prefetching holds the next segment beside the loaded one: at least what the handle without it holds.
  EXPECT_GE(bd["playback_60fps_prefetch"]["max_memory_bytes_over_file_per_vertex"].get<double>(),
            bd["memory_bytes_over_file_per_vertex"].get<double>());
  for (const nlohmann::json* c : {&pb, &bd["seeks"], &bd["playback_60fps_prefetch"]}) {
    EXPECT_GT((*c)["calls"].get<uint64_t>(), 0u);
    EXPECT_GT((*c)["median_us"].get<double>(), 0.0);
    EXPECT_LE((*c)["median_us"].get<double>(), (*c)["p99_us"].get<double>());
    EXPECT_LE((*c)["p99_us"].get<double>(), (*c)["worst_us"].get<double>());
  }
  EXPECT_GT(pb["ratio_to_meshopt"].get<double>(), 0.0);
  // What the default handle holds beyond the file, by kind, adds up to it.
  double kinds = 0;
  for (const char* k : {"static", "motion", "segment", "grid", "other"})
    kinds += bd["memory_over_file_per_vertex_by_kind"][k].get<double>();
  EXPECT_GT(bd["memory_over_file_per_vertex_by_kind"]["segment"].get<double>(), 0.0);
  EXPECT_NEAR(kinds, bd["memory_bytes_over_file_per_vertex"].get<double>(), 1e-6);
}

// Each triangle rotated to start at its smallest index (orientation kept), sorted.
std::vector<std::array<uint32_t, 3>> triangleSet(const std::vector<uint32_t>& t) {
  std::vector<std::array<uint32_t, 3>> out;
  for (size_t i = 0; i + 2 < t.size(); i += 3) {
    const uint32_t* c = &t[i];
    const int r = c[1] < c[0] && c[1] <= c[2] ? 1 : (c[2] < c[0] && c[2] < c[1] ? 2 : 0);
    out.push_back({c[r], c[(r + 1) % 3], c[(r + 2) % 3]});
  }
  std::sort(out.begin(), out.end());
  return out;
}

// --value-refit: both solves meet the bound (encode verifies it) and write files; a
// value it does not know is bad usage (exit 2).
TEST_F(Cli, ValueRefitChoosesTheSolve) {
  for (const char* v : {"exact", "fast"}) {
    const std::string out = dir_ + "/" + v + ".pdeanim";
    const CmdResult r = run("encode " + src() + " -o " + out + " --max-error 1e-3 --quiet --value-refit " + v);
    ASSERT_EQ(r.code, 0) << v << ": " << r.err;
    EXPECT_TRUE(exists(out)) << v;
  }
  const CmdResult bad = run("encode " + src() + " -o " + dir_ + "/x.pdeanim --max-error 1e-3 --quiet --value-refit windowed");
  EXPECT_EQ(bad.code, 2);
  EXPECT_FALSE(exists(dir_ + "/x.pdeanim"));
}

TEST_F(Cli, TriangleOrderIsReorderedUnlessKept) {
  // Default: the same triangles (orientation kept) in another order, with a smaller file
  // (the smallest 'TOPO' of a few orders; nothing else depends on the order).
  // --keep-triangle-order: exactly the source triangles, in the source order.
  // The simulated tube lists its triangles in rows, already the smallest order; a mesh
  // with its triangles shuffled (a fixed permutation) is not.
  io::ObjMesh source, kept, reordered;
  ASSERT_TRUE(io::readObj(dir_ + "/mesh.obj", &source).ok());
  ASSERT_GT(source.triangles.size(), 300u);
  const size_t T = source.triangles.size() / 3;
  std::vector<uint32_t> shuffled;
  for (size_t i = 0; i < T; ++i) {
    const size_t k = (i * 7919) % T;  // T is not a multiple of 7919
    shuffled.insert(shuffled.end(), source.triangles.begin() + 3 * k, source.triangles.begin() + 3 * k + 3);
  }
  source.triangles = shuffled;
  ASSERT_TRUE(io::writeObj(dir_ + "/shuffled.obj", source.positions.data(),
                           static_cast<uint32_t>(source.positions.size() / 3), source.triangles).ok());
  const std::string shuffled_src = "--mesh " + dir_ + "/shuffled.obj --cache " + dir_ + "/anim.pc2";
  CmdResult r = run("encode " + shuffled_src + " -o " + dir_ + "/k.pdeanim --keep-triangle-order --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  r = run("encode " + shuffled_src + " -o " + dir_ + "/r.pdeanim --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_EQ(run("eval " + dir_ + "/k.pdeanim --t 0 -o " + dir_ + "/k.obj").code, 0);
  ASSERT_EQ(run("eval " + dir_ + "/r.pdeanim --t 0 -o " + dir_ + "/r.obj").code, 0);
  ASSERT_TRUE(io::readObj(dir_ + "/k.obj", &kept).ok());
  ASSERT_TRUE(io::readObj(dir_ + "/r.obj", &reordered).ok());
  EXPECT_EQ(kept.triangles, source.triangles);
  EXPECT_NE(reordered.triangles, source.triangles);
  EXPECT_EQ(triangleSet(reordered.triangles), triangleSet(source.triangles));
  EXPECT_EQ(kept.positions, reordered.positions);  // same fit: the order changes nothing else
  const std::string k = slurp(dir_ + "/k.pdeanim"), d = slurp(dir_ + "/r.pdeanim");
  EXPECT_LT(d.size(), k.size());
  // The bound holds for both (decode checks nothing of the order; diff measures it).
  r = run("diff " + dir_ + "/r.pdeanim " + shuffled_src + " --json");
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST_F(Cli, CorruptedAndTruncatedFilesFailInOneLine) {
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/a.pdeanim --quiet").code, 0);
  std::string file = slurp(dir_ + "/a.pdeanim");
  {
    std::ofstream(dir_ + "/trunc.pdeanim", std::ios::binary) << file.substr(0, file.size() * 2 / 3);
    std::string flipped = file;
    flipped[file.size() / 2] ^= 0x10;
    std::ofstream(dir_ + "/flip.pdeanim", std::ios::binary) << flipped;
  }
  for (const char* name : {"trunc", "flip"}) {
    for (const std::string& cmd : {"decode " + dir_ + "/" + name + ".pdeanim -o " + dir_ + "/x.pc2",
                                  "info " + dir_ + "/" + name + ".pdeanim",
                                  "eval " + dir_ + "/" + name + ".pdeanim --t 1.2 -o " + dir_ + "/x.obj"}) {
      const CmdResult r = run(cmd);
      EXPECT_EQ(r.code, 1) << cmd;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << cmd << ": " << r.err;
    }
    EXPECT_FALSE(exists(dir_ + "/x.pc2"));
  }
}

TEST_F(Cli, BadInputsAndOutputsLeaveNoFiles) {
  // Unwritable output directory: error, nothing written.
  CmdResult r = run("encode " + src() + " -o " + dir_ + "/no/such/dir/a.pdeanim --quiet");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("pdeanim encode:"), std::string::npos) << r.err;
  // A cache whose vertex count does not match the mesh: error naming both; an existing
  // output file is not clobbered.
  ASSERT_EQ(run("encode " + src() + " -o " + dir_ + "/keep.pdeanim --quiet").code, 0);
  const std::string before = slurp(dir_ + "/keep.pdeanim");
  ASSERT_EQ(run("simulate --motion wave --rings 11 --sides 8 --frames 5 --out-dir " + dir_ + "/other").code, 0);
  r = run("encode --mesh " + dir_ + "/mesh.obj --cache " + dir_ + "/other/anim.pc2 -o " + dir_ + "/keep.pdeanim --quiet");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("mesh.obj"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("anim.pc2"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir_ + "/keep.pdeanim"), before);
  // Bad usage is exit code 2.
  EXPECT_EQ(run("encode --mesh " + dir_ + "/mesh.obj").code, 2);
  EXPECT_EQ(run("decode " + dir_ + "/keep.pdeanim -o " + dir_ + "/x.txt").code, 2);
  // No leftovers from the atomic writes.
  const CmdResult ls = run("info " + dir_ + "/keep.pdeanim");
  EXPECT_EQ(ls.code, 0);
  EXPECT_NE(std::system(("ls " + dir_ + " | grep -q tmp").c_str()), 0);
}

TEST_F(Cli, SimulateSceneWritesMeshCacheAndMeta) {
  const std::string out = dir_ + "/cloth";
  CmdResult r = run("simulate --scene cloth --resolution 6 --frames 8 -o " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("simulation time"), std::string::npos) << r.out;
  io::ObjMesh mesh;
  ASSERT_TRUE(io::readObj(out + "/mesh.obj", &mesh).ok());
  io::PointCache cache;
  ASSERT_TRUE(io::readPc2(out + "/anim.pc2", &cache).ok());
  EXPECT_EQ(cache.point_count, 49u);  // 7 x 7 particles
  EXPECT_EQ(cache.sample_count, 8u);
  EXPECT_EQ(mesh.positions.size(), 3u * 49u);
  const nlohmann::json meta = nlohmann::json::parse(slurp(out + "/meta.json"));
  EXPECT_EQ(meta["name"], "cloth");
  EXPECT_EQ(meta["vertices"].get<uint32_t>(), 49u);
  EXPECT_EQ(meta["frames"].get<uint32_t>(), 8u);
  EXPECT_EQ(meta["faces"].get<uint32_t>(), 72u);
  for (const char* key : {"simulator", "method", "fps", "bbox_diagonal", "max_displacement",
                          "max_displacement_over_bbox_diagonal", "bbox_min_all_frames", "bbox_max_all_frames",
                          "description", "parameters", "simulation_wall_time_s"})
    EXPECT_TRUE(meta.contains(key)) << key;
  EXPECT_GT(meta["max_displacement"].get<double>(), 0.0);
  // Two runs give the same bytes.
  ASSERT_EQ(run("simulate --scene cloth --resolution 6 --frames 8 -o " + out + "2").code, 0);
  EXPECT_EQ(slurp(out + "/anim.pc2"), slurp(out + "2/anim.pc2"));
  EXPECT_EQ(slurp(out + "/mesh.obj"), slurp(out + "2/mesh.obj"));
  // The soft bodies too (smallest lattices).
  for (const char* scene : {"twist-bar", "drop"}) {
    r = run(std::string("simulate --scene ") + scene + " --resolution 2 --frames 4 -o " + dir_ + "/" + scene);
    EXPECT_EQ(r.code, 0) << scene << ": " << r.err;
    EXPECT_TRUE(exists(dir_ + "/" + scene + "/meta.json")) << scene;
  }
  EXPECT_NE(std::system(("ls -a " + out + " | grep -q tmp").c_str()), 0);
}

TEST_F(Cli, SimulateRejectsBadOptions) {
  const std::string o = " -o " + dir_ + "/bad";
  for (const std::string& args : {"simulate --scene nope" + o, "simulate --scene cloth --motion twist" + o,
                                 "simulate --scene cloth --resolution 0" + o, "simulate --scene cloth --frames 0" + o,
                                 "simulate --scene cloth --rings 5" + o, std::string("simulate --scene cloth"),
                                 "simulate --scene drop --resolution 5000" + o, "simulate --motion nope" + o,
                                 "demo --replace-frames 1" + o, "demo --motion twist --replace-frames 2" + o}) {
    const CmdResult r = run(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.err;
  }
  EXPECT_FALSE(exists(dir_ + "/bad/anim.pc2"));
  // An output directory that cannot be made: runtime failure, one line.
  const CmdResult r = run("simulate --scene cloth --resolution 4 --frames 3 -o " + dir_ + "/mesh.obj/sub");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST_F(Cli, DemoWritesFileTablePlotAndReplaceFrames) {
  const std::string out = dir_ + "/demo";
  const CmdResult r = run("demo --scene cloth --resolution 6 --frames 17 --replace-frames 2,4 -o " + out + " --json " +
                          dir_ + "/demo.json");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"mesh.obj", "anim.pc2", "meta.json", "demo.pdeanim", "decoded.pc2", "decoded.glb", "error.svg"})
    EXPECT_TRUE(exists(out + "/" + f)) << f;
  for (const char* method : {"| draco |", "| gltf-f32 |", "| gltf-meshopt |", "| raw-zstd |"})
    EXPECT_NE(r.out.find(method), std::string::npos) << method << "\n" << r.out;
  EXPECT_EQ(slurp(out + "/error.svg").rfind("<svg", 0), 0u);
  EXPECT_EQ(slurp(out + "/decoded.glb").rfind("glTF", 0), 0u);
  const nlohmann::json rep = nlohmann::json::parse(slurp(dir_ + "/demo.json"));
  ASSERT_GE(rep["table"].size(), 5u);
  EXPECT_EQ(rep["table"][0]["codec"], "pdeanim");
  EXPECT_LE(rep["table"][0]["max_error_rel"].get<double>(), 1e-3);
  EXPECT_EQ(rep["table"][0]["bytes"].get<size_t>(), slurp(out + "/demo.pdeanim").size());
  ASSERT_EQ(rep["replace_frames"].size(), 2u);
  EXPECT_EQ(rep["replace_frames"][1]["k"].get<uint32_t>(), 4u);
  EXPECT_EQ(rep["replace_frames"][1]["keyframes"].get<uint32_t>(), 5u);
  EXPECT_EQ(rep["replace_frames"][1]["inbetween_frames"].get<uint32_t>(), 12u);
  EXPECT_GT(rep["replace_frames"][1]["lerp_max_rel"].get<double>(), 0.0);
  // The file decodes with the CLI too.
  EXPECT_EQ(run("info " + out + "/demo.pdeanim").code, 0);
}

}  // namespace
}  // namespace pdeanim

namespace pdeanim {
namespace {

TEST_F(Cli, BenchWritesEveryReport) {
  const std::string d = dir_;
  CmdResult r = run("bench " + d + " --max-errors 1e-2 --threads 1 --csv " + d + "/b.csv --md " + d + "/b.md --json " +
                    d + "/b.json --svg " + d + "/b.svg --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  const std::string csv = slurp(d + "/b.csv");
  for (const char* m : {",pdeanim,", ",pdeanim-paper,", ",draco,", ",gltf-f32,", ",gltf-quant,", ",gltf-meshopt,",
                        ",pca,", ",raw-zstd,"})
    EXPECT_NE(csv.find(m), std::string::npos) << m;
  const auto j = nlohmann::json::parse(slurp(d + "/b.json"));
  EXPECT_EQ(j["rows"].size(), 8u);
  ASSERT_EQ(j["decode_speed"].size(), 1u);
  EXPECT_GT(j["decode_speed"][0]["pdeanim_over_draco"].get<double>(), 0.0);
  EXPECT_NE(slurp(d + "/b.md").find("**geomean**"), std::string::npos);
  EXPECT_NE(slurp(d + "/b.svg").find("</svg>"), std::string::npos);
  // Redrawn from the CSV alone.
  r = run("bench --from-csv " + d + "/b.csv --max-errors 1e-2 --md -");
  ASSERT_EQ(r.code, 0) << r.err;
  // The scene's row is the same (geomeans and speeds may differ in the last digit: the
  // CSV is rounded).
  const std::string md = slurp(d + "/b.md");
  const std::string row = md.substr(md.find("| pdeanim_cli_"), md.find("\n| **geomean**") - md.find("| pdeanim_cli_"));
  EXPECT_NE(r.out.find(row), std::string::npos) << row;
  EXPECT_NE(r.out.find("| **geomean** |"), std::string::npos);
  EXPECT_NE(r.out.find("### Decode speed"), std::string::npos);
  // The old spelling (--data) and a method subset, CSV to stdout.
  r = run("bench --data " + d + " --methods draco,raw-zstd --bounds 1e-3 --csv -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 3) << r.out;  // header + 2 rows, no tables
  EXPECT_FALSE(r.err.empty());  // progress
}

TEST_F(Cli, BenchBadUsageExits2) {
  for (const std::string& args : {std::string("bench"), "bench " + dir_ + " --max-errors abc",
                                  "bench " + dir_ + " --methods nope", "bench " + dir_ + " --max-errors 2"}) {
    const CmdResult r = run(args);
    EXPECT_EQ(r.code, 2) << args;
    EXPECT_FALSE(r.err.empty()) << args;
  }
  ASSERT_EQ(::mkdir((dir_ + "/empty").c_str(), 0755), 0);
  const CmdResult r = run("bench " + dir_ + "/empty --quiet");  // a directory without scenes: a failure
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST_F(Cli, DiffTableSvgAndErrorColouredGlb) {
  const std::string d = dir_;
  ASSERT_EQ(run("encode " + src() + " -o " + d + "/a.pdeanim --max-error 1e-3 --quiet").code, 0);
  CmdResult r = run("diff " + d + "/a.pdeanim " + src() + " -o " + d + "/err.glb --svg " + d + "/err.svg --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["frame_max_rel"].size(), 40u);
  ASSERT_EQ(j["frame_mean_rel"].size(), 40u);
  EXPECT_LE(j["max_error_rel"].get<double>(), 1e-3);
  EXPECT_GT(j["max_error_rel"].get<double>(), 0.0);
  const int worst = j["worst_frame"];
  EXPECT_DOUBLE_EQ(j["frame_max_rel"][worst].get<double>(), j["max_error_rel"].get<double>());
  EXPECT_EQ(j["glb_frame"].get<int>(), worst);
  const std::string glb = slurp(d + "/err.glb");
  ASSERT_GT(glb.size(), 20u);
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  EXPECT_NE(glb.find("COLOR_0"), std::string::npos);
  EXPECT_NE(slurp(d + "/err.svg").find("</svg>"), std::string::npos);
  r = run("diff " + d + "/a.pdeanim " + src() + " --frame 3 -o " + d + "/f3.glb");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("<- worst"), std::string::npos);
  EXPECT_NE(r.out.find("frame 3"), std::string::npos);
  EXPECT_EQ(run("diff " + d + "/a.pdeanim " + src() + " --frame 99 -o " + d + "/x.glb").code, 2);
  EXPECT_FALSE(exists(d + "/x.glb"));
  EXPECT_EQ(run("diff " + d + "/a.pdeanim --cache " + d + "/anim.pc2").code, 2);  // --mesh missing
  std::ofstream(d + "/bad.pdeanim") << "not a pdeanim file";
  r = run("diff " + d + "/bad.pdeanim " + src());
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

}  // namespace
}  // namespace pdeanim
