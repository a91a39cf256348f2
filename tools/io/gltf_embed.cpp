#include "tools/io/gltf_embed.h"

#include <cstring>
#include <new>
#include <string>

#include <nlohmann/json.hpp>

namespace pdeanim::io {
namespace {

constexpr const char* kExtension = "PDEANIM_mesh_animation";
constexpr uint32_t kGlbMagic = 0x46546C67, kJsonChunk = 0x4E4F534A, kBinChunk = 0x004E4942;

uint32_t le32(const uint8_t* p) { return p[0] | (p[1] << 8) | (p[2] << 16) | (uint32_t(p[3]) << 24); }
void put32(std::vector<uint8_t>* out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void pad4(std::vector<uint8_t>* bytes, uint8_t fill) {
  while (bytes->size() % 4) bytes->push_back(fill);
}

// The JSON and BIN chunks of a .glb (glTF 2.0 §4.4), each checked against the file size.
Status splitGlb(const std::vector<uint8_t>& glb, std::string* json, std::vector<uint8_t>* bin) {
  if (glb.size() < 20 || le32(glb.data()) != kGlbMagic || le32(glb.data() + 4) != 2)
    return Status(ErrorCode::BadInput, "glTF embed: not a glTF 2.0 .glb");
  size_t at = 12;
  while (at + 8 <= glb.size()) {
    const uint32_t len = le32(glb.data() + at), type = le32(glb.data() + at + 4);
    if (len > glb.size() - at - 8) return Status(ErrorCode::Corrupt, "glTF embed: chunk past the end");
    const uint8_t* p = glb.data() + at + 8;
    if (type == kJsonChunk) json->assign(reinterpret_cast<const char*>(p), len);
    if (type == kBinChunk) bin->assign(p, p + len);
    at += 8 + len;
  }
  return json->empty() ? Status(ErrorCode::Corrupt, "glTF embed: no JSON chunk") : Status();
}

std::vector<uint8_t> joinGlb(std::string json, std::vector<uint8_t> bin) {
  while (json.size() % 4) json.push_back(' ');
  pad4(&bin, 0);
  std::vector<uint8_t> out;
  put32(&out, kGlbMagic);
  put32(&out, 2);
  put32(&out, static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  put32(&out, static_cast<uint32_t>(json.size()));
  put32(&out, kJsonChunk);
  out.insert(out.end(), json.begin(), json.end());
  put32(&out, static_cast<uint32_t>(bin.size()));
  put32(&out, kBinChunk);
  out.insert(out.end(), bin.begin(), bin.end());
  return out;
}

}  // namespace

Status embedPdeanimAnimation(const std::vector<uint8_t>& pdeanim, double t_start, double t_end, std::vector<uint8_t>* glb) {
  if (pdeanim.empty() || !(t_start >= 0) || !(t_end >= t_start))
    return Status(ErrorCode::InvalidArgument, "glTF embed: needs the file's bytes and a time range from 0");
  try {
    std::string text;
    std::vector<uint8_t> bin;
    PDEANIM_RETURN_IF_ERROR(splitGlb(*glb, &text, &bin));
    nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.contains("buffers") || j["buffers"].size() != 1 || !j.contains("meshes") ||
        j["meshes"].size() != 1 || j["meshes"][0]["primitives"].size() != 1 || j["nodes"].size() != 1)
      return Status(ErrorCode::BadInput, "glTF embed: expects one buffer, node, mesh and primitive");

    // The file's bytes, 4-byte aligned, at the end of the BIN chunk (glTF 2.0 §3.6.2.4:
    // bufferView offsets need no alignment without byteStride, but aligned is cheap).
    pad4(&bin, 0);
    const size_t offset = bin.size();
    bin.insert(bin.end(), pdeanim.begin(), pdeanim.end());
    j["buffers"][0]["byteLength"] = bin.size();
    const size_t view = j["bufferViews"].size();
    j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", pdeanim.size()},
                                {"name", "pdeanim"}});
    j["meshes"][0]["primitives"][0]["extensions"][kExtension] = {{"bufferView", view}};

    // The driving animation (spec §"Animation"): the morph-target one if there is one, else a
    // new one holding the node's scale at 1 (samplers need accessors: two times, two scales).
    if (!j.contains("animations") || j["animations"].empty()) {
      const float times[2] = {static_cast<float>(t_start), static_cast<float>(t_end)};
      const float ones[6] = {1, 1, 1, 1, 1, 1};
      pad4(&bin, 0);
      const size_t toff = bin.size();
      bin.resize(toff + sizeof times + sizeof ones);
      std::memcpy(bin.data() + toff, times, sizeof times);
      std::memcpy(bin.data() + toff + sizeof times, ones, sizeof ones);
      j["buffers"][0]["byteLength"] = bin.size();
      const size_t v0 = j["bufferViews"].size();
      j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", toff}, {"byteLength", sizeof times}});
      j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", toff + sizeof times}, {"byteLength", sizeof ones}});
      const size_t a0 = j["accessors"].size();
      j["accessors"].push_back({{"bufferView", v0}, {"componentType", 5126}, {"count", 2}, {"type", "SCALAR"},
                                {"min", {times[0]}}, {"max", {times[1]}}});
      j["accessors"].push_back({{"bufferView", v0 + 1}, {"componentType", 5126}, {"count", 2}, {"type", "VEC3"}});
      j["animations"] = nlohmann::json::array();
      j["animations"].push_back(
          {{"name", "pdeanim"},
           {"samplers", {{{"input", a0}, {"output", a0 + 1}, {"interpolation", "LINEAR"}}}},
           {"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "scale"}}}}}}});
    }
    j["animations"][0]["extensions"][kExtension] = {{"nodes", {0}}};
    if (!j.contains("extensionsUsed")) j["extensionsUsed"] = nlohmann::json::array();
    j["extensionsUsed"].push_back(kExtension);
    *glb = joinGlb(j.dump(), std::move(bin));
    return Status();
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::LimitExceeded, "glTF embed: out of memory");
  }
}

}  // namespace pdeanim::io
