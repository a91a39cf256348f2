// Draco anchor study (issue #10): one Draco mesh per frame under many measurement
// variants, geomean bpvf per bound. A standalone diagnostic (libdraco only, its own
// OBJ/PC2 reader), not part of the CLI; see bench/README.md "Draco anchor study".
//
//   g++ -O2 -std=c++17 research/draco_study.cpp -ldraco -o build/draco_study
//   build/draco_study [options] SCENE_DIR...
//
// Options (defaults = today's bench measurement):
//   --bounds 1e-2,1e-3,1e-4
//   --crit euclid|linf|mean|worst|halfstep  per-frame error criterion (max Euclidean / max per-coordinate /
//                                  mean Euclidean / its worst case sqrt(3)/2 step / half a step)
//   --ref frame0|all|own           bound x diagonal of: frame 0's bbox | the bbox of all frames | each frame's bbox
//   --scope frame|scene            bits per frame | one bits for the whole scene (the largest per-frame bits)
//   --pick formula|decoded         bits from the quantizer formula | from decoding Draco's output
//   --speed N                      encoder speed 0..10 (decoder speed the same)
//   --method eb|seq                edgebreaker | sequential
//   --pred default|none|diff|para|multi|cmulti
//   --mesh plain|dedup|weld        dedup: Draco's DeduplicateAttributeValues+DeduplicatePointIds per frame;
//                                  weld: merge vertices equal on every frame before encoding
//   --quant auto|anim|grid|gridframe  auto: Draco's per-frame bbox; anim: explicit origin/range over all
//                                  frames; grid: explicit, origin and step on the source grid (--grid) over
//                                  all frames; gridframe: the same per frame
//   --grid Q                       source grid (0.015625)
//   --min-bits N                   never fewer than N bits (a floor some exporters apply)
//   --cli                          measure the draco_encoder tool on per-frame OBJ files (-qp bits -cl 10-speed)
//   --scenes                       print per-scene rows (mean bits, bytes, bpvf)
// bpvf is always 8 bytes / (V F) over the source vertex count V.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/core/encoder_buffer.h>
#include <draco/mesh/mesh.h>

