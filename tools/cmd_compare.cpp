// pdeanim compare — the paper's comparison (the paper's Tables 2 and 3; spec/rationale.md, "The paper's experiments"): the PDE
// closed form fitted to two keyframes against a least-squares cubic Bézier and a
// uniform cubic B-spline fitted to each keyframe separately, at the same u values.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "codec/paper/baselines.h"
#include "codec/curves.h"
#include "codec/paper/fit.h"
#include "codec/parameterization.h"
#include "tools/cli_check.h"
#include "tools/commands.h"
#include "tools/io/animation_io.h"

namespace pdeanim::cli {
namespace {

constexpr uint32_t kDefaultCurveLength = 70;  // the paper's curves have 67-71 points

const char* const kHelp =
    "Fits, at the same parameter values u, (1) the PDE closed form (per curve and axis:\n"
    "one of the four forms, M, K and eight coefficients spanning both keyframes, tau = 0\n"
    "and 1), (2) a least-squares cubic Bezier and (3) a uniform cubic B-spline with four\n"
    "control points, each fitted to the two keyframes separately, and prints the paper's\n"
    "table (Tables 2/3), one row per method:\n"
    "  PM    total number of curve points used (sum of curve lengths)\n"
    "  PBB   design variables: 3-vector coefficients, 8 per curve for every method (PDE:\n"
    "        c1..c8; Bezier/B-spline: 4 control points x 2 keyframes). The PDE also has\n"
    "        form, M and K per axis, and --param paper has 3 u values per point, for all\n"
    "        three methods alike; neither is counted, as in the paper.\n"
    "  EA1, EA2, EA12  mean Euclidean point error at keyframe 1, keyframe 2, both\n"
    "  Em1, Em2, Em12  maximum error (scene units)\n"
    "  RMS12 root mean square error over both keyframes (what the least squares minimise)\n"
    "  CPU_ms  CPU time of the fits alone (u and curve extraction excluded)\n"
    "Then, for every frame strictly between the keyframes, the PDE evaluated at\n"
    "tau = (f - f1)/(f2 - f1) against linear interpolation of the two source keyframes and\n"
    "against linear interpolation of the two Bezier fits. Note: any full-rank pair of time\n"
    "functions interpolates two keyframes, so M is not identifiable from them; the fitter\n"
    "keeps M at its lower bound (0.05), whose in-between motion is nearly linear.\n"
    "Frames are 0-based indices into the point cache. Curves: --curves FILE (one curve per\n"
    "line, 0-based vertex indices) or automatic extraction on frame 0 with --curve-length\n"
    "points per curve (default 70). Exit codes: 0 ok, 1 unreadable input or frames out of\n"
    "range, 2 bad usage.";

struct Options {
  std::string mesh, cache, frames, curves, param = "paper";
  uint32_t curve_length = kDefaultCurveLength;
  double fps = 60.0;
  bool per_curve = false, json = false;
};

// Error sums of one method: point distances at the two keyframes.
struct ErrorStats {
  double sum[2] = {0, 0}, max[2] = {0, 0}, sum2 = 0.0;
  size_t count = 0;  // points per keyframe
  double cpu_ms = 0.0;

