// pdeanim encode — OBJ + PC2 (or MDD, an OBJ sequence, a glTF morph-target animation)
// in, a verified .pdeanim out.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tools/cli_check.h"
#include "tools/commands.h"
#include "codec/encode_file.h"
#include "codec/paper/paper.h"
#include "codec/plan.h"
#include "tools/io/animation_io.h"
#include "tools/io/frame_sources.h"
#include "tools/io/gltf.h"
#include "tools/io/output_files.h"
#include "tools/plan_file.h"

namespace pdeanim::cli {
namespace {

struct EncodeArgs {
  std::string mesh, cache, output, json_path, mode = "auto", keyframes, curves_file, param = "paper";
  std::string gltf, mesh_name, animation, obj_sequence, mdd;
  std::string up;  // "y", "z" or "" (not given: glTF is Y-up, other sources unrecorded)
  double max_error = 1e-3, max_error_abs = 0.0, fps = 60.0;
  bool fps_given = false;
  float pc2_start_frame = 0.0f;  // the PC2's startFrame (recorded in the metadata)
  double reserve = 0.0;           // fraction of the bound left for a quantized output
  uint32_t threads = 1, curve_length = 0, max_segment = 120;
  std::string value_refit = "fast";
  int parts = -1;
  double motion_step = 0.5, knot_tolerance = 1.0;
  uint32_t knot_step = 0;
  bool quiet = false, pde_basis = false, no_grid = false, no_clip_cuts = false, keep_triangle_order = false,
       no_value_knots = false, allow_external_uris = false;
  // The plan / range / join pipeline and the streaming encoder (codec/plan.h).
  bool make_plan = false;   // `pdeanim plan`
  bool stream = false;      // --stream
  std::string plan, frames; // --plan P --frames A:B
  uint32_t sample_step = 0;
  double plan_fps = 0.0;    // the plan's frame rate (range encodes read the source at it)
};

class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled) {}
  void update(double fraction) {
    if (!enabled_) return;
    const int width = 40, filled = static_cast<int>(fraction * width + 0.5);
    if (filled == last_) return;
    last_ = filled;
    std::fprintf(stderr, "\rencoding [%.*s%*s] %3d%%", filled, "########################################",
                 width - filled, "", static_cast<int>(fraction * 100 + 0.5));
    std::fflush(stderr);
  }
  void finish() {
    if (enabled_ && last_ >= 0) std::fprintf(stderr, "\n");
  }

 private:
  bool enabled_;
  int last_ = -1;
};

// How the reference length of a relative bound was chosen (spec "Reference length").
const char* referenceName(ReferenceLength r) {
  switch (r) {
    case ReferenceLength::FirstFrame: return "bbox diagonal of frame 0";
    case ReferenceLength::AllFrames: return "bbox diagonal of all frames (frame 0 is a single point)";
    case ReferenceLength::Unit: return "1 scene unit (every frame is a single point)";
  }
  return "bbox diagonal";
}

std::string metadataJson(const EncodeArgs& args, const EncodeOptions& o) {
  nlohmann::json j;
  j["encoder"] = "pdeanim 0.1.0";
  j["settings"] = {{"mode", args.mode}, {"max_error", args.max_error}, {"max_error_abs", args.max_error_abs},
                   {"curve_length", o.curve_length}, {"max_segment_frames", o.max_segment_frames}};
  // File names only: a file never embeds the encoding machine's directories.
  auto base = [](const std::string& p) {
    const size_t s = p.find_last_of('/');
    return s == std::string::npos ? p : p.substr(s + 1);
  };
  j["settings"]["parts"] = o.parts;
  if (!args.gltf.empty())
    j["source"] = {{"gltf", base(args.gltf)}, {"mesh_name", args.mesh_name}};
  else if (!args.obj_sequence.empty())
    j["source"] = {{"obj_sequence", base(args.obj_sequence)}};
  else
    j["source"] = {{"mesh", base(args.mesh)}, {args.mdd.empty() ? "cache" : "mdd", base(args.mdd.empty() ? args.cache : args.mdd)}};
  j["source"]["fps"] = args.fps;
  if (args.pc2_start_frame != 0.0f && std::isfinite(args.pc2_start_frame)) j["source"]["start_frame"] = args.pc2_start_frame;
  // The source's up axis: positions are stored as the source has them (never rotated);
  // a glTF output of decode rotates a Z-up file into glTF's Y-up.
  const std::string up = !args.up.empty() ? args.up : !args.gltf.empty() ? "y" : "";
  if (!up.empty()) j["up"] = up;
  // The file was encoded to (1 - reserve) x the bound asked for; decode's quantized
  // outputs may use the rest (Error_Bound / (1 - reserve) is the user's bound).
  if (args.reserve > 0) j["output_reserve"] = args.reserve;
  j["units"] = "source scene units; time in seconds";
  return j.dump();
}

