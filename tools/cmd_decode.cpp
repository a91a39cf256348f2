// pdeanim decode / eval — .pdeanim to PC2 or OBJ frames, or one pose at any time t.
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "codec/evaluate.h"
#include "format/pdeanim_format.h"
#include "tools/commands.h"
#include "tools/io/animation_io.h"

namespace pdeanim::cli {
namespace {

Status openEvaluator(const std::string& path, Encoded* encoded, Evaluator* evaluator, TimePolicy policy) {
  std::vector<uint8_t> bytes;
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
    char* end = nullptr;
    const double t = std::strtod(item.c_str(), &end);
    if (end == item.c_str() || *end != '\0' || !std::isfinite(t)) return false;
    times->push_back(t);
  }
  return !times->empty();
}

// "pose_%04d.obj" -> "pose_0007.obj". Only one %d-style conversion is accepted.
bool formatFramePath(const std::string& pattern, uint32_t index, std::string* out) {
  const size_t p = pattern.find('%');
  if (p == std::string::npos) return false;
  size_t q = p + 1;
  while (q < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[q]))) ++q;
  if (q >= pattern.size() || pattern[q] != 'd' || pattern.find('%', q) != std::string::npos) return false;
  char buf[64];
  std::snprintf(buf, sizeof buf, ("%" + pattern.substr(p + 1, q - p - 1) + "u").c_str(), index);
  *out = pattern.substr(0, p) + buf + pattern.substr(q + 1);
  return true;
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

int fail(const char* cmd, const Status& st) {
  std::fprintf(stderr, "pdeanim %s: %s\n", cmd, st.toString().c_str());
  return 1;
}

struct DecodeArgs {
  std::string input, output, times;
  double fps = 0.0;
  bool loop = false;
};

int runDecode(const DecodeArgs& args) {
  const bool obj = endsWith(args.output, ".obj");
  std::string probe;
  if (obj && !formatFramePath(args.output, 0, &probe)) {
    std::fprintf(stderr, "pdeanim decode: an OBJ output needs one frame pattern such as pose_%%04d.obj\n");
    return 2;
  }
  if (!obj && !endsWith(args.output, ".pc2")) {
    std::fprintf(stderr, "pdeanim decode: output must end in .pc2 or .obj (with a %%d frame pattern)\n");
    return 2;
  }
  Encoded enc;
  Evaluator ev;
  Status st = openEvaluator(args.input, &enc, &ev, args.loop ? TimePolicy::Loop : TimePolicy::Clamp);
  if (!st.ok()) return fail("decode", st);
  std::vector<double> times;
  if (!args.times.empty()) {
    if (!parseTimes(args.times, &times)) {
      std::fprintf(stderr, "pdeanim decode: --times takes comma-separated seconds\n");
      return 2;
    }
  } else if (args.fps > 0) {
    const double dur = enc.header.t_end - enc.header.t_start;
    const uint32_t n = static_cast<uint32_t>(std::floor(dur * args.fps + 1e-9)) + 1;
    for (uint32_t i = 0; i < n; ++i) times.push_back(enc.header.t_start + i / args.fps);
  } else {
    // Default: exactly the source frame times.
    for (uint32_t f = 0; f < enc.header.frame_count; ++f) times.push_back(f / enc.header.fps);
  }
  const size_t per = static_cast<size_t>(ev.vertexCount()) * 3;
  io::PointCache cache;
  cache.point_count = ev.vertexCount();
  cache.sample_count = static_cast<uint32_t>(times.size());
  cache.sample_rate = 1.0f;
  if (!obj) cache.positions.resize(per * times.size());
  std::vector<float> pose(per);
  for (size_t i = 0; i < times.size(); ++i) {
    float* dst = obj ? pose.data() : cache.positions.data() + i * per;
    st = ev.evaluate(times[i], dst);
    if (!st.ok()) return fail("decode", st);
    if (obj) {
      std::string path;
      formatFramePath(args.output, static_cast<uint32_t>(i), &path);
      st = io::writeObj(path, dst, ev.vertexCount(), enc.triangles);
      if (!st.ok()) return fail("decode", st);
    }
  }
  if (!obj) {
    st = io::writePc2(args.output, cache);
    if (!st.ok()) return fail("decode", st);
  }
  return 0;
}

