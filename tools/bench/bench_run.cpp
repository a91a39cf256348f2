#include "tools/bench/bench_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "codec/encode.h"
#include "runtime/evaluate.h"
#include "format/pdeanim_format.h"
#include "tools/bench/draco_frames.h"
#include "tools/bench/pca.h"
#include "codec/encode_file.h"
#include "codec/paper/paper.h"
#include "tools/io/gltf.h"
#include "tools/io/output_files.h"

namespace pdeanim::bench {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }

constexpr const char* kIds[kMethodCount] = {"pdeanim",    "pdeanim-paper", "draco", "gltf-f32",
                                            "gltf-quant", "gltf-meshopt",  "pca",   "raw-zstd"};

// The error of decoded frames against the source, the same measures as measureError.
ErrorStats compareFrames(const Animation& src, const std::vector<float>& dec) {
  ErrorAccumulator acc;
  const size_t per_frame = 3 * static_cast<size_t>(src.vertex_count);
  for (uint32_t f = 0; f < src.frame_count; ++f) acc.addFrame(src.frame(f), dec.data() + f * per_frame, src.vertex_count);
  return acc.finish();
}

// Runs decode at least once and again while the total is under 0.2 s (at most 5
// runs); returns the fastest run. The last run's output is kept.
Status timeDecode(const std::function<Status()>& decode, double* seconds) {
  double best = 1e300, total = 0;
  for (int run = 0; run < 5 && (run == 0 || total < 0.2); ++run) {
    const auto t0 = Clock::now();
    PDEANIM_RETURN_IF_ERROR(decode());
    const double s = since(t0);
    best = std::min(best, s);
    total += s;
  }
  *seconds = best;
  return Status();
}

std::string fmtBound(double b) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0e", b);
  return buf;
}

struct SceneCtx {
  const std::string& scene;
  const Animation& anim;
  const BenchOptions& opt;
  double diag, vf;
  SceneResult* result;

  Status add(Method m, const std::string& setting, double bound, const std::vector<uint8_t>& bytes, double enc_s,
             const std::function<Status(std::vector<float>*)>& decode, const char* ext) {
    std::vector<float> frames;
    double dec_s = 0;
    PDEANIM_RETURN_IF_ERROR(timeDecode([&] { return decode(&frames); }, &dec_s));
    if (frames.size() != anim.positions.size())
      return Status(ErrorCode::Internal, std::string(methodId(m)) + ": decoded frame count differs");
    const ErrorStats e = compareFrames(anim, frames);
    BenchRow r;
    r.scene = scene;
    r.method = methodId(m);
    r.setting = setting;
    r.bound = bound;
    r.vertices = anim.vertex_count;
    r.frames = anim.frame_count;
    r.bytes = bytes.size();
    r.bpvf = 8.0 * bytes.size() / vf;
    r.max_error = e.max / diag;
    r.mean_error = e.mean / diag;
    r.rms_error = e.rms / diag;
    r.kg_error = e.karni_gotsman;
    r.encode_s = enc_s;
    r.decode_s = dec_s;
    r.meets = bound <= 0 || r.max_error <= bound;
    result->rows.push_back(r);
    if (opt.verbose)
      std::fprintf(stderr, "  %-14s %-9s %10zu B %8.3f bpvf  max %.3e%s  enc %.2fs dec %.4fs\n", r.method.c_str(),
                   setting.c_str(), r.bytes, r.bpvf, r.max_error, r.meets ? "" : " (fails)", enc_s, dec_s);
    if (!opt.keep_dir.empty()) {
      const std::string path = opt.keep_dir + "/" + scene + "." + r.method + "." + setting + "." + ext;
      PDEANIM_RETURN_IF_ERROR(io::writeFileAtomic(path, bytes.data(), bytes.size()));
    }
    return Status();
  }

  bool want(Method m) const { return std::find(opt.methods.begin(), opt.methods.end(), m) != opt.methods.end(); }
};

