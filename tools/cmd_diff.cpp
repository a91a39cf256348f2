// pdeanim diff FILE.pdeanim --mesh M.obj --cache A.pc2 [-o err.glb] [--svg F] [--json]
// — where a file's error is: a per-frame table of max and mean vertex error (relative
// to the frame-0 bbox diagonal), an SVG of both over time, and a .glb of one frame (the
// worst by default) with each vertex's error as its colour.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "codec/encode.h"
#include "runtime/evaluate.h"
#include "format/pdeanim_format.h"
#include "tools/commands.h"
#include "tools/cli_check.h"
#include "tools/io/output_files.h"
#include "tools/io/animation_io.h"
#include "tools/io/gltf.h"

namespace pdeanim::cli {
namespace {

struct DiffArgs {
  std::string input, mesh, cache, glb, svg;
  double fps = 0.0;  // 0: the file's fps
  int frame = -1;    // -1: the worst frame
  bool json = false;
};

// Blue (0) -> cyan -> green -> yellow -> red (1): a heat map readable in any viewer.
void heat(double x, float* rgb) {
  x = std::clamp(x, 0.0, 1.0);
  const double r = std::clamp(1.5 - std::fabs(4 * x - 3), 0.0, 1.0);
  const double g = std::clamp(1.5 - std::fabs(4 * x - 2), 0.0, 1.0);
  const double b = std::clamp(1.5 - std::fabs(4 * x - 1), 0.0, 1.0);
  rgb[0] = static_cast<float>(r);
  rgb[1] = static_cast<float>(g);
  rgb[2] = static_cast<float>(b);
}

std::string errorSvg(const std::vector<double>& fmax, const std::vector<double>& fmean, double bound,
                     const std::string& title) {
  const double W = 900, H = 380, L = 70, R = 20, T = 40, B = 50;
  const double pw = W - L - R, ph = H - T - B;
  double lo = 1e300, hi = 0;
  for (double v : fmax) hi = std::max(hi, v);
  for (double v : fmean)
    if (v > 0) lo = std::min(lo, v);
  if (bound > 0) hi = std::max(hi, bound);
  if (!(hi > 0)) hi = 1e-3;
  if (lo > hi) lo = hi / 10;
  const int e0 = static_cast<int>(std::floor(std::log10(lo))), e1 = std::max(e0 + 1, static_cast<int>(std::ceil(std::log10(hi * 1.5))));
  const size_t n = fmax.size();
  auto X = [&](size_t f) { return L + pw * (n > 1 ? static_cast<double>(f) / (n - 1) : 0.5); };
  auto Y = [&](double v) {
    v = std::max(v, std::pow(10.0, e0));
    return T + ph * (1.0 - (std::log10(v) - e0) / (e1 - e0));
  };
  std::string s;
  char b[512];
  std::snprintf(b, sizeof b,
                "<?xml version='1.0' encoding='UTF-8'?>\n<svg xmlns='http://www.w3.org/2000/svg' width='%.0f' "
                "height='%.0f' font-family='sans-serif'>\n<rect width='100%%' height='100%%' fill='white'/>\n"
                "<text x='%.0f' y='22' font-size='15' font-weight='bold'>",
                W, H, L);
  s += b;
  s += title + "</text>\n";
  std::snprintf(b, sizeof b, "<rect x='%.0f' y='%.0f' width='%.0f' height='%.0f' fill='none' stroke='#333'/>\n", L, T, pw, ph);
  s += b;
  for (int e = e0; e <= e1; ++e) {
    std::snprintf(b, sizeof b,
                  "<line x1='%.0f' y1='%.1f' x2='%.0f' y2='%.1f' stroke='#ddd'/><text x='%.0f' y='%.1f' "
                  "font-size='11' text-anchor='end'>1e%d</text>\n",
                  L, Y(std::pow(10.0, e)), L + pw, Y(std::pow(10.0, e)), L - 5, Y(std::pow(10.0, e)) + 4, e);
    s += b;
  }
  const size_t step = std::max<size_t>(1, n / 10);
  for (size_t f = 0; f < n; f += step) {
    std::snprintf(b, sizeof b, "<text x='%.1f' y='%.0f' font-size='11' text-anchor='middle'>%zu</text>\n", X(f), T + ph + 16, f);
    s += b;
  }
  std::snprintf(b, sizeof b,
                "<text x='%.0f' y='%.0f' font-size='12' text-anchor='middle'>source frame</text>\n<text x='18' "
                "y='%.0f' font-size='12' text-anchor='middle' transform='rotate(-90 18 %.0f)'>vertex error / bbox "
                "diagonal (log)</text>\n",
                L + pw / 2, H - 12, T + ph / 2, T + ph / 2);
  s += b;
  auto line = [&](const std::vector<double>& v, const char* col, const char* name, double ly) {
    std::string pts;
    for (size_t f = 0; f < v.size(); ++f) {
      std::snprintf(b, sizeof b, "%.1f,%.1f ", X(f), Y(v[f]));
      pts += b;
    }
    std::snprintf(b, sizeof b, "<polyline fill='none' stroke='%s' stroke-width='1.6' points='", col);
    s += b + pts + "'/>\n";
    std::snprintf(b, sizeof b,
                  "<line x1='%.0f' y1='%.0f' x2='%.0f' y2='%.0f' stroke='%s' stroke-width='3'/><text x='%.0f' "
                  "y='%.0f' font-size='12'>%s</text>\n",
                  L + pw - 270 + (ly - T) * 7, T - 8.0, L + pw - 248 + (ly - T) * 7, T - 8.0, col,
                  L + pw - 242 + (ly - T) * 7, T - 4.0, name);
    s += b;
  };
  line(fmax, "#d62728", "max error", T);        // legend above the plot, left item
  line(fmean, "#1f77b4", "mean error", T + 16);  // right item
  if (bound > 0) {
    std::snprintf(b, sizeof b,
                  "<line x1='%.0f' y1='%.1f' x2='%.0f' y2='%.1f' stroke='#555' stroke-dasharray='6 4'/><text "
                  "x='%.0f' y='%.1f' font-size='11' fill='#555'>bound</text>\n",
                  L, Y(bound), L + pw, Y(bound), L + 4, Y(bound) - 4);
    s += b;
  }
  s += "</svg>\n";
  return s;
}

int fail(const Status& st) {
  std::fprintf(stderr, "pdeanim diff: %s\n", st.toString().c_str());
  return 1;
}

int runDiff(const DiffArgs& a) {
  // Neither output may be an input or the other output; both are written together at
  // the end, or neither.
  Status st = io::checkOutputs({a.input, a.mesh, a.cache}, {a.glb, a.svg});
  if (!st.ok()) return fail(st);
  io::OutputFiles outputs;
  std::vector<uint8_t> bytes;
  Encoded enc;
  st = readFile(a.input, &bytes);
  if (st.ok()) st = readEncoded(bytes.data(), bytes.size(), &enc);
  Evaluator ev;
  if (st.ok()) st = ev.init(enc);
  if (!st.ok()) return fail(st);
  Animation anim;
  st = io::loadAnimation(a.mesh, a.cache, a.fps > 0 ? a.fps : enc.header.fps, &anim);
  if (!st.ok()) return fail(st);
  ErrorStats e;
  st = measureError(ev, anim, &e);
  if (!st.ok()) return fail(st);
  const double diag = frameBounds(anim, 0).diagonal();
  const double bound = enc.header.error_bound;  // scene units, 0 = none recorded
  uint32_t worst = 0;
  for (uint32_t f = 0; f < anim.frame_count; ++f)
    if (e.frame_max[f] > e.frame_max[worst]) worst = f;
  const uint32_t shown = a.frame >= 0 ? static_cast<uint32_t>(a.frame) : worst;
  if (shown >= anim.frame_count) {
    std::fprintf(stderr, "pdeanim diff: --frame %d: the cache has %u frames\n", a.frame, anim.frame_count);
    return 2;
  }
  if (!a.glb.empty()) {
    std::vector<float> pos(3 * static_cast<size_t>(anim.vertex_count)), col(pos.size());
    st = ev.evaluate(shown / anim.fps, pos.data());
    if (!st.ok()) return fail(st);
    const float* src = anim.frame(shown);
    const double top = e.frame_max[shown] > 0 ? e.frame_max[shown] : 1.0;
    for (uint32_t v = 0; v < anim.vertex_count; ++v) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += std::pow(static_cast<double>(pos[3 * v + k]) - src[3 * v + k], 2);
      heat(std::sqrt(d2) / top, &col[3 * v]);
    }
    std::string temp;
    st = outputs.stage(a.glb, &temp);
    if (st.ok()) st = io::writeGltfColoredMeshFile(temp, pos.data(), col.data(), anim.vertex_count, anim.triangles);
    if (!st.ok()) return fail(st);
  }
  std::vector<double> rmax, rmean;
  for (uint32_t f = 0; f < anim.frame_count; ++f) {
    rmax.push_back(e.frame_max[f] / diag);
    rmean.push_back(e.frame_mean[f] / diag);
  }
  if (!a.svg.empty()) {
    char title[256];
    std::snprintf(title, sizeof title, "pdeanim diff: vertex error per frame (max %.3g, mean %.3g of the diagonal)",
                  e.max / diag, e.mean / diag);
    const std::string svg = errorSvg(rmax, rmean, bound / diag, title);
    st = outputs.stageBytes(a.svg, svg.data(), svg.size());
    if (!st.ok()) return fail(st);
  }
  st = outputs.commit();
  if (!st.ok()) return fail(st);
  if (a.json) {
    nlohmann::json j = {{"file", a.input}, {"vertices", anim.vertex_count}, {"frames", anim.frame_count},
                        {"bbox_diagonal", diag}, {"bound_rel", bound / diag}, {"max_error_rel", e.max / diag},
                        {"mean_error_rel", e.mean / diag}, {"rms_error_rel", e.rms / diag},
                        {"karni_gotsman", e.karni_gotsman}, {"worst_frame", worst}, {"frame_max_rel", rmax},
                        {"frame_mean_rel", rmean}};
    if (!a.glb.empty()) j["glb_frame"] = shown;
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("%s against %s: %u vertices, %u frames; errors relative to the frame-0 diagonal %.6g\n",
              a.input.c_str(), a.cache.c_str(), anim.vertex_count, anim.frame_count, diag);
  std::printf("%6s %10s %12s %12s\n", "frame", "t (s)", "max", "mean");
  for (uint32_t f = 0; f < anim.frame_count; ++f)
    std::printf("%6u %10.4f %12.4e %12.4e%s\n", f, f / anim.fps, rmax[f], rmean[f], f == worst ? "  <- worst" : "");
  std::printf("all frames: max %.4e  mean %.4e  rms %.4e  Karni-Gotsman %.4f%s\n", e.max / diag, e.mean / diag,
              e.rms / diag, e.karni_gotsman, bound > 0 ? "" : "  (no bound recorded)");
  if (!a.glb.empty()) std::printf("wrote %s (frame %u, colour = error / that frame's max)\n", a.glb.c_str(), shown);
  return 0;
}

}  // namespace

void addDiffCommand(CLI::App& app, int* exit_code) {
  auto a = std::make_shared<DiffArgs>();
  CLI::App* sub = app.add_subcommand("diff", "Per-frame error of a .pdeanim against its source; SVG and error-coloured .glb");
  sub->add_option("input", a->input, "Input .pdeanim")->required()->check(CLI::ExistingFile);
  sub->add_option("--mesh", a->mesh, "Source mesh (OBJ)")->required()->check(CLI::ExistingFile);
  sub->add_option("--cache", a->cache, "Source point cache (PC2)")->required()->check(CLI::ExistingFile);
  sub->add_option("-o,--out", a->glb, "Write one frame as .glb with the vertex error as COLOR_0");
  sub->add_option("--frame", a->frame, "Frame for -o (default: the worst)")
      ->check(numberIn(-1, 1e9, "frame index, -1 = the worst"));
  sub->add_option("--svg", a->svg, "Write the error over time as SVG");
  sub->add_option("--fps", a->fps, "Frame rate of the cache (default: the file's)")
      ->check(numberIn(0.0, kMaxFps, "frames per second, 0 = the file's"));
  sub->add_flag("--json", a->json, "Print a JSON object instead of the table");
  sub->callback([a, exit_code] { *exit_code = runDiff(*a); });
}

}  // namespace pdeanim::cli
