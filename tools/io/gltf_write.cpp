#include "tools/io/gltf.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <new>
#include <sstream>

#include <meshoptimizer.h>
#include <tiny_gltf.h>

#include <nlohmann/json.hpp>

#include "format/pdeanim_format.h"
#include "tools/io/output_files.h"

namespace pdeanim::io {
namespace {

constexpr int32_t kInt16Max = 32767;  // normalized SHORT: n / 32767, -32768 unused
constexpr const char* kMeshopt = "EXT_meshopt_compression";
constexpr const char* kQuant = "KHR_mesh_quantization";
constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A, kChunkBin = 0x004E4942;

uint32_t getLE32(const uint8_t* p) { return p[0] | (p[1] << 8) | (p[2] << 16) | (static_cast<uint32_t>(p[3]) << 24); }
void putLE32(std::vector<uint8_t>* out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<uint8_t>(v >> (8 * i)));
}

size_t align4(size_t n) { return (n + 3) & ~size_t(3); }

// The two chunks of a .glb.
struct Glb {
  std::string json;
  std::vector<uint8_t> bin;
};

Status parseGlb(const uint8_t* data, size_t size, Glb* glb) {
  if (size < 20 || getLE32(data) != kGlbMagic) return Status(ErrorCode::BadMagic, "not a .glb file");
  if (getLE32(data + 4) != 2) return Status(ErrorCode::UnsupportedVersion, "glb version is not 2");
  const size_t length = std::min<size_t>(getLE32(data + 8), size);
  size_t pos = 12;
  bool have_json = false;
  while (pos + 8 <= length) {
    const size_t n = getLE32(data + pos), type = getLE32(data + pos + 4);
    pos += 8;
    if (n > length - pos) return Status(ErrorCode::Truncated, "glb chunk runs past the end of the file");
    if (type == kChunkJson && !have_json) {
      glb->json.assign(reinterpret_cast<const char*>(data + pos), n);
      have_json = true;
    } else if (type == kChunkBin && glb->bin.empty()) {
      glb->bin.assign(data + pos, data + pos + n);
    }
    pos += align4(n);
  }
  if (!have_json) return Status(ErrorCode::Corrupt, "glb has no JSON chunk");
  return Status();
}

std::vector<uint8_t> packGlb(const std::string& json, const std::vector<uint8_t>& bin) {
  std::vector<uint8_t> out;
  const size_t jn = align4(json.size()), bn = align4(bin.size());
  out.reserve(28 + jn + bn);
  putLE32(&out, kGlbMagic);
  putLE32(&out, 2);
  putLE32(&out, static_cast<uint32_t>(12 + 8 + jn + (bin.empty() ? 0 : 8 + bn)));
  putLE32(&out, static_cast<uint32_t>(jn));
  putLE32(&out, kChunkJson);
  out.insert(out.end(), json.begin(), json.end());
  out.resize(out.size() + jn - json.size(), ' ');
  if (!bin.empty()) {
    putLE32(&out, static_cast<uint32_t>(bn));
    putLE32(&out, kChunkBin);
    out.insert(out.end(), bin.begin(), bin.end());
    out.resize(out.size() + bn - bin.size(), 0);
  }
  return out;
}

// Builds a tinygltf model piece by piece: one data buffer (0), and with meshopt a
// second, empty fallback buffer (1) that the uncompressed views point into.
struct ModelBuilder {
  tinygltf::Model model;
  std::vector<uint8_t> data;   // buffer 0
  size_t fallback_bytes = 0;   // buffer 1 (meshopt only)
  bool meshopt = false;

  size_t appendData(const void* p, size_t n) {
    data.resize(align4(data.size()));
    const size_t at = data.size();
    data.insert(data.end(), static_cast<const uint8_t*>(p), static_cast<const uint8_t*>(p) + n);
    return at;
  }