  void add(int frame, double d) {
    sum[frame] += d;
    sum2 += d * d;
    max[frame] = std::max(max[frame], d);
  }
  double mean(int frame) const { return count ? sum[frame] / count : 0.0; }
  double mean12() const { return count ? (sum[0] + sum[1]) / (2.0 * count) : 0.0; }
  double max12() const { return std::max(max[0], max[1]); }
  double rms12() const { return count ? std::sqrt(sum2 / (2.0 * count)) : 0.0; }
};

struct InbetweenStats {
  double sum = 0.0, max = 0.0;
  void add(double d) {
    sum += d;
    max = std::max(max, d);
  }
};

enum Method { kPde = 0, kBezier = 1, kBSpline = 2, kMethodCount = 3 };
const char* const kMethodNames[kMethodCount] = {"PDE", "Bezier", "B-spline"};

struct CurveResult {
  size_t points = 0;
  ErrorStats stats[kMethodCount];
  int forms[3] = {0, 0, 0};
  double m[3] = {0, 0, 0}, k[3] = {0, 0, 0};
};

double distance3(const double a[3], const float* b) {
  double s = 0.0;
  for (int c = 0; c < 3; ++c) {
    const double d = a[c] - b[c];
    s += d * d;
  }
  return std::sqrt(s);
}

// CPU time of this thread in ms (the paper's "CPU time"; unlike wall time it does not
// count waiting for a core on a shared machine).
double cpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}
double msSince(double t0) { return cpuMs() - t0; }

nlohmann::json rowJson(const ErrorStats& s, size_t pm, size_t pbb) {
  nlohmann::json row;
  row["PM"] = pm;
  row["PBB"] = pbb;
  row["EA1"] = s.mean(0);
  row["EA2"] = s.mean(1);
  row["EA12"] = s.mean12();
  row["Em1"] = s.max[0];
  row["Em2"] = s.max[1];
  row["Em12"] = s.max12();
  row["RMS12"] = s.rms12();
  row["CPU_ms"] = s.cpu_ms;
  return row;
}

int runCompare(const Options& opt) {
  auto usage = [](const std::string& message) {
    std::fprintf(stderr, "pdeanim compare: %s\n", message.c_str());
    return 2;
  };
  auto failure = [](const std::string& message) {
    std::fprintf(stderr, "pdeanim compare: %s\n", message.c_str());
    return 1;
  };
  if (opt.mesh.empty() || opt.cache.empty() || opt.frames.empty())
    return usage("--mesh, --cache and --frames are required (see --help)");
  int f1 = 0, f2 = 0;
  if (!parseFramePair(opt.frames, &f1, &f2) || f1 >= f2)
    return usage("--frames must be two increasing 0-based frame indices 'F1,F2', got '" + opt.frames + "'");
  if (opt.param != "paper" && opt.param != "chord")
    return usage("--param must be 'paper' or 'chord', got '" + opt.param + "'");
  if (!(opt.fps > 0.0) || !std::isfinite(opt.fps)) return usage("--fps must be a positive number");
  if (opt.curve_length < 1) return usage("--curve-length must be at least 1");

  Animation anim;
  std::string warning;
  Status status = io::loadAnimation(opt.mesh, opt.cache, opt.fps, &anim, &warning);
  if (!status.ok()) return failure(status.toString());
  if (!warning.empty()) std::fprintf(stderr, "pdeanim compare: warning: %s\n", warning.c_str());
  if (static_cast<unsigned long>(f2) >= anim.frame_count)
    return failure("frame " + std::to_string(f2) + " out of range: " + opt.cache + " has " +
                   std::to_string(anim.frame_count) + " frames (0-based)");
  const uint32_t k1 = static_cast<uint32_t>(f1), k2 = static_cast<uint32_t>(f2);

  std::vector<Chain> chains;
  if (!opt.curves.empty()) {
    status = io::readCurvesFile(opt.curves, anim.vertex_count, &chains);
    if (!status.ok()) return failure(status.toString());
  } else {
    CurveOptions co;
    co.target_length = opt.curve_length;
    chains = extractCurves(anim.vertex_count, anim.triangles, anim.frame(0), co);
  }
  chains.erase(std::remove_if(chains.begin(), chains.end(), [](const Chain& c) { return c.empty(); }), chains.end());
  if (chains.empty()) return failure("no curves to fit");

  const float* key[2] = {anim.frame(k1), anim.frame(k2)};
  const double tau_keys[2] = {0.0, 1.0};
  const FitOptions fit_options;
  const int inbetween_count = static_cast<int>(k2 - k1) - 1;
  // In-between accumulators: PDE, linear interpolation of the source, of the Bézier fits.
  std::vector<InbetweenStats> ib_pde(inbetween_count), ib_lin(inbetween_count), ib_bez(inbetween_count);
  std::vector<CurveResult> results(chains.size());
  ErrorStats total[kMethodCount];
  size_t pm = 0, longest = 0;
  double param_ms = 0.0;

  std::vector<double> u, samples;
  for (size_t ci = 0; ci < chains.size(); ++ci) {
    const Chain& chain = chains[ci];
    const int n = static_cast<int>(chain.size());
    CurveResult& res = results[ci];
    res.points = chain.size();
    pm += chain.size();
    longest = std::max(longest, chain.size());

    // u per axis (3n values, axis-major): the paper's Eqs. 9-10 over both keyframes, or
    // the mean of the two keyframes' chord-length u shared by the three axes.
    const double tp = cpuMs();
    if (opt.param == "paper") {
      u = paperParam(chain, anim, {k1, k2});
    } else {
      const std::vector<double> a = chordParam(chain, key[0]), b = chordParam(chain, key[1]);
      u.assign(3 * static_cast<size_t>(n), 0.0);
      for (int axis = 0; axis < 3; ++axis)
        for (int i = 0; i < n; ++i) u[axis * n + i] = 0.5 * (a[i] + b[i]);
    }
    param_ms += msSince(tp);

    // Fits. fitted[method][frame][i*3 + axis].
    std::vector<double> fitted[kMethodCount][2];
    for (auto& m : fitted)
      for (auto& f : m) f.assign(3 * static_cast<size_t>(n), 0.0);
    AxisFit pde[3];
    double ctrl[kMethodCount][2][3][4];  // Bézier / B-spline control values [frame][axis]
    // samples[axis][frame * n + i]: the keyframes' coordinates, as doubles.
    samples.resize(6 * static_cast<size_t>(n));
    for (int axis = 0; axis < 3; ++axis)
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < n; ++i)
          samples[(2 * static_cast<size_t>(axis) + j) * n + i] = key[j][3 * static_cast<size_t>(chain[i]) + axis];
    auto axisU = [&](int axis) { return u.data() + static_cast<size_t>(axis) * n; };
    auto axisSamples = [&](int axis, int j) { return samples.data() + (2 * static_cast<size_t>(axis) + j) * n; };

    // Each method's fits of the whole curve are timed as one block.
    double t0 = cpuMs();
    for (int axis = 0; axis < 3; ++axis) pde[axis] = fitAxis(axisU(axis), n, tau_keys, 2, axisSamples(axis, 0), fit_options);
    res.stats[kPde].cpu_ms += msSince(t0);
    const CurveBasis bases[kMethodCount] = {CurveBasis::Bezier, CurveBasis::Bezier, CurveBasis::BSpline};
    for (int method : {kBezier, kBSpline}) {
      t0 = cpuMs();
      for (int axis = 0; axis < 3; ++axis)
        for (int j = 0; j < 2; ++j) fitCurveAxis(bases[method], axisU(axis), n, axisSamples(axis, j), ctrl[method][j][axis]);
      res.stats[method].cpu_ms += msSince(t0);
    }
    for (int axis = 0; axis < 3; ++axis) {
      res.forms[axis] = pde[axis].form;
      res.m[axis] = pde[axis].m;
      res.k[axis] = pde[axis].k;
      const double* ua = axisU(axis);
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < n; ++i) {
          fitted[kPde][j][3 * i + axis] = evalAxisFit(pde[axis], ua[i], tau_keys[j]);
          for (int method : {kBezier, kBSpline})
            fitted[method][j][3 * i + axis] = evalCurve(bases[method], ctrl[method][j][axis], ua[i]);
        }
    }
    for (int method = 0; method < kMethodCount; ++method) {
      res.stats[method].count = chain.size();
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < n; ++i)
          res.stats[method].add(j, distance3(&fitted[method][j][3 * i], key[j] + 3 * static_cast<size_t>(chain[i])));
    }

    // Frames strictly between the keyframes.
    for (int q = 0; q < inbetween_count; ++q) {
      const uint32_t f = k1 + 1 + q;
      const double tau = static_cast<double>(f - k1) / (k2 - k1);
      const float* src = anim.frame(f);
      for (int i = 0; i < n; ++i) {
        const float* truth = src + 3 * static_cast<size_t>(chain[i]);
        double p[3], lin[3], bez[3];
        for (int axis = 0; axis < 3; ++axis) {
          const double ua = u[static_cast<size_t>(axis) * n + i];
          p[axis] = evalAxisFit(pde[axis], ua, tau);
          lin[axis] = (1.0 - tau) * key[0][3 * static_cast<size_t>(chain[i]) + axis] +
                      tau * key[1][3 * static_cast<size_t>(chain[i]) + axis];
          bez[axis] = (1.0 - tau) * evalCurve(CurveBasis::Bezier, ctrl[kBezier][0][axis], ua) +
                      tau * evalCurve(CurveBasis::Bezier, ctrl[kBezier][1][axis], ua);
        }
        ib_pde[q].add(distance3(p, truth));
        ib_lin[q].add(distance3(lin, truth));
        ib_bez[q].add(distance3(bez, truth));
      }
    }
    for (int method = 0; method < kMethodCount; ++method) {
      const ErrorStats& s = res.stats[method];
      ErrorStats& t = total[method];
      for (int j = 0; j < 2; ++j) {
        t.sum[j] += s.sum[j];
        t.max[j] = std::max(t.max[j], s.max[j]);
      }
      t.sum2 += s.sum2;
      t.count += s.count;
      t.cpu_ms += s.cpu_ms;
    }
  }

  const size_t pbb = 8 * chains.size();
  const double diag = frameBounds(anim, 0).diagonal();
  if (opt.json) {
    nlohmann::json out;
    out["mesh"] = opt.mesh;
    out["cache"] = opt.cache;
    out["frames"] = {k1, k2};
    out["param"] = opt.param;
    out["vertices"] = anim.vertex_count;
    out["curves"] = chains.size();
    out["curve_source"] = opt.curves.empty() ? "extracted" : opt.curves;
    if (opt.curves.empty()) out["curve_length"] = opt.curve_length;
    out["bbox_diagonal"] = diag;
    out["param_ms"] = param_ms;
    for (int method = 0; method < kMethodCount; ++method) out[kMethodNames[method]] = rowJson(total[method], pm, pbb);
    nlohmann::json ib;
    ib["frame"] = nlohmann::json::array();
    for (const char* key_name : {"tau", "PDE_mean", "PDE_max", "linear_mean", "linear_max", "Bezier_linear_mean",
                                 "Bezier_linear_max"})
      ib[key_name] = nlohmann::json::array();
    for (int q = 0; q < inbetween_count; ++q) {
      ib["frame"].push_back(k1 + 1 + q);
      ib["tau"].push_back(static_cast<double>(q + 1) / (k2 - k1));
      ib["PDE_mean"].push_back(ib_pde[q].sum / pm);
      ib["PDE_max"].push_back(ib_pde[q].max);
      ib["linear_mean"].push_back(ib_lin[q].sum / pm);
      ib["linear_max"].push_back(ib_lin[q].max);
      ib["Bezier_linear_mean"].push_back(ib_bez[q].sum / pm);
      ib["Bezier_linear_max"].push_back(ib_bez[q].max);
    }
    out["inbetween"] = ib;
    if (opt.per_curve) {
      nlohmann::json curves = nlohmann::json::array();
      for (size_t ci = 0; ci < results.size(); ++ci) {
        const CurveResult& r = results[ci];
        nlohmann::json c;
        c["curve"] = ci;
        for (int method = 0; method < kMethodCount; ++method) c[kMethodNames[method]] = rowJson(r.stats[method], r.points, 8);
        c["forms"] = {r.forms[0], r.forms[1], r.forms[2]};
        c["M"] = {r.m[0], r.m[1], r.m[2]};
        c["K"] = {r.k[0], r.k[1], r.k[2]};
        curves.push_back(c);
      }
      out["per_curve"] = curves;
    }
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  }

  std::printf("pdeanim compare: %s + %s, keyframes %u and %u (tau 0 and 1), %u vertices\n", opt.mesh.c_str(),
              opt.cache.c_str(), k1, k2, anim.vertex_count);
  if (opt.curves.empty())
    std::printf("curves: %zu extracted (target length %u, longest %zu), %zu points; u: %s (%.2f ms)\n",
                chains.size(), opt.curve_length, longest, pm, opt.param.c_str(), param_ms);
  else
    std::printf("curves: %zu from %s (longest %zu), %zu points; u: %s (%.2f ms)\n", chains.size(), opt.curves.c_str(),
                longest, pm, opt.param.c_str(), param_ms);
  std::printf("errors in scene units; bbox diagonal of frame 0 = %.6g\n\n", diag);
  std::printf("%-9s %7s %6s %11s %11s %11s %11s %11s %11s %11s %9s\n", "method", "PM", "PBB", "EA1", "EA2", "EA12",
              "Em1", "Em2", "Em12", "RMS12", "CPU_ms");
  for (int method = 0; method < kMethodCount; ++method) {
    const ErrorStats& s = total[method];
    std::printf("%-9s %7zu %6zu %11.4e %11.4e %11.4e %11.4e %11.4e %11.4e %11.4e %9.2f\n", kMethodNames[method], pm,
                pbb, s.mean(0), s.mean(1), s.mean12(), s.max[0], s.max[1], s.max12(), s.rms12(), s.cpu_ms);
  }
  if (opt.per_curve) {
    std::printf("\nper curve (EA12 / Em12; PDE forms and K per axis x,y,z):\n");
    std::printf("%5s %6s %11s %11s %11s %11s %11s %11s  %s\n", "curve", "points", "PDE_EA12", "PDE_Em12", "Bez_EA12",
                "Bez_Em12", "BSp_EA12", "BSp_Em12", "forms K");
    for (size_t ci = 0; ci < results.size(); ++ci) {
      const CurveResult& r = results[ci];
      std::printf("%5zu %6zu %11.4e %11.4e %11.4e %11.4e %11.4e %11.4e  %d%d%d %.3g %.3g %.3g\n", ci, r.points,
                  r.stats[kPde].mean12(), r.stats[kPde].max12(), r.stats[kBezier].mean12(), r.stats[kBezier].max12(),
                  r.stats[kBSpline].mean12(), r.stats[kBSpline].max12(), r.forms[0], r.forms[1], r.forms[2], r.k[0],
                  r.k[1], r.k[2]);
    }
  }
  if (inbetween_count > 0) {
    std::printf("\nin-between frames: PDE at tau = (f - %u)/%u vs linear interpolation of the source keyframes\n"
                "(linear) and of the two Bezier fits (Bez+lin):\n",
                k1, k2 - k1);
    std::printf("%6s %7s %11s %11s %11s %11s %11s %11s\n", "frame", "tau", "PDE_mean", "PDE_max", "lin_mean", "lin_max",
                "Bezlin_mean", "Bezlin_max");
    double s_pde = 0, s_lin = 0, s_bez = 0, m_pde = 0, m_lin = 0, m_bez = 0;
    for (int q = 0; q < inbetween_count; ++q) {
      std::printf("%6u %7.4f %11.4e %11.4e %11.4e %11.4e %11.4e %11.4e\n", k1 + 1 + q,
                  static_cast<double>(q + 1) / (k2 - k1), ib_pde[q].sum / pm, ib_pde[q].max, ib_lin[q].sum / pm,
                  ib_lin[q].max, ib_bez[q].sum / pm, ib_bez[q].max);
      s_pde += ib_pde[q].sum;
      s_lin += ib_lin[q].sum;
      s_bez += ib_bez[q].sum;
      m_pde = std::max(m_pde, ib_pde[q].max);
      m_lin = std::max(m_lin, ib_lin[q].max);
      m_bez = std::max(m_bez, ib_bez[q].max);
    }
    const double cnt = static_cast<double>(pm) * inbetween_count;
    std::printf("%6s %7s %11.4e %11.4e %11.4e %11.4e %11.4e %11.4e\n", "all", "", s_pde / cnt, m_pde, s_lin / cnt,
                m_lin, s_bez / cnt, m_bez);
  } else {
    std::printf("\nno frames between the keyframes\n");
  }
  return 0;
}

}  // namespace