namespace {

struct Scene {
  std::string name;
  uint32_t V = 0, F = 0;
  std::vector<uint32_t> tris;
  std::vector<float> pos;  // F * V * 3
  const float* frame(uint32_t f) const { return pos.data() + size_t(f) * V * 3; }
};

bool loadScene(const std::string& dir, Scene* s) {
  std::ifstream obj(dir + "/mesh.obj");
  if (!obj) return false;
  std::string line;
  uint32_t nv = 0;
  while (std::getline(obj, line)) {
    std::istringstream is(line);
    std::string tag;
    is >> tag;
    if (tag == "v") ++nv;
    if (tag == "f") {
      std::vector<long> idx;
      std::string tok;
      while (is >> tok) {
        long i = std::strtol(tok.c_str(), nullptr, 10);
        idx.push_back(i < 0 ? long(nv) + i : i - 1);
      }
      for (size_t k = 1; k + 1 < idx.size(); ++k) {
        s->tris.push_back(uint32_t(idx[0]));
        s->tris.push_back(uint32_t(idx[k]));
        s->tris.push_back(uint32_t(idx[k + 1]));
      }
    }
  }
  std::ifstream pc2(dir + "/anim.pc2", std::ios::binary);
  if (!pc2) return false;
  char magic[12];
  int32_t version, points, samples;
  float start, rate;
  pc2.read(magic, 12);
  pc2.read(reinterpret_cast<char*>(&version), 4);
  pc2.read(reinterpret_cast<char*>(&points), 4);
  pc2.read(reinterpret_cast<char*>(&start), 4);
  pc2.read(reinterpret_cast<char*>(&rate), 4);
  pc2.read(reinterpret_cast<char*>(&samples), 4);
  if (!pc2 || std::memcmp(magic, "POINTCACHE2", 11) != 0 || uint32_t(points) != nv) return false;
  s->V = nv;
  s->F = uint32_t(samples);
  s->pos.resize(size_t(s->F) * s->V * 3);
  pc2.read(reinterpret_cast<char*>(s->pos.data()), std::streamsize(s->pos.size() * 4));
  std::string d = dir;
  while (!d.empty() && d.back() == '/') d.pop_back();
  s->name = d.substr(d.find_last_of('/') + 1);
  return bool(pc2);
}

struct Options {
  std::vector<double> bounds = {1e-2, 1e-3, 1e-4};
  std::string crit = "euclid", ref = "frame0", scope = "frame", pick = "formula", method = "eb", pred = "default",
              mesh = "plain", quant = "auto";
  int speed = 5;
  int min_bits = 1;  // --min-bits: never quantize coarser than this
  double grid = 0.015625;
  bool cli = false, scenes = false;
};

// Quantization of one frame: origin + range per Draco's attribute quantization transform.
struct Quant {
  float origin[3];
  float range;
  bool explicit_ = false;
};

void bboxOf(const float* p, uint32_t n, float mn[3], float mx[3]) {
  for (int a = 0; a < 3; ++a) mn[a] = mx[a] = p[a];
  for (uint32_t v = 1; v < n; ++v)
    for (int a = 0; a < 3; ++a) mn[a] = std::min(mn[a], p[3 * v + a]), mx[a] = std::max(mx[a], p[3 * v + a]);
}

double diagOf(const float mn[3], const float mx[3]) {
  double d = 0;
  for (int a = 0; a < 3; ++a) d += double(mx[a] - mn[a]) * (mx[a] - mn[a]);
  return std::sqrt(d);
}

Quant autoQuant(const float* p, uint32_t n) {
  Quant q;
  float mx[3];
  bboxOf(p, n, q.origin, mx);
  q.range = 0;
  for (int a = 0; a < 3; ++a) q.range = std::max(q.range, mx[a] - q.origin[a]);
  if (q.range == 0.0f) q.range = 1.0f;
  return q;
}

// Error of quantizing with (q, bits), as Draco's Quantizer/Dequantizer compute it.
double quantError(const float* p, uint32_t n, const Quant& q, int bits, const std::string& crit) {
  const float max_q = float((1u << bits) - 1u);
  if (crit == "worst") return std::sqrt(3.0) / 2 * q.range / max_q;  // the bound, not the error
  if (crit == "halfstep") return 0.5 * q.range / max_q;
  const float inv_delta = max_q / q.range, delta = q.range / max_q;
  double worst = 0, sum = 0;
  for (uint32_t v = 0; v < n; ++v) {
    double d2 = 0, li = 0;
    for (int a = 0; a < 3; ++a) {
      const float x = p[3 * v + a] - q.origin[a];
      const int32_t qi = int32_t(std::floor(x * inv_delta + 0.5f));
      const float back = float(qi) * delta + q.origin[a];
      const double d = double(back) - p[3 * v + a];
      d2 += d * d;
      li = std::max(li, std::fabs(d));
    }
    if (crit == "linf") worst = std::max(worst, li);
    else worst = std::max(worst, std::sqrt(d2));
    sum += std::sqrt(d2);
  }
  return crit == "mean" ? sum / n : worst;
}

int predId(const std::string& s) {
  if (s == "none") return draco::PREDICTION_NONE;
  if (s == "diff") return draco::PREDICTION_DIFFERENCE;
  if (s == "para") return draco::MESH_PREDICTION_PARALLELOGRAM;
  if (s == "multi") return draco::MESH_PREDICTION_MULTI_PARALLELOGRAM;
  if (s == "cmulti") return draco::MESH_PREDICTION_CONSTRAINED_MULTI_PARALLELOGRAM;
  return -100;  // default
}

// The mesh Draco sees: vertex positions of one frame through a weld map.
struct Topo {
  uint32_t n = 0;                 // encoded vertices
  std::vector<uint32_t> rep;      // encoded vertex -> a source vertex
  std::vector<uint32_t> tris;     // in encoded indices
};

Topo makeTopo(const Scene& s, bool weld) {
  Topo t;
  std::vector<uint32_t> map(s.V);
  if (!weld) {
    t.n = s.V;
    for (uint32_t v = 0; v < s.V; ++v) map[v] = v, t.rep.push_back(v);
  } else {
    // vertices equal on every frame: key = all frames' coordinates
    std::map<std::vector<float>, uint32_t> seen;
    for (uint32_t v = 0; v < s.V; ++v) {
      std::vector<float> key(size_t(s.F) * 3);
      for (uint32_t f = 0; f < s.F; ++f)
        for (int a = 0; a < 3; ++a) key[3 * f + a] = s.frame(f)[3 * v + a];
      auto it = seen.find(key);
      if (it == seen.end()) {
        seen.emplace(std::move(key), t.n);
        map[v] = t.n++;
        t.rep.push_back(v);
      } else {
        map[v] = it->second;
      }
    }
  }
  for (size_t i = 0; i + 2 < s.tris.size(); i += 3) {
    const uint32_t a = map[s.tris[i]], b = map[s.tris[i + 1]], c = map[s.tris[i + 2]];
    if (a == b || b == c || a == c) continue;
    t.tris.insert(t.tris.end(), {a, b, c});
  }
  return t;
}

std::vector<uint8_t> encode(const Options& o, const Topo& t, const float* frame_src, bool probe, int bits,
                            const Quant& q) {
  draco::Mesh mesh;
  mesh.set_num_points(t.n);
  draco::GeometryAttribute ga;
  ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, sizeof(float) * 3, 0);
  const int att_id = mesh.AddAttribute(ga, true, t.n);
  draco::PointAttribute* att = mesh.attribute(att_id);
  for (uint32_t v = 0; v < t.n; ++v) {
    float p[3] = {float(v), 0, 0};
    if (!probe) std::memcpy(p, frame_src + 3 * t.rep[v], sizeof p);
    att->SetAttributeValue(draco::AttributeValueIndex(v), p);
  }
  for (size_t i = 0; i + 2 < t.tris.size(); i += 3) {
    draco::Mesh::Face face;
    for (int k = 0; k < 3; ++k) face[k] = draco::PointIndex(t.tris[i + k]);
    mesh.AddFace(face);
  }
  if (o.mesh == "dedup" && !probe) {
    mesh.DeduplicateAttributeValues();
    mesh.DeduplicatePointIds();
  }
  draco::Encoder enc;
  enc.SetSpeedOptions(o.speed, o.speed);
  if (q.explicit_ && !probe)
    enc.SetAttributeExplicitQuantization(draco::GeometryAttribute::POSITION, bits, 3, q.origin, q.range);
  else
    enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, bits);
  enc.SetEncodingMethod(o.method == "seq" ? draco::MESH_SEQUENTIAL_ENCODING : draco::MESH_EDGEBREAKER_ENCODING);
  if (predId(o.pred) != -100) {
    const draco::Status st = enc.SetAttributePredictionScheme(draco::GeometryAttribute::POSITION, predId(o.pred));
    if (!st.ok()) { std::fprintf(stderr, "pred: %s\n", st.error_msg()); std::exit(1); }
  }
  draco::EncoderBuffer buf;
  const draco::Status st = enc.EncodeMeshToBuffer(mesh, &buf);
  if (!st.ok()) { std::fprintf(stderr, "encode: %s\n", st.error_msg()); std::exit(1); }
  return std::vector<uint8_t>(buf.data(), buf.data() + buf.size());
}

