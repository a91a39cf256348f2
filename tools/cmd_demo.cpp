// pdeanim demo / simulate — the built-in inputs (XPBD scenes, tools/sim/scenes.h; the
// procedural bar of tools/sim/procedural.h as a test input) and the main job run end to
// end on them: simulate, encode to a bound, verify, decode, compare with Draco per frame
// and float32 glTF morph targets, plot. `demo --replace-frames K` measures the paper's
// claim that the closed form can replace the simulation of the in-between frames.
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "runtime/evaluate.h"
#include "format/pdeanim_format.h"
#include "tools/bench/draco_frames.h"
#include "tools/cli_check.h"
#include "tools/bench/bench_run.h"
#include "tools/commands.h"
#include "codec/encode_file.h"
#include "tools/io/animation_io.h"
#include "tools/io/gltf.h"
#include "tools/io/output_files.h"
#include "tools/sim/procedural.h"
#include "tools/sim/scenes.h"
#include "tools/sim_input.h"

namespace pdeanim::cli {
namespace {

// ---------------------------------------------------------------------------------
// The comparison table: pdeanim (the file the demo wrote) next to the bench module's
// baselines at the same bound, each decoded from its own bytes (tools/bench/bench_run.h).

struct TableRow {
  std::string codec;
  double bytes = 0, max_error_rel = 0, seconds = 0;
};

std::vector<TableRow> printComparisonTable(const Animation& anim, const EncodeResult& r, double bound_rel,
                                           std::vector<double>* draco_frame_error) {
  const double diag = r.stats.bbox_diagonal;
  const double vf = static_cast<double>(anim.vertex_count) * anim.frame_count;
  std::vector<TableRow> rows;
  rows.push_back({"pdeanim", static_cast<double>(r.bytes.size()), r.stats.errors.max / diag, r.encode_seconds});
  bench::BenchOptions bo;
  bo.bounds = {bound_rel};
  bo.methods = {bench::Method::Draco, bench::Method::GltfF32, bench::Method::GltfMeshopt, bench::Method::Pca,
                bench::Method::RawZstd};
  bench::SceneResult sr;
  const Status st = bench::benchScene("demo", anim, bo, &sr);
  if (st.ok()) {
    for (const bench::BenchRow& row : sr.rows) {
      if (!bench::rowMeets(row, bound_rel) && row.method != "gltf-f32") continue;
      rows.push_back({row.method + (row.meets ? "" : " (misses the bound)"), static_cast<double>(row.bytes),
                      row.max_error, row.encode_s});
    }
  } else {
    std::fprintf(stderr, "pdeanim demo: baselines skipped: %s\n", st.toString().c_str());
  }
  // Draco's per-frame error for the plot.
  bench::DracoFrames draco;
  if (bench::dracoEncodeFrames(anim, r.stats.bound_abs, bench::kDracoSpeed, &draco).ok()) {
    draco_frame_error->clear();
    for (uint32_t f = 0; f < anim.frame_count; ++f)
      draco_frame_error->push_back(
          bench::dracoQuantizationError(anim.frame(f), anim.vertex_count, draco.bits[f]) / diag);
  }
  double gltf = 0;
  for (const TableRow& row : rows)
    if (row.codec == "gltf-f32") gltf = row.bytes;
  std::printf("\n| codec | bytes | bits/vertex/frame | x smaller than glTF f32 | max error / diag | encode s |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (const TableRow& row : rows)
    std::printf("| %s | %.0f | %.3f | %.1f | %.3e | %.2f |\n", row.codec.c_str(), row.bytes, 8.0 * row.bytes / vf,
                gltf > 0 ? gltf / row.bytes : 0.0, row.max_error_rel, row.seconds);
  std::printf("\n");
  return rows;
}

// ---------------------------------------------------------------------------------
// The SVG plot: per-frame max error over time (pdeanim, Draco per frame, the bound).

std::string errorPlotSvg(const std::string& title, double fps, double bound, const std::vector<double>& ours,
                         const std::vector<double>& draco) {
  const double w = 720, h = 360, l = 80, r = 20, t = 40, b = 50;
  double ymax = bound * 1.15;
  for (double e : ours) ymax = std::max(ymax, e * 1.05);
  for (double e : draco) ymax = std::max(ymax, e * 1.05);
  const size_t n = std::max<size_t>(ours.size(), 2);
  auto px = [&](size_t f) { return l + (w - l - r) * f / (n - 1); };
  auto py = [&](double e) { return h - b - (h - t - b) * e / ymax; };
  auto line = [&](const std::vector<double>& v, const char* color) {
    std::string s = "<polyline fill=\"none\" stroke=\"" + std::string(color) + "\" stroke-width=\"1.5\" points=\"";
    char buf[64];
    for (size_t f = 0; f < v.size(); ++f) {
      std::snprintf(buf, sizeof buf, "%.1f,%.1f ", px(f), py(v[f]));
      s += buf;
    }
    return s + "\"/>\n";
  };
  char buf[512];
  std::string svg;
  std::snprintf(buf, sizeof buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" font-family=\"sans-serif\" "
                "font-size=\"12\">\n<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
                w, h);
  svg += buf;
  std::snprintf(buf, sizeof buf, "<text x=\"%.0f\" y=\"22\" font-size=\"14\">%s</text>\n", l, title.c_str());
  svg += buf;
  std::snprintf(buf, sizeof buf,
                "<line x1=\"%.0f\" y1=\"%.0f\" x2=\"%.0f\" y2=\"%.0f\" stroke=\"black\"/>\n"
                "<line x1=\"%.0f\" y1=\"%.0f\" x2=\"%.0f\" y2=\"%.0f\" stroke=\"black\"/>\n",
                l, h - b, w - r, h - b, l, t, l, h - b);
  svg += buf;
  for (int k = 0; k <= 4; ++k) {
    const double e = ymax * k / 4;
    std::snprintf(buf, sizeof buf, "<text x=\"%.0f\" y=\"%.1f\" text-anchor=\"end\">%.2e</text>\n", l - 6, py(e) + 4, e);
    svg += buf;
  }
  for (int k = 0; k <= 4; ++k) {
    const size_t f = (n - 1) * k / 4;
    std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%.0f\" text-anchor=\"middle\">%.2f s</text>\n", px(f),
                  h - b + 18, f / fps);
    svg += buf;
  }
  std::snprintf(buf, sizeof buf,
                "<line x1=\"%.0f\" y1=\"%.1f\" x2=\"%.0f\" y2=\"%.1f\" stroke=\"red\" stroke-dasharray=\"6,4\"/>\n"
                "<text x=\"%.0f\" y=\"%.1f\" fill=\"red\" text-anchor=\"end\">bound %.0e</text>\n",
                l, py(bound), w - r, py(bound), w - r, py(bound) - 5, bound);
  svg += buf;
  svg += line(ours, "#1f77b4");
  if (!draco.empty()) svg += line(draco, "#ff7f0e");
  std::snprintf(buf, sizeof buf,
                "<text x=\"%.0f\" y=\"%.0f\" fill=\"#1f77b4\">pdeanim</text>\n"
                "<text x=\"%.0f\" y=\"%.0f\" fill=\"#ff7f0e\">Draco per frame</text>\n"
                "<text x=\"%.0f\" y=\"%.0f\">max vertex error / bbox diagonal, per frame</text>\n",
                l + 10, t + 14, l + 80, t + 14, l, h - 10);
  svg += buf;
  return svg + "</svg>\n";
}

// ---------------------------------------------------------------------------------
// The replace-frames study

// Euclidean vertex errors of pose a vs b: max and sum (for the mean).
void poseError(const float* a, const float* b, uint32_t n, double* max, double* sum) {
  for (uint32_t v = 0; v < n; ++v) {
    const double dx = a[3 * v] - b[3 * v], dy = a[3 * v + 1] - b[3 * v + 1], dz = a[3 * v + 2] - b[3 * v + 2];
    const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
    *max = std::max(*max, d);
    *sum += d;
  }
}

struct ReplaceRow {
  uint32_t k = 0, keyframes = 0, compared_frames = 0;
  double sim_s = 0, encode_s = 0, eval_s = 0, bytes = 0;
  double key_max = 0;                  // coarse simulation vs full-rate at the keyframes
  double cf_max = 0, cf_mean = 0;      // closed form at the in-between frames vs full-rate
  double lerp_max = 0, lerp_mean = 0;  // linear interpolation of the keyframes, same frames
  // The same with every K-th frame of the full-rate run as keyframes (no simulation
  // drift: the in-betweening alone).
  double sub_cf_max = 0, sub_cf_mean = 0, sub_lerp_max = 0, sub_lerp_mean = 0;
};

// Encodes `key` (keyframes at fps/k), evaluates the closed form at every full-rate frame
// up to the last keyframe into *poses. Returns the encode result through *r.
Status closedFormInbetween(const Animation& key, uint32_t k, double fps, double max_error, EncodeResult* r,
                           std::vector<float>* poses, double* eval_seconds) {
  EncodeOptions o;
  o.max_error = max_error;
  o.threads = 1;
  PDEANIM_RETURN_IF_ERROR(encodeFile(key, o, "{}", r));
  const uint32_t last = (key.frame_count - 1) * k;
  poses->assign(static_cast<size_t>(last + 1) * key.vertex_count * 3, 0.0f);
  // Timed: parsing the file and evaluating the frames is the work that replaces the
  // in-between simulation.
  const auto t0 = Clock::now();
  Encoded enc;
  Evaluator ev;
  PDEANIM_RETURN_IF_ERROR(readEncoded(r->bytes.data(), r->bytes.size(), &enc));
  PDEANIM_RETURN_IF_ERROR(ev.init(enc));
  for (uint32_t f = 0; f <= last; ++f)
    PDEANIM_RETURN_IF_ERROR(ev.evaluate(f / fps, poses->data() + static_cast<size_t>(f) * key.vertex_count * 3));
  *eval_seconds = secondsSince(t0);
  return Status();
}

// Errors at the in-between frames (f % k != 0) of the closed form and of linear
// interpolation of `key` against the full-rate `ref`; the keyframes' own error vs ref.
void inbetweenErrors(const Animation& ref, const Animation& key, uint32_t k, const std::vector<float>& poses,
                     double* key_max, double* cf_max, double* cf_mean, double* lerp_max, double* lerp_mean,
                     uint32_t* compared) {
  const uint32_t last = (key.frame_count - 1) * k;
  double cf_sum = 0, lerp_sum = 0, key_sum = 0;
  uint32_t n = 0;
  std::vector<float> lerp(static_cast<size_t>(ref.vertex_count) * 3);
  for (uint32_t f = 0; f <= last; ++f) {
    const uint32_t i = f / k, j = f % k;
    if (j == 0) {
      poseError(key.frame(i), ref.frame(f), ref.vertex_count, key_max, &key_sum);
      continue;
    }
    const float s = static_cast<float>(j) / k;
    const float *p0 = key.frame(i), *p1 = key.frame(i + 1);
    for (size_t c = 0; c < lerp.size(); ++c) lerp[c] = p0[c] + s * (p1[c] - p0[c]);
    poseError(poses.data() + static_cast<size_t>(f) * ref.vertex_count * 3, ref.frame(f), ref.vertex_count, cf_max,
              &cf_sum);
    poseError(lerp.data(), ref.frame(f), ref.vertex_count, lerp_max, &lerp_sum);
    ++n;
  }
  const double count = std::max(1.0, static_cast<double>(n) * ref.vertex_count);
  *cf_mean = cf_sum / count;
  *lerp_mean = lerp_sum / count;
  *compared = n;
}

int runReplaceFrames(const SimArgs& a, const Input& full, nlohmann::json* report) {
  const Animation& ref = full.anim;
  const double diag = frameDiagonal(ref, 0);
  std::vector<ReplaceRow> rows;
  for (uint32_t k : a.replace_frames) {
    ReplaceRow row;
    row.k = k;
    Input coarse;
    if (const int rc = makeInput("demo", a, k, &coarse)) return rc;
    const Animation& key = coarse.anim;
    row.keyframes = key.frame_count;
    row.sim_s = coarse.sim_seconds;
    EncodeResult r;
    std::vector<float> poses;
    Status st = closedFormInbetween(key, k, a.fps, a.max_error, &r, &poses, &row.eval_s);
    if (!st.ok()) return fail("demo", st);
    row.encode_s = r.encode_seconds;
    row.bytes = static_cast<double>(r.bytes.size());
    inbetweenErrors(ref, key, k, poses, &row.key_max, &row.cf_max, &row.cf_mean, &row.lerp_max, &row.lerp_mean,
                    &row.compared_frames);
    // The same keyframe count taken from the full-rate run.
    Animation sub;
    sub.vertex_count = ref.vertex_count;
    sub.fps = ref.fps / k;
    sub.triangles = ref.triangles;
    sub.frame_count = key.frame_count;
    for (uint32_t i = 0; i < sub.frame_count; ++i)
      sub.positions.insert(sub.positions.end(), ref.frame(i * k), ref.frame(i * k) + 3 * size_t{ref.vertex_count});
    EncodeResult rs;
    double sub_eval = 0, sub_key = 0;
    uint32_t sub_n = 0;
    st = closedFormInbetween(sub, k, a.fps, a.max_error, &rs, &poses, &sub_eval);
    if (!st.ok()) return fail("demo", st);
    inbetweenErrors(ref, sub, k, poses, &sub_key, &row.sub_cf_max, &row.sub_cf_mean, &row.sub_lerp_max,
                    &row.sub_lerp_mean, &sub_n);
    rows.push_back(row);
  }
  std::printf("replace-frames: full-rate simulation %u frames, %.1f ms; errors relative to the bbox diagonal %.4g,\n"
              "measured on the in-between frames against the full-rate simulation\n\n",
              ref.frame_count, 1e3 * full.sim_seconds, diag);
  std::printf("| K | keyframes | sim ms | encode ms | eval ms | sim+encode+eval ms | sim+eval ms | full sim ms "
              "| keyframe drift max | closed form max | closed form mean | lerp max | lerp mean | bytes |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  nlohmann::json jrows = nlohmann::json::array();
  for (const ReplaceRow& r : rows) {
    std::printf("| %u | %u | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.3e | %.3e | %.3e | %.3e | %.3e | %.0f |\n", r.k,
                r.keyframes, 1e3 * r.sim_s, 1e3 * r.encode_s, 1e3 * r.eval_s, 1e3 * (r.sim_s + r.encode_s + r.eval_s),
                1e3 * (r.sim_s + r.eval_s), 1e3 * full.sim_seconds, r.key_max / diag, r.cf_max / diag,
                r.cf_mean / diag, r.lerp_max / diag, r.lerp_mean / diag, r.bytes);
    jrows.push_back({{"k", r.k},
                     {"keyframes", r.keyframes},
                     {"inbetween_frames", r.compared_frames},
                     {"sim_seconds", r.sim_s},
                     {"encode_seconds", r.encode_s},
                     {"eval_seconds", r.eval_s},
                     {"full_sim_seconds", full.sim_seconds},
                     {"keyframe_drift_max_rel", r.key_max / diag},
                     {"closed_form_max_rel", r.cf_max / diag},
                     {"closed_form_mean_rel", r.cf_mean / diag},
                     {"lerp_max_rel", r.lerp_max / diag},
                     {"lerp_mean_rel", r.lerp_mean / diag},
                     {"bytes", r.bytes},
                     {"subsampled_closed_form_max_rel", r.sub_cf_max / diag},
                     {"subsampled_closed_form_mean_rel", r.sub_cf_mean / diag},
                     {"subsampled_lerp_max_rel", r.sub_lerp_max / diag},
                     {"subsampled_lerp_mean_rel", r.sub_lerp_mean / diag}});
  }
  std::printf("\nkeyframes = every K-th frame of the full-rate run (no simulation drift; in-betweening only):\n\n");
  std::printf("| K | closed form max | closed form mean | lerp max | lerp mean |\n|---|---|---|---|---|\n");
  for (const ReplaceRow& r : rows)
    std::printf("| %u | %.3e | %.3e | %.3e | %.3e |\n", r.k, r.sub_cf_max / diag, r.sub_cf_mean / diag,
                r.sub_lerp_max / diag, r.sub_lerp_mean / diag);
  (*report)["replace_frames"] = jrows;
  return 0;
}

// ---------------------------------------------------------------------------------
// demo

int runDemo(const SimArgs& a) {
  if (!a.replace_frames.empty() && !a.motion.empty()) {
    std::fprintf(stderr, "pdeanim demo: --replace-frames needs a simulated --scene, not --motion\n");
    return 2;
  }
  Input in;
  if (const int rc = makeInput("demo", a, 1, &in)) return rc;
  // Every output is staged and all are renamed together at the end: a demo that fails
  // leaves none of them behind, and none may be the same file as another (--json).
  const std::string dir = a.out_dir;
  const std::vector<std::string> names = {dir + "/mesh.obj",    dir + "/anim.pc2",    dir + "/meta.json",
                                          dir + "/demo.pdeanim", dir + "/decoded.pc2", dir + "/decoded.glb",
                                          dir + "/pose_between_frames.obj", dir + "/error.svg", a.json_path};
  io::OutputFiles outputs;
  Status st = stageSource(in, dir, &outputs);
  if (st.ok()) st = io::checkOutputs({}, names);
  if (!st.ok()) return fail("demo", st);
  const Animation& anim = in.anim;
  std::printf("input: %s, %u vertices, %u triangles, %u frames at %g fps, simulated in %.2f s (%s/mesh.obj, "
              "anim.pc2, meta.json)\n",
              in.name.c_str(), anim.vertex_count, static_cast<uint32_t>(anim.triangles.size() / 3), anim.frame_count,
              anim.fps, in.sim_seconds, a.out_dir.c_str());
  EncodeOptions o;
  o.max_error = a.max_error;
  o.threads = a.threads;
  EncodeResult r;
  st = encodeFile(anim, o, "{\"encoder\":\"pdeanim 0.1.0\",\"source\":\"pdeanim demo " + in.name + "\"}", &r);
  if (!st.ok()) return fail("demo", st);
  const std::string path = a.out_dir + "/demo.pdeanim";
  st = outputs.stageBytes(path, r.bytes.data(), r.bytes.size());
  if (!st.ok()) return fail("demo", st);
  const double diag = r.stats.bbox_diagonal;
  std::printf("encoded: %s, %zu bytes, %.2f s; verified on all %u frames: max error %.3e of the bbox diagonal "
              "(bound %.1e), mean %.3e\n",
              path.c_str(), r.bytes.size(), r.encode_seconds, anim.frame_count, r.stats.errors.max / diag, a.max_error,
              r.stats.errors.mean / diag);
  // Decode: the source frame times into decoded.pc2, and one pose between frames.
  Encoded enc;
  st = readEncoded(r.bytes.data(), r.bytes.size(), &enc);
  Evaluator ev;
  if (st.ok()) st = ev.init(enc);
  io::PointCache decoded;
  decoded.point_count = anim.vertex_count;
  decoded.sample_count = anim.frame_count;
  decoded.positions.resize(anim.positions.size());
  const auto t_dec = Clock::now();
  for (uint32_t f = 0; st.ok() && f < anim.frame_count; ++f)
    st = ev.evaluate(anim.frameTime(f), decoded.positions.data() + static_cast<size_t>(f) * anim.vertex_count * 3);
  const double dec_s = secondsSince(t_dec);
  std::string temp;
  if (st.ok()) st = outputs.stage(dir + "/decoded.pc2", &temp);
  if (st.ok()) st = io::writePc2(temp, decoded);
  std::vector<float> pose(static_cast<size_t>(anim.vertex_count) * 3);
  const double t_mid = 0.5 * (enc.header.t_start + enc.header.t_end) + 0.25 / anim.fps;
  if (st.ok()) st = ev.evaluate(t_mid, pose.data());
  if (st.ok()) st = outputs.stage(dir + "/pose_between_frames.obj", &temp);
  if (st.ok()) st = io::writeObj(temp, pose.data(), anim.vertex_count, anim.triangles);
  if (st.ok()) {
    // The decoded animation as glTF morph targets (float32, one-hot STEP weights).
    Animation dec_anim = anim;
    dec_anim.positions = decoded.positions;
    std::vector<double> times(anim.frame_count);
    for (uint32_t f = 0; f < anim.frame_count; ++f) times[f] = anim.frameTime(f);
    std::vector<uint8_t> glb;
    st = io::writeGltfMorph(dec_anim, times, io::GltfMorphOptions(), &glb);
    if (st.ok()) st = outputs.stageBytes(dir + "/decoded.glb", glb.data(), glb.size());
  }
  if (!st.ok()) return fail("demo", st);
  std::printf("decoded: %u frames in %.1f ms -> %s/decoded.pc2 and decoded.glb; t = %.4f s (between frames) -> "
              "pose_between_frames.obj\n",
              anim.frame_count, 1e3 * dec_s, a.out_dir.c_str(), t_mid);
  std::vector<double> draco_err;
  const std::vector<TableRow> rows = printComparisonTable(anim, r, a.max_error, &draco_err);
  std::vector<double> ours(r.stats.errors.frame_max.size());
  for (size_t f = 0; f < ours.size(); ++f) ours[f] = r.stats.errors.frame_max[f] / diag;
  char title[160];
  std::snprintf(title, sizeof title, "pdeanim demo: %s, bound %.0e of the bbox diagonal", in.name.c_str(), a.max_error);
  const std::string svg = errorPlotSvg(title, anim.fps, a.max_error, ours, draco_err);
  st = outputs.stageBytes(dir + "/error.svg", svg.data(), svg.size());
  if (!st.ok()) return fail("demo", st);
  std::printf("plot: %s/error.svg\n", a.out_dir.c_str());
  nlohmann::json report;
  report["input"] = in.meta;
  for (const TableRow& row : rows)
    report["table"].push_back(
        {{"codec", row.codec}, {"bytes", row.bytes}, {"max_error_rel", row.max_error_rel}, {"encode_seconds", row.seconds}});
  if (!a.replace_frames.empty()) {
    std::printf("\n");
    if (const int rc = runReplaceFrames(a, in, &report)) return rc;
  }
  if (!a.json_path.empty()) {
    const std::string text = report.dump(2) + "\n";
    st = outputs.stageBytes(a.json_path, text.data(), text.size());
    if (!st.ok()) return fail("demo", st);
  }
  st = outputs.commit();
  if (!st.ok()) return fail("demo", st);
  return 0;
}

}  // namespace

void addDemoCommands(CLI::App& app, int* exit_code) {
  auto d = std::make_shared<SimArgs>();
  d->out_dir = "pdeanim-demo";
  CLI::App* demo = app.add_subcommand(
      "demo", "Simulate the default scene, encode it to 1e-3, decode, compare with Draco and glTF, plot");
  addInputOptions(demo, d.get());
  demo->add_option("-o,--out-dir", d->out_dir, "Where the input, the file, the decoded frames and the plot go")
      ->capture_default_str();
  demo->add_option("--max-error", d->max_error, "Bound relative to the bbox diagonal")
      ->capture_default_str()
      ->check(relativeErrorCheck());
  demo->add_option("--threads", d->threads, "Encoder threads")->capture_default_str()->check(threadsCheck());
  demo->add_option("--replace-frames", d->replace_frames,
                   "K[,K...]: also simulate every K-th frame only, encode those, evaluate the in-between frames in "
                   "closed form and compare with the full-rate simulation and with linear interpolation")
      ->delimiter(',')
      ->check(wholeIn(2, 1000, "frame steps"));
  demo->add_option("--json", d->json_path, "Write the figures as JSON");
  demo->callback([d, exit_code] { *exit_code = runDemo(*d); });
}

}  // namespace pdeanim::cli