void addCompareCommand(CLI::App& app, int* exit_code) {
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("compare", "PDE closed form vs cubic Bezier vs cubic B-spline on two keyframes "
                                                "(the paper's Tables 2/3)");
  sub->footer(kHelp);
  // Required options are checked in the callback so that a missing one exits with 2.
  sub->add_option("--mesh", opt->mesh, "mesh (OBJ), frame 0 of the animation");
  sub->add_option("--cache", opt->cache, "point cache (PC2)");
  sub->add_option("--frames", opt->frames, "the two keyframes 'F1,F2' (0-based, F1 < F2), e.g. 20,100");
  sub->add_option("--curves", opt->curves, "curve list (one curve per line, 0-based vertex indices)");
  sub->add_option("--curve-length", opt->curve_length, "target points per extracted curve (default 70)")
      ->check(wholeIn(1, 1000000, "points"));
  sub->add_option("--param", opt->param, "u values: paper (per axis, Eqs. 9-10, default) or chord");
  sub->add_option("--fps", opt->fps, "frame rate of the cache (default 60; recorded only)")->check(fpsCheck());
  sub->add_flag("--per-curve", opt->per_curve, "also print one row per curve");
  sub->add_flag("--json", opt->json, "print one JSON object instead of tables");
  sub->callback([opt, exit_code] { *exit_code = runCompare(*opt); });
}

}  // namespace pdeanim::cli