std::vector<float> decode(const std::vector<uint8_t>& b) {
  draco::DecoderBuffer db;
  db.Init(reinterpret_cast<const char*>(b.data()), b.size());
  draco::Decoder dec;
  auto r = dec.DecodeMeshFromBuffer(&db);
  if (!r.ok()) { std::fprintf(stderr, "decode failed\n"); std::exit(1); }
  std::unique_ptr<draco::Mesh> m = std::move(r).value();
  const draco::PointAttribute* att = m->GetNamedAttribute(draco::GeometryAttribute::POSITION);
  std::vector<float> out(3 * size_t(m->num_points()));
  for (draco::PointIndex i(0); i < m->num_points(); ++i) att->GetMappedValue(i, out.data() + 3 * i.value());
  return out;
}

// decoded point i = encoded vertex order[i] (probe frame: x = vertex index)
std::vector<uint32_t> pointOrder(const Options& o, const Topo& t) {
  int bits = 2;
  while (bits < 30 && (double(t.n) - 1) / ((1u << bits) - 1u) >= 0.25) ++bits;
  Quant q{};
  const std::vector<float> d = decode(encode(o, t, nullptr, true, bits, q));
  std::vector<uint32_t> order(d.size() / 3);
  for (size_t i = 0; i < order.size(); ++i) order[i] = uint32_t(std::lround(d[3 * i]));
  return order;
}

