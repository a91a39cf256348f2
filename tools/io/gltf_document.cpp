// The glTF document (tools/io/gltf_document.h).
#include "tools/io/gltf_document.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <new>
#include <string>
#include <vector>

#include <limits.h>
#include <stdlib.h>

#include <meshoptimizer.h>

#include <nlohmann/json.hpp>

#include "format/pdeanim_format.h"


namespace pdeanim::io::gltf_detail {

[[noreturn]] void fail(ErrorCode code, const std::string& message) { throw GltfError{Status(code, "glTF: " + message)}; }

[[noreturn]] void corrupt(const std::string& message) { fail(ErrorCode::Corrupt, message); }

[[noreturn]] void unsupported(const std::string& message) { fail(ErrorCode::BadInput, message); }

uint32_t getLE32(const uint8_t* p) { return p[0] | (p[1] << 8) | (p[2] << 16) | (static_cast<uint32_t>(p[3]) << 24); }

const json& member(const json& obj, const char* key, const std::string& what) {
  if (!obj.is_object() || !obj.contains(key)) corrupt(what + " has no \"" + key + "\"");
  return obj[key];
}

size_t uintOf(const json& v, const std::string& what) {
  if (!v.is_number_integer() && !v.is_number_unsigned()) corrupt(what + " is not a whole number");
  if (v.is_number_integer() && v.get<int64_t>() < 0) corrupt(what + " is negative");
  const uint64_t x = v.get<uint64_t>();
  if (x > (uint64_t(1) << 40)) fail(ErrorCode::LimitExceeded, what + " is too large");
  return static_cast<size_t>(x);
}

size_t uintAt(const json& obj, const char* key, const std::string& what, size_t fallback, bool required) {
  if (!obj.is_object() || !obj.contains(key)) {
    if (required) corrupt(what + " has no \"" + key + "\"");
    return fallback;
  }
  return uintOf(obj[key], what + "." + key);
}

std::string stringAt(const json& obj, const char* key, const std::string& fallback) {
  if (!obj.is_object() || !obj.contains(key) || !obj[key].is_string()) return fallback;
  return obj[key].get<std::string>();
}

const json& arrayAt(const json& root, const char* key) {
  static const json empty = json::array();
  if (!root.contains(key)) return empty;
  if (!root[key].is_array()) corrupt(std::string("\"") + key + "\" is not an array");
  return root[key];
}

const json& item(const json& root, const char* key, size_t index, const std::string& what) {
  const json& a = arrayAt(root, key);
  if (index >= a.size()) corrupt(what + " " + std::to_string(index) + " does not exist (" + key + " has " +
                                 std::to_string(a.size()) + ")");
  if (!a[index].is_object()) corrupt(what + " " + std::to_string(index) + " is not an object");
  return a[index];
}

bool hasExtension(const json& obj, const char* name) {
  return obj.is_object() && obj.contains("extensions") && obj["extensions"].is_object() &&
         obj["extensions"].contains(name);
}

bool base64Decode(const std::string& in, size_t from, std::vector<uint8_t>* out) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+' || c == '-') return 62;
    if (c == '/' || c == '_') return 63;
    return -1;
  };
  out->clear();
  out->reserve((in.size() - from) / 4 * 3);
  uint32_t acc = 0;
  int bits = 0;
  for (size_t i = from; i < in.size(); ++i) {
    const char c = in[i];
    if (c == '=') break;
    const int v = value(c);
    if (v < 0) return false;
    acc = (acc << 6) | static_cast<uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out->push_back(static_cast<uint8_t>(acc >> bits));
    }
  }
  return true;
}

std::string percentDecode(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
      out.push_back(static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16)));
      i += 2;
    } else {
      out.push_back(s[i]);
    }
  }
  return out;
}

