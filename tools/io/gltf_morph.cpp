#include "tools/io/gltf_morph.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <sstream>

#include <meshoptimizer.h>
#include <tiny_gltf.h>

#include <nlohmann/json.hpp>

#include "format/pdeanim_format.h"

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

}  // namespace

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
    const bool quant = options.positions == GltfPositions::Int16;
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
          meshopt_encodeFilterExp(filtered.data(), V, 12, std::clamp(options.exp_bits, 1, 24), buf.data());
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
      double lo[3], hi[3];
      frameRange(anim, lo, hi);
      double offset[3];
      for (int a = 0; a < 3; ++a) offset[a] = 0.5 * (lo[a] + hi[a]);
      info->min_step = gltfMinInt16Step(anim);
      const double step = std::max(options.step, info->min_step);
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
    tinygltf::Mesh mesh;
    mesh.name = "pdeanim";
    mesh.primitives.push_back(prim);
    mesh.weights.assign(F - 1, 0.0);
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
      an.name = "frames";
      tinygltf::AnimationSampler s;
      s.input = tacc;
      s.output = wacc;
      s.interpolation = "STEP";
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

namespace {

// Replaces every EXT_meshopt_compression view by its decoded bytes in one new BIN
// chunk (buffer 0), drops the fallback buffer: the result is a plain .glb.
Status decodeMeshopt(Glb* glb) {
  nlohmann::json j = nlohmann::json::parse(glb->json, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return Status(ErrorCode::Corrupt, "glb JSON does not parse");
  if (!j.contains("bufferViews") || !j["bufferViews"].is_array() || !j.contains("buffers") ||
      !j["buffers"].is_array() || j["buffers"].size() > 2)
    return Status(ErrorCode::Corrupt, "glb: unexpected buffers");
  std::vector<uint8_t> out;
  auto append = [&out](size_t n) {
    out.resize(align4(out.size()));
    const size_t at = out.size();
    out.resize(at + n);
    return at;
  };
  try {
    for (auto& v : j["bufferViews"]) {
      const size_t len = v.value("byteLength", size_t(0)), off = v.value("byteOffset", size_t(0));
      const int buffer = v.value("buffer", -1);
      if (v.contains("extensions") && v["extensions"].contains(kMeshopt)) {
        const auto& e = v["extensions"][kMeshopt];
        const size_t eoff = e.value("byteOffset", size_t(0)), elen = e.value("byteLength", size_t(0));
        const size_t stride = e.value("byteStride", size_t(0)), count = e.value("count", size_t(0));
        const std::string mode = e.value("mode", std::string()), filter = e.value("filter", std::string("NONE"));
        if (e.value("buffer", -1) != 0 || eoff > glb->bin.size() || elen > glb->bin.size() - eoff)
          return Status(ErrorCode::Corrupt, "meshopt view outside the BIN chunk");
        if (stride == 0 || stride > 256 || count > (size_t(1) << 28) || count * stride != len)
          return Status(ErrorCode::Corrupt, "meshopt view: bad count/stride");
        const size_t at = append(len);
        const uint8_t* src = glb->bin.data() + eoff;
        int rc = -1;
        if (mode == "ATTRIBUTES") {
          rc = meshopt_decodeVertexBuffer(out.data() + at, count, stride, src, elen);
          if (rc == 0 && filter == "EXPONENTIAL") meshopt_decodeFilterExp(out.data() + at, count, stride);
          else if (rc == 0 && filter != "NONE") return Status(ErrorCode::Corrupt, "meshopt filter not supported: " + filter);
        } else if (mode == "TRIANGLES") {
          if (stride != 2 && stride != 4) return Status(ErrorCode::Corrupt, "meshopt index stride");
          rc = meshopt_decodeIndexBuffer(out.data() + at, count, stride, src, elen);
        } else {
          return Status(ErrorCode::Corrupt, "meshopt mode not supported: " + mode);
        }
        if (rc != 0) return Status(ErrorCode::Corrupt, "meshopt decode failed");
        v["buffer"] = 0;
        v["byteOffset"] = at;
        v.erase("extensions");
      } else {
        if (buffer != 0 || off > glb->bin.size() || len > glb->bin.size() - off)
          return Status(ErrorCode::Corrupt, "glb view outside the BIN chunk");
        const size_t at = append(len);
        std::memcpy(out.data() + at, glb->bin.data() + off, len);
        v["byteOffset"] = at;
      }
    }
  } catch (const nlohmann::json::exception& e) {
    return Status(ErrorCode::Corrupt, std::string("glb JSON: ") + e.what());
  }
  j["buffers"] = nlohmann::json::array({{{"byteLength", out.size()}}});
  for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
    if (!j.contains(key) || !j[key].is_array()) continue;
    nlohmann::json keep = nlohmann::json::array();
    for (const auto& x : j[key])
      if (x != kMeshopt) keep.push_back(x);
    j[key] = keep;
  }
  glb->json = j.dump();
  glb->bin = std::move(out);
  return Status();
}

// Reads accessor `index` as `comps` doubles per element (float or normalized short).
Status readAccessor(const tinygltf::Model& m, int index, int comps, std::vector<float>* out, size_t* count) {
  if (index < 0 || index >= static_cast<int>(m.accessors.size())) return Status(ErrorCode::Corrupt, "glb: bad accessor");
  const tinygltf::Accessor& a = m.accessors[index];
  const int ncomp = a.type == TINYGLTF_TYPE_SCALAR ? 1 : a.type == TINYGLTF_TYPE_VEC3 ? 3 : 0;
  if (ncomp != comps || a.sparse.isSparse) return Status(ErrorCode::Corrupt, "glb: unexpected accessor type");
  if (a.bufferView < 0 || a.bufferView >= static_cast<int>(m.bufferViews.size()))
    return Status(ErrorCode::Corrupt, "glb: bad bufferView");
  const tinygltf::BufferView& v = m.bufferViews[a.bufferView];
  if (v.buffer < 0 || v.buffer >= static_cast<int>(m.buffers.size())) return Status(ErrorCode::Corrupt, "glb: bad buffer");
  const std::vector<unsigned char>& data = m.buffers[v.buffer].data;
  const size_t csize = a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ? 4
                       : a.componentType == TINYGLTF_COMPONENT_TYPE_SHORT ? 2 : 0;
  if (csize == 0 || (csize == 2 && !a.normalized)) return Status(ErrorCode::Corrupt, "glb: unexpected component type");
  const size_t stride = v.byteStride ? v.byteStride : csize * comps;
  const size_t start = v.byteOffset + a.byteOffset;
  if (a.count > 0 && (start > data.size() || v.byteLength > data.size() - v.byteOffset ||
                      a.byteOffset + (a.count - 1) * stride + csize * comps > v.byteLength))
    return Status(ErrorCode::Corrupt, "glb: accessor outside its buffer");
  out->resize(a.count * comps);
  for (size_t i = 0; i < a.count; ++i) {
    const unsigned char* p = data.data() + start + i * stride;
    for (int c = 0; c < comps; ++c) {
      if (csize == 4) {
        float x;
        std::memcpy(&x, p + 4 * c, 4);
        (*out)[i * comps + c] = x;
      } else {
        int16_t x;
        std::memcpy(&x, p + 2 * c, 2);
        (*out)[i * comps + c] = std::max(x / 32767.0f, -1.0f);
      }
    }
  }
  *count = a.count;
  return Status();
}

}  // namespace