// Error of the decoded frame against the source, over all source vertices.
double decodedError(const Scene& s, const Topo& t, const std::vector<uint32_t>& order, const float* src,
                    const std::vector<uint8_t>& buf, const std::string& crit) {
  const std::vector<float> d = decode(buf);
  std::vector<float> enc(3 * size_t(t.n));
  for (size_t i = 0; i < order.size(); ++i)
    for (int a = 0; a < 3; ++a) enc[3 * order[i] + a] = d[3 * i + a];
  // source vertex v -> encoded vertex: recompute by matching rep positions (weld map)
  std::vector<uint32_t> map(s.V);
  {
    std::map<std::vector<float>, uint32_t> key_of;
    if (t.n == s.V) for (uint32_t v = 0; v < s.V; ++v) map[v] = v;
    else {
      std::vector<std::vector<float>> keys(t.n);
      for (uint32_t e = 0; e < t.n; ++e) {
        std::vector<float> k(size_t(s.F) * 3);
        for (uint32_t f = 0; f < s.F; ++f)
          for (int a = 0; a < 3; ++a) k[3 * f + a] = s.frame(f)[3 * t.rep[e] + a];
        key_of[k] = e;
      }
      for (uint32_t v = 0; v < s.V; ++v) {
        std::vector<float> k(size_t(s.F) * 3);
        for (uint32_t f = 0; f < s.F; ++f)
          for (int a = 0; a < 3; ++a) k[3 * f + a] = s.frame(f)[3 * v + a];
        map[v] = key_of[k];
      }
    }
  }
  double worst = 0, sum = 0;
  for (uint32_t v = 0; v < s.V; ++v) {
    double d2 = 0, li = 0;
    for (int a = 0; a < 3; ++a) {
      const double e = double(enc[3 * map[v] + a]) - src[3 * v + a];
      d2 += e * e;
      li = std::max(li, std::fabs(e));
    }
    worst = std::max(worst, crit == "linf" ? li : std::sqrt(d2));
    sum += std::sqrt(d2);
  }
  return crit == "mean" ? sum / s.V : worst;
}

Quant quantFor(const Options& o, const Scene& s, uint32_t f, int bits, bool* ok) {
  *ok = true;
  const float* p = s.frame(f);
  if (o.quant == "auto") return autoQuant(p, s.V);
  float mn[3], mx[3];
  if (o.quant == "anim" || o.quant == "grid") {
    static const Scene* cached = nullptr;  // the bbox of all frames, once per scene
    static float cmn[3], cmx[3];
    if (cached != &s) {
      bboxOf(s.frame(0), s.V, cmn, cmx);
      for (uint32_t g = 1; g < s.F; ++g) {
        float a[3], b[3];
        bboxOf(s.frame(g), s.V, a, b);
        for (int k = 0; k < 3; ++k) cmn[k] = std::min(cmn[k], a[k]), cmx[k] = std::max(cmx[k], b[k]);
      }
      cached = &s;
    }
    std::memcpy(mn, cmn, sizeof mn);
    std::memcpy(mx, cmx, sizeof mx);
  } else {
    bboxOf(p, s.V, mn, mx);
  }
  Quant q;
  q.explicit_ = true;
  float ext = 0;
  for (int a = 0; a < 3; ++a) ext = std::max(ext, mx[a] - mn[a]);
  if (o.quant == "anim") {
    for (int a = 0; a < 3; ++a) q.origin[a] = mn[a];
    q.range = ext > 0 ? ext : 1.0f;
    return q;
  }
  // grid: origin on the grid, step = k * grid, range = step * (2^bits - 1) >= extent
  for (int a = 0; a < 3; ++a) q.origin[a] = float(std::floor(mn[a] / o.grid + 0.5) * o.grid);
  const double max_q = double((1u << bits) - 1u);
  const double k = std::max(1.0, std::ceil(ext / o.grid / max_q - 1e-9));
  q.range = float(k * o.grid * max_q);
  *ok = true;
  return q;
}

