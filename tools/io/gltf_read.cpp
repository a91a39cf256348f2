// pdeanim tools — the glTF 2.0 morph-target reader (tools/io/gltf.h says what
// it reads). It parses the JSON with nlohmann::json itself rather than through
// tinygltf: EXT_meshopt_compression views, the meshopt fallback buffer without data,
// KHR_mesh_quantization's integer accessors and sparse accessors all need their own
// checks, and every error names the glTF object it is about ("accessor 7: ...").
//
// Inside this file a failure throws GltfError (a Status); readGltfAnimation catches
// it, so no exception leaves the file.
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
#include "tools/io/gltf.h"

namespace pdeanim::io {
namespace {

using nlohmann::json;

constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A, kChunkBin = 0x004E4942;
constexpr const char* kMeshopt = "EXT_meshopt_compression";
// Limits on untrusted counts, checked before anything is allocated.
constexpr size_t kMaxElements = size_t(1) << 26;     // per accessor
constexpr size_t kMaxVertices = size_t(1) << 26;     // merged mesh
constexpr size_t kMaxFrames = size_t(1) << 20;
constexpr size_t kMaxFloats = size_t(1) << 28;       // vertices x frames x 3 (1 GiB of float32)
constexpr size_t kMaxBuffer = size_t(1) << 32;       // one buffer
constexpr size_t kMaxDecoded = size_t(1) << 30;      // all meshopt views together, bytes
constexpr size_t kMaxDoubles = size_t(1) << 27;      // base + morph targets, read as doubles (1 GiB)

struct GltfError {
  Status status;
};
[[noreturn]] void fail(ErrorCode code, const std::string& message) { throw GltfError{Status(code, "glTF: " + message)}; }
[[noreturn]] void corrupt(const std::string& message) { fail(ErrorCode::Corrupt, message); }
[[noreturn]] void unsupported(const std::string& message) { fail(ErrorCode::BadInput, message); }

uint32_t getLE32(const uint8_t* p) { return p[0] | (p[1] << 8) | (p[2] << 16) | (static_cast<uint32_t>(p[3]) << 24); }

// --- JSON access with type checks ---------------------------------------------------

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
size_t uintAt(const json& obj, const char* key, const std::string& what, size_t fallback, bool required = false) {
  if (!obj.is_object() || !obj.contains(key)) {
    if (required) corrupt(what + " has no \"" + key + "\"");
    return fallback;
  }
  return uintOf(obj[key], what + "." + key);
}
std::string stringAt(const json& obj, const char* key, const std::string& fallback = "") {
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

// --- base64 (data: URIs) -------------------------------------------------------------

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

// --- the document: JSON, buffers, views ----------------------------------------------

// A buffer uri other than data: must name a file inside the .gltf's folder (a
// conversion service must not be made to read other files): no scheme, no absolute
// path, no ".." above the folder, and no symbolic link leading out of it. BadInput
// naming the buffer otherwise; `encode --allow-external-uris` lifts this.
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

struct View {
  const uint8_t* data = nullptr;
  size_t size = 0;
  size_t stride = 0;  // 0 = tightly packed
};

struct Doc {
  json j;
  const uint8_t* bin = nullptr;  // the .glb's BIN chunk
  size_t bin_size = 0;
  bool glb = false;
  std::string base_dir;
  bool allow_external_uris = false;
  bool quantization = false;  // KHR_mesh_quantization in extensionsUsed or extensionsRequired
  std::map<size_t, std::vector<uint8_t>> files;     // buffers loaded from URIs
  std::vector<std::string> file_paths;              // the files those came from
  std::map<size_t, std::vector<uint8_t>> decoded;   // meshopt views, decoded
  size_t decoded_bytes = 0;                         // their total (a small file may not claim gigabytes)

  // The bytes of buffer i; fallback_ok: a meshopt fallback buffer (no data) gives
  // an empty result instead of an error.
  std::pair<const uint8_t*, size_t> buffer(size_t i) {
    const std::string what = "buffer " + std::to_string(i);
    const json& b = item(j, "buffers", i, "buffer");
    const size_t length = uintAt(b, "byteLength", what, 0, true);
    if (length > kMaxBuffer) fail(ErrorCode::LimitExceeded, what + " is larger than 4 GiB");
    if (!b.contains("uri")) {
      if (hasExtension(b, kMeshopt)) corrupt(what + " is the EXT_meshopt_compression fallback (no data), but a view "
                                                    "without the extension reads it");
      if (!glb || i != 0) corrupt(what + " has no uri (only buffer 0 of a .glb may use the BIN chunk)");
      if (!bin) fail(ErrorCode::Truncated, "buffer 0 has no data: the .glb has no BIN chunk");
      if (bin_size < length)
        fail(ErrorCode::Truncated, "the BIN chunk has " + std::to_string(bin_size) + " bytes, buffer 0 says " +
                                       std::to_string(length));
      return {bin, length};
    }
    auto it = files.find(i);
    if (it == files.end()) {
      if (!b["uri"].is_string()) corrupt(what + ".uri is not a string");
      const std::string uri = b["uri"].get<std::string>();
      std::vector<uint8_t> bytes;
      if (uri.rfind("data:", 0) == 0) {
        const size_t comma = uri.find(',');
        if (comma == std::string::npos || uri.rfind(";base64", comma) == std::string::npos ||
            !base64Decode(uri, comma + 1, &bytes))
          corrupt(what + ": the data URI is not base64");
      } else {
        if (!allow_external_uris) checkUriInsideFolder(uri, base_dir, what);
        else if (uri.find("://") != std::string::npos) unsupported(what + ": remote uri '" + uri + "' is not read");
        const std::string name = percentDecode(uri);
        const std::string path = (base_dir.empty() || name[0] == '/' ? std::string() : base_dir + "/") + name;
        const Status st = readFile(path, &bytes);
        if (!st.ok()) fail(ErrorCode::Io, what + ": cannot read '" + uri + "' (" + st.message() + ")");
        file_paths.push_back(path);
      }
      it = files.emplace(i, std::move(bytes)).first;
    }
    if (it->second.size() < length)
      fail(ErrorCode::Truncated, what + " has " + std::to_string(it->second.size()) + " bytes, byteLength says " +
                                     std::to_string(length));
    return {it->second.data(), length};
  }

  View view(size_t i) {
    const std::string what = "bufferView " + std::to_string(i);
    const json& v = item(j, "bufferViews", i, "bufferView");
    const size_t length = uintAt(v, "byteLength", what, 0, true);
    const size_t offset = uintAt(v, "byteOffset", what, 0);
    View out;
    out.stride = uintAt(v, "byteStride", what, 0);
    if (out.stride != 0 && (out.stride < 4 || out.stride > 252 || out.stride % 4 != 0))
      corrupt(what + ": byteStride " + std::to_string(out.stride) + " is not a multiple of 4 from 4 to 252");
    if (hasExtension(v, kMeshopt)) {
      auto it = decoded.find(i);
      if (it == decoded.end()) it = decoded.emplace(i, decodeMeshopt(v["extensions"][kMeshopt], length, what)).first;
      out.data = it->second.data();
      out.size = it->second.size();
      return out;
    }
    const auto [data, size] = buffer(uintAt(v, "buffer", what, 0, true));
    if (offset > size || length > size - offset)
      fail(ErrorCode::Truncated, what + " (offset " + std::to_string(offset) + ", " + std::to_string(length) +
                                     " bytes) runs past the end of its buffer (" + std::to_string(size) + " bytes)");
    out.data = data + offset;
    out.size = length;
    return out;
  }

  std::vector<uint8_t> decodeMeshopt(const json& e, size_t length, const std::string& what) {
    const std::string w = what + " (EXT_meshopt_compression)";
    const size_t count = uintAt(e, "count", w, 0, true), stride = uintAt(e, "byteStride", w, 0, true);
    const size_t offset = uintAt(e, "byteOffset", w, 0), size = uintAt(e, "byteLength", w, 0, true);
    const std::string mode = stringAt(e, "mode"), filter = stringAt(e, "filter", "NONE");
    if (count > kMaxElements) fail(ErrorCode::LimitExceeded, w + ": count is too large");
    if (stride == 0 || stride > 256 || count * stride > length)
      corrupt(w + ": count x byteStride does not fit the view's byteLength");
    const auto [data, bsize] = buffer(uintAt(e, "buffer", w, 0, true));
    if (offset > bsize || size > bsize - offset) fail(ErrorCode::Truncated, w + ": the compressed data runs past its buffer");
    if (length > kMaxDecoded - decoded_bytes)
      fail(ErrorCode::LimitExceeded, w + ": the decoded views would exceed 1 GiB");
    decoded_bytes += length;
    std::vector<uint8_t> out(length, 0);
    const uint8_t* src = data + offset;
    int rc = -1;
    if (mode == "ATTRIBUTES") {
      if (stride % 4 != 0) corrupt(w + ": ATTRIBUTES byteStride must be a multiple of 4");
      rc = meshopt_decodeVertexBuffer(out.data(), count, stride, src, size);
      if (rc == 0) {
        if (filter == "OCTAHEDRAL") {
          if (stride != 4 && stride != 8) corrupt(w + ": OCTAHEDRAL needs byteStride 4 or 8");
          meshopt_decodeFilterOct(out.data(), count, stride);
        } else if (filter == "QUATERNION") {
          if (stride != 8) corrupt(w + ": QUATERNION needs byteStride 8");
          meshopt_decodeFilterQuat(out.data(), count, stride);
        } else if (filter == "EXPONENTIAL") {
          meshopt_decodeFilterExp(out.data(), count, stride);
        } else if (filter != "NONE") {
          unsupported(w + ": filter '" + filter + "' is not supported");
        }
      }
    } else if (mode == "TRIANGLES" || mode == "INDICES") {
      if (stride != 2 && stride != 4) corrupt(w + ": " + mode + " byteStride must be 2 or 4");
      if (mode == "TRIANGLES") {
        if (count % 3 != 0) corrupt(w + ": TRIANGLES count is not a multiple of 3");
        rc = meshopt_decodeIndexBuffer(out.data(), count, stride, src, size);
      } else {
        rc = meshopt_decodeIndexSequence(out.data(), count, stride, src, size);
      }
    } else {
      unsupported(w + ": mode '" + mode + "' is not supported");
    }
    if (rc != 0) corrupt(w + ": the compressed data does not decode (meshoptimizer error " + std::to_string(rc) + ")");
    return out;
  }
};

// --- accessors ------------------------------------------------------------------------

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

// Reads elements [count x comps] of `bytes` with `stride` (0 = packed) into out.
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

struct Values {
  size_t count = 0, comps = 0;
  std::vector<double> v;  // count x comps
};

// What an accessor is read as: each use allows its own component types (glTF 2.0
// §3.7.2.1 mesh attributes and indices, §3.7.2.2 morph targets, §3.11 animation
// samplers, §3.10 inverseBindMatrices; KHR_mesh_quantization's tables widen the mesh
// and morph target attributes when the file uses the extension).
enum class Use { Position, Normal, MorphPosition, MorphNormal, Joints, Weights, Indices, KeyTimes,
                 TranslationOrScale, Rotation, MorphWeights, InverseBind };

struct ComponentKind {
  size_t type;
  bool normalized;
};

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

// Checks accessor `index`'s type and componentType for `use` (without reading its data);
// returns the accessor. Corrupt naming the accessor and what its use allows.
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

// Accessor `index` as doubles, checked for its use (checkAccessor).
Values readAccessor(Doc& doc, size_t index, const std::string& type_wanted, Use use, const std::string& context = "") {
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

// --- nodes ----------------------------------------------------------------------------

using Mat4 = std::array<double, 16>;  // column-major, as glTF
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
struct Trs {
  std::vector<double> t{0, 0, 0}, r{0, 0, 0, 1}, s{1, 1, 1};
};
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
// A node's static transform: its matrix (*has_matrix), or its TRS.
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

// --- animation samplers -----------------------------------------------------------------

struct Sampler {
  std::vector<double> keys;    // seconds, increasing
  std::vector<double> values;  // keys x (1 or 3) x width
  std::string interpolation;
  size_t width = 0;            // values per key: targets (weights), 3 or 4 (rotation)
  bool rotation = false;       // LINEAR = slerp, results normalized

  // The value at time t into w[width].
  void sample(double t, double* w) const {
    const size_t n = keys.size(), T = width;
    const bool cubic = interpolation == "CUBICSPLINE";
    auto value = [&](size_t k, size_t i) { return cubic ? values[(3 * k + 1) * T + i] : values[k * T + i]; };
    if (n == 1 || t <= keys.front() || t >= keys.back()) {
      const size_t k = n == 1 || t <= keys.front() ? 0 : n - 1;
      for (size_t i = 0; i < T; ++i) w[i] = value(k, i);
    } else {
      const size_t k = static_cast<size_t>(std::upper_bound(keys.begin(), keys.end(), t) - keys.begin()) - 1;
      const double dt = keys[k + 1] - keys[k], u = (t - keys[k]) / dt;
      if (interpolation == "STEP") {
        for (size_t i = 0; i < T; ++i) w[i] = value(k, i);
      } else if (!cubic && rotation) {
        // slerp on the shorter arc
        double d = 0;
        for (size_t i = 0; i < 4; ++i) d += value(k, i) * value(k + 1, i);
        const double sign = d < 0 ? -1.0 : 1.0;
        d = std::min(1.0, std::fabs(d));
        const double a = std::acos(d);
        double s0 = 1 - u, s1 = u;
        if (a > 1e-6) {
          s0 = std::sin((1 - u) * a) / std::sin(a);
          s1 = std::sin(u * a) / std::sin(a);
        }
        for (size_t i = 0; i < 4; ++i) w[i] = s0 * value(k, i) + sign * s1 * value(k + 1, i);
      } else if (!cubic) {
        for (size_t i = 0; i < T; ++i) w[i] = (1 - u) * value(k, i) + u * value(k + 1, i);
      } else {
        const double u2 = u * u, u3 = u2 * u;
        for (size_t i = 0; i < T; ++i) {
          const double p0 = value(k, i), p1 = value(k + 1, i);
          const double m0 = dt * values[(3 * k + 2) * T + i], m1 = dt * values[(3 * (k + 1)) * T + i];
          w[i] = (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * p1 + (u3 - u2) * m1;
        }
      }
    }
    if (rotation) {
      const double len = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + w[3] * w[3]);
      if (len > 0)
        for (size_t i = 0; i < 4; ++i) w[i] /= len;
    }
  }
};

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

// One node's animated TRS channels (of the animation read).
struct NodeChannels {
  int t = -1, r = -1, s = -1;  // index into the samplers read
};

void readAnimation(Doc& doc, const GltfReadOptions& options, Animation* anim, std::vector<double>* times,
                   GltfReadInfo* info) {
  const json& nodes = arrayAt(doc.j, "nodes");
  const json& meshes = arrayAt(doc.j, "meshes");
  const json& animations = arrayAt(doc.j, "animations");
  auto meshName = [&](size_t m) {
    const std::string n = stringAt(item(doc.j, "meshes", m, "mesh"), "name");
    return n.empty() ? "mesh " + std::to_string(m) : n;
  };
  auto targetCount = [&](size_t m) {
    const json& prims = member(item(doc.j, "meshes", m, "mesh"), "primitives", "mesh " + std::to_string(m));
    if (!prims.is_array() || prims.empty() || !prims[0].is_object()) corrupt("mesh " + std::to_string(m) + " has no primitives");
    return prims[0].contains("targets") && prims[0]["targets"].is_array() ? prims[0]["targets"].size() : size_t(0);
  };
  auto channelNode = [&](const json& ch) -> long {
    if (!ch.is_object() || !ch.contains("target") || !ch["target"].is_object() || !ch["target"].contains("node")) return -1;
    const size_t n = uintOf(ch["target"]["node"], "channel target.node");
    if (n >= nodes.size()) corrupt("an animation channel targets node " + std::to_string(n) + ", which does not exist");
    return static_cast<long>(n);
  };
  auto channelPath = [&](const json& ch) {
    return ch.is_object() && ch.contains("target") ? stringAt(ch["target"], "path") : std::string();
  };
  // Parents, and the chain from a node to its root.
  std::vector<long> parent(nodes.size(), -1);
  for (size_t i = 0; i < nodes.size(); ++i)
    for (const json& c : arrayAt(nodes[i], "children")) {
      const size_t ci = uintOf(c, nodeName(nodes, i) + ".children");
      if (ci >= nodes.size()) corrupt(nodeName(nodes, i) + ": child " + std::to_string(ci) + " does not exist");
      if (parent[ci] >= 0 || ci == i) corrupt("node " + std::to_string(ci) + " has two parents (or is its own)");
      parent[ci] = static_cast<long>(i);
    }
  auto chainOf = [&](size_t n) {
    std::vector<size_t> chain;
    for (long k = static_cast<long>(n); k >= 0; k = parent[k]) {
      if (chain.size() > nodes.size()) corrupt("the node hierarchy has a cycle");
      chain.push_back(static_cast<size_t>(k));
    }
    return chain;
  };
  // The nodes whose transforms matter for node n (its chain; with a skin, every joint's chain).
  auto relevantNodes = [&](size_t n) {
    std::vector<size_t> out = chainOf(n);
    if (nodes[n].contains("skin")) {
      const json& skin = item(doc.j, "skins", uintOf(nodes[n]["skin"], nodeName(nodes, n) + ".skin"), "skin");
      for (const json& jn : arrayAt(skin, "joints")) {
        const size_t j = uintOf(jn, "skin joint");
        if (j >= nodes.size()) corrupt("skin joint " + std::to_string(j) + " does not exist");
        for (size_t k : chainOf(j)) out.push_back(k);
      }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  };
  // The animations with a channel on node n's weights or on a relevant transform.
  auto animationsOf = [&](size_t n) {
    const std::vector<size_t> rel = relevantNodes(n);
    std::vector<size_t> out;
    for (size_t a = 0; a < animations.size(); ++a)
      for (const json& ch : arrayAt(animations[a], "channels")) {
        const long cn = channelNode(ch);
        if (cn < 0) continue;
        const std::string path = channelPath(ch);
        if ((path == "weights" && cn == static_cast<long>(n)) ||
            (path != "weights" && std::binary_search(rel.begin(), rel.end(), static_cast<size_t>(cn)))) {
          out.push_back(a);
          break;
        }
      }
    return out;
  };
  auto animationName = [&](size_t a) {
    const std::string n = animations[a].is_object() ? stringAt(animations[a], "name") : std::string();
    return std::to_string(a) + (n.empty() ? "" : " '" + n + "'");
  };
  auto animationList = [&](const std::vector<size_t>& list) {
    std::string s;
    for (size_t a : list) s += (s.empty() ? "" : ", ") + animationName(a);
    return s.empty() ? std::string("none") : s;
  };
  std::vector<size_t> all_animations(animations.size());
  for (size_t a = 0; a < animations.size(); ++a) all_animations[a] = a;
  // options.animation: a name, else a decimal index.
  long chosen = -1;
  if (!options.animation.empty()) {
    for (size_t a = 0; a < animations.size() && chosen < 0; ++a)
      if (animations[a].is_object() && stringAt(animations[a], "name") == options.animation) chosen = static_cast<long>(a);
    if (chosen < 0 && options.animation.find_first_not_of("0123456789") == std::string::npos && options.animation.size() < 10) {
      const long a = std::stol(options.animation);
      if (a < static_cast<long>(animations.size())) chosen = a;
    }
    if (chosen < 0)
      unsupported("no animation is named or numbered '" + options.animation + "' (animations: " + animationList(all_animations) + ")");
  }

  // Candidate nodes: they instance a mesh with morph targets, or are skinned, or move.
  std::vector<size_t> candidates;
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (!nodes[i].is_object() || !nodes[i].contains("mesh")) continue;
    const size_t m = uintOf(nodes[i]["mesh"], nodeName(nodes, i) + ".mesh");
    if (m >= meshes.size()) corrupt(nodeName(nodes, i) + ": mesh " + std::to_string(m) + " does not exist");
    if (!options.mesh_name.empty()) {
      if (meshName(m) == options.mesh_name || stringAt(nodes[i], "name") == options.mesh_name) candidates.push_back(i);
    } else if (targetCount(m) > 0 || nodes[i].contains("skin") || !animationsOf(i).empty()) {
      candidates.push_back(i);
    }
  }
  if (candidates.empty()) {
    std::string names;
    for (size_t m = 0; m < meshes.size(); ++m) names += (names.empty() ? "" : ", ") + meshName(m);
    if (!options.mesh_name.empty())
      unsupported("no mesh or node named '" + options.mesh_name + "' instances a mesh (meshes: " +
                  (names.empty() ? "none" : names) + ")");
    if (meshes.empty()) unsupported("the file has no meshes");
    unsupported("no mesh instanced by a node has morph targets, a skin or an animation (meshes: " + names +
                "): nothing to animate; a static mesh can be encoded with --mesh and a one-frame --cache");
  }
  std::vector<size_t> distinct;
  for (size_t i : candidates) {
    const size_t m = uintOf(nodes[i]["mesh"], "node.mesh");
    if (std::find(distinct.begin(), distinct.end(), m) == distinct.end()) distinct.push_back(m);
  }
  if (distinct.size() > 1) {
    std::string names;
    for (size_t m : distinct) names += (names.empty() ? "'" : ", '") + meshName(m) + "'";
    unsupported("several animated meshes (" + names + "): choose one with --mesh-name");
  }
  // The node: the first candidate the chosen animation drives (by default the first
  // candidate with an animation), else the first.
  size_t node = candidates.front();
  bool animated = false;
  for (size_t c : candidates) {
    const std::vector<size_t> as = animationsOf(c);
    if (chosen >= 0 ? std::find(as.begin(), as.end(), static_cast<size_t>(chosen)) != as.end() : !as.empty()) {
      node = c;
      animated = true;
      break;
    }
  }
  const size_t mesh = uintOf(nodes[node]["mesh"], "node.mesh");
  const size_t T = targetCount(mesh);
  if (!animated && chosen >= 0)
    unsupported("animation " + animationName(static_cast<size_t>(chosen)) + " does not drive mesh '" + meshName(mesh) +
                "' (animations that drive it: " + animationList(animationsOf(node)) + ")");
  if (!animated)
    unsupported("mesh '" + meshName(mesh) + "' is not animated: no animation drives its weights, its node or its skin (animations: " +
                animationList(all_animations) + ")");
  const bool skinned = nodes[node].contains("skin");

  // The channels of one animation that matter for the node, with whether any of them
  // changes over its keys (a constant channel only restates the node's static pose).
  struct Channel {
    size_t node;
    std::string path;
    Sampler sampler;
  };
  const std::vector<size_t> rel = relevantNodes(node);
  auto channelsOf = [&](size_t a, bool* moves) {
    const json& an = animations[a];
    const std::string aw = "animation " + animationName(a);
    std::vector<Channel> out;
    bool have_weights = false;
    *moves = false;
    for (const json& ch : arrayAt(an, "channels")) {
      const long cn = channelNode(ch);
      if (cn < 0) continue;
      const std::string path = channelPath(ch);
      const size_t si = uintAt(ch, "sampler", aw + " channel", 0, true);
      if (path == "weights") {
        if (cn != static_cast<long>(node) || have_weights) continue;
        if (T == 0) corrupt(aw + " animates the weights of a mesh without morph targets");
        out.push_back({node, path, readSampler(doc, an, si, T, false, "SCALAR", aw)});
        have_weights = true;
      } else {
        if (!std::binary_search(rel.begin(), rel.end(), static_cast<size_t>(cn))) continue;
        if (path != "translation" && path != "rotation" && path != "scale")
          unsupported(aw + ": channel path '" + path + "' is not supported");
        if (nodes[cn].contains("matrix")) corrupt(nodeName(nodes, cn) + " has a matrix and an animated " + path);
        out.push_back({static_cast<size_t>(cn), path,
                       readSampler(doc, an, si, path == "rotation" ? 4 : 3, path == "rotation",
                                   path == "rotation" ? "VEC4" : "VEC3", aw)});
      }
      const Sampler& sm = out.back().sampler;
      const bool cubic = sm.interpolation == "CUBICSPLINE";
      for (size_t k = 0; k < sm.keys.size() && !*moves; ++k)
        for (size_t i = 0; i < sm.width; ++i) {
          const double v0 = cubic ? sm.values[sm.width + i] : sm.values[i];
          const double vk = cubic ? sm.values[(3 * k + 1) * sm.width + i] : sm.values[k * sm.width + i];
          const bool tangent = cubic && (sm.values[3 * k * sm.width + i] != 0.0 || sm.values[(3 * k + 2) * sm.width + i] != 0.0);
          if (vk != v0 || (tangent && sm.keys.size() > 1)) *moves = true;
        }
    }
    return out;
  };

  // Which animations are read: the chosen one; by default every animation that drives
  // the node and changes something (exporters such as Blender's write one clip per
  // object or action, e.g. a constant node transform next to the morph weights), merged
  // when they drive distinct channels; if none changes anything, the first.
  std::vector<size_t> used;
  std::vector<Channel> channels;
  const std::vector<size_t> driving = animationsOf(node);
  if (chosen >= 0) {
    bool moves = false;
    channels = channelsOf(static_cast<size_t>(chosen), &moves);
    used.push_back(static_cast<size_t>(chosen));
  } else {
    for (size_t a : driving) {
      bool moves = false;
      std::vector<Channel> c = channelsOf(a, &moves);
      if (!moves) continue;
      for (const Channel& x : c)
        for (const Channel& y : channels)
          if (x.node == y.node && x.path == y.path)
            unsupported("animations " + animationList(used) + " and " + animationName(a) + " both move " +
                        nodeName(nodes, x.node) + " (" + x.path + "): choose one with --animation (animations that drive mesh '" +
                        meshName(mesh) + "': " + animationList(driving) + ")");
      used.push_back(a);
      for (Channel& x : c) channels.push_back(std::move(x));
    }
    if (used.empty()) {
      bool moves = false;
      channels = channelsOf(driving.front(), &moves);
      used.push_back(driving.front());
    }
  }
  std::vector<Sampler> samplers;
  int weights = -1;
  std::map<size_t, NodeChannels> moving;
  for (Channel& c : channels) {
    samplers.push_back(std::move(c.sampler));
    const int si = static_cast<int>(samplers.size() - 1);
    if (c.path == "weights") {
      weights = si;
    } else {
      NodeChannels& nc = moving[c.node];
      (c.path == "translation" ? nc.t : c.path == "rotation" ? nc.r : nc.s) = si;
    }
  }
  if (samplers.empty())
    unsupported("mesh '" + meshName(mesh) + "': animation " + animationList(used) + " has no channel that moves it");

  // Static transforms.
  std::vector<Mat4> local(nodes.size());
  std::vector<Trs> trs(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    bool has_matrix = false;
    local[i] = localMatrix(nodes[i], nodeName(nodes, i), &trs[i], &has_matrix);
  }

  // Primitives: merged.
  const json& prims = member(item(doc.j, "meshes", mesh, "mesh"), "primitives", "mesh");
  std::vector<double> base;                      // merged, 3 per vertex (local)
  std::vector<std::vector<double>> targets(T);   // merged displacements
  std::vector<uint32_t> triangles;
  std::vector<std::vector<double>> joints, jweights;  // skinned: per set of 4 influences
  for (size_t p = 0; p < prims.size(); ++p) {
    const std::string pw = "mesh '" + meshName(mesh) + "' primitive " + std::to_string(p);
    const json& prim = prims[p];
    if (!prim.is_object()) corrupt(pw + " is not an object");
    const size_t mode = uintAt(prim, "mode", pw, 4);
    if (mode != 4) {
      static const char* names[] = {"POINTS", "LINES", "LINE_LOOP", "LINE_STRIP", "TRIANGLES", "TRIANGLE_STRIP", "TRIANGLE_FAN"};
      unsupported(pw + " has mode " + std::to_string(mode) + (mode < 7 ? std::string(" (") + names[mode] + ")" : "") +
                  ": only TRIANGLES is supported");
    }
    if (hasExtension(prim, "KHR_draco_mesh_compression")) unsupported(pw + " is Draco-compressed (not supported)");
    const json& attrs = member(prim, "attributes", pw);
    if (!attrs.contains("POSITION")) corrupt(pw + " has no POSITION");
    const Values pos = readAccessor(doc, uintOf(attrs["POSITION"], pw + " POSITION"), "VEC3", Use::Position, pw + " POSITION");
    if (attrs.contains("NORMAL")) {  // not read (normals are recomputed), but a file with a wrong one is not valid glTF
      const size_t ni = uintOf(attrs["NORMAL"], pw + " NORMAL");
      checkAccessor(doc, ni, "VEC3", Use::Normal, "accessor " + std::to_string(ni) + " (" + pw + " NORMAL)");
    }
    const size_t first = base.size() / 3, V = pos.count;
    if (first + V > kMaxVertices) fail(ErrorCode::LimitExceeded, "more than 2^26 vertices");
    base.insert(base.end(), pos.v.begin(), pos.v.end());
    const size_t pt = prim.contains("targets") && prim["targets"].is_array() ? prim["targets"].size() : 0;
    if (pt != T) corrupt(pw + " has " + std::to_string(pt) + " morph targets, primitive 0 has " + std::to_string(T));
    for (size_t t = 0; t < T; ++t) {
      const json& tg = prim["targets"][t];
      if (tg.is_object() && tg.contains("NORMAL")) {
        const size_t ni = uintOf(tg["NORMAL"], pw + " target NORMAL");
        checkAccessor(doc, ni, "VEC3", Use::MorphNormal,
                      "accessor " + std::to_string(ni) + " (" + pw + " target " + std::to_string(t) + " NORMAL)");
      }
      if (tg.is_object() && tg.contains("POSITION")) {
        const Values d = readAccessor(doc, uintOf(tg["POSITION"], pw + " target"), "VEC3", Use::MorphPosition,
                                      pw + " target " + std::to_string(t) + " POSITION");
        if (d.count != V) corrupt(pw + " target " + std::to_string(t) + " has " + std::to_string(d.count) + " positions, the primitive " + std::to_string(V));
        targets[t].insert(targets[t].end(), d.v.begin(), d.v.end());
      } else {
        targets[t].resize(targets[t].size() + 3 * V, 0.0);
      }
      if ((t + 2) * (first + V) * 3 > kMaxDoubles)
        fail(ErrorCode::LimitExceeded, pw + ": " + std::to_string(T) + " morph targets x " + std::to_string(first + V) +
                                           " vertices is too large");
    }
    if (skinned) {
      for (size_t set = 0;; ++set) {
        const std::string jn = "JOINTS_" + std::to_string(set), wn = "WEIGHTS_" + std::to_string(set);
        if (!attrs.contains(jn) || !attrs.contains(wn)) {
          if (set == 0) corrupt(pw + " is skinned but has no JOINTS_0/WEIGHTS_0");
          if (p > 0 && set != joints.size()) corrupt(pw + " has another number of JOINTS_n sets than primitive 0");
          break;
        }
        const Values jv = readAccessor(doc, uintOf(attrs[jn], pw + " " + jn), "VEC4", Use::Joints, pw + " " + jn);
        const Values wv = readAccessor(doc, uintOf(attrs[wn], pw + " " + wn), "VEC4", Use::Weights, pw + " " + wn);
        if (jv.count != V || wv.count != V) corrupt(pw + ": " + jn + "/" + wn + " count differs from POSITION");
        if (p == 0) {
          joints.emplace_back();
          jweights.emplace_back();
        } else if (set >= joints.size()) {
          corrupt(pw + " has another number of JOINTS_n sets than primitive 0");
        }
        joints[set].insert(joints[set].end(), jv.v.begin(), jv.v.end());
        jweights[set].insert(jweights[set].end(), wv.v.begin(), wv.v.end());
      }
    }
    if (prim.contains("indices")) {
      const size_t ia = uintOf(prim["indices"], pw + ".indices");
      const json& acc = item(doc.j, "accessors", ia, "accessor");
      const size_t ct = uintAt(acc, "componentType", "accessor " + std::to_string(ia), 0, true);
      if (ct != 5121 && ct != 5123 && ct != 5125)
        corrupt("accessor " + std::to_string(ia) + " (indices of " + pw + "): componentType " + std::to_string(ct) + " is not unsigned");
      const Values idx = readAccessor(doc, ia, "SCALAR", Use::Indices, "indices of " + pw);
      if (idx.count % 3 != 0) corrupt(pw + ": the index count is not a multiple of 3");
      for (size_t k = 0; k < idx.count; ++k) {
        if (idx.v[k] >= V)
          corrupt(pw + ": index " + std::to_string(k) + " is " + std::to_string(static_cast<uint64_t>(idx.v[k])) +
                  ", out of range (" + std::to_string(V) + " vertices)");
        triangles.push_back(static_cast<uint32_t>(first + static_cast<size_t>(idx.v[k])));
      }
    } else {
      if (V % 3 != 0) corrupt(pw + ": no indices and a vertex count that is not a multiple of 3");
      for (size_t k = 0; k < V; ++k) triangles.push_back(static_cast<uint32_t>(first + k));
    }
  }
  const size_t V = base.size() / 3;

  // The skin: joints and inverse bind matrices (identity if absent).
  std::vector<size_t> joint_nodes;
  std::vector<Mat4> inverse_bind;
  if (skinned) {
    const size_t si = uintOf(nodes[node]["skin"], "skin");
    const json& skin = item(doc.j, "skins", si, "skin");
    for (const json& jn : arrayAt(skin, "joints")) joint_nodes.push_back(uintOf(jn, "skin joint"));
    if (joint_nodes.empty()) corrupt("skin " + std::to_string(si) + " has no joints");
    inverse_bind.assign(joint_nodes.size(), identity());
    if (skin.contains("inverseBindMatrices")) {
      const Values ibm = readAccessor(doc, uintOf(skin["inverseBindMatrices"], "skin.inverseBindMatrices"), "MAT4", Use::InverseBind,
                                      "skin " + std::to_string(si) + " inverseBindMatrices");
      if (ibm.count != joint_nodes.size()) corrupt("skin " + std::to_string(si) + ": inverseBindMatrices count differs from the joints");
      for (size_t k = 0; k < ibm.count; ++k) std::copy(ibm.v.begin() + 16 * k, ibm.v.begin() + 16 * (k + 1), inverse_bind[k].begin());
    }
    for (const auto& set : joints)
      for (double j : set)
        if (j >= joint_nodes.size()) corrupt("a JOINTS_n value (" + std::to_string(static_cast<uint64_t>(j)) + ") is not a joint of the skin");
  }

  // Key times: the union over the channels read.
  std::vector<double> keys;
  for (const Sampler& s : samplers) keys.insert(keys.end(), s.keys.begin(), s.keys.end());
  std::sort(keys.begin(), keys.end());
  {
    std::vector<double> u;
    for (double k : keys)
      if (u.empty() || k - u.back() > 1e-6 * std::max(1.0, std::fabs(k))) u.push_back(k);
    keys = std::move(u);
  }
  const size_t K = keys.size();
  double fps = options.fps;
  bool uniform = true;
  double min_dt = std::numeric_limits<double>::max();
  if (K > 1) {
    const double dt = (keys.back() - keys.front()) / (K - 1);
    for (size_t k = 0; k < K; ++k) {
      if (k > 0) min_dt = std::min(min_dt, keys[k] - keys[k - 1]);
      if (std::fabs(keys[k] - (keys.front() + k * dt)) > 1e-3 * dt + 1e-6 * std::fabs(keys[k])) uniform = false;
    }
  }
  std::vector<double> t;
  if (options.key_times || (fps <= 0 && uniform)) {
    t = keys;
    fps = K > 1 ? (K - 1) / (keys.back() - keys.front()) : 60.0;
  } else {
    if (fps <= 0) fps = std::clamp(std::round(1.0 / min_dt), 1.0, 10000.0);
    const double dur = keys.back() - keys.front();
    // + 1e-3 frame: float32 key times (t = 0.65 is stored as 0.6499999762) must not
    // lose the last frame.
    const double n = std::floor(dur * fps + 1e-3) + 1;
    if (n > kMaxFrames) fail(ErrorCode::LimitExceeded, "resampling " + std::to_string(dur) + " s at " + std::to_string(fps) + " fps gives too many frames");
    for (size_t k = 0; k < static_cast<size_t>(n); ++k) t.push_back(keys.front() + k / fps);
    if (info) info->resampled = true;
  }
  const size_t F = t.size();
  if (F > kMaxFrames || V * F * 3 > kMaxFloats)
    fail(ErrorCode::LimitExceeded, std::to_string(V) + " vertices x " + std::to_string(F) + " frames is too large");

  Animation res;
  res.vertex_count = static_cast<uint32_t>(V);
  res.frame_count = static_cast<uint32_t>(F);
  res.fps = fps;
  res.triangles = std::move(triangles);
  res.positions.resize(V * F * 3);
  std::vector<double> w(std::max<size_t>(T, 4)), pos(3 * V);
  std::vector<Mat4> world(nodes.size());
  std::vector<char> done(nodes.size());
  std::vector<Mat4> joint_matrix(joint_nodes.size());
  for (size_t f = 0; f < F; ++f) {
    // Node matrices at t[f].
    std::vector<Mat4> loc = local;
    for (const auto& [n, nc] : moving) {
      Trs x = trs[n];
      if (nc.t >= 0) samplers[nc.t].sample(t[f], x.t.data());
      if (nc.r >= 0) samplers[nc.r].sample(t[f], x.r.data());
      if (nc.s >= 0) samplers[nc.s].sample(t[f], x.s.data());
      loc[n] = trsMatrix(x);
    }
    std::fill(done.begin(), done.end(), 0);
    auto worldOf = [&](size_t n) {
      const std::vector<size_t> chain = chainOf(n);  // n ... root
      Mat4 m = identity();
      for (size_t k = chain.size(); k-- > 0;) {
        const size_t c = chain[k];
        m = done[c] ? world[c] : mul(m, loc[c]);
        world[c] = m;
        done[c] = 1;
      }
      return m;
    };
    // Morphed local positions.
    pos = base;
    if (weights >= 0) {
      samplers[weights].sample(t[f], w.data());
      for (size_t k = 0; k < T; ++k)
        if (w[k] != 0.0)
          for (size_t i = 0; i < 3 * V; ++i) pos[i] += w[k] * targets[k][i];
    }
    float* o = res.frame(static_cast<uint32_t>(f));
    auto store = [&](size_t v, const Mat4& m, double weight, double* acc) {
      const double x = pos[3 * v], y = pos[3 * v + 1], z = pos[3 * v + 2];
      for (int r = 0; r < 3; ++r) acc[r] += weight * (m[r] * x + m[4 + r] * y + m[8 + r] * z + m[12 + r]);
    };
    const Mat4 node_world = worldOf(node);
    for (size_t k = 0; k < joint_nodes.size(); ++k) joint_matrix[k] = mul(worldOf(joint_nodes[k]), inverse_bind[k]);
    for (size_t v = 0; v < V; ++v) {
      double acc[3] = {0, 0, 0};
      if (!skinned) {
        store(v, node_world, 1.0, acc);
      } else {
        // Linear blend skinning; the skinned mesh's own node transform is ignored (glTF 2.0).
        double total = 0;
        for (size_t set = 0; set < joints.size(); ++set)
          for (int c = 0; c < 4; ++c) {
            const double wt = jweights[set][4 * v + c];
            if (wt == 0.0) continue;
            store(v, joint_matrix[static_cast<size_t>(joints[set][4 * v + c])], wt, acc);
            total += wt;
          }
        if (!(total > 0)) corrupt("vertex " + std::to_string(v) + " has no skin weights");
        for (double& a : acc) a /= total;  // weights that do not sum to 1 are normalized
      }
      for (int r = 0; r < 3; ++r) {
        if (!std::isfinite(acc[r]) || std::fabs(acc[r]) > 3e38) corrupt("a position is not finite");
        o[3 * v + r] = static_cast<float>(acc[r]);
      }
    }
  }
  // A static result from a file that animates: say so, and name what would move it.
  bool still = F > 1;
  for (size_t f = 1; f < F && still; ++f)
    still = std::equal(res.frame(static_cast<uint32_t>(f)), res.frame(static_cast<uint32_t>(f)) + 3 * V, res.frame(0));
  if (still && info) {
    std::vector<size_t> others;
    for (size_t a : driving) {
      if (std::find(used.begin(), used.end(), a) != used.end()) continue;
      bool moves = false;
      channelsOf(a, &moves);
      if (moves) others.push_back(a);
    }
    std::string w = "mesh '" + meshName(mesh) + "' does not move in animation " + animationList(used) + " (all " +
                    std::to_string(F) + " frames are the same)";
    if (!others.empty()) w += "; animation " + animationList(others) + " moves it: choose with --animation";
    else w += "; no animation of the file moves it";
    info->warnings.push_back(w);
  }
  if (info) {
    info->animations = animationList(used);
    info->animation_count = static_cast<uint32_t>(animations.size());
    info->mesh_name = meshName(mesh);
    info->primitives = static_cast<uint32_t>(prims.size());
    info->targets = static_cast<uint32_t>(T);
    info->keys = static_cast<uint32_t>(K);
    info->interpolation = weights >= 0 ? samplers[weights].interpolation : samplers.front().interpolation;
    info->skinned = skinned;
    info->moving_nodes = static_cast<uint32_t>(moving.size());
    info->fps = fps;
    info->files = doc.file_paths;
  }
  *anim = std::move(res);
  if (times) *times = std::move(t);
}

}  // namespace

Status readGltfAnimation(const uint8_t* data, size_t size, const GltfReadOptions& options, Animation* anim,
                         std::vector<double>* times, GltfReadInfo* info) {
  GltfReadInfo local_info;
  if (!info) info = &local_info;
  *info = GltfReadInfo();
  try {
    Doc doc;
    doc.base_dir = options.base_dir;
    doc.allow_external_uris = options.allow_external_uris;
    parseContainer(data, size, &doc);
    readAnimation(doc, options, anim, times, info);
    return Status();
  } catch (const GltfError& e) {
    return e.status;
  } catch (const json::exception& e) {
    return Status(ErrorCode::Corrupt, std::string("glTF: unexpected JSON (") + e.what() + ")");
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::LimitExceeded, "glTF: out of memory");
  }
}

Status readGltfAnimationFile(const std::string& path, const GltfReadOptions& options_in, Animation* anim,
                             std::vector<double>* times, GltfReadInfo* info) {
  std::vector<uint8_t> bytes;
  PDEANIM_RETURN_IF_ERROR(readFile(path, &bytes));
  GltfReadOptions options = options_in;
  if (options.base_dir.empty()) {
    const size_t slash = path.find_last_of('/');
    options.base_dir = slash == std::string::npos ? "." : path.substr(0, slash);
  }
  const Status st = readGltfAnimation(bytes.data(), bytes.size(), options, anim, times, info);
  return st.ok() ? st : Status(st.code(), path + ": " + st.message());
}

Status readGltfMorph(const uint8_t* data, size_t size, Animation* anim, std::vector<double>* times) {
  GltfReadOptions o;
  o.key_times = true;
  std::vector<double> t;
  PDEANIM_RETURN_IF_ERROR(readGltfAnimation(data, size, o, anim, &t));
  anim->fps = t.size() > 1 && t[1] > t[0] ? 1.0 / (t[1] - t[0]) : 60.0;
  if (times) *times = std::move(t);
  return Status();
}

Status readGltfMorphFile(const std::string& path, Animation* anim, std::vector<double>* times) {
  std::vector<uint8_t> bytes;
  PDEANIM_RETURN_IF_ERROR(readFile(path, &bytes));
  return readGltfMorph(bytes.data(), bytes.size(), anim, times);
}

}  // namespace pdeanim::io