Status pdeanimDecode(const std::vector<uint8_t>& bytes, const Animation& anim, std::vector<float>* out) {
  Encoded enc;
  PDEANIM_RETURN_IF_ERROR(readEncoded(bytes.data(), bytes.size(), &enc));
  Evaluator ev;
  PDEANIM_RETURN_IF_ERROR(ev.init(enc));
  if (ev.vertexCount() != anim.vertex_count) return Status(ErrorCode::Internal, "pdeanim: vertex count differs");
  const size_t n = static_cast<size_t>(anim.vertex_count) * 3;
  out->resize(n * anim.frame_count);
  for (uint32_t f = 0; f < anim.frame_count; ++f)
    PDEANIM_RETURN_IF_ERROR(ev.evaluate(f / anim.fps, out->data() + f * n));
  return Status();
}

Status gltfDecode(const std::vector<uint8_t>& bytes, std::vector<float>* out) {
  Animation back;
  PDEANIM_RETURN_IF_ERROR(io::readGltfMorph(bytes.data(), bytes.size(), &back));
  *out = std::move(back.positions);
  return Status();
}

}  // namespace

const char* methodId(Method m) { return kIds[static_cast<int>(m)]; }

bool parseMethod(const std::string& id, Method* m) {
  for (int i = 0; i < kMethodCount; ++i)
    if (id == kIds[i]) {
      *m = static_cast<Method>(i);
      return true;
    }
  return false;
}

std::vector<Method> allMethods() {
  std::vector<Method> out;
  for (int i = 0; i < kMethodCount; ++i) out.push_back(static_cast<Method>(i));
  return out;
}

bool boundFree(Method m) { return m == Method::PdeanimPaper || m == Method::GltfF32 || m == Method::RawZstd; }

bool rowMeets(const BenchRow& row, double bound) {
  const bool made_for = row.bound <= 0 || std::fabs(row.bound - bound) <= 1e-9 * bound;
  return made_for && row.max_error <= bound;
}

