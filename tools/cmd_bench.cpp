// pdeanim bench / bench-decode — the rate-distortion benchmark of every method on
// scene directories (tools/bench/bench_run.h does one scene); decode speed at random t.
#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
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

#include <meshoptimizer.h>

#include "runtime/decoder.h"
#include "runtime/evaluate.h"
#include "runtime/pdeanim.h"
#include "format/pdeanim_format.h"
#include "tools/bench/bench_run.h"
#include "tools/bench/draco_frames.h"
#include "tools/cli_check.h"
#include "tools/commands.h"
#include "codec/encode_file.h"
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

struct BenchArgs {
  std::vector<std::string> dirs;
  std::string data, mesh, cache, from_csv, bounds = "1e-2,1e-3,1e-4", methods, json_path, csv_path, md_path, svg_path, keep_dir;
  double fps = 60.0;
  uint32_t threads = 1, frames = 0;
  int draco_speed = bench::kDracoSpeed;
  bool paper = false, quiet = false;
};


int usage(const std::string& why) {
  std::fprintf(stderr, "pdeanim bench: %s\n", why.c_str());
  return 2;
}

int runBench(const BenchArgs& args) {
  // Scenes: (name, mesh, cache).
  struct Scene {
    std::string name, mesh, cache;
  };
  std::vector<Scene> scenes;
  if (!args.mesh.empty()) scenes.push_back({baseName(args.mesh), args.mesh, args.cache});
  std::vector<std::string> dirs = args.dirs;
  if (!args.data.empty()) dirs.push_back(args.data);
  for (const std::string& d : dirs) {
    const std::vector<std::string> found = findScenes(d);
    if (found.empty()) {
      std::fprintf(stderr, "pdeanim bench: no scene (mesh.obj + anim.pc2) under %s\n", d.c_str());
      return 1;
    }
    for (const std::string& s : found) scenes.push_back({baseName(s), s + "/mesh.obj", s + "/anim.pc2"});
  }
  bench::BenchOptions opt;
  opt.bounds.clear();
  {
    std::stringstream ss(args.bounds);
    std::string item;
    while (std::getline(ss, item, ',')) {
      double b = 0.0;
      if (!parseFiniteNumber(item, &b) || !(b > 0.0) || b > kMaxRelativeError)
        return usage("--max-errors takes comma-separated numbers greater than 0 and at most " +
                     humanNumber(kMaxRelativeError) + " (fractions of the bbox diagonal); got '" + item + "'");
      opt.bounds.push_back(b);
    }
    if (opt.bounds.empty()) return usage("no bound given");
  }
  {
    // No report may replace an input (compared as files: device and inode).
    std::vector<std::string> inputs;
    for (const Scene& sc : scenes) {
      inputs.push_back(sc.mesh);
      inputs.push_back(sc.cache);
    }
    if (!args.from_csv.empty()) inputs.push_back(args.from_csv);
    std::vector<std::string> outputs;
    for (const std::string* p : {&args.md_path, &args.csv_path, &args.json_path, &args.svg_path})
      if (!p->empty() && *p != "-") outputs.push_back(*p);
    const Status st = io::checkOutputs(inputs, outputs);
    if (!st.ok()) {
      std::fprintf(stderr, "pdeanim bench: %s\n", st.toString().c_str());
      return 1;
    }
  }
  if (!args.methods.empty()) {
    opt.methods.clear();
    std::stringstream ss(args.methods);
    std::string item;
    while (std::getline(ss, item, ',')) {
      bench::Method m;
      if (!bench::parseMethod(item, &m)) return usage("unknown method '" + item + "'");
      opt.methods.push_back(m);
    }
  }
  opt.threads = std::max(1u, args.threads);
  opt.draco_speed = args.draco_speed;
  opt.keep_dir = args.keep_dir;
  opt.verbose = !args.quiet;
  std::vector<bench::BenchRow> rows;
  std::vector<bench::DecodeSpeed> speeds;
  if (!args.from_csv.empty()) {
    std::vector<uint8_t> bytes;
    Status st = readFile(args.from_csv, &bytes);
    if (st.ok()) st = bench::parseCsvReport(std::string(bytes.begin(), bytes.end()), &rows);
    if (!st.ok()) {
      std::fprintf(stderr, "pdeanim bench: %s\n", st.toString().c_str());
      return 1;
    }
    speeds = bench::speedsFromRows(rows, opt.bounds);
  }
  for (const Scene& sc : scenes) {
    Animation anim;
    std::string warning;
    Status st = io::loadAnimation(sc.mesh, sc.cache, args.fps, &anim, &warning);
    if (!st.ok()) {
      std::fprintf(stderr, "pdeanim bench: %s\n", st.toString().c_str());
      return 1;
    }
    if (!warning.empty()) std::fprintf(stderr, "pdeanim bench: warning: %s\n", warning.c_str());
    if (args.frames > 0 && args.frames < anim.frame_count) {
      anim.frame_count = args.frames;
      anim.positions.resize(static_cast<size_t>(anim.frame_count) * anim.vertex_count * 3);
    }
    if (!args.quiet)
      std::fprintf(stderr, "%s: %u vertices, %u frames\n", sc.name.c_str(), anim.vertex_count, anim.frame_count);
    bench::SceneResult res;
    st = bench::benchScene(sc.name, anim, opt, &res);
    if (!st.ok()) {
      std::fprintf(stderr, "pdeanim bench: %s: %s\n", sc.name.c_str(), st.toString().c_str());
      return 1;
    }
    rows.insert(rows.end(), res.rows.begin(), res.rows.end());
    speeds.insert(speeds.end(), res.speeds.begin(), res.speeds.end());
  }
  const std::string md = bench::markdownReport(rows, opt.bounds, speeds);
  // The tables go to stdout unless stdout already carries a report ('-').
  const bool stdout_taken = args.md_path == "-" || args.csv_path == "-" || args.json_path == "-" || args.svg_path == "-";
  if (!args.quiet && !stdout_taken) std::fputs(md.c_str(), stdout);
  const std::pair<const std::string*, std::string> outputs[] = {
      {&args.md_path, md},
      {&args.csv_path, args.csv_path.empty() ? "" : bench::csvReport(rows)},
      {&args.json_path, args.json_path.empty() ? "" : bench::jsonReport(rows, speeds)},
      {&args.svg_path, args.svg_path.empty() ? "" : bench::svgPlot(rows, opt.bounds)}};
  // The report files are written together, or none of them ('-' goes to stdout).
  io::OutputFiles files;
  for (const auto& out : outputs) {
    if (out.first->empty() || *out.first == "-") continue;
    const Status st = files.stageBytes(*out.first, out.second.data(), out.second.size());
    if (!st.ok()) {
      std::fprintf(stderr, "pdeanim bench: %s\n", st.toString().c_str());
      return 1;
    }
  }
  const Status st = files.commit();
  if (!st.ok()) {
    std::fprintf(stderr, "pdeanim bench: %s\n", st.toString().c_str());
    return 1;
  }
  for (const auto& out : outputs)
    if (*out.first == "-") std::fputs(out.second.c_str(), stdout);
  return 0;
}