// An OBJ sequence has no frame rate: without --fps one is assumed, with a warning.
void objSequenceRate(const EncodeArgs& args, std::string* warning) {
  if (!args.fps_given) *warning = "an OBJ sequence has no frame rate: assumed " + humanNumber(args.fps) + " fps (--fps sets it)";
}

// A plan's metadata: the file's own (metadataJson) and, under "plan", the encoder
// options its ranges must use; join removes "plan" (tools/cmd_join.cpp).
std::string planMetadataJson(const EncodeArgs& args, const EncodeOptions& o) {
  nlohmann::json j = nlohmann::json::parse(metadataJson(args, o));
  j["plan"] = {{"version", 1}, {"grid_fallback", o.grid_fallback}, {"value_fast_refit", o.value_fast_refit}};
  return j.dump();
}

// The frame rate of a PC2 without --fps: the "fps" of a meta.json beside it (what
// `simulate` and the benchmark scenes write). True if known (given or from there).
bool pc2FpsFromMeta(EncodeArgs* args, std::vector<std::string>* read) {
  if (args->fps_given) return true;
  const size_t slash = args->cache.find_last_of('/');
  const std::string meta = (slash == std::string::npos ? std::string() : args->cache.substr(0, slash + 1)) + "meta.json";
  std::ifstream f(meta);
  if (!f) return false;
  const nlohmann::json j = nlohmann::json::parse(f, nullptr, false);
  if (!(j.is_object() && j.contains("fps") && j["fps"].is_number())) return false;
  const double fps = j["fps"].get<double>();
  if (!(fps >= kMinFps && fps <= kMaxFps)) return false;
  args->fps = fps;
  read->push_back(meta);
  return true;
}

// A PC2 stores its samples' spacing in frames (sampleRate) and the first frame's
// number, never the frame rate: samples per second = fps / sampleRate. Without a known
// frame rate one is assumed, with a warning. Returns the samples' rate.
double pc2Rate(EncodeArgs* args, bool fps_known, float sample_rate, float start_frame, std::string* warning) {
  const bool spaced = std::isfinite(sample_rate) && sample_rate > 0 && sample_rate != 1.0f &&
                      args->fps / sample_rate <= kMaxFps && args->fps / sample_rate >= kMinFps;
  const double rate = spaced ? args->fps / sample_rate : args->fps;
  if (!fps_known) {
    std::string w = "'" + args->cache + "' (PC2) has no frame rate: assumed " + humanNumber(args->fps) + " fps";
    if (spaced) w += ", one sample every " + humanNumber(sample_rate) + " frames (" + humanNumber(rate) + " per second)";
    w += "; --fps sets it";
    *warning += (warning->empty() ? "" : "\n") + w;
  }
  args->pc2_start_frame = start_frame;
  args->fps = rate;
  return rate;
}