struct SceneOut {
  double bytes = 0, bits_sum = 0;
  uint32_t frames = 0;
};

SceneOut runScene(const Options& o, const Scene& s, double rel) {
  float mn[3], mx[3];
  double diag = 0;
  bboxOf(s.frame(0), s.V, mn, mx);
  const double diag0 = diagOf(mn, mx);
  if (o.ref == "all") {
    for (uint32_t g = 1; g < s.F; ++g) {
      float a[3], b[3];
      bboxOf(s.frame(g), s.V, a, b);
      for (int k = 0; k < 3; ++k) mn[k] = std::min(mn[k], a[k]), mx[k] = std::max(mx[k], b[k]);
    }
    diag = diagOf(mn, mx);
  } else {
    diag = diag0;
  }
  const Topo topo = makeTopo(s, o.mesh == "weld");
  std::vector<uint32_t> order;
  if (o.pick == "decoded") order = pointOrder(o, topo);
  auto boundOf = [&](uint32_t f) {
    if (o.ref != "own") return rel * diag;
    float a[3], b[3];
    bboxOf(s.frame(f), s.V, a, b);
    return rel * diagOf(a, b);
  };
  auto errOf = [&](uint32_t f, int bits) {
    bool ok;
    const Quant q = quantFor(o, s, f, bits, &ok);
    if (o.pick == "decoded") return decodedError(s, topo, order, s.frame(f), encode(o, topo, s.frame(f), false, bits, q), o.crit);
    return quantError(s.frame(f), s.V, q, bits, o.crit);
  };
  std::vector<int> bits(s.F);
  for (uint32_t f = 0; f < s.F; ++f) {
    int b = 1;
    if (o.pick == "decoded") {
      // start a few bits below the formula's choice (the search is monotone in practice)
      bool ok;
      while (b < 30 && quantError(s.frame(f), s.V, quantFor(o, s, f, b, &ok), b, o.crit) > boundOf(f)) ++b;
      b = std::max(1, b - 2);
    }
    while (b < 30 && errOf(f, b) > boundOf(f)) ++b;
    bits[f] = std::max(b, o.min_bits);
  }
  if (o.scope == "scene") {
    const int m = *std::max_element(bits.begin(), bits.end());
    std::fill(bits.begin(), bits.end(), m);
  }
  SceneOut out;
  out.frames = s.F;
  for (uint32_t f = 0; f < s.F; ++f) {
    bool ok;
    const Quant q = quantFor(o, s, f, bits[f], &ok);
    size_t bytes = 0;
    if (o.cli) {
      const std::string base = "/tmp/draco_study_cli";
      {
        std::FILE* fp = std::fopen((base + ".obj").c_str(), "w");
        for (uint32_t v = 0; v < s.V; ++v)
          std::fprintf(fp, "v %.9g %.9g %.9g\n", s.frame(f)[3 * v], s.frame(f)[3 * v + 1], s.frame(f)[3 * v + 2]);
        for (size_t i = 0; i + 2 < s.tris.size(); i += 3)
          std::fprintf(fp, "f %u %u %u\n", s.tris[i] + 1, s.tris[i + 1] + 1, s.tris[i + 2] + 1);
        std::fclose(fp);
      }
      const std::string cmd = "draco_encoder -i " + base + ".obj -o " + base + ".drc -qp " +
                              std::to_string(bits[f]) + " -cl " + std::to_string(10 - o.speed) + " > /dev/null 2>&1";
      if (std::system(cmd.c_str()) != 0) { std::fprintf(stderr, "draco_encoder failed\n"); std::exit(1); }
      std::ifstream in(base + ".drc", std::ios::binary | std::ios::ate);
      bytes = size_t(in.tellg());
    } else {
      bytes = encode(o, topo, s.frame(f), false, bits[f], q).size();
    }
    out.bytes += double(bytes);
    out.bits_sum += bits[f];
  }
  return out;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> r;
  std::stringstream ss(s);
  std::string t;
  while (std::getline(ss, t, ',')) r.push_back(t);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  std::vector<std::string> dirs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto val = [&]() -> std::string {
      if (i + 1 >= argc) { std::fprintf(stderr, "%s needs a value\n", a.c_str()); std::exit(2); }
      return argv[++i];
    };
    if (a == "--bounds") { o.bounds.clear(); for (auto& t : split(val())) o.bounds.push_back(std::stod(t)); }
    else if (a == "--crit") o.crit = val();
    else if (a == "--ref") o.ref = val();
    else if (a == "--scope") o.scope = val();
    else if (a == "--pick") o.pick = val();
    else if (a == "--speed") o.speed = std::stoi(val());
    else if (a == "--method") o.method = val();
    else if (a == "--pred") o.pred = val();
    else if (a == "--mesh") o.mesh = val();
    else if (a == "--quant") o.quant = val();
    else if (a == "--min-bits") o.min_bits = std::stoi(val());
    else if (a == "--grid") o.grid = std::stod(val());
    else if (a == "--cli") o.cli = true;
    else if (a == "--scenes") o.scenes = true;
    else if (!a.empty() && a[0] == '-') { std::fprintf(stderr, "unknown option %s\n", a.c_str()); return 2; }
    else dirs.push_back(a);
  }
  std::vector<Scene> scenes;
  for (const auto& d : dirs) {
    Scene s;
    if (loadScene(d, &s)) { scenes.push_back(std::move(s)); continue; }
    // a folder of scenes
    const std::string cmd = "ls -d " + d + "/*/ 2>/dev/null";
    std::FILE* p = popen(cmd.c_str(), "r");
    char buf[4096];
    while (p && std::fgets(buf, sizeof buf, p)) {
      std::string sub = buf;
      sub.erase(sub.find_last_not_of("\n/") + 1);
      Scene t;
      if (loadScene(sub, &t)) scenes.push_back(std::move(t));
    }
    if (p) pclose(p);
  }
  if (scenes.empty()) { std::fprintf(stderr, "no scenes\n"); return 1; }
  std::printf("crit=%s ref=%s scope=%s pick=%s speed=%d method=%s pred=%s mesh=%s quant=%s%s  (%zu scenes)\n",
              o.crit.c_str(), o.ref.c_str(), o.scope.c_str(), o.pick.c_str(), o.speed, o.method.c_str(),
              o.pred.c_str(), o.mesh.c_str(), o.quant.c_str(), o.cli ? " cli" : "", scenes.size());
  std::string line = "geomean bpvf:";
  for (double rel : o.bounds) {
    double logsum = 0;
    for (const Scene& s : scenes) {
      const SceneOut r = runScene(o, s, rel);
      const double bpvf = 8.0 * r.bytes / (double(s.V) * s.F);
      logsum += std::log(bpvf);
      if (o.scenes)
        std::printf("  %-18s %.0e  bits %.2f  bytes %.0f  bpvf %.3f\n", s.name.c_str(), rel, r.bits_sum / r.frames,
                    r.bytes, bpvf);
    }
    char cell[64];
    std::snprintf(cell, sizeof cell, "  %.0e %.2f", rel, std::exp(logsum / scenes.size()));
    line += cell;
    std::fflush(stdout);
  }
  std::printf("%s\n", line.c_str());
  return 0;
}
