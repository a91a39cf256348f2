// pdeanim decode / eval — .pdeanim to PC2 or OBJ frames, or one pose at any time t.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "runtime/evaluate.h"
#include "runtime/frame_sampler.h"
#include "format/pdeanim_format.h"
#include "tools/cli_check.h"
#include "tools/commands.h"
#include "tools/io/animation_io.h"
#include "tools/io/gltf_embed.h"
#include "tools/io/gltf.h"
#include "tools/io/output_files.h"

namespace pdeanim::cli {
namespace {

// A message about a temporary file names the file the user asked for instead.
Status withPath(const Status& st, const std::string& temp, const std::string& path) {
  if (temp.empty()) return st;
  std::string m = st.message();
  for (size_t at = m.find(temp); at != std::string::npos; at = m.find(temp, at + path.size()))
    m.replace(at, temp.size(), path);
  return Status(st.code(), m);
}

// file_bytes (if given) keeps the file as read, so that nothing reads it twice.
Status openEvaluator(const std::string& path, Encoded* encoded, Evaluator* evaluator, TimePolicy policy,
                     std::vector<uint8_t>* file_bytes = nullptr) {
  std::vector<uint8_t> local;
  std::vector<uint8_t>& bytes = file_bytes ? *file_bytes : local;
  PDEANIM_RETURN_IF_ERROR(readFile(path, &bytes));
  PDEANIM_RETURN_IF_ERROR(readEncoded(bytes.data(), bytes.size(), encoded));
  EvaluatorOptions eo;
  eo.policy = policy;
  return evaluator->init(*encoded, eo);
}

bool parseTimes(const std::string& text, std::vector<double>* times) {
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    double t = 0.0;
    if (!parseFiniteNumber(item, &t) || std::fabs(t) > kMaxSeconds) return false;
    times->push_back(t);
  }
  return !times->empty();
}

// At most this many frames are written by one decode (about 2.8 hours at 100 fps): the
// output frame count is derived from the file's time range and fps (or --fps), both
// untrusted, so it is checked before any frame is evaluated.
constexpr double kMaxOutputFrames = 1e6;
using io::formatFramePath;
// decode refuses to write more than this unless --max-output-size says otherwise: a small
// file decoded at a high --fps can ask for gigabytes.
constexpr uint64_t kDefaultMaxOutputBytes = uint64_t(1) << 30;
using io::kMaxPatternWidth;

// A glTF output holds every frame as a morph target and F x (F - 1) weights (the
// one-hot animation), so its frame count is capped lower than the other outputs'.
constexpr size_t kMaxGltfFrames = 4096;

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// "dir/walk.glb" -> "walk".
std::string fileStem(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  std::string s = slash == std::string::npos ? path : path.substr(slash + 1);
  const size_t dot = s.find_last_of('.');
  return dot == std::string::npos || dot == 0 ? s : s.substr(0, dot);
}

int fail(const char* cmd, const Status& st) {
  std::fprintf(stderr, "pdeanim %s: %s\n", cmd, st.toString().c_str());
  return 1;
}
int usage(const char* cmd, const std::string& what) {
  std::fprintf(stderr, "pdeanim %s: %s\n", cmd, what.c_str());
  return 2;
}

struct DecodeArgs {
  std::string input, output, times;
  bool times_given = false;  // --times was on the command line (an empty list is refused)
  double fps = 0.0;
  bool loop = false, no_normals = false;
  std::string gltf_compress;  // "", "meshopt" (KHR_mesh_quantization + EXT_meshopt_compression) or "quant"
  std::string up;             // the file's up axis for a glTF output: "y", "z", or "" (its metadata's)
  bool embed = false, fallback = false;  // PDEANIM_mesh_animation (tools/io/gltf_embed.h)
  uint64_t max_output_size = kDefaultMaxOutputBytes;  // 0: no limit
};

// The fraction of the user's bound an encode left for quantized outputs (metadata
// "output_reserve", 0 if none): the user's bound is Error_Bound / (1 - it).
double metadataReserve(const Encoded& enc) {
  const nlohmann::json j = nlohmann::json::parse(enc.metadata_json, nullptr, false);
  if (!j.is_object() || !j.contains("output_reserve") || !j["output_reserve"].is_number()) return 0.0;
  const double r = j["output_reserve"].get<double>();
  return r > 0 && r <= 0.5 ? r : 0.0;
}

// The up axis recorded in the file's metadata ('meta', spec §8.6): "y", "z" or "".
std::string metadataUp(const Encoded& enc) {
  const nlohmann::json j = nlohmann::json::parse(enc.metadata_json, nullptr, false);
  if (!j.is_object() || !j.contains("up") || !j["up"].is_string()) return "";
  const std::string up = j["up"].get<std::string>();
  return up == "y" || up == "z" ? up : "";
}

std::string bytesText(double n) {
  char t[64];
  if (n >= 1e9) std::snprintf(t, sizeof t, "%.3g GB", n / 1e9);
  else if (n >= 1e6) std::snprintf(t, sizeof t, "%.3g MB", n / 1e6);
  else if (n >= 1e3) std::snprintf(t, sizeof t, "%.3g kB", n / 1e3);
  else std::snprintf(t, sizeof t, "%.0f bytes", n);
  return t;
}

// About how many bytes the outputs will take (PC2/MDD exactly; OBJ text and glTF
// estimated from their layout), for the line decode prints and the --max-output-size check.
double outputBytes(const std::string& output, size_t frames, uint32_t vertices, size_t triangles, bool compress) {
  const double f = static_cast<double>(frames), v = vertices, t = static_cast<double>(triangles) / 3;
  if (endsWith(output, ".pc2")) return 32 + 12 * f * v;
  if (endsWith(output, ".mdd")) return 8 + 4 * f + 12 * f * v;
  if (endsWith(output, ".obj")) return f * (v * 36 + t * 24);          // "v x y z" at %.9g, "f a b c"
  return f * v * (compress ? 12 : 24) + t * 12 + 16 * f * f;           // positions + normals per frame, weights
}

// The output times: --times, or every 1/fps over the file's range, or the source frames.
// LimitExceeded if that is more than kMaxOutputFrames (counted in double: the header's
// fields are untrusted and a product of them may not fit any integer).
Status outputTimes(const DecodeArgs& args, const Header& h, std::vector<double>* times) {
  const double dur = h.t_end - h.t_start;
  if (args.times_given)  // parsed by the caller
    return times->size() <= kMaxOutputFrames
               ? Status()
               : Status(ErrorCode::LimitExceeded, "--times lists more than 1000000 times");
  const double fps = args.fps > 0 ? args.fps : h.fps;
  const double frames = args.fps > 0 ? std::floor(dur * fps + 1e-9) + 1.0 : static_cast<double>(h.frame_count);
  if (!(frames <= kMaxOutputFrames)) {
    char text[256];
    std::snprintf(text, sizeof text,
                  "the output would have %.4g frames (%.4g s at %.4g fps); at most %.0f frames are written: "
                  "use a lower --fps or --times",
                  frames, dur, fps, kMaxOutputFrames);
    return Status(ErrorCode::LimitExceeded, text);
  }
  const uint32_t n = static_cast<uint32_t>(frames);
  times->reserve(n);
  for (uint32_t i = 0; i < n; ++i) times->push_back(h.t_start + i / fps);
  // Resampled: the last output time is the last source time, so a duration that is not
  // a whole number of output frames keeps its tail (the last interval is shorter).
  if (args.fps > 0 && n > 0 && h.t_end - times->back() > 1e-6 / fps) {
    if (n + 1 > kMaxOutputFrames) return Status(ErrorCode::LimitExceeded, "the output would have more than 1000000 frames");
    times->push_back(h.t_end);
  }
  return Status();
}

// .glb / .gltf / .mdd: every frame is evaluated first (these formats are written in one
// piece), then the file is staged and renamed.
// file: the input's bytes (what --embed stores).
int writeWholeAnimation(const DecodeArgs& args, const Encoded& enc, const Evaluator& ev, FrameSampler& sampler,
                        const std::vector<double>& times, bool glb, bool gltf, const std::vector<uint8_t>& file) {
  if ((glb || gltf) && times.size() > kMaxGltfFrames)
    return fail("decode", Status(ErrorCode::LimitExceeded,
                                 "a glTF output holds at most " + std::to_string(kMaxGltfFrames) + " frames (one morph target each), "
                                 "this one would have " + std::to_string(times.size()) + ": use a lower --fps or --times"));
  if (glb || gltf)
    for (size_t i = 0; i < times.size(); ++i)
      if (times[i] < 0 || (i > 0 && !(times[i] > times[i - 1])))
        return usage("decode", "a glTF animation needs increasing times from 0 (--times " + humanNumber(times[i]) +
                                   " is " + (times[i] < 0 ? "negative" : "not after the time before it") + ")");
  Animation anim;
  anim.vertex_count = ev.vertexCount();
  anim.frame_count = static_cast<uint32_t>(times.size());
  anim.fps = enc.header.fps > 0 ? enc.header.fps : 60.0;
  anim.triangles = enc.triangles;
  const size_t per = static_cast<size_t>(ev.vertexCount()) * 3;
  if (times.size() * per > (size_t(1) << 28))
    return fail("decode", Status(ErrorCode::LimitExceeded, "the output would hold more than 2^28 coordinates: use a lower --fps"));
  anim.positions.resize(times.size() * per);
  for (size_t i = 0; i < times.size(); ++i) {
    const Status st = sampler.evaluate(times[i], anim.frame(static_cast<uint32_t>(i)));
    if (!st.ok()) return fail("decode", st);
  }
  std::vector<uint8_t> bytes;
  Status st;
  if ((glb || gltf) && (args.up.empty() ? metadataUp(enc) : args.up) == "z") {
    // Z-up into glTF's Y-up: (x, y, z) -> (x, z, -y), a rotation of -90 degrees about x
    // (what Blender's glTF exporter does).
    for (size_t i = 0; i + 2 < anim.positions.size(); i += 3) {
      const float y = anim.positions[i + 1];
      anim.positions[i + 1] = anim.positions[i + 2];
      anim.positions[i + 2] = -y;
    }
  }
  if (glb || gltf) {
    if (anim.triangles.empty()) return fail("decode", Status(ErrorCode::BadInput, "the file has no triangles: glTF needs a mesh"));
    io::GltfMorphOptions o;
    o.normals = !args.no_normals;
    o.linear = true;
    o.name = fileStem(args.output);
    o.target_names = true;
    // The file's bound holds end to end: what quantization adds must fit in what the
    // encoder left of it (spec §8.1: Max_Error is measured, Error_Bound asked for).
    const double bound = enc.header.error_bound / (1.0 - metadataReserve(enc)), used = enc.header.max_error;
    if (!args.gltf_compress.empty()) {
      o.positions = io::GltfPositions::Int16;
      o.meshopt = args.gltf_compress == "meshopt";
      o.max_error = bound > 0 ? std::max(bound - used, 1e-30) : 0.0;
    }
    io::GltfMorphInfo info;
    st = io::writeGltfMorph(anim, times, o, &bytes, &info);
    if (st.ok()) {
      char text[512];
      const std::string what = info.positions == io::GltfPositions::Int16
                                   ? "int16 positions (step " + humanNumber(info.step) + ")"
                                   : info.exp_bits > 0 ? "float32 positions (" + std::to_string(info.exp_bits) + "-bit EXPONENTIAL filter)"
                                                       : std::string("float32 positions");
      std::snprintf(text, sizeof text, "%s: %s, at most %.3g from the decoded frames; with the file's %.4g, at most %.4g from the source%s",
                    args.output.c_str(), what.c_str(), info.max_error, used, used + info.max_error,
                    bound > 0 ? (" (bound " + humanNumber(bound) + ")").c_str() : "");
      std::printf("%s%s\n", text,
                  !args.gltf_compress.empty() && info.positions != io::GltfPositions::Int16
                      ? ("; no int16 step keeps the bound (the file leaves " + humanNumber(std::max(bound - used, 0.0)) +
                         " of it; encode --reserve 0.1 leaves a tenth of the bound)").c_str()
                      : "");
    }
    if (st.ok() && args.embed) st = io::embedPdeanimAnimation(file, enc.header.t_start, enc.header.t_end, &bytes);
    if (st.ok() && gltf) {
      std::string text;
      st = io::gltfTextFromGlb(bytes, &text);
      bytes.assign(text.begin(), text.end());
    }
    if (!st.ok()) return fail("decode", st);
  }
  io::OutputFiles outputs;
  if (glb || gltf) {
    st = outputs.stageBytes(args.output, bytes.data(), bytes.size());
  } else {
    io::MddCache cache;
    cache.point_count = anim.vertex_count;
    cache.frame_count = anim.frame_count;
    cache.times.assign(times.begin(), times.end());
    cache.positions = std::move(anim.positions);
    std::string temp;
    st = outputs.stage(args.output, &temp);
    if (st.ok()) st = withPath(io::writeMdd(temp, cache), temp, args.output);
  }
  if (st.ok()) st = outputs.commit();
  if (!st.ok()) return fail("decode", st);
  return 0;
}

int runDecode(const DecodeArgs& args) {
  const bool obj = endsWith(args.output, ".obj");
  std::string probe;
  if (obj && !formatFramePath(args.output, 0, &probe))
    return usage("decode", "an OBJ output needs one frame pattern such as pose_%04d.obj (width at most " +
                               std::to_string(kMaxPatternWidth) + ")");
  const bool glb = endsWith(args.output, ".glb"), gltf = endsWith(args.output, ".gltf"), mdd = endsWith(args.output, ".mdd");
  if (!obj && !glb && !gltf && !mdd && !endsWith(args.output, ".pc2"))
    return usage("decode", "output must end in .pc2, .mdd, .glb, .gltf or .obj (with a %d frame pattern)");
  if ((!args.gltf_compress.empty() || args.no_normals || !args.up.empty()) && !glb && !gltf)
    return usage("decode", "--gltf-compress, --no-normals and --up need a .glb or .gltf output (other outputs keep the "
                           "source's axes)");
  if (args.embed && !glb && !gltf) return usage("decode", "--embed needs a .glb or .gltf output");
  if (args.fallback && !args.embed) return usage("decode", "--fallback needs --embed");
  if (args.embed && !args.gltf_compress.empty())
    return usage("decode", "--embed writes float positions: no --gltf-compress");
  std::vector<double> times;
  if (args.times_given && !parseTimes(args.times, &times))
    return usage("decode", "--times takes comma-separated seconds, each a finite number from " +
                               humanNumber(-kMaxSeconds) + " to " + humanNumber(kMaxSeconds));
  // Every output name first: two frames must never map to one file, and no output may
  // be the input. Nothing is written before these checks.
  Encoded enc;
  Evaluator ev;
  std::vector<uint8_t> file;
  Status st = openEvaluator(args.input, &enc, &ev, args.loop ? TimePolicy::Loop : TimePolicy::Clamp,
                            args.embed ? &file : nullptr);  // --embed stores the bytes read
  FrameSampler sampler;  // between source frames, spec §12.13
  if (st.ok()) st = sampler.init(&ev, enc.header, enc.cuts);
  if (!st.ok()) return fail("decode", st);
  st = outputTimes(args, enc.header, &times);
  if (!st.ok()) return fail("decode", st);
  if (args.embed && !args.fallback) times.assign(1, enc.header.t_start);  // the mesh only: the file animates it
  std::vector<std::string> names;
  if (obj) {
    std::unordered_map<std::string, size_t> seen;
    for (size_t i = 0; i < times.size(); ++i) {
      std::string path;
      if (!formatFramePath(args.output, static_cast<uint32_t>(i), &path))
        return usage("decode", "cannot format frame " + std::to_string(i) + " with the pattern " + args.output);
      const auto [it, fresh] = seen.emplace(path, i);
      if (!fresh)
        return usage("decode", "the pattern " + args.output + " maps frames " + std::to_string(it->second) + " and " +
                                   std::to_string(i) + " to the same file " + path + "; nothing written");
      names.push_back(std::move(path));
    }
  } else {
    names.push_back(args.output);
  }
  st = io::checkOutputs({args.input}, names);
  if (!st.ok()) return fail("decode", st);
  // What will be written, said before anything is (and refused above the limit).
  const double size = outputBytes(args.output, times.size(), ev.vertexCount(), enc.triangles.size(), !args.gltf_compress.empty());
  if (args.max_output_size > 0 && size > static_cast<double>(args.max_output_size)) {
    char text[320];
    std::snprintf(text, sizeof text,
                  "the output would be about %s (%zu frames x %u vertices), more than --max-output-size %s bytes: "
                  "use a lower --fps, fewer --times, or a larger --max-output-size (0 = no limit)",
                  bytesText(size).c_str(), times.size(), ev.vertexCount(),
                  std::to_string(args.max_output_size).c_str());
    return fail("decode", Status(ErrorCode::LimitExceeded, text));
  }
  std::printf("decode: %zu frames x %u vertices to %s (%s%s)\n", times.size(), ev.vertexCount(),
              args.output.c_str(), obj || glb || gltf ? "about " : "", bytesText(size).c_str());
  std::fflush(stdout);

  if (glb || gltf || mdd) return writeWholeAnimation(args, enc, ev, sampler, times, glb, gltf, file);

  // Frames are evaluated and written one at a time (memory does not grow with the
  // frame count), each file to a temporary that is renamed only when all are written.
  io::OutputFiles outputs;
  const size_t per = static_cast<size_t>(ev.vertexCount()) * 3;
  std::vector<float> pose(per);
  io::Pc2Writer pc2;
  std::string pc2_temp;
  if (!obj) {
    st = outputs.stage(args.output, &pc2_temp);
    if (st.ok()) st = pc2.open(pc2_temp, ev.vertexCount(), static_cast<uint32_t>(times.size()));
    if (!st.ok()) return fail("decode", withPath(st, pc2_temp, args.output));
  }
  for (size_t i = 0; i < times.size(); ++i) {
    st = sampler.evaluate(times[i], pose.data());
    if (!st.ok()) return fail("decode", st);
    if (obj) {
      std::string temp;
      st = outputs.stage(names[i], &temp);
      if (st.ok()) st = io::writeObj(temp, pose.data(), ev.vertexCount(), enc.triangles);
      if (!st.ok()) return fail("decode", withPath(st, temp, names[i]));
    } else {
      st = pc2.writeSample(pose.data());
      if (!st.ok()) return fail("decode", withPath(st, pc2_temp, args.output));
    }
  }
  if (!obj) {
    st = pc2.close();
    if (!st.ok()) return fail("decode", withPath(st, pc2_temp, args.output));
  }
  st = outputs.commit();
  if (!st.ok()) return fail("decode", st);
  return 0;
}

struct EvalArgs {
  std::string input, output;
  double t = 0.0;
  bool loop = false;
};

// Random access: only the segments holding the times t needs are read and decoded (t's
// own, or between frames those of the up to four frames of spec §12.13), each with its
// predecessor when a continued chain starts from its last knot values.
Status evaluateAt(const std::vector<uint8_t>& bytes, double t, TimePolicy policy, std::vector<float>* pose,
                  std::vector<uint32_t>* triangles) {
  RandomAccessReader index;
  PDEANIM_RETURN_IF_ERROR(index.open(bytes.data(), bytes.size()));
  const Encoded& s = index.staticPart();
  EvaluatorOptions eo;
  eo.policy = policy;
  Evaluator ev;
  PDEANIM_RETURN_IF_ERROR(ev.initStatic(s, eo));
  FrameSampler sampler;
  PDEANIM_RETURN_IF_ERROR(sampler.init(&ev, s.header, s.cuts));
  sampler.setFrameSource([&](double time, float* positions) {
    if (!ev.available(time)) {
      const size_t i = index.findSegment(ev.policyTime(time));
      Segment seg, prev;
      PDEANIM_RETURN_IF_ERROR(index.loadSegment(i, &seg));
      const bool needs_prev = segmentContinues(seg);
      if (needs_prev) PDEANIM_RETURN_IF_ERROR(index.loadSegment(i - 1, &prev));
      PDEANIM_RETURN_IF_ERROR(ev.setSegment(static_cast<uint32_t>(i), seg, needs_prev ? &prev : nullptr));
    }
    return ev.evaluate(time, positions);
  });
  pose->resize(static_cast<size_t>(ev.vertexCount()) * 3);
  *triangles = s.triangles;
  return sampler.evaluate(t, pose->data());
}

int runEval(const EvalArgs& args) {
  Status st = io::checkOutputs({args.input}, {args.output});
  if (!st.ok()) return fail("eval", st);
  std::vector<uint8_t> bytes;
  st = readFile(args.input, &bytes);
  std::vector<float> pose;
  std::vector<uint32_t> triangles;
  if (st.ok()) st = evaluateAt(bytes, args.t, args.loop ? TimePolicy::Loop : TimePolicy::Clamp, &pose, &triangles);
  if (!st.ok()) return fail("eval", st);
  io::OutputFiles outputs;
  std::string temp;
  st = outputs.stage(args.output, &temp);
  if (st.ok()) st = io::writeObj(temp, pose.data(), static_cast<uint32_t>(pose.size() / 3), triangles);
  if (st.ok()) st = outputs.commit();
  if (!st.ok()) return fail("eval", withPath(st, temp, args.output));
  return 0;
}

}  // namespace

