// pdeanim demo / simulate — the built-in default input (a procedural animation), and
// the main job run end to end on it: generate, encode to a bound, verify, decode.
#include <sys/stat.h>

#include <cstdio>
#include <string>
#include <vector>

#include "codec/evaluate.h"
#include "format/pdeanim_format.h"
#include "tools/cli_check.h"
#include "tools/commands.h"
#include "tools/encode_pipeline.h"
#include "tools/io/animation_io.h"
#include "tools/io/output_files.h"
#include "tools/sim/procedural.h"

namespace pdeanim::cli {
namespace {

struct SimArgs {
  std::string motion = "twist", out_dir = "pdeanim-demo";
  uint32_t frames = 120, rings = 61, sides = 16;
  double fps = 60.0, noise = 0.0, max_error = 1e-3;
  uint32_t threads = 2;
};

sim::BarOptions barOptions(const SimArgs& a, sim::Motion motion) {
  sim::BarOptions o;
  o.motion = motion;
  o.frames = a.frames;
  o.rings = a.rings;
  o.sides = a.sides;
  o.fps = a.fps;
  o.noise = a.noise;
  return o;
}

// Stages mesh.obj and anim.pc2 in `outputs` (written for real by its commit()).
Status writeSource(const Animation& anim, const std::string& dir, io::OutputFiles* outputs) {
  ::mkdir(dir.c_str(), 0755);  // an existing directory is fine; failures surface on write
  std::string temp;
  PDEANIM_RETURN_IF_ERROR(outputs->stage(dir + "/mesh.obj", &temp));
  PDEANIM_RETURN_IF_ERROR(io::writeObj(temp, anim.frame(0), anim.vertex_count, anim.triangles));
  io::PointCache cache;
  cache.point_count = anim.vertex_count;
  cache.sample_count = anim.frame_count;
  cache.positions = anim.positions;
  PDEANIM_RETURN_IF_ERROR(outputs->stage(dir + "/anim.pc2", &temp));
  return io::writePc2(temp, cache);
}

int runSimulate(const SimArgs& a) {
  sim::Motion motion;
  if (!sim::parseMotion(a.motion, &motion)) {
    std::fprintf(stderr, "pdeanim simulate: unknown motion '%s'\n", a.motion.c_str());
    return 2;
  }
  const Animation anim = sim::makeBar(barOptions(a, motion));
  io::OutputFiles outputs;
  Status st = writeSource(anim, a.out_dir, &outputs);
  if (st.ok()) st = outputs.commit();
  if (!st.ok()) {
    std::fprintf(stderr, "pdeanim simulate: %s\n", st.toString().c_str());
    return 1;
  }
  std::printf("wrote %s/mesh.obj and %s/anim.pc2: %u vertices, %u frames at %g fps\n", a.out_dir.c_str(),
              a.out_dir.c_str(), anim.vertex_count, anim.frame_count, anim.fps);
  return 0;
}

int runDemo(const SimArgs& a) {
  sim::Motion motion;
  if (!sim::parseMotion(a.motion, &motion)) {
    std::fprintf(stderr, "pdeanim demo: unknown motion '%s'\n", a.motion.c_str());
    return 2;
  }
  const Animation anim = sim::makeBar(barOptions(a, motion));
  // All four outputs are staged and renamed together at the end.
  io::OutputFiles outputs;
  Status st = writeSource(anim, a.out_dir, &outputs);
  if (!st.ok()) {
    std::fprintf(stderr, "pdeanim demo: %s\n", st.toString().c_str());
    return 1;
  }
  std::printf("input: procedural '%s' bar, %u vertices, %u triangles, %u frames (%s/mesh.obj, anim.pc2)\n",
              a.motion.c_str(), anim.vertex_count, static_cast<uint32_t>(anim.triangles.size() / 3),
              anim.frame_count, a.out_dir.c_str());
  EncodeOptions o;
  o.max_error = a.max_error;
  o.threads = a.threads;
  EncodeResult r;
  st = encodeVerified(anim, o, "{\"encoder\":\"pdeanim 0.1.0\",\"source\":\"pdeanim demo\"}", &r);
  if (!st.ok()) {
    std::fprintf(stderr, "pdeanim demo: %s\n", st.toString().c_str());
    return 1;
  }
  const std::string path = a.out_dir + "/demo.pdeanim";
  st = outputs.stageBytes(path, r.bytes.data(), r.bytes.size());
  if (!st.ok()) {
    std::fprintf(stderr, "pdeanim demo: %s\n", st.toString().c_str());
    return 1;
  }
  const double diag = r.stats.reference_length;  // what --max-error is relative to
  const double vf = static_cast<double>(anim.vertex_count) * anim.frame_count;
  std::printf("encoded: %s, %zu bytes, %.3f bits/vertex/frame, %.1fx smaller than float32, %.2f s\n", path.c_str(),
              r.bytes.size(), 8.0 * r.bytes.size() / vf, vf * 12.0 / r.bytes.size(), r.encode_seconds);
  std::printf("verified on all %u frames: max error %.3e of the bbox diagonal (bound %.1e), mean %.3e\n",
              anim.frame_count, r.errors.max / diag, a.max_error, r.errors.mean / diag);
  // Decode between source frames too: the closed form gives any t.
  Encoded enc;
  st = readEncoded(r.bytes.data(), r.bytes.size(), &enc);
  Evaluator ev;
  if (st.ok()) st = ev.init(enc);
  std::vector<float> pose(static_cast<size_t>(anim.vertex_count) * 3);
  const double t_mid = 0.5 * (enc.header.t_start + enc.header.t_end) + 0.25 / anim.fps;
  if (st.ok()) st = ev.evaluate(t_mid, pose.data());
  std::string pose_temp;
  if (st.ok()) st = outputs.stage(a.out_dir + "/pose_between_frames.obj", &pose_temp);
  if (st.ok()) st = io::writeObj(pose_temp, pose.data(), anim.vertex_count, anim.triangles);
  if (st.ok()) st = outputs.commit();
  if (!st.ok()) {
    std::fprintf(stderr, "pdeanim demo: %s\n", st.toString().c_str());
    return 1;
  }
  std::printf("evaluated t = %.4f s (between source frames) -> %s/pose_between_frames.obj\n", t_mid, a.out_dir.c_str());
  return 0;
}

void addCommonOptions(CLI::App* sub, SimArgs* a) {
  sub->add_option("--motion", a->motion, "rigid, bend, twist, noise or wave")->capture_default_str();
  sub->add_option("--frames", a->frames, "Frames")->capture_default_str()->check(wholeIn(1, 100000, "frames"));
  sub->add_option("--rings", a->rings, "Cross sections along the bar")->capture_default_str()->check(wholeIn(2, 10000, "rings"));
  sub->add_option("--sides", a->sides, "Vertices per cross section")->capture_default_str()->check(wholeIn(3, 10000, "vertices per ring"));
  sub->add_option("--fps", a->fps, "Frame rate")->capture_default_str()->check(fpsCheck());
  sub->add_option("--noise", a->noise, "Per-vertex jitter for --motion noise")->capture_default_str()
      ->check(numberIn(0.0, 1e6, "scene units"));
}

}  // namespace

void addDemoCommands(CLI::App& app, int* exit_code) {
  auto d = std::make_shared<SimArgs>();
  CLI::App* demo = app.add_subcommand("demo", "Run the main job on the built-in procedural input");
  addCommonOptions(demo, d.get());
  demo->add_option("--out-dir", d->out_dir, "Where the input, the file and a pose are written")->capture_default_str();
  demo->add_option("--max-error", d->max_error, "Bound relative to the bbox diagonal")->capture_default_str()
      ->check(relativeErrorCheck());
  demo->add_option("--threads", d->threads, "Encoder threads")->capture_default_str()->check(threadsCheck());
  demo->callback([d, exit_code] { *exit_code = runDemo(*d); });

  auto s = std::make_shared<SimArgs>();
  CLI::App* sim = app.add_subcommand("simulate", "Write a procedural animation as mesh.obj + anim.pc2");
  addCommonOptions(sim, s.get());
  sim->add_option("--out-dir", s->out_dir, "Output directory")->capture_default_str();
  sim->callback([s, exit_code] { *exit_code = runSimulate(*s); });
}

}  // namespace pdeanim::cli
