// pdeanim bench — the rate–distortion SVG (declared in bench_run.h). Hand-written SVG:
// no script, no external fonts; opens in any browser.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "tools/bench/bench_run.h"

namespace pdeanim::bench {
namespace {

struct Pt {
  double x, y;  // max error (rel), bpvf; x < kLossless: lossless (drawn at the left edge)
};

// Errors below this are float rounding (gltf-f32: base + (frame - base) in float), not
// a rate-distortion trade-off; they are drawn with the lossless points.
constexpr double kLossless = 1e-6;

const char* colorOf(const std::string& m) {
  static const std::map<std::string, const char*> c = {
      {"pdeanim", "#d62728"},  {"pdeanim-paper", "#ff9896"}, {"draco", "#1f77b4"},   {"gltf-f32", "#7f7f7f"},
      {"gltf-quant", "#bcbd22"}, {"gltf-meshopt", "#2ca02c"}, {"pca", "#9467bd"}, {"raw-zstd", "#8c564b"}};
  const auto it = c.find(m);
  return it == c.end() ? "#000000" : it->second;
}

std::string esc(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '<') o += "&lt;";
    else if (ch == '>') o += "&gt;";
    else if (ch == '&') o += "&amp;";
    else o += ch;
  }
  return o;
}

std::string fmtDecade(int e) {
  char b[16];
  if (e >= 0 && e <= 3) std::snprintf(b, sizeof b, "%d", static_cast<int>(std::lround(std::pow(10.0, e))));
  else std::snprintf(b, sizeof b, "1e%d", e);
  return b;
}

using Series = std::vector<std::pair<std::string, std::vector<Pt>>>;  // method -> points

void panel(std::ostringstream& o, double x0, double y0, double w, double h, const std::string& title,
           const Series& series) {
  // Data range in decades (lossless points are drawn at the left edge).
  double xmin = 1e300, xmax = 0, ymin = 1e300, ymax = 0;
  for (const auto& s : series)
    for (const Pt& p : s.second) {
      if (p.x >= kLossless) xmin = std::min(xmin, p.x), xmax = std::max(xmax, p.x);
      if (p.y > 0) ymin = std::min(ymin, p.y), ymax = std::max(ymax, p.y);
    }
  if (xmax <= 0) xmin = 1e-4, xmax = 1e-2;
  if (ymax <= 0) ymin = 1, ymax = 10;
  const int ex0 = static_cast<int>(std::floor(std::log10(xmin))) - 1, ex1 = static_cast<int>(std::ceil(std::log10(xmax)));
  const int ey0 = static_cast<int>(std::floor(std::log10(ymin))), ey1 = std::max(ey0 + 1, static_cast<int>(std::ceil(std::log10(ymax))));
  const double L = 58, R = 12, T = 26, B = 40;  // margins
  const double pw = w - L - R, ph = h - T - B;
  auto X = [&](double v) { return x0 + L + pw * (std::log10(v) - ex0) / (ex1 - ex0); };
  auto Y = [&](double v) { return y0 + T + ph * (1.0 - (std::log10(v) - ey0) / (ey1 - ey0)); };
  const double xlossless = x0 + L + 4;
  char b[512];
  std::snprintf(b, sizeof b, "<g><rect x='%.1f' y='%.1f' width='%.1f' height='%.1f' fill='white' stroke='#333'/>\n",
                x0 + L, y0 + T, pw, ph);
  o << b;
  std::snprintf(b, sizeof b, "<text x='%.1f' y='%.1f' font-size='13' font-weight='bold' text-anchor='middle'>%s</text>\n",
                x0 + L + pw / 2, y0 + 17, esc(title).c_str());
  o << b;
  for (int e = ex0; e <= ex1; ++e) {
    const double x = X(std::pow(10.0, e));
    std::snprintf(b, sizeof b,
                  "<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' stroke='#ddd'/>"
                  "<text x='%.1f' y='%.1f' font-size='10' text-anchor='middle'>%s</text>\n",
                  x, y0 + T, x, y0 + T + ph, x, y0 + T + ph + 13, fmtDecade(e).c_str());
    o << b;
  }
  for (int e = ey0; e <= ey1; ++e) {
    const double y = Y(std::pow(10.0, e));
    std::snprintf(b, sizeof b,
                  "<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' stroke='#ddd'/>"
                  "<text x='%.1f' y='%.1f' font-size='10' text-anchor='end'>%s</text>\n",
                  x0 + L, y, x0 + L + pw, y, x0 + L - 4, y + 3, fmtDecade(e).c_str());
    o << b;
  }
  std::snprintf(b, sizeof b,
                "<text x='%.1f' y='%.1f' font-size='11' text-anchor='middle'>max error / bbox diagonal (log)</text>\n"
                "<text x='%.1f' y='%.1f' font-size='11' text-anchor='middle' transform='rotate(-90 %.1f %.1f)'>"
                "bits per vertex per frame (log)</text>\n",
                x0 + L + pw / 2, y0 + h - 8, x0 + 14, y0 + T + ph / 2, x0 + 14, y0 + T + ph / 2);
  o << b;
  for (const auto& s : series) {
    std::vector<Pt> pts = s.second;
    std::sort(pts.begin(), pts.end(), [](const Pt& a, const Pt& c) { return a.x < c.x; });
    const char* col = colorOf(s.first);
    std::string line;
    for (const Pt& p : pts) {
      if (p.y <= 0) continue;
      const double x = p.x >= kLossless ? X(p.x) : xlossless, y = Y(p.y);
      std::snprintf(b, sizeof b, "%.1f,%.1f ", x, y);
      line += b;
      if (p.x >= kLossless)
        std::snprintf(b, sizeof b, "<circle cx='%.1f' cy='%.1f' r='3' fill='%s'/>\n", x, y, col);
      else
        std::snprintf(b, sizeof b, "<rect x='%.1f' y='%.1f' width='7' height='7' fill='none' stroke='%s' stroke-width='1.5'/>\n",
                      x - 3.5, y - 3.5, col);
      o << b;
    }
    if (pts.size() > 1 && pts.front().x >= kLossless) {
      std::snprintf(b, sizeof b, "<polyline points='%s' fill='none' stroke='%s' stroke-width='1.8'/>\n", line.c_str(), col);
      o << b;
    }
  }
  o << "</g>\n";
}