struct DecodeBenchArgs {
  std::string input;
  double seconds = 0.5;
  bool json = false;
  uint32_t window_frames = 16;  // the second C API handle's pdeanim_set_window_frames
  bool prefetch = false;        // also play in real time with pdeanim_prefetch on a worker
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
  // Fewer frames for a short --seconds (240 from 0.2 s up), so that the fixed cost of
  // encoding the comparison frames shrinks with the budget too.
  constexpr uint32_t kMaxDracoFrames = 240;
  constexpr double kMaxDracoBytes = 256.0 * 1024 * 1024;
  const uint32_t by_bytes = static_cast<uint32_t>(std::max(1.0, std::floor(kMaxDracoBytes / (12.0 * V))));
  const uint32_t by_budget = static_cast<uint32_t>(std::min(240.0, std::max(2.0, std::ceil(args.seconds * 1200.0))));
  const uint32_t sample = std::min({enc.header.frame_count, kMaxDracoFrames, by_bytes, by_budget});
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
  st = bench::dracoEncodeFrames(frames, bound, bench::kDracoSpeed, &draco);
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
  // meshoptimizer's vertex codec on the same frames quantized to 16 bits (x, y, z, pad).
  std::vector<std::vector<uint8_t>> mo_frames(frames.frame_count);
  {
    const Bounds bb = frameBounds(frames, 0);
    std::vector<uint16_t> q(4 * static_cast<size_t>(V));
    for (uint32_t f = 0; f < frames.frame_count; ++f) {
      for (uint32_t v = 0; v < V; ++v)
        for (int a = 0; a < 3; ++a) {
          const double ext = std::max(1e-30, double(bb.max[a]) - bb.min[a]) * 4;  // room for motion
          const double x = (frames.frame(f)[3 * v + a] - (bb.min[a] - ext / 4 * 1.5)) / ext;
          q[4 * v + a] = static_cast<uint16_t>(std::lround(std::min(1.0, std::max(0.0, x)) * 65535));
        }
      std::vector<uint8_t>& e = mo_frames[f];
      e.resize(meshopt_encodeVertexBufferBound(V, 8));
      e.resize(meshopt_encodeVertexBuffer(e.data(), e.size(), q.data(), V, 8));
    }
  }
  std::vector<uint16_t> mo_out(4 * static_cast<size_t>(V));
  const auto mstart = Clock::now();
  uint64_t mcalls = 0;
  do {
    for (const auto& e : mo_frames) {
      if (meshopt_decodeVertexBuffer(mo_out.data(), V, 8, e.data(), e.size()) != 0) {
        std::fprintf(stderr, "pdeanim bench-decode: meshoptimizer failed to decode its own frame\n");
        return 1;
      }
      ++mcalls;
    }
  } while (seconds(mstart) < args.seconds);
  const double meshopt_rate = mcalls / seconds(mstart);
  // Memory held by the runtime's lazy C API handle after evaluating at random times.
  // Then its evaluation rate at random t and in forward playback (consecutive source
  // frames, looping): the handle holds a grid segment as two frames, so random t there
  // decodes forward or from the segment's start. Both for the default handle (whole
  // segments) and for one with a window of --window-frames (pdeanim_set_window_frames).
  struct CapiRun {
    size_t bytes = 0, peak = 0;
    double random = 0, forward = 0;
  };
  // The memory figures are taken after 64 random evaluations (each may resolve a
  // segment), fewer for a --seconds below 0.1 so that the minimum work stays small.
  const uint32_t probes = static_cast<uint32_t>(std::min(64.0, std::max(4.0, std::ceil(args.seconds * 640.0))));
  auto capiRun = [&](uint32_t window_frames) {
    CapiRun r;
    pdeanim_decoder* h = nullptr;
    if (pdeanim_open_memory(bytes.data(), bytes.size(), &h) == PDEANIM_OK &&
        pdeanim_set_window_frames(h, window_frames) == PDEANIM_OK) {
      for (uint32_t i = 0; i < probes; ++i) (void)pdeanim_evaluate(h, times[i], out.data(), nullptr);
      r.bytes = pdeanim_memory_bytes(h);
      r.peak = pdeanim_memory_peak_bytes(h);
      r.random = rate(args.seconds, [&] { (void)pdeanim_evaluate(h, times[k++ & 1023], out.data(), nullptr); });
      const uint64_t frame_count = std::max(1u, enc.header.frame_count);
      uint64_t f = 0;
      r.forward = rate(args.seconds, [&] {
        (void)pdeanim_evaluate(h, enc.header.t_start + static_cast<double>(f++ % frame_count) / enc.header.fps, out.data(),
                               nullptr);
      });
    }
    pdeanim_close(h);
    return r;
  };
  const CapiRun capi = capiRun(PDEANIM_DEFAULT_WINDOW_FRAMES), windowed = capiRun(args.window_frames);
  // What the default handle holds beyond the file, by kind, after the same evaluations
  // (the Decoder under the C API).
  nlohmann::json held_by_kind;
  {
    Decoder d;
    if (d.open(bytes.data(), bytes.size()).ok()) {
      for (uint32_t i = 0; i < probes; ++i) (void)d.evaluate(times[i], out.data(), nullptr);
      const Evaluator::MemoryBreakdown m = d.evaluator().memoryBreakdown();
      const size_t evaluator = m.total(), held = d.memoryBytes();
      held_by_kind = {{"static", (m.space_blocks + m.vertex_index + m.curve_table + m.offsets + m.triangles) / double(V)},
                      {"motion", m.motion / double(V)},
                      {"segment", (m.axes + m.chains + m.knots + m.pieces + m.extras) / double(V)},
                      {"grid", (m.grid + m.grid_stream) / double(V)},
                      {"other", (static_cast<double>(held) - static_cast<double>(bytes.size()) - evaluator) / V}};
    }
  }
  // What a player sees, on one fresh default handle and one thread: every call timed.
  // Forward playback at 60 fps from the start to the end of the file (segment loads
  // included, at most kMaxPlaybackCalls calls), then random seeks.
  struct CallTimes {
    uint64_t calls = 0;
    double median_us = 0, p99_us = 0, worst_us = 0, total_s = 0;
  };
  auto summarize = [](std::vector<double> us) {
    CallTimes c;
    c.calls = us.size();
    if (us.empty()) return c;
    for (double u : us) c.total_s += u * 1e-6;
    std::sort(us.begin(), us.end());
    c.median_us = us[us.size() / 2];
    c.p99_us = us[std::min(us.size() - 1, static_cast<size_t>(std::ceil(0.99 * us.size())) - 1)];
    c.worst_us = us.back();
    return c;
  };
  constexpr uint64_t kMaxPlaybackCalls = 36000;  // ten minutes at 60 fps
  const double duration = std::max(0.0, enc.header.t_end - enc.header.t_start);
  const uint64_t playback_calls =
      std::min<uint64_t>(kMaxPlaybackCalls, static_cast<uint64_t>(std::floor(duration * 60.0 + 1e-9)) + 1);
  const uint32_t seek_calls = static_cast<uint32_t>(std::min(1024.0, std::max(16.0, std::ceil(args.seconds * 1000.0))));
  // The t of forward playback's call i: 60 calls a second from the start, the last at the end.
  auto playbackTime = [&](uint64_t i) {
    return std::min(enc.header.t_end, enc.header.t_start + static_cast<double>(i) / 60.0);
  };
  CallTimes playback, seeks;
  {
    pdeanim_decoder* h = nullptr;
    if (pdeanim_open_memory(bytes.data(), bytes.size(), &h) == PDEANIM_OK) {
      std::vector<double> us;
      us.reserve(playback_calls);
      for (uint64_t i = 0; i < playback_calls; ++i) {
        const double t = playbackTime(i);
        const auto c0 = Clock::now();
        (void)pdeanim_evaluate(h, t, out.data(), nullptr);
        us.push_back(seconds(c0) * 1e6);
      }
      playback = summarize(std::move(us));
      us.clear();
      for (uint32_t i = 0; i < seek_calls; ++i) {
        const auto c0 = Clock::now();
        (void)pdeanim_evaluate(h, times[i & 1023], out.data(), nullptr);
        us.push_back(seconds(c0) * 1e6);
      }
      seeks = summarize(std::move(us));
    }
    pdeanim_close(h);
  }
  // As an engine plays with a worker: the first segment prefetched before playback starts
  // (untimed), then the calls paced at 1/60 s of real time, a second thread calling
  // pdeanim_prefetch one segment ahead of the last call's t.
  struct PacedRun {
    CallTimes calls;
    size_t max_held = 0;  // the most pdeanim_memory_bytes after a call
  };
  PacedRun paced;  // the default handle, prefetching one segment ahead
  if (args.prefetch) {
    pdeanim_decoder* h = nullptr;
    if (pdeanim_open_memory(bytes.data(), bytes.size(), &h) == PDEANIM_OK) {
      const double ahead = duration / std::max<uint32_t>(1, enc.header.segment_count);
      std::atomic<double> now{enc.header.t_start};
      std::atomic<bool> done{false};
      (void)pdeanim_prefetch(h, enc.header.t_start);
      std::thread worker([&] {
        while (!done.load()) {
          (void)pdeanim_prefetch(h, now.load() + ahead);
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
      });
      std::vector<double> us;
      us.reserve(playback_calls);
      const auto start = Clock::now();
      for (uint64_t i = 0; i < playback_calls; ++i) {
        std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                                  std::chrono::duration<double>(static_cast<double>(i) / 60.0)));
        const double t = playbackTime(i);
        now = t;
        const auto c0 = Clock::now();
        (void)pdeanim_evaluate(h, t, out.data(), nullptr);
        us.push_back(seconds(c0) * 1e6);
        paced.max_held = std::max(paced.max_held, pdeanim_memory_bytes(h));
      }
      done = true;
      worker.join();
      paced.calls = summarize(std::move(us));
    }
    pdeanim_close(h);
  }
  const double playback_vps = playback.total_s > 0 ? playback.calls * static_cast<double>(V) / playback.total_s : 0.0;
  auto overFile = [&](size_t held) { return (static_cast<double>(held) - static_cast<double>(bytes.size())) / V; };
  // What the evaluator with every segment resolved holds, per vertex, by kind.
  const Evaluator::MemoryBreakdown mb = single.memoryBreakdown();
  const nlohmann::json breakdown = {
      {"space_blocks", mb.space_blocks / double(V)}, {"vertex_index", mb.vertex_index / double(V)},
      {"curve_table", mb.curve_table / double(V)},   {"triangles", mb.triangles / double(V)},
      {"offsets", mb.offsets / double(V)},           {"motion", mb.motion / double(V)},
      {"segment_axes", mb.axes / double(V)},         {"segment_chains", mb.chains / double(V)},
      {"segment_knots", mb.knots / double(V)},       {"segment_pieces", mb.pieces / double(V)},     {"segment_extras", mb.extras / double(V)},
      {"segment_grid", mb.grid / double(V)},         {"segment_grid_stream", mb.grid_stream / double(V)},
      {"segments", enc.header.segment_count}};
  const double vps = eval1 * V, vps_n = evaln * V, mem = copy * V, dr = draco_rate * V, mr = meshopt_rate * V;
  if (args.json) {
    nlohmann::json j = {{"file", args.input}, {"vertices", V}, {"evaluations_per_s", eval1},
                        {"vertices_per_s", vps}, {"vertices_per_s_all_threads", vps_n}, {"threads", mo.threads},
                        {"vertices_per_s_with_normals", evalnorm * V}, {"memcpy_vertices_per_s", mem},
                        {"ratio_to_memcpy", vps / mem}, {"draco_vertices_per_s", dr}, {"ratio_to_draco", vps / dr},
                        {"meshopt_vertices_per_s", mr}, {"ratio_to_meshopt", vps / mr},
                        {"comparison_frames", sample},
                        {"memory_bytes", capi.bytes}, {"file_bytes", bytes.size()},
                        {"memory_peak_bytes", capi.peak},
                        {"memory_peak_bytes_over_file_per_vertex", overFile(capi.peak)},
                        {"capi_evaluations_per_s_random", capi.random},
                        {"capi_evaluations_per_s_forward", capi.forward},
                        {"memory_bytes_over_file_per_vertex", overFile(capi.bytes)},
                        {"memory_over_file_per_vertex_by_kind", held_by_kind},
                        {"windowed",
                         {{"window_frames", args.window_frames},
                          {"memory_bytes", windowed.bytes},
                          {"memory_bytes_over_file_per_vertex", overFile(windowed.bytes)},
                          {"memory_peak_bytes", windowed.peak},
                          {"memory_peak_bytes_over_file_per_vertex", overFile(windowed.peak)},
                          {"capi_evaluations_per_s_random", windowed.random},
                          {"capi_evaluations_per_s_forward", windowed.forward}}},
                        {"playback_60fps",
                         {{"calls", playback.calls},
                          {"median_us", playback.median_us},
                          {"p99_us", playback.p99_us},
                          {"worst_us", playback.worst_us},
                          {"vertices_per_s", playback_vps},
                          {"ratio_to_meshopt", playback_vps / mr}}},
                        {"seeks",
                         {{"calls", seeks.calls},
                          {"median_us", seeks.median_us},
                          {"p99_us", seeks.p99_us},
                          {"worst_us", seeks.worst_us}}},
                        {"evaluator_bytes", single.memoryBytes()},
                        {"evaluator_bytes_per_vertex_by_kind", breakdown},
                        {"evaluator_bytes_per_vertex", static_cast<double>(single.memoryBytes()) / V}};
    auto pacedJson = [&](const PacedRun& r) {
      return nlohmann::json{{"calls", r.calls.calls},
                            {"median_us", r.calls.median_us},
                            {"p99_us", r.calls.p99_us},
                            {"worst_us", r.calls.worst_us},
                            {"max_memory_bytes_over_file_per_vertex", overFile(r.max_held)}};
    };
    if (args.prefetch) j["playback_60fps_prefetch"] = pacedJson(paced);
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%s: %u vertices, evaluator holds %zu bytes (%.1f per vertex)\n", args.input.c_str(), V,
                single.memoryBytes(), static_cast<double>(single.memoryBytes()) / V);
    std::printf("evaluate, 1 thread:     %10.3e vertices/s (%.3f x memcpy, %.1f x Draco)\n", vps, vps / mem, vps / dr);
    std::printf("evaluate, %u threads:    %10.3e vertices/s\n", mo.threads, vps_n);
    std::printf("evaluate + normals:     %10.3e vertices/s\n", evalnorm * V);
    std::printf("memcpy of the output:   %10.3e vertices/s\n", mem);
    std::printf("Draco decode per frame: %10.3e vertices/s\n", dr);
    std::printf("meshopt decode (16-bit):%10.3e vertices/s (pdeanim %.2f x meshopt)\n", mr, vps / mr);
    std::printf("C API handle holds %zu bytes: file %zu + %.1f per vertex (peak %.1f per vertex)\n", capi.bytes,
                bytes.size(), overFile(capi.bytes), overFile(capi.peak));
    std::printf("C API evaluations/s:    %10.3e random t, %10.3e forward playback\n", capi.random, capi.forward);
    std::printf("with a %u-frame window: file + %.1f per vertex (peak %.1f); %10.3e random t, %10.3e forward\n",
                args.window_frames, overFile(windowed.bytes), overFile(windowed.peak), windowed.random, windowed.forward);
    std::printf("playback at 60 fps:     median %.1f us, p99 %.1f us, worst %.1f us a call (%llu calls, loads "
                "included: %.3f x meshopt)\n",
                playback.median_us, playback.p99_us, playback.worst_us, static_cast<unsigned long long>(playback.calls),
                playback_vps / mr);
    std::printf("random seeks:           median %.1f us, p99 %.1f us, worst %.1f us a call (%llu calls)\n",
                seeks.median_us, seeks.p99_us, seeks.worst_us, static_cast<unsigned long long>(seeks.calls));
  }
  return 0;
}

}  // namespace

