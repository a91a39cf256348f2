// pdeanim tools — the glTF 2.0 animation reader (tools/io/gltf.h says what it reads): which
// mesh and animations, the merged primitives, the skin, the key times, and the frames
// sampled from them. The document under it (JSON, buffers, views, accessors, nodes,
// samplers) is gltf_document.h. It parses the JSON with nlohmann::json itself rather
// than through tinygltf: EXT_meshopt_compression views, the meshopt fallback buffer
// without data, KHR_mesh_quantization's integer accessors and sparse accessors all need
// their own checks, and every error names the glTF object it is about ("accessor 7: ...").
//
// A failure throws GltfError (a Status); readGltfAnimation catches it, so no exception
// leaves tools/io.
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

#include "tools/io/gltf_document.h"

namespace pdeanim::io {
namespace {

using namespace gltf_detail;

// The primitives of mesh `mesh` merged into one vertex list: positions, T morph-target
// displacements, triangles and (skinned) the JOINTS_n/WEIGHTS_n sets, each checked.
struct MergedMesh {
  std::vector<double> base;                      // 3 per vertex (local)
  std::vector<std::vector<double>> targets;      // per morph target, 3 per vertex
  std::vector<uint32_t> triangles;
  std::vector<std::vector<double>> joints, jweights;  // skinned: per set of 4 influences
  uint32_t primitives = 0;
};

MergedMesh mergePrimitives(Doc& doc, size_t mesh, const std::string& mesh_name, size_t T, bool skinned) {
  const json& prims = member(item(doc.j, "meshes", mesh, "mesh"), "primitives", "mesh");
  MergedMesh out;
  out.primitives = static_cast<uint32_t>(prims.size());
  std::vector<double>& base = out.base;
  std::vector<std::vector<double>>& targets = out.targets;
  targets.resize(T);
  std::vector<uint32_t>& triangles = out.triangles;
  std::vector<std::vector<double>>& joints = out.joints;
  std::vector<std::vector<double>>& jweights = out.jweights;
  for (size_t p = 0; p < prims.size(); ++p) {
    const std::string pw = "mesh '" + mesh_name + "' primitive " + std::to_string(p);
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
  return out;
}

// The skin of node `node`: its joints and inverse bind matrices (identity if absent),
// every JOINTS_n value checked against the joint count.
void readSkin(Doc& doc, const json& nodes, size_t node, const std::vector<std::vector<double>>& joints,
              std::vector<size_t>* joint_nodes, std::vector<Mat4>* inverse_bind) {
  const size_t si = uintOf(nodes[node]["skin"], "skin");
  const json& skin = item(doc.j, "skins", si, "skin");
  for (const json& jn : arrayAt(skin, "joints")) joint_nodes->push_back(uintOf(jn, "skin joint"));
  if (joint_nodes->empty()) corrupt("skin " + std::to_string(si) + " has no joints");
  inverse_bind->assign(joint_nodes->size(), identity());
  if (skin.contains("inverseBindMatrices")) {
    const Values ibm = readAccessor(doc, uintOf(skin["inverseBindMatrices"], "skin.inverseBindMatrices"), "MAT4", Use::InverseBind,
                                    "skin " + std::to_string(si) + " inverseBindMatrices");
    if (ibm.count != joint_nodes->size()) corrupt("skin " + std::to_string(si) + ": inverseBindMatrices count differs from the joints");
    for (size_t k = 0; k < ibm.count; ++k) std::copy(ibm.v.begin() + 16 * k, ibm.v.begin() + 16 * (k + 1), (*inverse_bind)[k].begin());
  }
  for (const auto& set : joints)
    for (double j : set)
      if (j >= joint_nodes->size()) corrupt("a JOINTS_n value (" + std::to_string(static_cast<uint64_t>(j)) + ") is not a joint of the skin");
}

// The sample times: the union of the channels' key times (`key_count` of them), kept as
// they are when uniform (or options.key_times), else resampled at options.fps or at 1 / the
// smallest key interval rounded to a whole fps; *fps_out is the rate.
std::vector<double> sampleTimes(const std::vector<Sampler>& samplers, const GltfReadOptions& options, double* fps_out,
                                size_t* key_count, GltfReadInfo* info) {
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
  *key_count = K;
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
  *fps_out = fps;
  return t;
}

struct NodeChannels {
  int t = -1, r = -1, s = -1;  // index into the samplers read
};

// The scene as the animation reader sees it: nodes, meshes, animations, the node
// hierarchy, and which animations drive a node (its weights, or a transform of its chain
// or of its skin's joints).
struct SceneGraph {
  Doc& doc;
  const json& nodes;
  const json& meshes;
  const json& animations;
  std::vector<long> parent;  // per node, -1 for a root

  explicit SceneGraph(Doc& d)
      : doc(d),
        nodes(arrayAt(d.j, "nodes")),
        meshes(arrayAt(d.j, "meshes")),
        animations(arrayAt(d.j, "animations")),
        parent(nodes.size(), -1) {
    for (size_t i = 0; i < nodes.size(); ++i)
      for (const json& c : arrayAt(nodes[i], "children")) {
        const size_t ci = uintOf(c, nodeName(nodes, i) + ".children");
        if (ci >= nodes.size()) corrupt(nodeName(nodes, i) + ": child " + std::to_string(ci) + " does not exist");
        if (parent[ci] >= 0 || ci == i) corrupt("node " + std::to_string(ci) + " has two parents (or is its own)");
        parent[ci] = static_cast<long>(i);
      }
  }
  auto meshName(size_t m) const {
    const std::string n = stringAt(item(doc.j, "meshes", m, "mesh"), "name");
    return n.empty() ? "mesh " + std::to_string(m) : n;
  }
  auto targetCount(size_t m) const {
    const json& prims = member(item(doc.j, "meshes", m, "mesh"), "primitives", "mesh " + std::to_string(m));
    if (!prims.is_array() || prims.empty() || !prims[0].is_object()) corrupt("mesh " + std::to_string(m) + " has no primitives");
    return prims[0].contains("targets") && prims[0]["targets"].is_array() ? prims[0]["targets"].size() : size_t(0);
  }
  long channelNode(const json& ch) const {
    if (!ch.is_object() || !ch.contains("target") || !ch["target"].is_object() || !ch["target"].contains("node")) return -1;
    const size_t n = uintOf(ch["target"]["node"], "channel target.node");
    if (n >= nodes.size()) corrupt("an animation channel targets node " + std::to_string(n) + ", which does not exist");
    return static_cast<long>(n);
  }
  auto channelPath(const json& ch) const {
    return ch.is_object() && ch.contains("target") ? stringAt(ch["target"], "path") : std::string();
  }
  auto chainOf(size_t n) const {
    std::vector<size_t> chain;
    for (long k = static_cast<long>(n); k >= 0; k = parent[k]) {
      if (chain.size() > nodes.size()) corrupt("the node hierarchy has a cycle");
      chain.push_back(static_cast<size_t>(k));
    }
    return chain;
  }
  // The nodes whose transforms matter for node n (its chain; with a skin, every joint's chain).
  auto relevantNodes(size_t n) const {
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
  }
  // The animations with a channel on node n's weights or on a relevant transform.
  auto animationsOf(size_t n) const {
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
  }
  auto animationName(size_t a) const {
    const std::string n = animations[a].is_object() ? stringAt(animations[a], "name") : std::string();
    return std::to_string(a) + (n.empty() ? "" : " '" + n + "'");
  }
  auto animationList(const std::vector<size_t>& list) const {
    std::string s;
    for (size_t a : list) s += (s.empty() ? "" : ", ") + animationName(a);
    return s.empty() ? std::string("none") : s;
  }
};

// Which node is read (the mesh it instances) and which animation the user chose (-1: by
// default every one that moves it); errors list the meshes and the animations.
struct NodeChoice {
  size_t node = 0, mesh = 0, targets = 0;
  bool skinned = false;
  long animation = -1;
};

NodeChoice chooseNode(const SceneGraph& g, const GltfReadOptions& options) {
  const json& nodes = g.nodes;
  const json& meshes = g.meshes;
  const json& animations = g.animations;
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
      unsupported("no animation is named or numbered '" + options.animation + "' (animations: " + g.animationList(all_animations) + ")");
  }

  // Candidate nodes: they instance a mesh with morph targets, or are skinned, or move.
  std::vector<size_t> candidates;
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (!nodes[i].is_object() || !nodes[i].contains("mesh")) continue;
    const size_t m = uintOf(nodes[i]["mesh"], nodeName(nodes, i) + ".mesh");
    if (m >= meshes.size()) corrupt(nodeName(nodes, i) + ": mesh " + std::to_string(m) + " does not exist");
    if (!options.mesh_name.empty()) {
      if (g.meshName(m) == options.mesh_name || stringAt(nodes[i], "name") == options.mesh_name) candidates.push_back(i);
    } else if (g.targetCount(m) > 0 || nodes[i].contains("skin") || !g.animationsOf(i).empty()) {
      candidates.push_back(i);
    }
  }
  if (candidates.empty()) {
    std::string names;
    for (size_t m = 0; m < meshes.size(); ++m) names += (names.empty() ? "" : ", ") + g.meshName(m);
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
    for (size_t m : distinct) names += (names.empty() ? "'" : ", '") + g.meshName(m) + "'";
    unsupported("several animated meshes (" + names + "): choose one with --mesh-name");
  }
  // The node: the first candidate the chosen animation drives (by default the first
  // candidate with an animation), else the first.
  size_t node = candidates.front();
  bool animated = false;
  for (size_t c : candidates) {
    const std::vector<size_t> as = g.animationsOf(c);
    if (chosen >= 0 ? std::find(as.begin(), as.end(), static_cast<size_t>(chosen)) != as.end() : !as.empty()) {
      node = c;
      animated = true;
      break;
    }
  }
  const size_t mesh = uintOf(nodes[node]["mesh"], "node.mesh");
  if (!animated && chosen >= 0)
    unsupported("animation " + g.animationName(static_cast<size_t>(chosen)) + " does not drive mesh '" + g.meshName(mesh) +
                "' (animations that drive it: " + g.animationList(g.animationsOf(node)) + ")");
  if (!animated)
    unsupported("mesh '" + g.meshName(mesh) + "' is not animated: no animation drives its weights, its node or its skin (animations: " +
                g.animationList(all_animations) + ")");
  NodeChoice out;
  out.node = node;
  out.mesh = mesh;
  out.targets = g.targetCount(mesh);
  out.skinned = nodes[node].contains("skin");
  out.animation = chosen;
  return out;
}

// One animation channel read for the node: the node it moves, its path, its sampler.
struct Channel {
  size_t node;
  std::string path;
  Sampler sampler;
};

// The channels read for the chosen node, and in *used the animations they come from.
// The channels of animation `a` that matter for the chosen node (rel: g.relevantNodes of
// it), and in *moves whether any of them changes over its keys (a constant channel only
// restates the node's static pose).
std::vector<Channel> channelsOf(const SceneGraph& g, const NodeChoice& choice, const std::vector<size_t>& rel, size_t a,
                                bool* moves) {
  Doc& doc = g.doc;
  const json& nodes = g.nodes;
  const json& animations = g.animations;
  const size_t node = choice.node, T = choice.targets;
  const json& an = animations[a];
  const std::string aw = "animation " + g.animationName(a);
  std::vector<Channel> out;
  bool have_weights = false;
  *moves = false;
  for (const json& ch : arrayAt(an, "channels")) {
    const long cn = g.channelNode(ch);
    if (cn < 0) continue;
    const std::string path = g.channelPath(ch);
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
}

std::vector<Channel> readChannels(const SceneGraph& g, const NodeChoice& choice, std::vector<size_t>* used) {
  const json& nodes = g.nodes;
  const long chosen = choice.animation;
  const size_t node = choice.node, mesh = choice.mesh;
  const std::vector<size_t> rel = g.relevantNodes(node);

  // Which animations are read: the chosen one; by default every animation that drives
  // the node and changes something (exporters such as Blender's write one clip per
  // object or action, e.g. a constant node transform next to the morph weights), merged
  // when they drive distinct channels; if none changes anything, the first.
  std::vector<Channel> channels;
  const std::vector<size_t> driving = g.animationsOf(node);
  if (chosen >= 0) {
    bool moves = false;
    channels = channelsOf(g, choice, rel, static_cast<size_t>(chosen), &moves);
    used->push_back(static_cast<size_t>(chosen));
  } else {
    for (size_t a : driving) {
      bool moves = false;
      std::vector<Channel> c = channelsOf(g, choice, rel, a, &moves);
      if (!moves) continue;
      for (const Channel& x : c)
        for (const Channel& y : channels)
          if (x.node == y.node && x.path == y.path)
            unsupported("animations " + g.animationList(*used) + " and " + g.animationName(a) + " both move " +
                        nodeName(nodes, x.node) + " (" + x.path + "): choose one with --animation (animations that drive mesh '" +
                        g.meshName(mesh) + "': " + g.animationList(driving) + ")");
      used->push_back(a);
      for (Channel& x : c) channels.push_back(std::move(x));
    }
    if (used->empty()) {
      bool moves = false;
      channels = channelsOf(g, choice, rel, driving.front(), &moves);
      used->push_back(driving.front());
    }
  }
  return channels;
}

void readAnimation(Doc& doc, const GltfReadOptions& options, Animation* anim, std::vector<double>* times,
                   GltfReadInfo* info) {
  SceneGraph g(doc);
  const json& nodes = g.nodes;
  const json& animations = g.animations;
  const NodeChoice choice = chooseNode(g, options);
  const size_t node = choice.node, mesh = choice.mesh, T = choice.targets;
  const bool skinned = choice.skinned;

  std::vector<size_t> used;
  std::vector<Channel> channels = readChannels(g, choice, &used);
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
    unsupported("mesh '" + g.meshName(mesh) + "': animation " + g.animationList(used) + " has no channel that moves it");

  // Static transforms.
  std::vector<Mat4> local(nodes.size());
  std::vector<Trs> trs(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    bool has_matrix = false;
    local[i] = localMatrix(nodes[i], nodeName(nodes, i), &trs[i], &has_matrix);
  }

  // Primitives: merged.
  MergedMesh merged = mergePrimitives(doc, mesh, g.meshName(mesh), T, skinned);
  std::vector<double>& base = merged.base;
  std::vector<std::vector<double>>& targets = merged.targets;
  std::vector<uint32_t>& triangles = merged.triangles;
  const std::vector<std::vector<double>>& joints = merged.joints;
  const std::vector<std::vector<double>>& jweights = merged.jweights;
  const size_t V = base.size() / 3;

  // The skin: joints and inverse bind matrices (identity if absent).
  std::vector<size_t> joint_nodes;
  std::vector<Mat4> inverse_bind;
  if (skinned) readSkin(doc, nodes, node, joints, &joint_nodes, &inverse_bind);

  // Key times: the union over the channels read, or resampled.
  double fps = options.fps;
  size_t K = 0;
  std::vector<double> t = sampleTimes(samplers, options, &fps, &K, info);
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
      const std::vector<size_t> chain = g.chainOf(n);  // n ... root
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
    const std::vector<size_t> rel = g.relevantNodes(node);
    for (size_t a : g.animationsOf(node)) {
      if (std::find(used.begin(), used.end(), a) != used.end()) continue;
      bool moves = false;
      channelsOf(g, choice, rel, a, &moves);
      if (moves) others.push_back(a);
    }
    std::string w = "mesh '" + g.meshName(mesh) + "' does not move in animation " + g.animationList(used) + " (all " +
                    std::to_string(F) + " frames are the same)";
    if (!others.empty()) w += "; animation " + g.animationList(others) + " moves it: choose with --animation";
    else w += "; no animation of the file moves it";
    info->warnings.push_back(w);
  }
  if (info) {
    info->animations = g.animationList(used);
    info->animation_count = static_cast<uint32_t>(animations.size());
    info->mesh_name = g.meshName(mesh);
    info->primitives = merged.primitives;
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