Status benchScene(const std::string& scene, const Animation& anim, const BenchOptions& opt, SceneResult* result) {
  *result = SceneResult();
  const double diag = frameBounds(anim, 0).diagonal();
  if (!(diag > 0)) return Status(ErrorCode::InvalidArgument, scene + ": the first frame has no extent");
  SceneCtx c{scene, anim, opt, diag, static_cast<double>(anim.vertex_count) * anim.frame_count, result};
  const std::vector<double> no_times;

  // Bound-free methods first.
  if (c.want(Method::PdeanimPaper)) {
    PaperOptions o;
    o.threads = opt.threads;
    EncodeResult r;
    PDEANIM_RETURN_IF_ERROR(encodePaperFile(anim, o, "{}", &r));
    PDEANIM_RETURN_IF_ERROR(c.add(Method::PdeanimPaper, "paper", 0, r.bytes, r.encode_seconds,
                                  [&](std::vector<float>* f) { return pdeanimDecode(r.bytes, anim, f); }, "pdeanim"));
  }
  if (c.want(Method::GltfF32)) {
    const auto t0 = Clock::now();
    std::vector<uint8_t> glb;
    PDEANIM_RETURN_IF_ERROR(io::writeGltfMorph(anim, no_times, io::GltfMorphOptions(), &glb));
    PDEANIM_RETURN_IF_ERROR(c.add(Method::GltfF32, "float32", 0, glb, since(t0),
                                  [&](std::vector<float>* f) { return gltfDecode(glb, f); }, "glb"));
  }
  if (c.want(Method::RawZstd)) {
    const auto t0 = Clock::now();
    std::vector<uint8_t> bytes;
    PDEANIM_RETURN_IF_ERROR(rawZstdEncode(anim, &bytes));
    PDEANIM_RETURN_IF_ERROR(c.add(Method::RawZstd, "lossless", 0, bytes, since(t0),
                                  [&](std::vector<float>* f) {
                                    Animation a;
                                    PDEANIM_RETURN_IF_ERROR(rawZstdDecode(bytes.data(), bytes.size(), &a));
                                    *f = std::move(a.positions);
                                    return Status();
                                  },
                                  "rawz"));
  }
  PcaModel pca;
  double pca_s = 0;
  if (c.want(Method::Pca)) {
    const auto t0 = Clock::now();
    PDEANIM_RETURN_IF_ERROR(pcaAnalyze(anim, &pca));
    pca_s = since(t0);
  }
  // Draco sees the positions-only mesh with texture-seam duplicates merged (as
  // draco_encoder does); its decoded points are expanded back to the source vertices.
  std::vector<uint32_t> draco_order, draco_weld;
  Animation draco_anim;
  if (c.want(Method::Draco)) {
    weldIdenticalVertices(anim, &draco_anim, &draco_weld);
    PDEANIM_RETURN_IF_ERROR(dracoPointOrder(draco_anim, opt.draco_speed, &draco_order));
  }

  for (double rel : opt.bounds) {
    const double abs = rel * diag;
    const std::string set = fmtBound(rel);
    DecodeSpeed speed;
    speed.scene = scene;
    speed.bound = rel;
    const double vf = c.vf;
    auto last_rate = [&] { return vf / result->rows.back().decode_s; };
    if (c.want(Method::Pdeanim)) {
      EncodeOptions o;
      o.max_error = rel;
      o.threads = opt.threads;
      EncodeResult r;
      PDEANIM_RETURN_IF_ERROR(encodeFile(anim, o, "{}", &r));
      PDEANIM_RETURN_IF_ERROR(c.add(Method::Pdeanim, set, rel, r.bytes, r.encode_seconds,
                                    [&](std::vector<float>* f) { return pdeanimDecode(r.bytes, anim, f); }, "pdeanim"));
      speed.pdeanim = last_rate();
    }
    if (c.want(Method::Draco)) {
      DracoFrames d;
      PDEANIM_RETURN_IF_ERROR(dracoEncodeFrames(draco_anim, abs, opt.draco_speed, &d));
      std::vector<uint8_t> all;  // the size is the sum of the frames; kept for keep_dir
      for (const auto& b : d.frames) all.insert(all.end(), b.begin(), b.end());
      const size_t n = static_cast<size_t>(anim.vertex_count) * 3;
      PDEANIM_RETURN_IF_ERROR(c.add(Method::Draco, set, rel, all, d.encode_seconds,
                                    [&](std::vector<float>* out) {
                                      out->assign(n * anim.frame_count, 0.0f);
                                      std::vector<float> p, w(static_cast<size_t>(draco_anim.vertex_count) * 3);
                                      uint32_t points = 0;
                                      for (uint32_t f = 0; f < anim.frame_count; ++f) {
                                        PDEANIM_RETURN_IF_ERROR(dracoDecodeFrame(d.frames[f], &p, &points));
                                        if (points != draco_order.size())
                                          return Status(ErrorCode::Internal, "draco: point count differs from the probe");
                                        for (uint32_t i = 0; i < points; ++i)
                                          for (int a = 0; a < 3; ++a) w[3 * draco_order[i] + a] = p[3 * i + a];
                                        float* o = out->data() + f * n;
                                        for (uint32_t v = 0; v < anim.vertex_count; ++v)
                                          for (int a = 0; a < 3; ++a) o[3 * v + a] = w[3 * draco_weld[v] + a];
                                      }
                                      return Status();
                                    },
                                    "drc"));
      speed.draco = last_rate();
    }
    if (c.want(Method::GltfQuant) || c.want(Method::GltfMeshopt)) {
      // Coarsest step meeting the bound: per-axis rounding <= step/2 gives a vertex
      // error <= step sqrt(3)/2, so start there and search up to 2 bound (where one
      // axis alone would exceed it), measuring the decoded file.
      const auto t0 = Clock::now();
      io::GltfMorphOptions q;
      q.positions = io::GltfPositions::Int16;
      auto quantError = [&](double step, std::vector<uint8_t>* glb) {
        q.step = step;
        std::vector<float> frames;
        if (!io::writeGltfMorph(anim, no_times, q, glb).ok() || !gltfDecode(*glb, &frames).ok()) return 1e300;
        return compareFrames(anim, frames).max;
      };
      std::vector<uint8_t> glb;
      double lo = abs * 2.0 / std::sqrt(3.0) * 0.999, hi = 2.0 * abs;
      if (quantError(lo, &glb) > abs) {
        lo *= 0.9;  // float rounding of the dequantization; one retry, else it fails
        quantError(lo, &glb);
      } else {
        for (int it = 0; it < 6; ++it) {
          const double mid = 0.5 * (lo + hi);
          if (quantError(mid, &glb) <= abs) lo = mid;
          else hi = mid;
        }
      }
      q.step = lo;
      io::GltfMorphInfo info;
      PDEANIM_RETURN_IF_ERROR(io::writeGltfMorph(anim, no_times, q, &glb, &info));
      const double search_s = since(t0);
      char sbuf[48];
      std::snprintf(sbuf, sizeof sbuf, "%s-step%.3g", set.c_str(), info.step / diag);
      if (c.want(Method::GltfQuant))
        PDEANIM_RETURN_IF_ERROR(c.add(Method::GltfQuant, sbuf, rel, glb, search_s,
                                      [&](std::vector<float>* f) { return gltfDecode(glb, f); }, "glb"));
      if (c.want(Method::GltfMeshopt)) {
        const auto t1 = Clock::now();
        q.meshopt = true;
        std::vector<uint8_t> mo;
        PDEANIM_RETURN_IF_ERROR(io::writeGltfMorph(anim, no_times, q, &mo));
        PDEANIM_RETURN_IF_ERROR(c.add(Method::GltfMeshopt, sbuf, rel, mo, search_s + since(t1),
                                      [&](std::vector<float>* f) { return gltfDecode(mo, f); }, "glb"));
        speed.meshopt = last_rate();
      }
    }
    if (c.want(Method::Pca)) {
      const auto t0 = Clock::now();
      PcaResult p;
      PDEANIM_RETURN_IF_ERROR(pcaEncodeForBound(pca, anim, abs, &p));
      PDEANIM_RETURN_IF_ERROR(c.add(Method::Pca, set + "-k" + std::to_string(p.k), rel, p.bytes, pca_s + since(t0),
                                    [&](std::vector<float>* f) {
                                      Animation a;
                                      PDEANIM_RETURN_IF_ERROR(pcaDecode(p.bytes.data(), p.bytes.size(), &a));
                                      *f = std::move(a.positions);
                                      return Status();
                                    },
                                    "pca"));
    }
    result->speeds.push_back(speed);
  }
  return Status();
}