  // Adds a bufferView over `raw` (count elements of `stride` bytes). With meshopt the
  // bytes are compressed with `mode` ("ATTRIBUTES", "TRIANGLES") and `filter`; `filtered`
  // is what the vertex codec sees (the filter's output), or raw if null.
  int addView(const void* raw, size_t count, size_t stride, int target, const char* mode = "ATTRIBUTES",
              const char* filter = "NONE", const void* filtered = nullptr, bool strided = true) {
    tinygltf::BufferView view;
    view.byteLength = count * stride;
    view.target = target;
    if (strided && target == TINYGLTF_TARGET_ARRAY_BUFFER) view.byteStride = stride;
    if (!meshopt) {
      view.buffer = 0;
      view.byteOffset = appendData(raw, count * stride);
    } else {
      std::vector<uint8_t> enc;
      if (std::strcmp(mode, "TRIANGLES") == 0) {
        // EXT_meshopt_compression requires header 0xe1 (index codec version 1; 0.18 writes
        // 0 unless told). The setting is process-wide; 'TOPO' method 1 sets the same.
        meshopt_encodeIndexVersion(1);
        enc.resize(meshopt_encodeIndexBufferBound(count, count));
        if (stride == 4)
          enc.resize(meshopt_encodeIndexBuffer(enc.data(), enc.size(), static_cast<const uint32_t*>(raw), count));
        else
          enc.resize(meshopt_encodeIndexBuffer(enc.data(), enc.size(), static_cast<const uint16_t*>(raw), count));
      } else {
        enc.resize(meshopt_encodeVertexBufferBound(count, stride));
        enc.resize(meshopt_encodeVertexBuffer(enc.data(), enc.size(), filtered ? filtered : raw, count, stride));
      }
      fallback_bytes = align4(fallback_bytes);
      view.buffer = 1;
      view.byteOffset = fallback_bytes;
      fallback_bytes += count * stride;
      // Carried in extras because tinygltf 2.7 does not write bufferView extensions;
      // finishGlb() moves it to extensions.EXT_meshopt_compression.
      tinygltf::Value::Object ext;
      ext["buffer"] = tinygltf::Value(0);
      ext["byteOffset"] = tinygltf::Value(static_cast<int>(appendData(enc.data(), enc.size())));
      ext["byteLength"] = tinygltf::Value(static_cast<int>(enc.size()));
      ext["byteStride"] = tinygltf::Value(static_cast<int>(stride));
      ext["count"] = tinygltf::Value(static_cast<int>(count));
      ext["mode"] = tinygltf::Value(std::string(mode));
      if (std::strcmp(filter, "NONE") != 0) ext["filter"] = tinygltf::Value(std::string(filter));
      tinygltf::Value::Object extras;
      extras[kMeshopt] = tinygltf::Value(ext);
      view.extras = tinygltf::Value(extras);
    }
    model.bufferViews.push_back(view);
    return static_cast<int>(model.bufferViews.size() - 1);
  }

  int addAccessor(int view, int component, int type, size_t count, bool normalized, std::vector<double> mn = {},
                  std::vector<double> mx = {}) {
    tinygltf::Accessor a;
    a.bufferView = view;
    a.componentType = component;
    a.type = type;
    a.count = count;
    a.normalized = normalized;
    a.minValues = std::move(mn);
    a.maxValues = std::move(mx);
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size() - 1);
  }

  // Serializes with tinygltf, then (meshopt) fixes the JSON up: the fallback buffer
  // gets its byteLength and "fallback": true, the views their extension.
  Status finishGlb(std::vector<uint8_t>* glb) {
    model.buffers.resize(1);
    model.buffers[0].data = data;
    if (meshopt) {
      model.buffers.resize(2);  // written by tinygltf as an empty data URI; replaced below
    }
    tinygltf::TinyGLTF writer;
    std::ostringstream os;
    if (!writer.WriteGltfSceneToStream(&model, os, false, true))
      return Status(ErrorCode::Internal, "tinygltf could not write the glb");
    const std::string s = os.str();
    *glb = std::vector<uint8_t>(s.begin(), s.end());
    if (!meshopt) return Status();
    Glb parts;
    PDEANIM_RETURN_IF_ERROR(parseGlb(glb->data(), glb->size(), &parts));
    nlohmann::json j = nlohmann::json::parse(parts.json);
    j["buffers"][1] = {{"byteLength", fallback_bytes}, {"extensions", {{kMeshopt, {{"fallback", true}}}}}};
    for (auto& v : j["bufferViews"]) {
      if (v.contains("extras") && v["extras"].contains(kMeshopt)) {
        v["extensions"][kMeshopt] = v["extras"][kMeshopt];
        v.erase("extras");
      }
    }
    *glb = packGlb(j.dump(), parts.bin);
    return Status();
  }
};