void addDecodeCommands(CLI::App& app, int* exit_code) {
  auto d = std::make_shared<DecodeArgs>();
  CLI::App* sub = app.add_subcommand("decode", "Decode .pdeanim to PC2, MDD, glTF (.glb/.gltf morph targets) or OBJ frames (pattern with %d)");
  sub->add_option("input", d->input, "Input .pdeanim")->required();
  sub->add_option("-o,--output", d->output, "OUT.pc2, OUT.mdd, OUT.glb, OUT.gltf, or OUT_%04d.obj for one OBJ per frame")->required();
  auto* fps = sub->add_option("--fps", d->fps, "Resample at this frame rate over the file's time range (the last frame is the last source "
                              "time)")
                  ->check(fpsCheck());
  sub->add_option("--times", d->times, "Comma-separated times in seconds")
      ->excludes(fps)
      ->each([d](const std::string&) { d->times_given = true; });
  sub->add_option("--max-output-size", d->max_output_size,
                  "Refuse to write more than this many bytes (0 = no limit); decode says what it writes first")
      ->capture_default_str()
      ->check(wholeIn(0, uint64_t(1) << 50, "bytes"));
  sub->add_flag("--loop", d->loop, "Times outside the range wrap around (default: clamp)");
  sub->add_flag("--gltf-compress{meshopt}", d->gltf_compress,
                "glTF output: KHR_mesh_quantization (int16 positions) + EXT_meshopt_compression; "
                "--gltf-compress=quant: KHR_mesh_quantization only (Blender 3.4 opens it). The step keeps the "
                "file's bound (float32 where int16 cannot)")
      ->check(CLI::IsMember({"meshopt", "quant"}));
  sub->add_option("--up", d->up,
                  "glTF output: the file's up axis (default: as its metadata records, else y); z is rotated into "
                  "glTF's Y-up")
      ->check(CLI::IsMember({"y", "z"}));
  sub->add_flag("--no-normals", d->no_normals,
                "glTF output: no NORMAL attribute and no normal per morph target (about half the size; viewers "
                "compute normals)");
  sub->add_flag("--embed", d->embed,
                "glTF output: the mesh plus this .pdeanim in the PDEANIM_mesh_animation extension");
  sub->add_flag("--fallback", d->fallback, "--embed: also every output frame as morph targets, for other loaders");
  sub->callback([d, exit_code] { *exit_code = runDecode(*d); });

  auto e = std::make_shared<EvalArgs>();
  CLI::App* ev = app.add_subcommand("eval", "Evaluate one pose at any time t (seconds) to OBJ");
  ev->add_option("input", e->input, "Input .pdeanim")->required();
  ev->add_option("--t", e->t, "Time in seconds (clamped to the file's range unless --loop)")
      ->required()->check(secondsCheck());
  ev->add_option("-o,--output", e->output, "Output OBJ")->required();
  ev->add_flag("--loop", e->loop, "Times outside the range wrap around");
  ev->callback([e, exit_code] { *exit_code = runEval(*e); });
}

}  // namespace pdeanim::cli