// ---- reports -------------------------------------------------------------------

std::string csvReport(const std::vector<BenchRow>& rows) {
  std::ostringstream o;
  o << "scene,method,setting,bound,vertices,frames,bytes,bpvf,max_error,mean_error,rms_error,kg_error,encode_s,"
       "decode_s,meets\n";
  char buf[512];
  for (const BenchRow& r : rows) {
    std::snprintf(buf, sizeof buf, "%s,%s,%s,%g,%u,%u,%zu,%.9g,%.9g,%.9g,%.9g,%.9g,%.6g,%.6g,%d\n", r.scene.c_str(),
                  r.method.c_str(), r.setting.c_str(), r.bound, r.vertices, r.frames, r.bytes, r.bpvf, r.max_error,
                  r.mean_error, r.rms_error, r.kg_error, r.encode_s, r.decode_s, r.meets ? 1 : 0);
    o << buf;
  }
  return o.str();
}

Status parseCsvReport(const std::string& text, std::vector<BenchRow>* rows) {
  rows->clear();
  std::istringstream in(text);
  std::string line;
  size_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (n == 1 || line.empty()) continue;  // header
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string item;
    while (std::getline(ss, item, ',')) f.push_back(item);
    if (f.size() < 15) return Status(ErrorCode::BadInput, "csv line " + std::to_string(n) + ": expected 15 columns");
    try {
      BenchRow r;
      r.scene = f[0];
      r.method = f[1];
      r.setting = f[2];
      r.bound = std::stod(f[3]);
      r.vertices = static_cast<uint32_t>(std::stoul(f[4]));
      r.frames = static_cast<uint32_t>(std::stoul(f[5]));
      r.bytes = std::stoull(f[6]);
      r.bpvf = std::stod(f[7]);
      r.max_error = std::stod(f[8]);
      r.mean_error = std::stod(f[9]);
      r.rms_error = std::stod(f[10]);
      r.kg_error = std::stod(f[11]);
      r.encode_s = std::stod(f[12]);
      r.decode_s = std::stod(f[13]);
      r.meets = f[14] == "1";
      rows->push_back(r);
    } catch (const std::exception&) {
      return Status(ErrorCode::BadInput, "csv line " + std::to_string(n) + ": not a number");
    }
  }
  return Status();
}