// Reads the source named by the options (exactly one of them; checked by the caller).
// *read gets the input files found while reading (an OBJ sequence's frames, a .gltf's
// buffers), which the outputs must not be either.
Status loadSource(EncodeArgs* args, Animation* anim, std::string* warning, std::vector<std::string>* read) {
  if (!args->gltf.empty()) {
    io::GltfReadOptions o;
    o.mesh_name = args->mesh_name;
    o.animation = args->animation;
    o.fps = args->fps_given ? args->fps : 0.0;
    o.allow_external_uris = args->allow_external_uris;
    io::GltfReadInfo info;
    PDEANIM_RETURN_IF_ERROR(io::readGltfAnimationFile(args->gltf, o, anim, nullptr, &info));
    *read = info.files;
    if (info.resampled && !args->fps_given) {
      char text[256];
      std::snprintf(text, sizeof text, "the %u key times of '%s' are not uniform: resampled at %g fps (1 / the smallest "
                    "key interval, rounded); --fps sets the rate", info.keys, info.mesh_name.c_str(), info.fps);
      *warning = text;
    }
    for (const std::string& w : info.warnings) *warning += (warning->empty() ? "" : "\n") + w;
    if (info.animation_count > 1 && !args->quiet)
      std::fprintf(stderr, "pdeanim encode: read animation %s of the %u in '%s'\n", info.animations.c_str(),
                   info.animation_count, args->gltf.c_str());
    args->fps = anim->fps;
    return Status();
  }
  if (!args->obj_sequence.empty()) {
    PDEANIM_RETURN_IF_ERROR(io::loadObjSequence(args->obj_sequence, args->fps, anim, read));
    objSequenceRate(*args, warning);
    return Status();
  }
  if (!args->mdd.empty()) {
    PDEANIM_RETURN_IF_ERROR(io::loadMddAnimation(args->mesh, args->mdd, args->fps_given ? args->fps : 0.0, anim, warning));
    args->fps = anim->fps;
    return Status();
  }
  const bool fps_known = pc2FpsFromMeta(args, read);
  io::PointCache pc2;
  PDEANIM_RETURN_IF_ERROR(io::loadAnimation(args->mesh, args->cache, args->fps, anim, warning, &pc2));
  anim->fps = pc2Rate(args, fps_known, pc2.sample_rate, pc2.start_frame, warning);
  return Status();
}

// Opens the source named by the options to be read a few frames at a time (PC2, MDD and
// OBJ sequences; a glTF is read whole into *held). Warnings and *read as loadSource's.
// A range encode (args->plan_fps > 0) reads it at the plan's frame rate.
Status openSource(EncodeArgs* args, Animation* held, std::unique_ptr<FrameSource>* out, std::string* warning,
                  std::vector<std::string>* read) {
  if (args->plan_fps > 0) {
    args->fps = args->plan_fps;
    args->fps_given = true;
  }
  if (!args->gltf.empty()) {
    PDEANIM_RETURN_IF_ERROR(loadSource(args, held, warning, read));
    *out = std::make_unique<AnimationFrameSource>(*held);
    return Status();
  }
  if (!args->obj_sequence.empty()) {
    PDEANIM_RETURN_IF_ERROR(io::openObjSequenceSource(args->obj_sequence, args->fps, out, read));
    objSequenceRate(*args, warning);
    return Status();
  }
  if (!args->mdd.empty()) {
    PDEANIM_RETURN_IF_ERROR(io::openMddSource(args->mesh, args->mdd, args->fps_given ? args->fps : 0.0, out));
    args->fps = (*out)->fps();
    return Status();
  }
  const bool fps_known = pc2FpsFromMeta(args, read);
  return io::openPc2Source(
      args->mesh, args->cache,
      [&](const io::CacheHeader& h) {
        return args->plan_fps > 0 ? args->plan_fps : pc2Rate(args, fps_known, h.sample_rate, h.start_frame, warning);
      },
      out);
}