struct EvalArgs {
  std::string input, output;
  double t = 0.0;
  bool loop = false;
};

// Random access: only the segment holding t (and its predecessor, whose last knot
// values a continued Hermite chain starts from) is read and decoded.
Status evaluateAt(const std::vector<uint8_t>& bytes, double t, TimePolicy policy, std::vector<float>* pose,
                  std::vector<uint32_t>* triangles) {
  FileIndex index;
  PDEANIM_RETURN_IF_ERROR(index.open(bytes.data(), bytes.size()));
  const Encoded& s = index.staticPart();
  EvaluatorOptions eo;
  eo.policy = policy;
  Evaluator ev;
  PDEANIM_RETURN_IF_ERROR(ev.initStatic(s, eo));
  const size_t i = index.findSegment(ev.policyTime(t));
  Segment seg, prev;
  PDEANIM_RETURN_IF_ERROR(index.loadSegment(i, &seg));
  bool needs_prev = false;
  for (const Term& term : seg.terms) needs_prev |= term.time == TimeKind::HermiteCont;
  if (needs_prev) PDEANIM_RETURN_IF_ERROR(index.loadSegment(i - 1, &prev));
  PDEANIM_RETURN_IF_ERROR(ev.setSegment(static_cast<uint32_t>(i), seg, needs_prev ? &prev : nullptr));
  pose->resize(static_cast<size_t>(ev.vertexCount()) * 3);
  *triangles = s.triangles;
  return ev.evaluate(t, pose->data());
}

int runEval(const EvalArgs& args) {
  std::vector<uint8_t> bytes;
  Status st = readFile(args.input, &bytes);
  std::vector<float> pose;
  std::vector<uint32_t> triangles;
  if (st.ok()) st = evaluateAt(bytes, args.t, args.loop ? TimePolicy::Loop : TimePolicy::Clamp, &pose, &triangles);
  if (!st.ok()) return fail("eval", st);
  st = io::writeObj(args.output, pose.data(), static_cast<uint32_t>(pose.size() / 3), triangles);
  if (!st.ok()) return fail("eval", st);
  return 0;
}

}  // namespace

void addDecodeCommands(CLI::App& app, int* exit_code) {
  auto d = std::make_shared<DecodeArgs>();
  CLI::App* sub = app.add_subcommand("decode", "Decode .pdeanim to PC2, or to OBJ frames (pattern with %d)");
  sub->add_option("input", d->input, "Input .pdeanim")->required();
  sub->add_option("-o,--output", d->output, "OUT.pc2, or OUT_%04d.obj for one OBJ per frame")->required();
  auto* fps = sub->add_option("--fps", d->fps, "Resample at this frame rate over the file's time range");
  sub->add_option("--times", d->times, "Comma-separated times in seconds")->excludes(fps);
  sub->add_flag("--loop", d->loop, "Times outside the range wrap around (default: clamp)");
  sub->callback([d, exit_code] { *exit_code = runDecode(*d); });

  auto e = std::make_shared<EvalArgs>();
  CLI::App* ev = app.add_subcommand("eval", "Evaluate one pose at any time t (seconds) to OBJ");
  ev->add_option("input", e->input, "Input .pdeanim")->required();
  ev->add_option("--t", e->t, "Time in seconds (clamped to the file's range unless --loop)")->required();
  ev->add_option("-o,--output", e->output, "Output OBJ")->required();
  ev->add_flag("--loop", e->loop, "Times outside the range wrap around");
  ev->callback([e, exit_code] { *exit_code = runEval(*e); });
}

}  // namespace pdeanim::cli
