// pdeanim bench / bench-decode — size and error against Draco per frame and float32
// glTF morph targets, measured side by side in one run; decode speed at random t.
#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "codec/evaluate.h"
#include "format/pdeanim_format.h"
#include "tools/bench/draco_frames.h"
#include "tools/cli_check.h"
#include "tools/commands.h"
#include "tools/encode_pipeline.h"
#include "tools/io/animation_io.h"
#include "tools/io/output_files.h"

namespace pdeanim::cli {
namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }

bool fileExists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

// Scenes: DIR itself if it holds mesh.obj + anim.pc2, else each such subdirectory.
std::vector<std::string> findScenes(const std::string& dir) {
  std::vector<std::string> out;
  if (fileExists(dir + "/mesh.obj") && fileExists(dir + "/anim.pc2")) return {dir};
  if (DIR* d = ::opendir(dir.c_str())) {
    while (dirent* e = ::readdir(d)) {
      const std::string name = e->d_name;
      if (name[0] == '.') continue;
      const std::string sub = dir + "/" + name;
      if (fileExists(sub + "/mesh.obj") && fileExists(sub + "/anim.pc2")) out.push_back(sub);
    }
    ::closedir(d);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string baseName(const std::string& p) {
  const size_t s = p.find_last_of('/');
  return s == std::string::npos ? p : p.substr(s + 1);
}

// Bytes of an uncompressed glTF 2.0 .glb holding the mesh with one float32 morph
// target per frame after the first (positions, uint32 indices, accessor JSON).
double float32MorphBytes(const Animation& anim) {
  const double positions = 12.0 * anim.vertex_count * anim.frame_count;
  const double indices = 4.0 * anim.triangles.size();
  const double json = 400.0 + 180.0 * anim.frame_count;  // accessors + bufferViews + weights
  return positions + indices + json + 28.0;                // glb header + chunk headers
}

struct BenchArgs {
  std::string data, mesh, cache, bounds = "1e-2,1e-3,1e-4", json_path;
  double fps = 60.0;
  uint32_t threads = 1, frames = 0;
  bool paper = false, quiet = false;
};

int runBench(const BenchArgs& args) {
  std::vector<std::string> scenes;
  if (!args.mesh.empty()) {
    scenes.push_back("");
  } else {
    scenes = findScenes(args.data);
    if (scenes.empty()) {
      std::fprintf(stderr, "pdeanim bench: no scene (mesh.obj + anim.pc2) under %s\n", args.data.c_str());
      return 1;
    }
  }
  std::vector<double> bounds;
  {
    std::stringstream ss(args.bounds);
    std::string item;
    while (std::getline(ss, item, ',')) {
      double rel = 0.0;
      if (!parseFiniteNumber(item, &rel) || !(rel > 0.0) || rel > kMaxRelativeError) {
        std::fprintf(stderr, "pdeanim bench: --bounds takes comma-separated numbers greater than 0 and at most %s "
                             "(fractions of the bbox diagonal); got '%s'\n", humanNumber(kMaxRelativeError).c_str(), item.c_str());
        return 2;
      }
      bounds.push_back(rel);
    }
  }
  {
    // The report must not replace an input.
    std::vector<std::string> inputs;
    for (const std::string& scene : scenes) {
      inputs.push_back(scene.empty() ? args.mesh : scene + "/mesh.obj");
      inputs.push_back(scene.empty() ? args.cache : scene + "/anim.pc2");
    }
    const Status st = io::checkOutputs(inputs, {args.json_path == "-" ? std::string() : args.json_path});
    if (!st.ok()) {
      std::fprintf(stderr, "pdeanim bench: %s\n", st.toString().c_str());
      return 1;
    }
  }
  nlohmann::json report = nlohmann::json::array();
  std::map<double, std::vector<double>> log_ours, log_draco;
  if (!args.quiet)
    std::printf("%-18s %6s %4s %7s | %9s %7s %9s %7s | %9s %7s | %6s %7s\n", "scene", "verts", "frm", "bound",
                "pdeanim B", "bpvf", "max err", "enc s", "draco B", "bpvf", "f32 mt", "x draco");
  for (const std::string& scene : scenes) {
    Animation anim;
    const std::string mesh = scene.empty() ? args.mesh : scene + "/mesh.obj";
    const std::string cache = scene.empty() ? args.cache : scene + "/anim.pc2";
    std::string warning;
    Status st = io::loadAnimation(mesh, cache, args.fps, &anim, &warning);
    if (!st.ok()) {
      std::fprintf(stderr, "pdeanim bench: %s\n", st.toString().c_str());
      return 1;
    }
    if (!warning.empty()) std::fprintf(stderr, "pdeanim bench: warning: %s\n", warning.c_str());
    if (args.frames > 0 && args.frames < anim.frame_count) {
      anim.frame_count = args.frames;
      anim.positions.resize(static_cast<size_t>(anim.frame_count) * anim.vertex_count * 3);
    }
    const std::string name = scene.empty() ? baseName(mesh) : baseName(scene);
    const double diag = frameBounds(anim, 0).diagonal();
    const double vf = static_cast<double>(anim.vertex_count) * anim.frame_count;
    const double f32 = 8.0 * float32MorphBytes(anim) / vf;
    for (double rel : bounds) {
      EncodeOptions o;
      o.max_error = rel;
      o.threads = args.threads;
      EncodeResult r;
      st = encodeVerified(anim, o, "{}", &r);
      if (!st.ok()) {
        std::fprintf(stderr, "pdeanim bench: %s at %g: %s\n", name.c_str(), rel, st.toString().c_str());
        return 1;
      }
      bench::DracoFrames draco;
      st = bench::dracoEncodeFrames(anim, r.stats.bound_abs, 5, &draco);
      if (!st.ok()) {
        std::fprintf(stderr, "pdeanim bench: %s\n", st.toString().c_str());
        return 1;
      }
      FileBytes kinds;
      measureFile(r.bytes.data(), r.bytes.size(), &kinds);
      const double ours = 8.0 * r.bytes.size() / vf, theirs = 8.0 * draco.total_bytes / vf;
      log_ours[rel].push_back(std::log(ours));
      log_draco[rel].push_back(std::log(theirs));
      if (!args.quiet)
        std::printf("%-18s %6u %4u %7.0e | %9zu %7.3f %9.2e %7.2f | %9zu %7.3f | %6.1f %7.2f\n", name.c_str(),
                    anim.vertex_count, anim.frame_count, rel, r.bytes.size(), ours, r.errors.max / diag,
                    r.encode_seconds, draco.total_bytes, theirs, f32, theirs / ours);
      nlohmann::json row = {{"scene", name}, {"vertices", anim.vertex_count}, {"frames", anim.frame_count},
                            {"bound_rel", rel}, {"bytes", r.bytes.size()}, {"bpvf", ours},
                            {"max_error_rel", r.errors.max / diag}, {"mean_error_rel", r.errors.mean / diag},
                            {"rms_error_rel", r.errors.rms / diag}, {"karni_gotsman", r.errors.karni_gotsman},
                            {"encode_seconds", r.encode_seconds}, {"curves", r.stats.curves},
                            {"segments", r.stats.segments}, {"terms", r.stats.terms},
                            {"draco_bytes", draco.total_bytes}, {"draco_bpvf", theirs},
                            {"draco_max_error_rel", draco.max_error / diag}, {"float32_morph_bpvf", f32},
                            {"bytes_per_kind", {{"topology", kinds.topology}, {"curves", kinds.curves},
                                                {"parameters", kinds.parameters}, {"coefficients", kinds.coefficients},
                                                {"metadata", kinds.metadata}, {"seek", kinds.seek},
                                                {"header", kinds.header}, {"detail", kinds.detail}}}};
      report.push_back(row);
    }
    if (args.paper) {
      EncodeOptions o;
      o.mode = EncodeMode::Paper;
      o.threads = args.threads;
      EncodeResult r;
      st = encodeVerified(anim, o, "{}", &r);
      if (!st.ok()) {
        std::fprintf(stderr, "pdeanim bench: %s paper mode: %s\n", name.c_str(), st.toString().c_str());
        return 1;
      }
      const double ours = 8.0 * r.bytes.size() / vf;
      if (!args.quiet)
        std::printf("%-18s %6u %4u %7s | %9zu %7.3f %9.2e %7.2f | (paper mode: mean err %.2e)\n", name.c_str(),
                    anim.vertex_count, anim.frame_count, "paper", r.bytes.size(), ours, r.errors.max / diag,
                    r.encode_seconds, r.errors.mean / diag);
      report.push_back({{"scene", name}, {"mode", "paper"}, {"bytes", r.bytes.size()}, {"bpvf", ours},
                        {"max_error_rel", r.errors.max / diag}, {"mean_error_rel", r.errors.mean / diag},
                        {"encode_seconds", r.encode_seconds}, {"curves", r.stats.curves}});
    }
  }
  nlohmann::json summary = nlohmann::json::array();
  for (double rel : bounds) {
    double a = 0, b = 0;
    for (double x : log_ours[rel]) a += x;
    for (double x : log_draco[rel]) b += x;
    const double n = static_cast<double>(log_ours[rel].size());
    const double ga = std::exp(a / n), gb = std::exp(b / n);
    if (!args.quiet)
      std::printf("geometric mean at %.0e: pdeanim %.3f bpvf, Draco per frame %.3f bpvf (%.2fx)\n", rel, ga, gb, gb / ga);
    summary.push_back({{"bound_rel", rel}, {"pdeanim_bpvf_geomean", ga}, {"draco_bpvf_geomean", gb}});
  }
  if (!args.json_path.empty()) {
    const std::string text = nlohmann::json{{"rows", report}, {"summary", summary}}.dump(2) + "\n";
    if (args.json_path == "-") {
      std::fputs(text.c_str(), stdout);
    } else {
      io::OutputFiles outputs;
      Status st = outputs.stageBytes(args.json_path, text.data(), text.size());
      if (st.ok()) st = outputs.commit();
      if (!st.ok()) {
        std::fprintf(stderr, "pdeanim bench: %s\n", st.toString().c_str());
        return 1;
      }
    }
  }
  return 0;
}

struct DecodeBenchArgs {
  std::string input;
  double seconds = 0.5;
  bool json = false;
};

// Runs body repeatedly for about `budget` seconds; returns calls per second.
template <class F>
double rate(double budget, F&& body) {
  body();  // warm-up
  uint64_t calls = 0;
  const auto start = Clock::now();
  double elapsed = 0;
  do {
    for (int i = 0; i < 8; ++i) body();
    calls += 8;
    elapsed = seconds(start);
  } while (elapsed < budget);
  return calls / elapsed;
}

int runBenchDecode(const DecodeBenchArgs& args) {
  std::vector<uint8_t> bytes;
  Encoded enc;
  Status st = readFile(args.input, &bytes);
  if (st.ok()) st = readEncoded(bytes.data(), bytes.size(), &enc);
  Evaluator single, multi;
  if (st.ok()) st = single.init(enc);
  EvaluatorOptions mo;
  mo.threads = std::max(1u, std::thread::hardware_concurrency());
  if (st.ok()) st = multi.init(enc, mo);
  if (!st.ok()) {
    std::fprintf(stderr, "pdeanim bench-decode: %s\n", st.toString().c_str());
    return 1;
  }
  const uint32_t V = single.vertexCount();
  std::vector<float> out(3 * static_cast<size_t>(V)), src(out.size(), 1.0f);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> uni(enc.header.t_start, enc.header.t_end);
  std::vector<double> times(1024);
  for (double& t : times) t = uni(rng);
  size_t k = 0;
  const double eval1 = rate(args.seconds, [&] { (void)single.evaluate(times[k++ & 1023], out.data()); });
  const double evaln = rate(args.seconds, [&] { (void)multi.evaluate(times[k++ & 1023], out.data()); });
  std::vector<float> normals(out.size());
  const double evalnorm = rate(args.seconds, [&] { (void)single.evaluate(times[k++ & 1023], out.data(), normals.data()); });
  const double copy = rate(args.seconds, [&] {
    std::memcpy(out.data(), src.data(), out.size() * sizeof(float));
    src[k++ % src.size()] += 1.0f;  // keep the copy from being optimized away
  });
  // Draco: the same frames (decoded at the source frame times), encoded per frame with
  // the coarsest quantization meeting the file's recorded bound (or its error).
  // At most kMaxDracoFrames frames, evenly spread over the source frames, and at most
  // kMaxDracoBytes of positions: memory is bounded whatever the header's frame_count
  // (the reader checks it against the time range, but a long animation is still long).
  constexpr uint32_t kMaxDracoFrames = 240;
  constexpr double kMaxDracoBytes = 256.0 * 1024 * 1024;
  const uint32_t by_bytes = static_cast<uint32_t>(std::max(1.0, std::floor(kMaxDracoBytes / (12.0 * V))));
  const uint32_t sample = std::min({enc.header.frame_count, kMaxDracoFrames, by_bytes});
  Animation frames;
  frames.vertex_count = V;
  frames.frame_count = sample;
  frames.fps = enc.header.fps;
  frames.triangles = enc.triangles;
  frames.positions.resize(static_cast<size_t>(frames.frame_count) * V * 3);
  for (uint32_t i = 0; i < sample; ++i) {
    const uint64_t f = sample > 1 ? static_cast<uint64_t>(i) * (enc.header.frame_count - 1) / (sample - 1) : 0;
    st = single.evaluate(enc.header.t_start + f / enc.header.fps, frames.frame(i));
    if (!st.ok()) {
      std::fprintf(stderr, "pdeanim bench-decode: %s\n", st.toString().c_str());
      return 1;
    }
  }
  const double bound = enc.header.error_bound > 0 ? enc.header.error_bound : std::max(1e-6f, enc.header.max_error);
  bench::DracoFrames draco;
  st = bench::dracoEncodeFrames(frames, bound, 5, &draco);
  if (!st.ok()) {
    std::fprintf(stderr, "pdeanim bench-decode: %s\n", st.toString().c_str());
    return 1;
  }
  std::vector<float> dpos;
  uint32_t dv = 0;
  const auto dstart = Clock::now();
  uint64_t dcalls = 0;
  do {
    for (const auto& buf : draco.frames) {
      st = bench::dracoDecodeFrame(buf, &dpos, &dv);
      if (!st.ok()) {
        std::fprintf(stderr, "pdeanim bench-decode: %s\n", st.toString().c_str());
        return 1;
      }
      ++dcalls;
    }
  } while (seconds(dstart) < args.seconds);
  const double draco_rate = dcalls / seconds(dstart);
  const double vps = eval1 * V, vps_n = evaln * V, mem = copy * V, dr = draco_rate * V;
  if (args.json) {
    nlohmann::json j = {{"file", args.input}, {"vertices", V}, {"evaluations_per_s", eval1},
                        {"vertices_per_s", vps}, {"vertices_per_s_all_threads", vps_n}, {"threads", mo.threads},
                        {"vertices_per_s_with_normals", evalnorm * V}, {"memcpy_vertices_per_s", mem},
                        {"ratio_to_memcpy", vps / mem}, {"draco_vertices_per_s", dr}, {"ratio_to_draco", vps / dr},
                        {"evaluator_bytes", single.memoryBytes()},
                        {"evaluator_bytes_per_vertex", static_cast<double>(single.memoryBytes()) / V}};
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%s: %u vertices, evaluator holds %zu bytes (%.1f per vertex)\n", args.input.c_str(), V,
                single.memoryBytes(), static_cast<double>(single.memoryBytes()) / V);
    std::printf("evaluate, 1 thread:     %10.3e vertices/s (%.3f x memcpy, %.1f x Draco)\n", vps, vps / mem, vps / dr);
    std::printf("evaluate, %u threads:    %10.3e vertices/s\n", mo.threads, vps_n);
    std::printf("evaluate + normals:     %10.3e vertices/s\n", evalnorm * V);
    std::printf("memcpy of the output:   %10.3e vertices/s\n", mem);
    std::printf("Draco decode per frame: %10.3e vertices/s\n", dr);
  }
  return 0;
}

}  // namespace