void frameRange(const Animation& anim, double lo[3], double hi[3]) {
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = anim.positions.empty() ? 0.0 : anim.positions[a];
  for (size_t i = 0; i < anim.positions.size(); i += 3)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], static_cast<double>(anim.positions[i + a]));
      hi[a] = std::max(hi[a], static_cast<double>(anim.positions[i + a]));
    }
}

// Unit area-weighted vertex normals of frame f (a vertex on no triangle, or whose
// triangles cancel, gets +Z so that every NORMAL is a unit vector).
void vertexNormals(const Animation& anim, uint32_t f, std::vector<float>* out) {
  const size_t V = anim.vertex_count;
  std::vector<double> acc(3 * V, 0.0);
  const float* p = anim.frame(f);
  for (size_t t = 0; t + 2 < anim.triangles.size(); t += 3) {
    const uint32_t a = anim.triangles[t], b = anim.triangles[t + 1], c = anim.triangles[t + 2];
    const double e1[3] = {p[3 * b] - double(p[3 * a]), p[3 * b + 1] - double(p[3 * a + 1]), p[3 * b + 2] - double(p[3 * a + 2])};
    const double e2[3] = {p[3 * c] - double(p[3 * a]), p[3 * c + 1] - double(p[3 * a + 1]), p[3 * c + 2] - double(p[3 * a + 2])};
    const double nx = e1[1] * e2[2] - e1[2] * e2[1], ny = e1[2] * e2[0] - e1[0] * e2[2], nz = e1[0] * e2[1] - e1[1] * e2[0];
    for (uint32_t v : {a, b, c}) {
      acc[3 * v] += nx;
      acc[3 * v + 1] += ny;
      acc[3 * v + 2] += nz;
    }
  }
  out->resize(3 * V);
  for (size_t v = 0; v < V; ++v) {
    const double len = std::sqrt(acc[3 * v] * acc[3 * v] + acc[3 * v + 1] * acc[3 * v + 1] + acc[3 * v + 2] * acc[3 * v + 2]);
    for (int a = 0; a < 3; ++a)
      (*out)[3 * v + a] = len > 0 && std::isfinite(len) ? static_cast<float>(acc[3 * v + a] / len) : (a == 2 ? 1.0f : 0.0f);
  }
}

// What float32 arithmetic in a viewer (base + weight x target, node scale and offset)
// may add to a reconstructed position: a few roundings of the largest coordinate.
double positionSlack(const Animation& anim) {
  double big = 0.0;
  for (float x : anim.positions) big = std::max(big, std::fabs(static_cast<double>(x)));
  return 8.0 * std::numeric_limits<float>::epsilon() * big;
}

// Largest distance between a frame and its reconstruction from int16 values
// round((x - offset) / step) (base) and their differences (targets), exact arithmetic.
double int16Error(const Animation& anim, const double offset[3], double step) {
  double worst = 0.0;
  for (size_t i = 0; i + 2 < anim.positions.size(); i += 3) {
    double d2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double x = anim.positions[i + a];
      const double n = std::clamp(std::round((x - offset[a]) / step), -double(kInt16Max), double(kInt16Max));
      d2 += std::pow(offset[a] + n * step - x, 2);
    }
    worst = std::max(worst, d2);
  }
  return std::sqrt(worst);
}

// The same for float32 targets (base + (frame - base), each rounded to float).
double floatError(const Animation& anim) {
  const size_t n = static_cast<size_t>(anim.vertex_count) * 3;
  double worst = 0.0;
  for (uint32_t f = 1; f < anim.frame_count; ++f) {
    const float* p = anim.frame(f);
    const float* b = anim.frame(0);
    for (size_t i = 0; i + 2 < n; i += 3) {
      double d2 = 0.0;
      for (int a = 0; a < 3; ++a) {
        const float d = p[i + a] - b[i + a];
        d2 += std::pow(static_cast<double>(b[i + a] + d) - p[i + a], 2);
      }
      worst = std::max(worst, d2);
    }
  }
  return std::sqrt(worst);
}