void addBenchCommands(CLI::App& app, int* exit_code) {
  auto b = std::make_shared<BenchArgs>();
  CLI::App* sub = app.add_subcommand(
      "bench", "Rate-distortion benchmark: pdeanim, Draco, glTF morph targets (f32, quantized, meshopt), PCA, raw zstd");
  sub->add_option("dirs", b->dirs, "Scene directories (mesh.obj + anim.pc2) or directories of scenes")
      ->check(CLI::ExistingDirectory);
  sub->add_option("--data", b->data, "A scene directory or a directory of scenes (same as a positional DIR)")
      ->check(CLI::ExistingDirectory);
  sub->add_option("--mesh", b->mesh, "Mesh (OBJ), with --cache: one more scene")->check(CLI::ExistingFile);
  sub->add_option("--cache", b->cache, "Point cache (PC2), with --mesh")->check(CLI::ExistingFile);
  sub->add_option("--max-errors,--bounds", b->bounds, "Relative bounds (of the frame-0 bbox diagonal)")
      ->capture_default_str();
  sub->add_option("--methods", b->methods,
                  "Comma-separated subset of pdeanim,pdeanim-paper,draco,gltf-f32,gltf-quant,gltf-meshopt,pca,raw-zstd");
  sub->add_option("--threads", b->threads, "pdeanim encoder threads")->capture_default_str()->check(threadsCheck());
  sub->add_option("--frames", b->frames, "Use only the first N frames of each scene (0 = all)")
      ->check(wholeIn(0, 1000000, "frames, 0 = all"));
  sub->add_option("--fps", b->fps, "Frame rate of the caches")->capture_default_str()->check(fpsCheck());
  sub->add_option("--draco-speed", b->draco_speed, "Draco encoder/decoder speed 0..10 (3 = draco_encoder's default level 7; 5 = the library's)")
      ->check(wholeIn(0, 10, "Draco speed"))
      ->capture_default_str();
  sub->add_option("--md", b->md_path, "Write the Markdown tables (one per bound, geometric means) ('-' = stdout)");
  sub->add_option("--csv", b->csv_path, "Write every row as CSV ('-' = stdout)");
  sub->add_option("--json", b->json_path, "Write every row and the decode speeds as JSON ('-' = stdout)");
  sub->add_option("--svg", b->svg_path, "Write the rate-distortion plot (SVG)");
  sub->add_option("--from-csv", b->from_csv, "Redraw the reports from a CSV this command wrote (no encoding)")
      ->check(CLI::ExistingFile);
  sub->add_option("--keep-dir", b->keep_dir, "Also write every encoded file into this directory")
      ->check(CLI::ExistingDirectory);
  sub->add_flag("--paper", b->paper, "Accepted for old scripts (paper mode is always measured)");
  sub->add_flag("--quiet", b->quiet, "No progress on stderr, no tables on stdout");
  sub->callback([b, exit_code] {
    if (b->mesh.empty() != b->cache.empty()) {
      std::fprintf(stderr, "pdeanim bench: --mesh and --cache go together\n");
      *exit_code = 2;
      return;
    }
    if (b->dirs.empty() && b->data.empty() && b->mesh.empty() && b->from_csv.empty()) {
      std::fprintf(stderr, "pdeanim bench: give one or more scene directories (or --mesh and --cache)\n");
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
  dec->add_flag("--prefetch", d->prefetch,
                "Also play in real time at 60 fps with pdeanim_prefetch one segment ahead on a second thread");
  dec->add_option("--window-frames", d->window_frames,
                  "Window of the second C API handle measured (pdeanim_set_window_frames; 0 = whole segments)")
      ->capture_default_str()
      ->check(CLI::Range(0u, 1000000u));
  dec->callback([d, exit_code] { *exit_code = runBenchDecode(*d); });
}

}  // namespace pdeanim::cli