void checkUriInsideFolder(const std::string& uri, const std::string& base_dir, const std::string& what) {
  const std::string hint = " (a buffer must be a data: URI or a file inside the .gltf's folder; "
                           "--allow-external-uris reads it anyway)";
  // RFC 3986 scheme: a letter, then letters, digits, '+', '-', '.', then ':'.
  size_t k = 0;
  if (!uri.empty() && std::isalpha(static_cast<unsigned char>(uri[0]))) {
    k = 1;
    while (k < uri.size() && (std::isalnum(static_cast<unsigned char>(uri[k])) || uri[k] == '+' || uri[k] == '-' || uri[k] == '.')) ++k;
    if (k < uri.size() && uri[k] == ':')
      unsupported(what + ": uri '" + uri + "' has the scheme '" + uri.substr(0, k) + ":', only data: is read" + hint);
  }
  const std::string path = percentDecode(uri);
  if (path.empty()) corrupt(what + ": uri is empty");
  if (path[0] == '/') unsupported(what + ": uri '" + uri + "' is an absolute path" + hint);
  if (path.find('\0') != std::string::npos) corrupt(what + ": uri '" + uri + "' holds a NUL byte");
  long depth = 0;
  for (size_t b = 0; b <= path.size();) {
    size_t e = path.find('/', b);
    if (e == std::string::npos) e = path.size();
    const std::string seg = path.substr(b, e - b);
    if (seg == "..") {
      if (--depth < 0) unsupported(what + ": uri '" + uri + "' leads out of the .gltf's folder" + hint);
    } else if (!seg.empty() && seg != ".") {
      ++depth;
    }
    b = e + 1;
  }
  // Symbolic links: the file's real path must still be inside the folder's.
  const std::string dir = base_dir.empty() ? std::string(".") : base_dir;
  char* real_dir = ::realpath(dir.c_str(), nullptr);
  char* real_file = ::realpath((dir + "/" + path).c_str(), nullptr);
  bool inside = true;
  if (real_dir && real_file) {
    const std::string d = real_dir, f = real_file;
    inside = d == "/" || (f.size() > d.size() && f.compare(0, d.size(), d) == 0 && f[d.size()] == '/');
  }
  std::free(real_dir);
  std::free(real_file);
  if (!inside) unsupported(what + ": uri '" + uri + "' is a link to a file outside the .gltf's folder" + hint);
}

int componentCount(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4") return 4;
  if (type == "MAT4") return 16;
  return 0;
}

size_t componentSize(size_t type) {
  switch (type) {
    case 5120: case 5121: return 1;
    case 5122: case 5123: return 2;
    case 5125: case 5126: return 4;
  }
  return 0;
}

double component(const uint8_t* p, size_t type, bool normalized) {
  switch (type) {
    case 5120: { const int8_t x = static_cast<int8_t>(*p); return normalized ? std::max(x / 127.0, -1.0) : x; }
    case 5121: return normalized ? *p / 255.0 : *p;
    case 5122: { int16_t x; std::memcpy(&x, p, 2); return normalized ? std::max(x / 32767.0, -1.0) : x; }
    case 5123: { uint16_t x; std::memcpy(&x, p, 2); return normalized ? x / 65535.0 : x; }
    case 5125: { uint32_t x; std::memcpy(&x, p, 4); return x; }
    default: { float x; std::memcpy(&x, p, 4); return x; }
  }
}

void readElements(const View& v, size_t offset, size_t count, size_t comps, size_t ctype, bool normalized,
                  const std::string& what, double* out) {
  const size_t elem = comps * componentSize(ctype);
  const size_t stride = v.stride ? v.stride : elem;
  if (count == 0) return;
  if (v.stride && v.stride < elem) corrupt(what + ": byteStride " + std::to_string(v.stride) + " is smaller than an element");
  if (offset > v.size || (count - 1) > (v.size - offset) / stride || (count - 1) * stride + elem > v.size - offset)
    corrupt(what + ": " + std::to_string(count) + " elements from byteOffset " + std::to_string(offset) +
            " run past the end of the bufferView (" + std::to_string(v.size) + " bytes)");
  const size_t csize = componentSize(ctype);
  for (size_t i = 0; i < count; ++i) {
    const uint8_t* p = v.data + offset + i * stride;
    for (size_t c = 0; c < comps; ++c) out[i * comps + c] = component(p + c * csize, ctype, normalized);
  }
}

std::vector<ComponentKind> allowedComponents(Use use, bool quantization) {
  const ComponentKind F{5126, false}, B{5120, false}, Bn{5120, true}, UB{5121, false}, UBn{5121, true},
      S{5122, false}, Sn{5122, true}, US{5123, false}, USn{5123, true}, UI{5125, false};
  switch (use) {
    case Use::Position:
      if (quantization) return {F, B, Bn, UB, UBn, S, Sn, US, USn};
      return {F};
    case Use::MorphPosition:
      if (quantization) return {F, B, Bn, S, Sn};
      return {F};
    case Use::Normal:
    case Use::MorphNormal:
      if (quantization) return {F, Bn, Sn};
      return {F};
    case Use::Joints: return {UB, US};
    case Use::Weights: return {F, UBn, USn};
    case Use::Indices: return {UB, US, UI};
    case Use::Rotation:
    case Use::MorphWeights: return {F, Bn, UBn, Sn, USn};
    case Use::KeyTimes:
    case Use::TranslationOrScale:
    case Use::InverseBind: return {F};
  }
  return {F};
}