Status readGltfMorph(const uint8_t* data, size_t size, Animation* anim, std::vector<double>* times) {
  try {
    Glb glb;
    PDEANIM_RETURN_IF_ERROR(parseGlb(data, size, &glb));
    std::vector<uint8_t> plain;
    if (glb.json.find(kMeshopt) != std::string::npos) {
      PDEANIM_RETURN_IF_ERROR(decodeMeshopt(&glb));
      plain = packGlb(glb.json, glb.bin);
      data = plain.data();
      size = plain.size();
    }
    tinygltf::TinyGLTF loader;
    tinygltf::Model m;
    std::string err, warn;
    if (size > std::numeric_limits<unsigned int>::max()) return Status(ErrorCode::LimitExceeded, "glb too large");
    if (!loader.LoadBinaryFromMemory(&m, &err, &warn, data, static_cast<unsigned int>(size)))
      return Status(ErrorCode::Corrupt, "tinygltf: " + err);
    if (m.meshes.size() != 1 || m.meshes[0].primitives.size() != 1 || m.nodes.empty())
      return Status(ErrorCode::Corrupt, "glb: expected one mesh with one primitive");
    const tinygltf::Primitive& prim = m.meshes[0].primitives[0];
    const tinygltf::Node& node = m.nodes[0];
    const auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end()) return Status(ErrorCode::Corrupt, "glb: no POSITION");
    std::vector<float> base, target;
    size_t V = 0, n = 0;
    PDEANIM_RETURN_IF_ERROR(readAccessor(m, pos->second, 3, &base, &V));
    const size_t F = prim.targets.size() + 1;
    if (V == 0 || V > (size_t(1) << 26) || F > (size_t(1) << 20) || V * F > (size_t(1) << 30))
      return Status(ErrorCode::LimitExceeded, "glb: too many vertices or frames");
    double scale[3] = {1, 1, 1}, offset[3] = {0, 0, 0};
    if (node.scale.size() == 3)
      for (int a = 0; a < 3; ++a) scale[a] = node.scale[a];
    if (node.translation.size() == 3)
      for (int a = 0; a < 3; ++a) offset[a] = node.translation[a];
    Animation out;
    out.vertex_count = static_cast<uint32_t>(V);
    out.frame_count = static_cast<uint32_t>(F);
    out.positions.resize(V * F * 3);
    for (size_t f = 0; f < F; ++f) {
      if (f > 0) {
        const auto it = prim.targets[f - 1].find("POSITION");
        if (it == prim.targets[f - 1].end()) return Status(ErrorCode::Corrupt, "glb: target without POSITION");
        PDEANIM_RETURN_IF_ERROR(readAccessor(m, it->second, 3, &target, &n));
        if (n != V) return Status(ErrorCode::Corrupt, "glb: target size differs from the base");
      }
      float* o = out.frame(static_cast<uint32_t>(f));
      for (size_t i = 0; i < 3 * V; ++i) {
        const float local = f == 0 ? base[i] : base[i] + target[i];
        o[i] = static_cast<float>(offset[i % 3] + scale[i % 3] * local);
      }
    }
    // Indices.
    if (prim.indices < 0 || prim.indices >= static_cast<int>(m.accessors.size()))
      return Status(ErrorCode::Corrupt, "glb: no indices");
    {
      const tinygltf::Accessor& a = m.accessors[prim.indices];
      if (a.bufferView < 0 || a.bufferView >= static_cast<int>(m.bufferViews.size()) || a.count % 3 != 0)
        return Status(ErrorCode::Corrupt, "glb: bad index accessor");
      const tinygltf::BufferView& v = m.bufferViews[a.bufferView];
      const size_t cs = a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT     ? 4
                        : a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2 : 0;
      if (cs == 0 || v.buffer < 0 || v.buffer >= static_cast<int>(m.buffers.size()))
        return Status(ErrorCode::Corrupt, "glb: bad index type");
      const auto& d = m.buffers[v.buffer].data;
      const size_t start = v.byteOffset + a.byteOffset;
      if (start > d.size() || a.count * cs > d.size() - start) return Status(ErrorCode::Corrupt, "glb: indices outside the buffer");
      out.triangles.resize(a.count);
      for (size_t i = 0; i < a.count; ++i) {
        uint32_t x = 0;
        if (cs == 4) std::memcpy(&x, d.data() + start + 4 * i, 4);
        else { uint16_t y; std::memcpy(&y, d.data() + start + 2 * i, 2); x = y; }
        if (x >= V) return Status(ErrorCode::Corrupt, "glb: index out of range");
        out.triangles[i] = x;
      }
    }
    // Times: the weights animation's input.
    std::vector<double> t;
    if (!m.animations.empty() && !m.animations[0].samplers.empty()) {
      std::vector<float> tf;
      PDEANIM_RETURN_IF_ERROR(readAccessor(m, m.animations[0].samplers[0].input, 1, &tf, &n));
      t.assign(tf.begin(), tf.end());
    }
    if (t.size() != F) {
      t.clear();
      for (size_t f = 0; f < F; ++f) t.push_back(f / 60.0);
    }
    out.fps = F > 1 && t[1] > t[0] ? 1.0 / (t[1] - t[0]) : 60.0;
    *anim = std::move(out);
    if (times) *times = std::move(t);
    return Status();
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::LimitExceeded, "glb: out of memory");
  }
}

Status readGltfMorphFile(const std::string& path, Animation* anim, std::vector<double>* times) {
  std::vector<uint8_t> bytes;
  PDEANIM_RETURN_IF_ERROR(readFile(path, &bytes));
  return readGltfMorph(bytes.data(), bytes.size(), anim, times);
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