void addBenchCommands(CLI::App& app, int* exit_code) {
  auto b = std::make_shared<BenchArgs>();
  CLI::App* sub = app.add_subcommand("bench", "Size and error vs Draco per frame and float32 morph targets");
  sub->add_option("--data", b->data, "A scene directory (mesh.obj + anim.pc2) or a directory of scenes")
      ->check(CLI::ExistingDirectory);
  sub->add_option("--mesh", b->mesh, "Mesh (OBJ), instead of --data")->check(CLI::ExistingFile);
  sub->add_option("--cache", b->cache, "Point cache (PC2), with --mesh")->check(CLI::ExistingFile);
  sub->add_option("--bounds", b->bounds, "Relative bounds to measure")->capture_default_str();
  sub->add_option("--threads", b->threads, "Encoder threads")->capture_default_str()->check(threadsCheck());
  sub->add_option("--frames", b->frames, "Use only the first N frames (0 = all)")
      ->check(wholeIn(0, 100000000, "frames; 0 = all"));
  sub->add_option("--fps", b->fps, "Frame rate of the caches")->capture_default_str()->check(fpsCheck());
  sub->add_flag("--paper", b->paper, "Also run paper mode per scene");
  sub->add_option("--json", b->json_path, "Write all rows as JSON to this file ('-' = stdout)");
  sub->add_flag("--quiet", b->quiet, "No table");
  sub->callback([b, exit_code] {
    if (b->mesh.empty() == b->data.empty() || b->mesh.empty() != b->cache.empty()) {
      std::fprintf(stderr, "pdeanim bench: give --data DIR, or --mesh and --cache\n");
      *exit_code = 2;
      return;
    }
    *exit_code = runBench(*b);
  });

  auto d = std::make_shared<DecodeBenchArgs>();
  CLI::App* dec = app.add_subcommand("bench-decode", "Evaluation speed at random t vs memcpy and Draco decode");
  dec->add_option("input", d->input, "Input .pdeanim")->required();
  dec->add_option("--seconds", d->seconds, "Time per measurement")->capture_default_str()
      ->check(numberIn(0.0, 3600.0, "seconds per measurement", true));
  dec->add_flag("--json", d->json, "Print a JSON object");
  dec->callback([d, exit_code] { *exit_code = runBenchDecode(*d); });
}

}  // namespace pdeanim::cli