const char* useName(Use use) {
  switch (use) {
    case Use::Position: return "POSITION";
    case Use::Normal: return "NORMAL";
    case Use::MorphPosition: return "morph target POSITION";
    case Use::MorphNormal: return "morph target NORMAL";
    case Use::Joints: return "JOINTS_n";
    case Use::Weights: return "WEIGHTS_n";
    case Use::Indices: return "indices";
    case Use::KeyTimes: return "animation sampler input";
    case Use::TranslationOrScale: return "translation or scale sampler output";
    case Use::Rotation: return "rotation sampler output";
    case Use::MorphWeights: return "weights sampler output";
    case Use::InverseBind: return "inverseBindMatrices";
  }
  return "";
}

std::string componentName(ComponentKind k) {
  std::string n;
  switch (k.type) {
    case 5120: n = "BYTE"; break;
    case 5121: n = "UNSIGNED_BYTE"; break;
    case 5122: n = "SHORT"; break;
    case 5123: n = "UNSIGNED_SHORT"; break;
    case 5125: n = "UNSIGNED_INT"; break;
    case 5126: n = "FLOAT"; break;
    default: n = std::to_string(k.type);
  }
  return n + (k.normalized ? " normalized" : "");
}

const json& checkAccessor(Doc& doc, size_t index, const std::string& type_wanted, Use use, const std::string& what) {
  const json& a = item(doc.j, "accessors", index, "accessor");
  const std::string type = stringAt(a, "type");
  if (componentCount(type) == 0) corrupt(what + ": type '" + type + "' is not SCALAR/VEC2/VEC3/VEC4/MAT4");
  if (type != type_wanted) corrupt(what + " is " + type + ", expected " + type_wanted + " for " + useName(use));
  const size_t ctype = uintAt(a, "componentType", what, 0, true);
  if (componentSize(ctype) == 0) corrupt(what + ": componentType " + std::to_string(ctype) + " is not a glTF component type");
  if (a.contains("normalized") && !a["normalized"].is_boolean()) corrupt(what + ".normalized is not a boolean");
  const bool normalized = a.contains("normalized") && a["normalized"].get<bool>();
  if (normalized && (ctype == 5126 || ctype == 5125))
    corrupt(what + ": normalized is true for componentType " + componentName({ctype, false}) + " (glTF 2.0 §5.1)");
  const std::vector<ComponentKind> allowed = allowedComponents(use, doc.quantization);
  for (const ComponentKind& k : allowed)
    if (k.type == ctype && k.normalized == normalized) return a;
  std::string list;
  for (const ComponentKind& k : allowed) list += (list.empty() ? "" : ", ") + componentName(k);
  const std::string allows = allowed.size() == 1 ? ", where FLOAT (5126) is expected" : "; glTF allows " + list;
  corrupt(what + ": componentType " + std::to_string(ctype) + " (" + componentName({ctype, normalized}) +
          ") is not allowed for " + useName(use) + allows +
          (doc.quantization ? " (with KHR_mesh_quantization)" : "") +
          (!doc.quantization && allowedComponents(use, true).size() > allowed.size()
               ? " (more with KHR_mesh_quantization, which the file does not use)"
               : ""));
}