double gm(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += std::log(x);
  return v.empty() ? 0.0 : std::exp(s / v.size());
}

}  // namespace

std::string svgPlot(const std::vector<BenchRow>& rows, const std::vector<double>& bounds) {
  std::vector<std::string> scenes, methods;
  for (const BenchRow& r : rows)
    if (std::find(scenes.begin(), scenes.end(), r.scene) == scenes.end()) scenes.push_back(r.scene);
  for (Method m : allMethods())  // legend in the canonical order
    for (const BenchRow& r : rows)
      if (r.method == methodId(m)) {
        methods.push_back(r.method);
        break;
      }
  const int panels = static_cast<int>(scenes.size()) + 1, cols = std::min(4, panels);
  const int prow = (panels + cols - 1) / cols;
  const double pw = 380, ph = 300, top = 100;
  const double W = cols * pw, H = top + prow * ph + 10;
  std::ostringstream o;
  char b[512];
  std::snprintf(b, sizeof b,
                "<?xml version='1.0' encoding='UTF-8'?>\n<svg xmlns='http://www.w3.org/2000/svg' width='%.0f' "
                "height='%.0f' viewBox='0 0 %.0f %.0f' font-family='sans-serif'>\n<rect width='100%%' height='100%%' "
                "fill='#fafafa'/>\n<text x='12' y='22' font-size='16' font-weight='bold'>pdeanim bench: rate against "
                "max vertex error, every frame decoded from each method's own bytes</text>\n",
                W, H, W, H);
  o << b;
  // Legend (wraps to a second line on narrow pictures), then the note.
  double lx = 12, ly = 45;
  for (const auto& m : methods) {
    const double item = 40 + 7.0 * m.size();
    if (lx + item > W - 10) lx = 12, ly += 18;
    std::snprintf(b, sizeof b,
                  "<line x1='%.0f' y1='%.0f' x2='%.0f' y2='%.0f' stroke='%s' stroke-width='3'/><circle cx='%.0f' "
                  "cy='%.0f' r='3' fill='%s'/><text x='%.0f' y='%.0f' font-size='12'>%s</text>\n",
                  lx, ly, lx + 22, ly, colorOf(m), lx + 11, ly, colorOf(m), lx + 27, ly + 4, m.c_str());
    o << b;
    lx += item;
  }
  std::snprintf(b, sizeof b,
                "<text x='12' y='%.0f' font-size='11' fill='#555'>Squares at the left edge: lossless (max error "
                "below 1e-6). Only files meeting their bound are drawn;</text>\n<text x='12' y='%.0f' "
                "font-size='11' fill='#555'>a method's geometric mean is over the scenes where it meets the "
                "bound.</text>\n", ly + 20, ly + 34);
  o << b;
  auto collect = [&](const std::string& scene) {
    Series s;
    for (const auto& m : methods) {
      std::vector<Pt> pts;
      for (const BenchRow& r : rows)
        if (r.scene == scene && r.method == m && r.meets) pts.push_back({r.max_error, r.bpvf});
      if (!pts.empty()) s.push_back({m, pts});
    }
    return s;
  };
  int i = 0;
  for (const auto& sc : scenes) {
    panel(o, (i % cols) * pw, top + (i / cols) * ph, pw, ph, sc, collect(sc));
    ++i;
  }
  // Geometric mean over the scenes where a method meets the bound.
  Series g;
  for (const auto& m : methods) {
    std::vector<Pt> pts;
    bool free_method = false;
    std::vector<double> xs, ys;
    for (const BenchRow& r : rows)
      if (r.method == m && r.bound <= 0) {
        free_method = true;
        if (r.max_error > 0) xs.push_back(r.max_error);
        ys.push_back(r.bpvf);
      }
    if (free_method) {
      if (!ys.empty()) pts.push_back({xs.size() == ys.size() ? gm(xs) : 0.0, gm(ys)});
    } else {
      for (double bd : bounds) {
        xs.clear();
        ys.clear();
        for (const BenchRow& r : rows)
          if (r.method == m && rowMeets(r, bd)) {
            if (r.max_error > 0) xs.push_back(r.max_error);
            ys.push_back(r.bpvf);
          }
        if (!ys.empty()) pts.push_back({xs.size() == ys.size() ? gm(xs) : 0.0, gm(ys)});
      }
    }
    if (!pts.empty()) g.push_back({m, pts});
  }
  panel(o, (i % cols) * pw, top + (i / cols) * ph, pw, ph, "geometric mean (" + std::to_string(scenes.size()) + " scenes)", g);
  o << "</svg>\n";
  return o.str();
}

}  // namespace pdeanim::bench