int runEncode(EncodeArgs args) {
  const char* name = args.make_plan ? "plan" : "encode";
  const int sources = !args.gltf.empty() + !args.obj_sequence.empty() + (!args.mesh.empty() || !args.cache.empty() || !args.mdd.empty());
  if (sources != 1 || (!args.mesh.empty() && args.cache.empty() && args.mdd.empty()) ||
      (args.mesh.empty() && (!args.cache.empty() || !args.mdd.empty())) || (!args.cache.empty() && !args.mdd.empty())) {
    std::fprintf(stderr, "pdeanim encode: give one source: --mesh M.obj --cache A.pc2, --mesh M.obj --mdd A.mdd, "
                         "--gltf IN.glb|IN.gltf, or --obj-sequence 'f_%%04d.obj'\n");
    return 2;
  }
  if ((args.make_plan || args.stream || !args.plan.empty()) && args.mode != "auto") {
    std::fprintf(stderr, "pdeanim %s: plans, ranges and --stream are auto mode only\n", name);
    return 2;
  }
  if (args.stream && !args.plan.empty()) {
    std::fprintf(stderr, "pdeanim encode: --stream and --plan are two ways to encode: give one\n");
    return 2;
  }
  if (!args.mesh_name.empty() && args.gltf.empty()) {
    std::fprintf(stderr, "pdeanim encode: --mesh-name needs --gltf\n");
    return 2;
  }
  if (!args.animation.empty() && args.gltf.empty()) {
    std::fprintf(stderr, "pdeanim encode: --animation needs --gltf\n");
    return 2;
  }
  std::string probe;
  if (!args.obj_sequence.empty() && !io::formatFramePath(args.obj_sequence, 0, &probe)) {
    std::fprintf(stderr, "pdeanim encode: --obj-sequence needs one frame pattern such as 'frames/f_%%04d.obj'\n");
    return 2;
  }
  // No output may be an input (or another output): checked on the files themselves
  // before anything is read or written.
  Status st = io::checkOutputs({args.mesh, args.cache, args.mdd, args.gltf, args.curves_file, args.plan},
                               {args.output, args.json_path == "-" ? std::string() : args.json_path});
  if (!st.ok()) {
    std::fprintf(stderr, "pdeanim %s: %s\n", name, st.toString().c_str());
    return 1;
  }
  // The plan of a range encode: its options and frame rate are the plan's.
  const bool streaming = args.make_plan || args.stream || !args.plan.empty();
  Encoded plan;
  nlohmann::json plan_settings;
  uint32_t range_a = 0, range_b = 0;
  if (!args.plan.empty()) {
    st = readPlanFile(args.plan, &plan, &plan_settings);
    if (!st.ok()) {
      std::fprintf(stderr, "pdeanim %s: %s\n", name, st.toString().c_str());
      return 1;
    }
    args.plan_fps = plan.header.fps;
    range_b = plan.header.frame_count - 1;
    if (!args.frames.empty() && !parseFrameRange(args.frames, &range_a, &range_b)) {
      std::fprintf(stderr, "pdeanim encode: --frames takes A:B, the first and last source frame of whole segments\n");
      return 2;
    }
  } else if (!args.frames.empty()) {
    std::fprintf(stderr, "pdeanim encode: --frames needs --plan\n");
    return 2;
  }
  Animation anim;
  std::unique_ptr<FrameSource> source;
  std::string warning;
  std::vector<std::string> read;
  st = streaming ? openSource(&args, &anim, &source, &warning, &read) : loadSource(&args, &anim, &warning, &read);
  if (st.ok() && !read.empty())
    st = io::checkOutputs(read, {args.output, args.json_path == "-" ? std::string() : args.json_path});
  if (!st.ok()) {
    std::fprintf(stderr, "pdeanim %s: %s\n", name, st.toString().c_str());
    return 1;
  }
  for (size_t a = 0, b = 0; !warning.empty() && a <= warning.size(); a = b + 1) {
    b = std::min(warning.find('\n', a), warning.size());
    std::fprintf(stderr, "pdeanim %s: warning: %s\n", name, warning.substr(a, b - a).c_str());
  }
  EncodeOptions o;
  o.max_error = args.max_error * (1.0 - args.reserve);
  o.max_error_abs = args.max_error_abs * (1.0 - args.reserve);
  o.threads = args.threads;
  o.curve_length = args.curve_length;
  o.max_segment_frames = std::max<uint32_t>(1, args.max_segment);
  o.pde_space_basis = args.pde_basis;
  o.value_knots = !args.no_value_knots;
  o.value_fast_refit = args.value_refit == "fast";
  o.parts = args.parts;
  o.motion_step = args.motion_step;
  o.grid_fallback = !args.no_grid;
  o.clip_cuts = !args.no_clip_cuts;
  o.keep_triangle_order = args.keep_triangle_order;
  o.motion_knot_step = args.knot_step;
  o.motion_knot_tolerance = args.knot_tolerance;
  PaperOptions po;  // --mode paper
  po.param = args.param == "chord" ? ParamKind::Chord : ParamKind::PerAxis;
  po.curve_length = args.curve_length;
  po.threads = args.threads;
  if (!args.keyframes.empty()) {
    if (!parseFramePair(args.keyframes, &po.keyframe_a, &po.keyframe_b)) {
      std::fprintf(stderr, "pdeanim encode: --keyframes takes A,B: two frame indices from 0 to 100000000\n");
      return 2;
    }
  }
  const uint32_t vertex_count = streaming ? source->vertexCount() : anim.vertex_count;
  const uint32_t frame_count = streaming ? source->frameCount() : anim.frame_count;
  if (!args.plan.empty()) {  // the encoder's choices are the plan's
    o.grid_fallback = plan_settings.value("grid_fallback", true);
    o.value_fast_refit = plan_settings.value("value_fast_refit", true);
  }
  if (!args.curves_file.empty()) {
    st = io::readCurvesFile(args.curves_file, vertex_count, &o.curves);
    if (!st.ok()) {
      std::fprintf(stderr, "pdeanim %s: %s\n", name, st.toString().c_str());
      return 1;
    }
  }
  ProgressBar bar(!args.quiet && isatty(2));
  o.progress = [&bar](double x) { bar.update(x); };
  EncodeResult r;
  po.curves = o.curves;
  const auto started = std::chrono::steady_clock::now();
  PlanStats plan_stats;
  PlanOptions plan_options;
  plan_options.sample_step = args.sample_step;
  if (args.make_plan) {
    Encoded made;
    st = makePlan(source.get(), o, plan_options, planMetadataJson(args, o), &made, &plan_stats);
    if (st.ok()) st = serializeVerified(&made, made.metadata_json, &r);
    r.stats = plan_stats.sample;
    r.stats.segments = made.header.segment_count;
    r.stats.parts = made.motion.part_count;
    r.stats.curves = made.header.curve_count;
    r.stats.source_cuts = static_cast<uint32_t>(made.cuts.size());
  }
 else if (!args.plan.empty()) {
    Encoded partial;
    st = encodeRange(source.get(), plan, range_a, range_b, o, &partial, &r.stats);
    if (st.ok()) st = serializeVerified(&partial, plan.metadata_json, &r);
  } else if (args.stream) {
    st = encodeStreaming(source.get(), o, plan_options, metadataJson(args, o), &r);
  } else {
    st = args.mode == "paper" ? encodePaperFile(anim, po, metadataJson(args, o), &r)
                              : encodeFile(anim, o, metadataJson(args, o), &r);
  }
  if (args.make_plan || !args.plan.empty())
    r.encode_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  bar.finish();
  if (!st.ok()) {
    std::fprintf(stderr, "pdeanim %s: %s\n", name, st.toString().c_str());
    // A request that cannot be met (a bound below the float32 precision of the input,
    // curves that do not cover the mesh) is bad usage, not a failure of the encoder.
    return st.code() == ErrorCode::InvalidArgument ? 2 : 1;
  }
  // Both outputs go to temporaries first and are renamed together: a failure on the
  // report leaves no .pdeanim behind (and an existing one untouched).
  io::OutputFiles outputs;
  st = outputs.stageBytes(args.output, r.bytes.data(), r.bytes.size());
  if (!st.ok()) {
    std::fprintf(stderr, "pdeanim %s: %s\n", name, st.toString().c_str());
    return 1;
  }
  FileBytes kinds;
  measureFile(r.bytes.data(), r.bytes.size(), &kinds);
  // The length a relative bound and relative errors refer to (spec "Reference length").
  const double diag = r.stats.reference_length > 0 ? r.stats.reference_length : 1.0;
  const double vf = static_cast<double>(vertex_count) * frame_count;
  const double bpvf = 8.0 * r.bytes.size() / vf;
  const double raw = vf * 12.0;
  nlohmann::json j;
  j["output"] = args.output;
  j["mode"] = args.mode;
  j["vertices"] = vertex_count;
  j["frames"] = frame_count;
  if (args.make_plan) {
    j["kind"] = "plan";
    j["sample_step"] = plan_stats.sample_step;
    j["sample_frames"] = plan_stats.sample_frames;
    j["curve_splits"] = plan_stats.curve_splits;
  } else if (!args.plan.empty()) {
    j["kind"] = "partial";
    j["range"] = {range_a, range_b};
  }
  j["bytes"] = r.bytes.size();
  j["bpvf"] = bpvf;
  j["ratio_to_float32"] = raw / r.bytes.size();
  j["bound_abs"] = r.stats.bound_abs;
  if (args.reserve > 0) j["output_bound_abs"] = r.stats.bound_abs / (1.0 - args.reserve);
  j["bound_rel"] = r.stats.bound_abs / diag;
  j["bbox_diagonal"] = r.stats.bbox_diagonal;
  j["reference_length"] = diag;
  j["reference"] = referenceName(r.stats.reference);
  j["max_error_abs"] = r.stats.errors.max;
  j["max_error_rel"] = r.stats.errors.max / diag;
  j["mean_error_rel"] = r.stats.errors.mean / diag;
  j["rms_error_rel"] = r.stats.errors.rms / diag;
  j["karni_gotsman"] = r.stats.errors.karni_gotsman;
  j["curves"] = r.stats.curves;
  j["split_curves"] = r.stats.split_curves;
  j["chord_curves"] = r.stats.chord_curves;
  j["per_axis_curves"] = r.stats.per_axis_curves;
  j["segments"] = r.stats.segments;
  j["parts"] = r.stats.parts;
  j["grid_segments"] = r.stats.grid_segments;
  j["source_cuts"] = r.stats.source_cuts;
  j["clip_cuts"] = r.stats.cuts.size();
  j["clip_cut_frames"] = r.stats.cuts;
  j["cut_curves"] = r.stats.cut_curves;
  j["terms"] = r.stats.terms;
  j["attempts"] = r.stats.attempts;
  j["encode_seconds"] = r.encode_seconds;
  j["bytes_per_kind"] = {{"header", kinds.header}, {"detail", kinds.detail}, {"topology", kinds.topology}, {"curves", kinds.curves},
                         {"parameters", kinds.parameters}, {"motion", kinds.motion}, {"coefficients", kinds.coefficients},
                         {"metadata", kinds.metadata}, {"seek", kinds.seek}};
  const std::string report = j.dump(2) + "\n";
  if (!args.json_path.empty() && args.json_path != "-") {
    st = outputs.stageBytes(args.json_path, report.data(), report.size());
    if (!st.ok()) {
      std::fprintf(stderr, "pdeanim %s: report: %s; no file written\n", name, st.toString().c_str());
      return 1;
    }
  }
  st = outputs.commit();
  if (!st.ok()) {
    std::fprintf(stderr, "pdeanim %s: %s\n", name, st.toString().c_str());
    return 1;
  }
  if (args.json_path == "-") std::fputs(report.c_str(), stdout);
  if (args.make_plan && !args.quiet && args.json_path != "-") {
    std::printf("%s: a plan of %u vertices x %u frames in %u segments: %u parts, %u curves, %u clip cuts, bound %.4g "
                "scene units; static part from every %u%s frame (%u frames), %.2f s\n",
                args.output.c_str(), vertex_count, frame_count, r.stats.segments, r.stats.parts, r.stats.curves,
                r.stats.source_cuts, r.stats.bound_abs, plan_stats.sample_step,
                plan_stats.sample_step == 1 ? "st" : plan_stats.sample_step == 2 ? "nd" : plan_stats.sample_step == 3 ? "rd" : "th",
                plan_stats.sample_frames, r.encode_seconds);
  } else if (!args.quiet && args.json_path != "-") {
    std::printf("%s: %zu bytes, %.3f bpvf, %.1fx smaller than float32\n", args.output.c_str(), r.bytes.size(), bpvf,
                raw / r.bytes.size());
    char bound[32] = "none (paper mode)";
    if (args.mode != "paper") std::snprintf(bound, sizeof bound, "%.3g", r.stats.bound_abs / diag);
    std::printf("error (rel. to %s %.4g): max %.3e  mean %.3e  rms %.3e  (bound %s)  KG %.4f\n", referenceName(r.stats.reference), diag,
                r.stats.errors.max / diag, r.stats.errors.mean / diag, r.stats.errors.rms / diag, bound, r.stats.errors.karni_gotsman);
    if (r.stats.grid_segments) std::printf("%u of %u segments as quantized positions (grid fallback)\n", r.stats.grid_segments, r.stats.segments);
    std::printf("%u parts, %u curves (%u splits, %u chord / %u per-axis u), %u segments, %u terms, %.2f s\n",
                r.stats.parts, r.stats.curves, r.stats.split_curves, r.stats.chord_curves, r.stats.per_axis_curves,
                r.stats.segments, r.stats.terms, r.encode_seconds);
    std::printf("bytes: topology %llu, curves %llu, parameters %llu, detail %llu, motion %llu, coefficients %llu, "
                "metadata %llu, seek %llu, header %llu\n",
                (unsigned long long)kinds.topology, (unsigned long long)kinds.curves,
                (unsigned long long)kinds.parameters, (unsigned long long)kinds.detail, (unsigned long long)kinds.motion,
                (unsigned long long)kinds.coefficients, (unsigned long long)kinds.metadata,
                (unsigned long long)kinds.seek, (unsigned long long)kinds.header);
  }
  return 0;
}

}  // namespace