Values readAccessor(Doc& doc, size_t index, const std::string& type_wanted, Use use, const std::string& context) {
  const std::string what = "accessor " + std::to_string(index) + (context.empty() ? "" : " (" + context + ")");
  const json& a = checkAccessor(doc, index, type_wanted, use, what);
  Values out;
  out.count = uintAt(a, "count", what, 0, true);
  out.comps = componentCount(type_wanted);
  const size_t ctype = uintAt(a, "componentType", what, 0, true);
  const bool normalized = a.contains("normalized") && a["normalized"].get<bool>();
  if (out.count == 0) corrupt(what + " has count 0");
  if (out.count > kMaxElements || out.count * out.comps > kMaxElements)
    fail(ErrorCode::LimitExceeded, what + ": count " + std::to_string(out.count) + " is too large");
  if (a.contains("bufferView")) {
    // The view's bytes bound the count before anything is allocated.
    const View v = doc.view(uintOf(a["bufferView"], what + ".bufferView"));
    const size_t offset = uintAt(a, "byteOffset", what, 0);
    const size_t elem = out.comps * componentSize(ctype), stride = v.stride ? v.stride : elem;
    if (offset > v.size || out.count - 1 > (v.size - offset) / stride)
      corrupt(what + ": " + std::to_string(out.count) + " elements from byteOffset " + std::to_string(offset) +
              " run past the end of the bufferView (" + std::to_string(v.size) + " bytes)");
    out.v.assign(out.count * out.comps, 0.0);
    readElements(v, offset, out.count, out.comps, ctype, normalized, what, out.v.data());
  } else {
    out.v.assign(out.count * out.comps, 0.0);
  }
  if (a.contains("sparse")) {
    const json& s = a["sparse"];
    const std::string sw = what + ".sparse";
    const size_t n = uintAt(s, "count", sw, 0, true);
    if (n == 0 || n > out.count) corrupt(sw + ": count " + std::to_string(n) + " is not from 1 to the accessor's count");
    const json& si = member(s, "indices", sw);
    const json& sv = member(s, "values", sw);
    const size_t itype = uintAt(si, "componentType", sw + ".indices", 0, true);
    if (itype != 5121 && itype != 5123 && itype != 5125) corrupt(sw + ".indices: componentType is not unsigned");
    std::vector<double> idx(n), val(n * out.comps);
    View iv = doc.view(uintAt(si, "bufferView", sw + ".indices", 0, true));
    iv.stride = 0;  // sparse data is tightly packed
    readElements(iv, uintAt(si, "byteOffset", sw, 0), n, 1, itype, false, sw + ".indices", idx.data());
    View vv = doc.view(uintAt(sv, "bufferView", sw + ".values", 0, true));
    vv.stride = 0;
    readElements(vv, uintAt(sv, "byteOffset", sw, 0), n, out.comps, ctype, normalized, sw + ".values", val.data());
    for (size_t k = 0; k < n; ++k) {
      if (idx[k] >= out.count) corrupt(sw + ": index " + std::to_string(static_cast<uint64_t>(idx[k])) + " is out of range");
      const size_t at = static_cast<size_t>(idx[k]);
      for (size_t c = 0; c < out.comps; ++c) out.v[at * out.comps + c] = val[k * out.comps + c];
    }
  }
  for (double x : out.v)
    if (!std::isfinite(x)) corrupt(what + " holds a value that is not finite");
  return out;
}

Mat4 identity() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }

Mat4 mul(const Mat4& a, const Mat4& b) {
  Mat4 r{};
  for (int c = 0; c < 4; ++c)
    for (int rr = 0; rr < 4; ++rr) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[k * 4 + rr] * b[c * 4 + k];
      r[c * 4 + rr] = s;
    }
  return r;
}

std::vector<double> numbers(const json& node, const char* key, size_t n, const std::string& what) {
  if (!node.contains(key)) return {};
  const json& a = node[key];
  if (!a.is_array() || a.size() != n) corrupt(what + "." + key + " is not " + std::to_string(n) + " numbers");
  std::vector<double> out;
  for (const json& x : a) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) corrupt(what + "." + key + " is not " + std::to_string(n) + " numbers");
    out.push_back(x.get<double>());
  }
  return out;
}

Mat4 trsMatrix(const Trs& trs) {
  const double x = trs.r[0], y = trs.r[1], z = trs.r[2], w = trs.r[3];
  const double R[9] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w),   // column 0
                       2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w),   // column 1
                       2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)};  // column 2
  Mat4 r = identity();
  for (int c = 0; c < 3; ++c)
    for (int rr = 0; rr < 3; ++rr) r[c * 4 + rr] = R[c * 3 + rr] * trs.s[c];
  for (int rr = 0; rr < 3; ++rr) r[12 + rr] = trs.t[rr];
  return r;
}

Mat4 localMatrix(const json& node, const std::string& what, Trs* trs, bool* has_matrix) {
  const std::vector<double> m = numbers(node, "matrix", 16, what);
  *has_matrix = !m.empty();
  if (*has_matrix) {
    Mat4 r;
    std::copy(m.begin(), m.end(), r.begin());
    return r;
  }
  const std::vector<double> t = numbers(node, "translation", 3, what), q = numbers(node, "rotation", 4, what),
                            s = numbers(node, "scale", 3, what);
  if (!t.empty()) trs->t = t;
  if (!q.empty()) trs->r = q;
  if (!s.empty()) trs->s = s;
  return trsMatrix(*trs);
}

std::string nodeName(const json& nodes, size_t i) {
  const std::string n = stringAt(nodes[i], "name");
  return "node " + std::to_string(i) + (n.empty() ? "" : " '" + n + "'");
}