// The same through meshopt's EXPONENTIAL filter with `bits` mantissa bits, which the
// writer applies to the base (frame 0) and to every target.
double expError(const Animation& anim, int bits) {
  const size_t V = anim.vertex_count, n = V * 3;
  auto filtered = [&](const std::vector<float>& d) {
    std::vector<uint32_t> e(n);
    meshopt_encodeFilterExp(e.data(), V, 12, bits, d.data());
    meshopt_decodeFilterExp(e.data(), V, 12);
    std::vector<float> r(n);
    std::memcpy(r.data(), e.data(), n * sizeof(float));
    return r;
  };
  const float* b = anim.frame(0);
  const std::vector<float> base = filtered(std::vector<float>(b, b + n));
  std::vector<float> d(n);
  double worst = 0.0;
  for (uint32_t f = 0; f < anim.frame_count; ++f) {
    const float* p = anim.frame(f);
    for (size_t i = 0; i < n; ++i) d[i] = f == 0 ? 0.0f : p[i] - b[i];
    const std::vector<float> r = f == 0 ? d : filtered(d);
    for (size_t i = 0; i + 2 < n; i += 3) {
      double d2 = 0.0;
      for (int a = 0; a < 3; ++a) d2 += std::pow(static_cast<double>(base[i + a] + r[i + a]) - p[i + a], 2);
      worst = std::max(worst, d2);
    }
  }
  return std::sqrt(worst);
}

const char kBase64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string base64(const std::vector<uint8_t>& in) {
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (size_t i = 0; i < in.size(); i += 3) {
    const uint32_t n = (uint32_t(in[i]) << 16) | (i + 1 < in.size() ? uint32_t(in[i + 1]) << 8 : 0) |
                       (i + 2 < in.size() ? uint32_t(in[i + 2]) : 0);
    out.push_back(kBase64[(n >> 18) & 63]);
    out.push_back(kBase64[(n >> 12) & 63]);
    out.push_back(i + 1 < in.size() ? kBase64[(n >> 6) & 63] : '=');
    out.push_back(i + 2 < in.size() ? kBase64[n & 63] : '=');
  }
  return out;
}

}  // namespace