std::vector<DecodeSpeed> speedsFromRows(const std::vector<BenchRow>& rows, const std::vector<double>& bounds) {
  std::vector<DecodeSpeed> out;
  std::vector<std::string> scenes;
  for (const BenchRow& r : rows)
    if (std::find(scenes.begin(), scenes.end(), r.scene) == scenes.end()) scenes.push_back(r.scene);
  for (const std::string& sc : scenes)
    for (double b : bounds) {
      DecodeSpeed s;
      s.scene = sc;
      s.bound = b;
      bool any = false;
      for (const BenchRow& r : rows) {
        if (r.scene != sc || r.bound <= 0 || std::fabs(r.bound - b) > 1e-9 * b || !(r.decode_s > 0)) continue;
        const double rate = static_cast<double>(r.vertices) * r.frames / r.decode_s;
        if (r.method == "pdeanim") s.pdeanim = rate, any = true;
        if (r.method == "draco") s.draco = rate, any = true;
        if (r.method == "gltf-meshopt") s.meshopt = rate, any = true;
      }
      if (any) out.push_back(s);
    }
  return out;
}

std::string jsonReport(const std::vector<BenchRow>& rows, const std::vector<DecodeSpeed>& speeds) {
  nlohmann::json j = {{"rows", nlohmann::json::array()}, {"decode_speed", nlohmann::json::array()}};
  for (const BenchRow& r : rows)
    j["rows"].push_back({{"scene", r.scene}, {"method", r.method}, {"setting", r.setting}, {"bound", r.bound},
                         {"vertices", r.vertices}, {"frames", r.frames}, {"bytes", r.bytes}, {"bpvf", r.bpvf},
                         {"max_error", r.max_error}, {"mean_error", r.mean_error}, {"rms_error", r.rms_error},
                         {"kg_error", r.kg_error}, {"encode_s", r.encode_s}, {"decode_s", r.decode_s},
                         {"meets", r.meets}});
  for (const DecodeSpeed& s : speeds)
    j["decode_speed"].push_back({{"scene", s.scene}, {"bound", s.bound}, {"pdeanim_vertices_per_s", s.pdeanim},
                                 {"draco_vertices_per_s", s.draco}, {"meshopt_vertices_per_s", s.meshopt},
                                 {"pdeanim_over_draco", s.draco > 0 ? s.pdeanim / s.draco : 0.0},
                                 {"pdeanim_over_meshopt", s.meshopt > 0 ? s.pdeanim / s.meshopt : 0.0}});
  return j.dump(2) + "\n";
}

namespace {

std::vector<std::string> sceneOrder(const std::vector<BenchRow>& rows) {
  std::vector<std::string> out;
  for (const BenchRow& r : rows)
    if (std::find(out.begin(), out.end(), r.scene) == out.end()) out.push_back(r.scene);
  return out;
}

std::vector<std::string> methodOrder(const std::vector<BenchRow>& rows) {
  std::vector<std::string> out;
  for (int i = 0; i < kMethodCount; ++i)
    for (const BenchRow& r : rows)
      if (r.method == kIds[i]) {
        out.push_back(kIds[i]);
        break;
      }
  return out;
}

const BenchRow* findRow(const std::vector<BenchRow>& rows, const std::string& scene, const std::string& method,
                        double bound) {
  for (const BenchRow& r : rows)
    if (r.scene == scene && r.method == method &&
        (r.bound <= 0 || std::fabs(r.bound - bound) <= 1e-9 * bound))
      return &r;
  return nullptr;
}

double geomean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += std::log(x);
  return v.empty() ? 0.0 : std::exp(s / v.size());
}

}  // namespace