namespace {

// `encode` and `plan` take the same source and encoder options; `plan` makes the plan
// of a range encode (codec/plan.h) instead of the file.
void addEncodeOrPlan(CLI::App& app, bool make_plan, int* exit_code) {
  auto args = std::make_shared<EncodeArgs>();
  args->make_plan = make_plan;
  CLI::App* sub =
      make_plan ? app.add_subcommand("plan", "Plan the encoding of a large animation in ranges of segments (encode "
                                             "--plan P --frames A:B, then join): the static part and motion knots")
                : app.add_subcommand("encode", "Encode an animation (OBJ + PC2/MDD, OBJ sequence, glTF) to .pdeanim (verified bound)");
  if (make_plan) {
    sub->add_option("--sample-step", args->sample_step,
                    "Decide the static part (parts, curves) from every N-th frame; 0 = automatic (at most 2^25 "
                    "vertex-frames, every frame below that)")
        ->capture_default_str()->check(wholeIn(0, 1000000, "frames, 0 = automatic"));
  } else {
    sub->add_option("--plan", args->plan,
                    "Encode whole segments of this plan (pdeanim plan) from the same source: a partial file for "
                    "pdeanim join; the bound and the encoder options are the plan's")
        ->check(CLI::ExistingFile);
    sub->add_option("--frames", args->frames,
                    "With --plan: A:B, the first frame of a segment and the last frame of a segment (default: all)");
    sub->add_flag("--stream", args->stream,
                  "Read the source a segment at a time (PC2, MDD, OBJ sequences): memory independent of the frame "
                  "count; the static part is decided from a sample of the frames (as pdeanim plan)");
    sub->add_option("--sample-step", args->sample_step,
                    "--stream: decide the static part from every N-th frame; 0 = automatic")
        ->capture_default_str()->check(wholeIn(0, 1000000, "frames, 0 = automatic"));
  }
  sub->add_option("--mesh", args->mesh, "Mesh (OBJ), frame 0 / topology (with --cache or --mdd)")->check(CLI::ExistingFile);
  sub->add_option("--cache", args->cache, "Point cache (PC2), vertex order of the mesh")->check(CLI::ExistingFile);
  sub->add_option("--mdd", args->mdd, "Point cache (MDD, big-endian; its times give the fps), vertex order of the mesh")
      ->check(CLI::ExistingFile);
  sub->add_option("--gltf", args->gltf,
                  "glTF 2.0 morph-target animation (.glb or .gltf), sampled at its weights keys (or at --fps)")
      ->check(CLI::ExistingFile);
  sub->add_option("--mesh-name", args->mesh_name, "--gltf: the mesh (or node) to read when several are animated");
  sub->add_option("--animation", args->animation,
                  "--gltf: the animation to read, by name or index (default: every animation that moves the mesh, "
                  "merged)");
  sub->add_option("--up", args->up,
                  "The source's up axis, recorded in the file's metadata (positions are kept as they are; decode "
                  "to glTF turns a Z-up file Y-up). Default: y for --gltf (glTF is Y-up), else not recorded")
      ->check(CLI::IsMember({"y", "z"}));
  sub->add_flag("--allow-external-uris", args->allow_external_uris,
               "--gltf: also read buffer uris outside the .gltf's folder (absolute paths, '..' above it, "
               "links out of it, schemes other than data:); refused by default");
  sub->add_option("--obj-sequence", args->obj_sequence,
                  "One OBJ per frame, a printf pattern such as 'frames/f_%04d.obj' (from index 0 or 1 to the first "
                  "missing index; one connectivity)");
  sub->add_option("-o,--output", args->output, "Output .pdeanim (written atomically)")->required();
  sub->add_option("--max-error", args->max_error,
                  "Largest vertex distance on any source frame, relative to the reference length: the first "
                  "frame's bbox diagonal; if the first frame is a single point, the diagonal of all frames' bbox; "
                  "if that is 0 too, 1 scene unit (the summary prints the one used)")
      ->capture_default_str()->check(relativeErrorCheck());
  sub->add_option("--reserve", args->reserve,
                  "Leave this fraction of the bound for a quantized output: the file is encoded to (1 - F) x the "
                  "bound, and decode --gltf-compress may use the rest for its int16 steps (recorded in the metadata)")
      ->capture_default_str()->check(numberIn(0.0, 0.5, "fraction of the bound"));
  sub->add_option("--max-error-abs", args->max_error_abs, "The same bound in scene units (overrides --max-error)")
      ->check(positiveUpTo(kMaxAbsoluteError, "scene units"));
  sub->add_option("--mode", args->mode, "auto (the codec) or paper (the paper's method, no bound)")
      ->capture_default_str()->check(CLI::IsMember({"auto", "paper"}));
  sub->add_option("--threads", args->threads, "Worker threads (the output does not depend on it)")
      ->capture_default_str()->check(threadsCheck());
  sub->add_option("--json", args->json_path, "Write the report as JSON to this file ('-' = stdout)");
  sub->add_flag("--quiet", args->quiet, "No progress bar, no summary");
  auto* fps = sub->add_option("--fps", args->fps,
                              "Frame rate of the PC2 cache or OBJ sequence; --gltf: resample at this rate; --mdd: "
                              "overrides the MDD's times")
                  ->capture_default_str()->check(fpsCheck());
  sub->add_option("--keyframes", args->keyframes, "Paper mode: the two keyframes A,B (default first,last)");
  sub->add_option("--param", args->param, "Paper mode: u parameterization, paper (per axis) or chord")
      ->capture_default_str()->check(CLI::IsMember({"paper", "chord"}));
  sub->add_option("--curves", args->curves_file, "Explicit curves: one vertex-index chain per line")
      ->check(CLI::ExistingFile);
  sub->add_option("--curve-length", args->curve_length, "Target points per extracted curve (0 = mode default)")
      ->check(wholeIn(0, 1000000, "points; 0 = mode default"));
  sub->add_option("--max-segment", args->max_segment, "Auto mode: time segment length in frames (streaming/seek unit)")
      ->capture_default_str()->check(wholeIn(1, 1000000, "frames"));
  sub->add_option("--parts", args->parts,
                  "Auto mode: motion-frame parts, -1 = automatic (tries none, about one per 16 vertices (at most 64) and, under 2048 vertices, a finer count; keeps the smallest file), 0 = none")
      ->capture_default_str()->check(numberIn(-1, 4096, "parts, -1 = automatic"));
  sub->add_option("--motion-step", args->motion_step,
                  "Auto mode: motion knot quantization step as a fraction of the bound (0.01 to 4)")
      ->capture_default_str()->check(numberIn(0.01, 4.0, "fraction of the bound"));
  sub->add_option("--knot-step", args->knot_step,
                  "Auto mode: source frames per motion knot, 0 = automatic (the longest of 8, 4, 2, 1 that follows "
                  "the parts' motion within --knot-tolerance of the bound)")
      ->capture_default_str()->check(wholeIn(0, 65536, "frames, 0 = automatic"));
  sub->add_option("--knot-tolerance", args->knot_tolerance,
                  "Auto mode: how far the interpolated motion may leave the per-frame fit, as a fraction of the bound "
                  "(0.01 to 100)")
      ->capture_default_str()->check(numberIn(0.01, 100.0, "fraction of the bound"));
  sub->add_flag("--no-grid", args->no_grid,
                "Auto mode: never store a segment as quantized positions (the fallback used where it is smaller)");
  sub->add_flag("--no-clip-cuts", args->no_clip_cuts,
                "Auto mode: do not detect clip cuts (pose jumps between frames), so no knot has a jump");
  sub->add_flag("--keep-triangle-order", args->keep_triangle_order,
                "Auto mode: store the triangles in the source order with their corners as given (by default they "
                "may be reordered and rotated, orientation and vertex ids kept, for a smaller 'TOPO'; a decoded "
                "OBJ or glTF then lists the same triangles in another order)");
  sub->add_option("--value-refit", args->value_refit,
                  "Auto mode, value knots: fast (each refit's normal equations by a banded Cholesky) or exact "
                  "(a dense pivoted LDLT, as the first 2.2 encoder; slower, the same least squares)")
      ->capture_default_str()->check(CLI::IsMember({"exact", "fast"}));
  sub->add_flag("--no-value-knots", args->no_value_knots,
                "Auto mode: value + slope Hermite knots (format 2.1) instead of value-only knots (2.2)");
  sub->add_flag("--pde-basis", args->pde_basis,
                "Auto mode: before splitting a curve, try the PDE space basis ExpTrig(K) as a second basis");
  sub->callback([args, exit_code, fps] {
    args->fps_given = fps->count() > 0;
    *exit_code = runEncode(*args);
  });
}

}  // namespace

void addEncodeCommand(CLI::App& app, int* exit_code) {
  addEncodeOrPlan(app, false, exit_code);
  addEncodeOrPlan(app, true, exit_code);
}

}  // namespace pdeanim::cli