Status gltfTextFromGlb(const std::vector<uint8_t>& glb, std::string* gltf) {
  Glb parts;
  PDEANIM_RETURN_IF_ERROR(parseGlb(glb.data(), glb.size(), &parts));
  nlohmann::json j = nlohmann::json::parse(parts.json, nullptr, false);
  if (j.is_discarded() || !j.contains("buffers") || !j["buffers"].is_array() || j["buffers"].empty())
    return Status(ErrorCode::Internal, "glTF writer: unexpected .glb JSON");
  parts.bin.resize(j["buffers"][0].value("byteLength", size_t(0)));
  j["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(parts.bin);
  *gltf = j.dump(1) + "\n";
  return Status();
}

double gltfMinInt16Step(const Animation& anim) {
  double lo[3], hi[3];
  frameRange(anim, lo, hi);
  double half = 0.0, disp = 0.0;
  for (int a = 0; a < 3; ++a) half = std::max(half, 0.5 * (hi[a] - lo[a]));
  const size_t n = static_cast<size_t>(anim.vertex_count) * 3;
  for (uint32_t f = 1; f < anim.frame_count; ++f) {
    const float* p = anim.frame(f);
    const float* b = anim.frame(0);
    for (size_t i = 0; i < n; ++i) disp = std::max(disp, std::fabs(static_cast<double>(p[i]) - b[i]));
  }
  // +1 step of slack for the rounding of both ends of a displacement.
  return std::max({half, disp, 1e-30}) / (kInt16Max - 2);
}

Status writeGltfMorph(const Animation& anim, const std::vector<double>& times_in, const GltfMorphOptions& options,
                      std::vector<uint8_t>* glb, GltfMorphInfo* info) {
  const uint32_t V = anim.vertex_count, F = anim.frame_count;
  if (V == 0 || F == 0 || anim.triangles.empty() ||
      anim.positions.size() != static_cast<size_t>(V) * F * 3)
    return Status(ErrorCode::InvalidArgument, "glTF morph writer: needs vertices, triangles and frames");
  if (!times_in.empty() && times_in.size() != F)
    return Status(ErrorCode::InvalidArgument, "glTF morph writer: one time per frame");
  std::vector<double> times = times_in;
  if (times.empty())
    for (uint32_t f = 0; f < F; ++f) times.push_back(anim.frameTime(f));
  GltfMorphInfo local;
  if (!info) info = &local;
  *info = GltfMorphInfo();

  try {
    ModelBuilder b;
    b.meshopt = options.meshopt;
    tinygltf::Model& m = b.model;
    m.asset.version = "2.0";
    m.asset.generator = "pdeanim";
    // The positions: with a budget (options.max_error), the coarsest int16 step whose
    // reconstruction stays inside it, else float32 (with meshopt, the fewest
    // EXPONENTIAL mantissa bits that do).
    const double slack = positionSlack(anim);
    bool quant = options.positions == GltfPositions::Int16;
    double step = 0.0, offset[3] = {0, 0, 0};
    int exp_bits = std::clamp(options.exp_bits, 1, 24);
    if (quant) {
      double lo[3], hi[3];
      frameRange(anim, lo, hi);
      for (int a = 0; a < 3; ++a) offset[a] = 0.5 * (lo[a] + hi[a]);
      info->min_step = gltfMinInt16Step(anim);
      step = std::max(options.step, info->min_step);
      if (options.max_error > 0 && options.step <= 0) {
        // Rounding moves a vertex by at most sqrt(3)/2 steps.
        step = std::max(info->min_step, 2.0 * (options.max_error - slack) / std::sqrt(3.0));
        if (int16Error(anim, offset, step) + slack > options.max_error) quant = false;
      }
    }
    if (!quant && options.meshopt && options.max_error > 0) {
      exp_bits = 24;
      for (int bits = 8; bits < 24; ++bits)
        if (expError(anim, bits) + slack <= options.max_error) {
          exp_bits = bits;
          break;
        }
    }
    if (quant) {
      m.extensionsUsed.push_back(kQuant);
      m.extensionsRequired.push_back(kQuant);
    }
    if (options.meshopt) {
      m.extensionsUsed.push_back(kMeshopt);
      m.extensionsRequired.push_back(kMeshopt);
    }

    // Indices.
    const size_t nidx = anim.triangles.size();
    int idx_acc;
    if (V <= 65535) {
      std::vector<uint16_t> idx(anim.triangles.begin(), anim.triangles.end());
      const int view = b.addView(idx.data(), nidx, 2, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER, "TRIANGLES");
      idx_acc = b.addAccessor(view, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR, nidx, false);
    } else {
      const int view = b.addView(anim.triangles.data(), nidx, 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER, "TRIANGLES");
      idx_acc = b.addAccessor(view, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, nidx, false);
    }

    // Positions: base (frame 0) and one target per later frame.
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.indices = idx_acc;
    tinygltf::Node node;
    node.mesh = 0;
    const size_t n = static_cast<size_t>(V) * 3;
    if (!quant) {
      std::vector<float> buf(n);
      std::vector<uint32_t> filtered(n);
      for (uint32_t f = 0; f < F; ++f) {
        const float* p = anim.frame(f);
        const float* base = anim.frame(0);
        std::vector<double> mn(3, std::numeric_limits<double>::max()), mx(3, -std::numeric_limits<double>::max());
        for (size_t i = 0; i < n; ++i) {
          buf[i] = f == 0 ? p[i] : p[i] - base[i];
          mn[i % 3] = std::min(mn[i % 3], static_cast<double>(buf[i]));
          mx[i % 3] = std::max(mx[i % 3], static_cast<double>(buf[i]));
        }
        int view;
        if (options.meshopt) {
          // EXPONENTIAL filter: the view then holds the filter's output (what a decoder
          // reconstructs), so the bound is checked on the decoded file, not on `buf`.
          meshopt_encodeFilterExp(filtered.data(), V, 12, exp_bits, buf.data());
          view = b.addView(buf.data(), V, 12, TINYGLTF_TARGET_ARRAY_BUFFER, "ATTRIBUTES", "EXPONENTIAL",
                           filtered.data());
        } else {
          view = b.addView(buf.data(), V, 12, TINYGLTF_TARGET_ARRAY_BUFFER);
        }
        const int acc = b.addAccessor(view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, V, false, mn, mx);
        if (f == 0)
          prim.attributes["POSITION"] = acc;
        else
          prim.targets.push_back({{"POSITION", acc}});
      }
    } else {
      info->step = step;
      const double scale = step * kInt16Max;  // node scale: normalized 1.0 = kInt16Max steps
      node.translation = {offset[0], offset[1], offset[2]};
      node.scale = {scale, scale, scale};
      auto q = [&](float x, int a) {
        const double v = std::round((x - offset[a]) / step);
        return static_cast<int32_t>(std::clamp(v, -double(kInt16Max), double(kInt16Max)));
      };
      std::vector<int16_t> buf(static_cast<size_t>(V) * 4, 0);  // VEC3 + pad: byteStride 8
      std::vector<int32_t> q0(n);
      for (size_t i = 0; i < n; ++i) q0[i] = q(anim.frame(0)[i], static_cast<int>(i % 3));
      for (uint32_t f = 0; f < F; ++f) {
        const float* p = anim.frame(f);
        // min/max in the stored component type (integers, as the glTF accessor
        // schema asks for non-float components; tinygltf writes them as ints).
        std::vector<double> mn(3, kInt16Max), mx(3, -kInt16Max);
        for (uint32_t v = 0; v < V; ++v)
          for (int a = 0; a < 3; ++a) {
            const size_t i = 3 * static_cast<size_t>(v) + a;
            const int32_t d = f == 0 ? q0[i] : std::clamp(q(p[i], a) - q0[i], -kInt16Max, kInt16Max);
            buf[4 * static_cast<size_t>(v) + a] = static_cast<int16_t>(d);
            mn[a] = std::min(mn[a], double(d));
            mx[a] = std::max(mx[a], double(d));
          }
        const int view = b.addView(buf.data(), V, 8, TINYGLTF_TARGET_ARRAY_BUFFER);
        const int acc = b.addAccessor(view, TINYGLTF_COMPONENT_TYPE_SHORT, TINYGLTF_TYPE_VEC3, V, true, mn, mx);
        if (f == 0)
          prim.attributes["POSITION"] = acc;
        else
          prim.targets.push_back({{"POSITION", acc}});
      }
    }
    info->positions = quant ? GltfPositions::Int16 : GltfPositions::Float32;
    info->exp_bits = !quant && options.meshopt ? exp_bits : 0;
    info->max_error = (quant ? int16Error(anim, offset, step) : options.meshopt ? expError(anim, exp_bits) : floatError(anim)) + slack;
    if (options.normals) {
      // Area-weighted vertex normals of every frame: the base's as NORMAL, the others
      // as displacements from it in the targets (what a renderer adds up).
      // With meshopt the displacements go through the EXPONENTIAL filter (12 mantissa
      // bits: about 2e-4 of a unit normal); the base stays exact (unit length).
      std::vector<float> n0, nf, buf(n);
      std::vector<uint32_t> filtered(n);
      for (uint32_t f = 0; f < F; ++f) {
        vertexNormals(anim, f, f == 0 ? &n0 : &nf);
        for (size_t i = 0; i < n; ++i) buf[i] = f == 0 ? n0[i] : nf[i] - n0[i];
        int view;
        if (options.meshopt && f > 0) {
          meshopt_encodeFilterExp(filtered.data(), V, 12, 12, buf.data());
          view = b.addView(buf.data(), V, 12, TINYGLTF_TARGET_ARRAY_BUFFER, "ATTRIBUTES", "EXPONENTIAL", filtered.data());
        } else {
          view = b.addView(buf.data(), V, 12, TINYGLTF_TARGET_ARRAY_BUFFER);
        }
        const int acc = b.addAccessor(view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, V, false);
        if (f == 0)
          prim.attributes["NORMAL"] = acc;
        else
          prim.targets[f - 1]["NORMAL"] = acc;
      }
    }
    tinygltf::Mesh mesh;
    mesh.name = "pdeanim";
    if (!options.name.empty()) node.name = options.name;
    mesh.primitives.push_back(prim);
    mesh.weights.assign(F - 1, 0.0);
    if (F > 1 && options.target_names) {
      // mesh.extras.targetNames: the convention Blender and three.js read shape-key /
      // morph-target names from; a target is named after its output frame.
      tinygltf::Value::Array names;
      char text[32];
      for (uint32_t f = 1; f < F; ++f) {
        std::snprintf(text, sizeof text, "frame_%04u", f);
        names.emplace_back(std::string(text));
      }
      tinygltf::Value::Object extras;
      extras["targetNames"] = tinygltf::Value(names);
      mesh.extras = tinygltf::Value(extras);
    }
    m.meshes.push_back(mesh);
    m.nodes.push_back(node);
    tinygltf::Scene scene;
    scene.nodes.push_back(0);
    m.scenes.push_back(scene);
    m.defaultScene = 0;

    // The one-hot STEP weights animation (only with more than one frame).
    if (F > 1) {
      std::vector<float> t(times.begin(), times.end());
      const int tview = b.addView(t.data(), F, 4, 0, "ATTRIBUTES", "NONE", nullptr, false);
      const int tacc = b.addAccessor(tview, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, F, false,
                                     {static_cast<double>(t.front())}, {static_cast<double>(t.back())});
      std::vector<float> w(static_cast<size_t>(F) * (F - 1), 0.0f);
      for (uint32_t f = 1; f < F; ++f) w[static_cast<size_t>(f) * (F - 1) + (f - 1)] = 1.0f;
      const int wview = b.addView(w.data(), w.size(), 4, 0, "ATTRIBUTES", "NONE", nullptr, false);
      const int wacc = b.addAccessor(wview, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, w.size(), false);
      tinygltf::Animation an;
      an.name = options.name.empty() ? "frames" : options.name;
      tinygltf::AnimationSampler s;
      s.input = tacc;
      s.output = wacc;
      s.interpolation = options.linear ? "LINEAR" : "STEP";
      an.samplers.push_back(s);
      tinygltf::AnimationChannel c;
      c.sampler = 0;
      c.target_node = 0;
      c.target_path = "weights";
      an.channels.push_back(c);
      m.animations.push_back(an);
    }
    return b.finishGlb(glb);
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::LimitExceeded, "glTF morph writer: out of memory");
  }
}