std::string markdownTable(const std::vector<BenchRow>& rows, double bound) {
  const auto scenes = sceneOrder(rows);
  const auto methods = methodOrder(rows);
  std::ostringstream o;
  char buf[64];
  o << "### max error <= " << fmtBound(bound) << " of the bbox diagonal: bits per vertex per frame\n\n| scene |";
  for (const auto& m : methods) o << " " << m << " |";
  o << "\n|---|";
  for (size_t i = 0; i < methods.size(); ++i) o << "---:|";
  o << "\n";
  std::map<std::string, std::vector<double>> ok;
  std::map<std::string, int> fails;
  for (const auto& s : scenes) {
    o << "| " << s << " |";
    for (const auto& m : methods) {
      const BenchRow* r = findRow(rows, s, m, bound);
      if (!r) {
        o << " – |";
      } else if (!rowMeets(*r, bound)) {
        ++fails[m];
        std::snprintf(buf, sizeof buf, " fails (%.2f) |", r->bpvf);
        o << buf;
      } else {
        ok[m].push_back(r->bpvf);
        std::snprintf(buf, sizeof buf, " %.3f |", r->bpvf);
        o << buf;
      }
    }
    o << "\n";
  }
  o << "| **geomean** |";
  for (const auto& m : methods) {
    if (ok[m].empty()) std::snprintf(buf, sizeof buf, " fails on %d |", fails[m]);
    else if (fails[m] > 0) std::snprintf(buf, sizeof buf, " **%.3f** (fails on %d) |", geomean(ok[m]), fails[m]);
    else std::snprintf(buf, sizeof buf, " **%.3f** |", geomean(ok[m]));
    o << buf;
  }
  o << "\n\n\"fails (x)\": the method's best file (x bpvf) still exceeds the bound; such scenes are left out of "
       "that method's geometric mean, so a geomean marked \"fails on N\" is over fewer scenes.\n\n";
  return o.str();
}

std::string markdownReport(const std::vector<BenchRow>& rows, const std::vector<double>& bounds,
                           const std::vector<DecodeSpeed>& speeds) {
  std::ostringstream o;
  for (double b : bounds) o << markdownTable(rows, b);
  if (!speeds.empty()) {
    o << "### Decode speed, bytes -> every frame as float positions (million vertices/s, one thread, same run)\n\n"
         "| scene | bound | pdeanim | draco | gltf-meshopt | pdeanim / draco | pdeanim / meshopt |\n"
         "|---|---|---:|---:|---:|---:|---:|\n";
    std::map<double, std::vector<double>> rd, rm;
    char buf[256];
    for (const DecodeSpeed& s : speeds) {
      const double a = s.draco > 0 ? s.pdeanim / s.draco : 0, b = s.meshopt > 0 ? s.pdeanim / s.meshopt : 0;
      if (a > 0) rd[s.bound].push_back(a);
      if (b > 0) rm[s.bound].push_back(b);
      std::snprintf(buf, sizeof buf, "| %s | %s | %.1f | %.1f | %.1f | %.2f | %.2f |\n", s.scene.c_str(),
                    fmtBound(s.bound).c_str(), s.pdeanim / 1e6, s.draco / 1e6, s.meshopt / 1e6, a, b);
      o << buf;
    }
    for (double bd : bounds) {
      std::snprintf(buf, sizeof buf, "| **geomean** | %s | | | | **%.2f** | **%.2f** |\n", fmtBound(bd).c_str(),
                    geomean(rd[bd]), geomean(rm[bd]));
      o << buf;
    }
    o << "\nAbsolute speeds vary by about ±25 % on shared machines; the ratios are measured in the same run. "
         "pdeanim: parse + Evaluator::init + evaluate at every frame time; draco: decode every frame's mesh; "
         "meshopt: parse the .glb, meshopt-decode every stream, dequantize base + target per frame.\n\n";
  }
  return o.str();
}

}  // namespace pdeanim::bench