Sampler readSampler(Doc& doc, const json& animation, size_t index, size_t width, bool rotation, const std::string& type,
                    const std::string& aw) {
  const json& samplers = arrayAt(animation, "samplers");
  if (index >= samplers.size() || !samplers[index].is_object())
    corrupt(aw + ": sampler " + std::to_string(index) + " does not exist");
  const json& s = samplers[index];
  Sampler sampler;
  sampler.width = width;
  sampler.rotation = rotation;
  sampler.interpolation = stringAt(s, "interpolation", "LINEAR");
  const Use use = rotation ? Use::Rotation : type == "SCALAR" ? Use::MorphWeights : Use::TranslationOrScale;
  if (sampler.interpolation != "STEP" && sampler.interpolation != "LINEAR" && sampler.interpolation != "CUBICSPLINE")
    corrupt(aw + ": interpolation '" + sampler.interpolation + "' is not STEP, LINEAR or CUBICSPLINE");
  const Values in = readAccessor(doc, uintAt(s, "input", aw + " sampler", 0, true), "SCALAR", Use::KeyTimes, aw + " sampler input");
  const Values out = readAccessor(doc, uintAt(s, "output", aw + " sampler", 0, true), type, use, aw + " sampler output");
  sampler.keys = in.v;
  for (size_t k = 1; k < sampler.keys.size(); ++k)
    if (!(sampler.keys[k] > sampler.keys[k - 1])) corrupt(aw + ": the key times are not increasing");
  const size_t per_key = (sampler.interpolation == "CUBICSPLINE" ? 3 : 1) * width;
  if (out.v.size() != in.count * per_key)
    corrupt(aw + ": the sampler output has " + std::to_string(out.v.size()) + " values, expected " +
            std::to_string(in.count) + " keys x " + std::to_string(per_key));
  sampler.values = out.v;
  return sampler;
}

void parseContainer(const uint8_t* data, size_t size, Doc* doc) {
  std::string text;
  if (size >= 4 && getLE32(data) == kGlbMagic) {
    if (size < 20) fail(ErrorCode::Truncated, "the .glb ends inside its header");
    if (getLE32(data + 4) != 2) fail(ErrorCode::UnsupportedVersion, ".glb container version is not 2");
    const size_t length = getLE32(data + 8);
    if (length > size) fail(ErrorCode::Truncated, "the .glb is " + std::to_string(size) + " bytes, its header says " + std::to_string(length));
    size_t pos = 12;
    bool have_json = false;
    while (pos + 8 <= length) {
      const size_t n = getLE32(data + pos), type = getLE32(data + pos + 4);
      pos += 8;
      if (n > length - pos) fail(ErrorCode::Truncated, "a .glb chunk runs past the end of the file");
      if (type == kChunkJson && !have_json) {
        text.assign(reinterpret_cast<const char*>(data + pos), n);
        have_json = true;
      } else if (type == kChunkBin && !doc->bin) {
        doc->bin = data + pos;
        doc->bin_size = n;
      }
      pos += n;
    }
    if (!have_json) fail(ErrorCode::Truncated, "the .glb has no JSON chunk");
    doc->glb = true;
  } else {
    size_t i = 0;
    while (i < size && std::isspace(data[i])) ++i;
    if (i == size || data[i] != '{') fail(ErrorCode::BadMagic, "neither a .glb (magic 'glTF') nor .gltf JSON");
    text.assign(reinterpret_cast<const char*>(data), size);
  }
  doc->j = json::parse(text, nullptr, false);
  if (doc->j.is_discarded() || !doc->j.is_object()) corrupt("the JSON does not parse (truncated or damaged file?)");
  const json& asset = member(doc->j, "asset", "the file");
  if (stringAt(asset, "version").rfind("2.", 0) != 0) fail(ErrorCode::UnsupportedVersion, "asset.version is not 2.x");
  for (const char* key : {"extensionsUsed", "extensionsRequired"})
    for (const json& e : arrayAt(doc->j, key))
      if (e.is_string() && e.get<std::string>() == "KHR_mesh_quantization") doc->quantization = true;
  for (const json& e : arrayAt(doc->j, "extensionsRequired")) {
    const std::string name = e.is_string() ? e.get<std::string>() : std::string();
    if (name == "KHR_draco_mesh_compression" || name == "KHR_meshopt_compression" || name == "EXT_mesh_gpu_instancing")
      unsupported("extension " + name + " is required and not supported");
  }
}

}  // namespace pdeanim::io::gltf_detail