Status writeGltfMorphFile(const std::string& path, const Animation& anim, const std::vector<double>& times,
                          const GltfMorphOptions& options, GltfMorphInfo* info) {
  std::vector<uint8_t> glb;
  PDEANIM_RETURN_IF_ERROR(writeGltfMorph(anim, times, options, &glb, info));
  return writeFileAtomic(path, glb.data(), glb.size());
}

Status writeGltfColoredMeshFile(const std::string& path, const float* positions, const float* colors,
                                uint32_t vertex_count, const std::vector<uint32_t>& triangles) {
  if (vertex_count == 0 || triangles.empty()) return Status(ErrorCode::InvalidArgument, "empty mesh");
  ModelBuilder b;
  tinygltf::Model& m = b.model;
  m.asset.version = "2.0";
  m.asset.generator = "pdeanim diff";
  const int iview = b.addView(triangles.data(), triangles.size(), 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  const int iacc = b.addAccessor(iview, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, triangles.size(), false);
  std::vector<double> mn(3, std::numeric_limits<double>::max()), mx(3, -std::numeric_limits<double>::max());
  for (size_t i = 0; i < 3 * static_cast<size_t>(vertex_count); ++i) {
    mn[i % 3] = std::min(mn[i % 3], static_cast<double>(positions[i]));
    mx[i % 3] = std::max(mx[i % 3], static_cast<double>(positions[i]));
  }
  const int pview = b.addView(positions, vertex_count, 12, TINYGLTF_TARGET_ARRAY_BUFFER);
  const int pacc = b.addAccessor(pview, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, vertex_count, false, mn, mx);
  const int cview = b.addView(colors, vertex_count, 12, TINYGLTF_TARGET_ARRAY_BUFFER);
  const int cacc = b.addAccessor(cview, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, vertex_count, false);
  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  prim.indices = iacc;
  prim.attributes["POSITION"] = pacc;
  prim.attributes["COLOR_0"] = cacc;
  tinygltf::Material mat;  // unlit-looking: no metal, rough, white base colour x vertex colour
  mat.pbrMetallicRoughness.metallicFactor = 0.0;
  mat.pbrMetallicRoughness.roughnessFactor = 1.0;
  mat.doubleSided = true;
  m.materials.push_back(mat);
  prim.material = 0;
  tinygltf::Mesh mesh;
  mesh.primitives.push_back(prim);
  m.meshes.push_back(mesh);
  tinygltf::Node node;
  node.mesh = 0;
  m.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  m.scenes.push_back(scene);
  m.defaultScene = 0;
  std::vector<uint8_t> glb;
  PDEANIM_RETURN_IF_ERROR(b.finishGlb(&glb));
  return writeFileAtomic(path, glb.data(), glb.size());
}

}  // namespace pdeanim::io
