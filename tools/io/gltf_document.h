// pdeanim tools (internal) — the glTF 2.0 document as gltf_read.cpp reads it: the JSON with
// type-checked access, buffers (data: URIs, files inside the .gltf's folder, the .glb
// chunk), views (EXT_meshopt_compression decoded), accessors checked against the types
// their use allows, node transforms and animation samplers. A failure throws GltfError
// (a Status); readGltfAnimation catches it, so no exception leaves tools/io.
#pragma once

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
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
#include "format/status.h"
#include "tools/io/gltf.h"

namespace pdeanim::io::gltf_detail {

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

[[noreturn]] void fail(ErrorCode code, const std::string& message);

[[noreturn]] void corrupt(const std::string& message);

[[noreturn]] void unsupported(const std::string& message);

uint32_t getLE32(const uint8_t* p);

// --- JSON access with type checks ---------------------------------------------------

const json& member(const json& obj, const char* key, const std::string& what);

size_t uintOf(const json& v, const std::string& what);

size_t uintAt(const json& obj, const char* key, const std::string& what, size_t fallback, bool required = false);

std::string stringAt(const json& obj, const char* key, const std::string& fallback = "");

const json& arrayAt(const json& root, const char* key);

const json& item(const json& root, const char* key, size_t index, const std::string& what);

bool hasExtension(const json& obj, const char* name);

// --- base64 (data: URIs) -------------------------------------------------------------

bool base64Decode(const std::string& in, size_t from, std::vector<uint8_t>* out);

std::string percentDecode(const std::string& s);

// --- the document: JSON, buffers, views ----------------------------------------------

// A buffer uri other than data: must name a file inside the .gltf's folder (a
// conversion service must not be made to read other files): no scheme, no absolute
// path, no ".." above the folder, and no symbolic link leading out of it. BadInput
// naming the buffer otherwise; `encode --allow-external-uris` lifts this.
void checkUriInsideFolder(const std::string& uri, const std::string& base_dir, const std::string& what);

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

int componentCount(const std::string& type);

size_t componentSize(size_t type);

double component(const uint8_t* p, size_t type, bool normalized);

// Reads elements [count x comps] of `bytes` with `stride` (0 = packed) into out.
void readElements(const View& v, size_t offset, size_t count, size_t comps, size_t ctype, bool normalized,
                  const std::string& what, double* out);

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

std::vector<ComponentKind> allowedComponents(Use use, bool quantization);

const char* useName(Use use);

std::string componentName(ComponentKind k);

// Checks accessor `index`'s type and componentType for `use` (without reading its data);
// returns the accessor. Corrupt naming the accessor and what its use allows.
const json& checkAccessor(Doc& doc, size_t index, const std::string& type_wanted, Use use, const std::string& what);

// Accessor `index` as doubles, checked for its use (checkAccessor).
Values readAccessor(Doc& doc, size_t index, const std::string& type_wanted, Use use, const std::string& context = "");

// --- nodes ----------------------------------------------------------------------------

using Mat4 = std::array<double, 16>;  // column-major, as glTF

Mat4 identity();

Mat4 mul(const Mat4& a, const Mat4& b);

std::vector<double> numbers(const json& node, const char* key, size_t n, const std::string& what);

struct Trs {
  std::vector<double> t{0, 0, 0}, r{0, 0, 0, 1}, s{1, 1, 1};
};

Mat4 trsMatrix(const Trs& trs);

// A node's static transform: its matrix (*has_matrix), or its TRS.
Mat4 localMatrix(const json& node, const std::string& what, Trs* trs, bool* has_matrix);

std::string nodeName(const json& nodes, size_t i);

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
                    const std::string& aw);

void parseContainer(const uint8_t* data, size_t size, Doc* doc);

}  // namespace pdeanim::io::gltf_detail
