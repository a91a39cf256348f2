// Automatic curve extraction: cover a triangle mesh with chains of edge-connected
// vertices (the paper picked its curves by hand).
//
// Algorithm (all steps deterministic; ties go to the lower vertex index):
//  1. Adjacency: undirected edges of all triangles, deduplicated by sorting (repeated
//     indices in degenerate triangles and non-manifold edges fall out naturally), as
//     CSR lists sorted by neighbour index.
//  2. Sweep axis: the principal axis of the rest pose (largest covariance eigenvector).
//     When the two largest variances are within kIsotropicRatio of each other the
//     eigenvector is ill-defined (square cloth, sphere), so the coordinate axis with the
//     largest variance is used instead (x, y, z order within the same ratio): it is
//     stable and matches procedural grids.
//  3. Seeds in order of their coordinate along the axis. A chain grows from its seed
//     along +axis, each step taking the unvisited neighbour whose edge is most parallel
//     to the chain's running direction (an average of recent edges, so one zig-zag of an
//     irregular triangulation does not turn the chain); then, if still short, it grows
//     from the seed the other way. Chains stop at target_length. Small look-ahead terms
//     steer away from dead ends, from leaving a neighbour with no way out, and towards
//     the border of the visited region. Sweeping from one end of the axis produces rows
//     of parallel chains, like scan lines.
//  4. Leftover chains of 1-3 vertices squeezed between parallel chains are spliced as a
//     detour into a neighbouring chain with room (H[i], S..., H[i+1]).
#include "codec/curves.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <new>

namespace pdeanim {
namespace {

// Two top variances closer than this ratio count as "no preferred axis".
constexpr double kIsotropicRatio = 1.05;
// Weight of the newest edge in the running direction (exponential moving average).
constexpr double kDirectionBlend = 0.5;
// Score penalty for stepping onto a vertex with no unvisited neighbour left, while the
// chain still needs more than one vertex: a dead end makes a short chain.
constexpr double kDeadEndPenalty = 1.5;
// Per unvisited neighbour of the candidate: prefers vertices on the border of the
// visited region, so a new chain hugs the previous one and leaves fewer gaps
// (Warnsdorff's rule).
constexpr double kCrowdWeight = 0.1;
// Per neighbour of the candidate that would be left with no way out but the candidate.
// Both weights are small so straightness still dominates; together they give fewer,
// longer curves (spec/rationale.md, "Curve extraction weights").
constexpr double kStrandWeight = 0.6;
// Vertices of higher degree skip the strand look-ahead, so scoring stays O(1) per
// candidate next to a fan centre.
constexpr uint32_t kMaxStrandDegree = 64;
// Chains up to this length may be spliced into a neighbouring chain as a detour.
constexpr size_t kMaxInserted = 3;

struct Adjacency {
  std::vector<uint32_t> offsets;    // vertex_count + 1
  std::vector<uint32_t> neighbors;  // sorted per vertex
  const uint32_t* begin(uint32_t v) const { return neighbors.data() + offsets[v]; }
  const uint32_t* end(uint32_t v) const { return neighbors.data() + offsets[v + 1]; }
};

Adjacency buildAdjacency(uint32_t vertex_count, const std::vector<uint32_t>& triangles) {
  // Each undirected edge once per direction as a 64-bit key (from << 32 | to); sorting
  // the keys gives both deduplication and CSR order without hashing.
  std::vector<uint64_t> keys;
  keys.reserve(triangles.size() * 2);
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = triangles[t + e];
      const uint32_t b = triangles[t + (e + 1) % 3];
      if (a == b || a >= vertex_count || b >= vertex_count) continue;
      keys.push_back(static_cast<uint64_t>(a) << 32 | b);
      keys.push_back(static_cast<uint64_t>(b) << 32 | a);
    }
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  Adjacency adj;
  adj.offsets.assign(static_cast<size_t>(vertex_count) + 1, 0);
  adj.neighbors.resize(keys.size());
  for (size_t i = 0; i < keys.size(); ++i) {
    ++adj.offsets[(keys[i] >> 32) + 1];
    adj.neighbors[i] = static_cast<uint32_t>(keys[i]);
  }
  for (uint32_t v = 0; v < vertex_count; ++v) adj.offsets[v + 1] += adj.offsets[v];
  return adj;
}

struct Vec3 {
  double x = 0, y = 0, z = 0;
};
Vec3 sub(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
// Unit vector, or zero for a zero-length input (coincident vertices): a zero direction
// scores 0 against everything, so it neither attracts nor repels.
Vec3 normalized(const Vec3& a) {
  const double n = std::sqrt(dot(a, a));
  if (!(n > 0.0) || !std::isfinite(n)) return {};
  return {a.x / n, a.y / n, a.z / n};
}

Vec3 sweepAxis(uint32_t vertex_count, const float* positions) {
  if (!positions || vertex_count < 2) return {1, 0, 0};
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (uint32_t v = 0; v < vertex_count; ++v)
    mean += Eigen::Vector3d(positions[3 * size_t{v}], positions[3 * size_t{v} + 1], positions[3 * size_t{v} + 2]);
  mean /= vertex_count;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (uint32_t v = 0; v < vertex_count; ++v) {
    const Eigen::Vector3d d =
        Eigen::Vector3d(positions[3 * size_t{v}], positions[3 * size_t{v} + 1], positions[3 * size_t{v} + 2]) -
        mean;
    cov += d * d.transpose();
  }
  if (!cov.allFinite()) return {1, 0, 0};
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  const Eigen::Vector3d values = solver.eigenvalues();  // ascending
  if (solver.info() == Eigen::Success && values[2] > kIsotropicRatio * values[1]) {
    Eigen::Vector3d axis = solver.eigenvectors().col(2);
    // An eigenvector's sign is arbitrary; fix it so the sweep direction is reproducible.
    int largest = 0;
    for (int a = 1; a < 3; ++a)
      if (std::abs(axis[a]) > std::abs(axis[largest])) largest = a;
    if (axis[largest] < 0) axis = -axis;
    return {axis[0], axis[1], axis[2]};
  }
  int best = 0;
  for (int a = 1; a < 3; ++a)
    if (cov(a, a) > kIsotropicRatio * cov(best, best)) best = a;
  Vec3 axis;
  (best == 0 ? axis.x : best == 1 ? axis.y : axis.z) = 1.0;
  return axis;
}

class ChainGrower {
 public:
  ChainGrower(uint32_t vertex_count, const Adjacency& adj, const float* positions, uint32_t target)
      : adj_(adj), positions_(positions), target_(target), chain_of_(vertex_count, kNone), free_(vertex_count) {
    for (uint32_t v = 0; v < vertex_count; ++v) free_[v] = adj.offsets[v + 1] - adj.offsets[v];
  }

  static constexpr uint32_t kNone = UINT32_MAX;

  Vec3 position(uint32_t v) const {
    if (!positions_) return {};
    return {positions_[3 * size_t{v}], positions_[3 * size_t{v} + 1], positions_[3 * size_t{v} + 2]};
  }
  bool visited(uint32_t v) const { return chain_of_[v] != kNone; }
  std::vector<uint32_t>& chainOf() { return chain_of_; }

  // Grows a chain from seed; returns it with seed somewhere inside (backward part first).
  Chain grow(uint32_t seed, const Vec3& axis, uint32_t chain_id) {
    visit(seed, chain_id);
    forward_.assign(1, seed);
    extend(&forward_, axis, chain_id, target_);
    backward_.clear();
    backward_.push_back(seed);
    if (forward_.size() < target_) {
      // Continue through the seed: the running direction there is the reverse of the
      // first forward edge when one exists.
      Vec3 back = {-axis.x, -axis.y, -axis.z};
      if (forward_.size() > 1) back = normalized(sub(position(forward_[0]), position(forward_[1])));
      extend(&backward_, back, chain_id, target_ - static_cast<uint32_t>(forward_.size()) + 1);
    }
    Chain chain(backward_.rbegin(), backward_.rend());
    chain.insert(chain.end(), forward_.begin() + 1, forward_.end());
    return chain;
  }

 private:
  // Appends to path (which holds at least its start vertex) until it has `limit` vertices
  // or no unvisited neighbour remains.
  void extend(std::vector<uint32_t>* path, Vec3 direction, uint32_t chain_id, uint32_t limit) {
    while (path->size() < limit) {
      const uint32_t current = path->back();
      const Vec3 here = position(current);
      const bool needs_more = path->size() + 1 < limit;
      uint32_t best = kNone;
      double best_score = -1e300;
      Vec3 best_edge;
      for (const uint32_t* n = adj_.begin(current); n != adj_.end(current); ++n) {
        if (visited(*n)) continue;
        const Vec3 edge = normalized(sub(position(*n), here));
        double score = dot(edge, direction);
        if (needs_more) {
          const uint32_t free_count = free_[*n];
          if (free_count == 0) score -= kDeadEndPenalty;
          score -= kCrowdWeight * free_count;
          score -= kStrandWeight * strandCount(*n);
        }
        if (score > best_score) {  // strict: ties keep the lower index
          best_score = score;
          best = *n;
          best_edge = edge;
        }
      }
      if (best == kNone) return;
      visit(best, chain_id);
      path->push_back(best);
      if (dot(best_edge, best_edge) > 0.0) {
        const Vec3 blended = {kDirectionBlend * best_edge.x + (1 - kDirectionBlend) * direction.x,
                              kDirectionBlend * best_edge.y + (1 - kDirectionBlend) * direction.y,
                              kDirectionBlend * best_edge.z + (1 - kDirectionBlend) * direction.z};
        const Vec3 unit = normalized(blended);
        // A reversal cancels the blend to zero; then follow the new edge.
        direction = dot(unit, unit) > 0.0 ? unit : best_edge;
      }
    }
  }

  void visit(uint32_t v, uint32_t chain_id) {
    chain_of_[v] = chain_id;
    for (const uint32_t* n = adj_.begin(v); n != adj_.end(v); ++n) --free_[*n];
  }

  // Unvisited neighbours of n whose only unvisited neighbour is n: taking n leaves them
  // with at most one way out (the chain must end there next). Not scored for vertices of
  // very high degree (a fan centre), which would make every step around them O(degree).
  uint32_t strandCount(uint32_t n) const {
    if (adj_.offsets[n + 1] - adj_.offsets[n] > kMaxStrandDegree) return 0;
    uint32_t count = 0;
    for (const uint32_t* y = adj_.begin(n); y != adj_.end(n); ++y) count += !visited(*y) && free_[*y] == 1;
    return count;
  }

  const Adjacency& adj_;
  const float* positions_;
  uint32_t target_;
  std::vector<uint32_t> chain_of_;
  std::vector<uint32_t> free_;  // unvisited neighbours per vertex, kept current by visit()
  std::vector<uint32_t> forward_, backward_;  // reused between chains
};

bool adjacent(const Adjacency& adj, uint32_t a, uint32_t b) {
  return std::binary_search(adj.begin(a), adj.end(a), b);
}

// Splices a short chain S into a host chain H between two consecutive host vertices
// H[i], H[i+1] that are adjacent to S's two ends (a detour through S), when the result
// stays within target. Catches the 1-3 vertex leftovers squeezed between parallel chains,
// which have no free chain end next to them.
void insertShortChains(const Adjacency& adj, uint32_t target, size_t max_inserted,
                       std::vector<uint32_t>* chain_of, std::vector<Chain>* chains) {
  std::vector<uint32_t> position_in_chain(chain_of->size(), 0);
  for (const Chain& c : *chains)
    for (size_t i = 0; i < c.size(); ++i) position_in_chain[c[i]] = static_cast<uint32_t>(i);
  std::vector<uint32_t> order;
  for (uint32_t c = 0; c < chains->size(); ++c)
    if ((*chains)[c].size() <= max_inserted) order.push_back(c);
  std::stable_sort(order.begin(), order.end(),
                   [&](uint32_t a, uint32_t b) { return (*chains)[a].size() < (*chains)[b].size(); });
  for (const uint32_t s : order) {
    Chain& small = (*chains)[s];
    if (small.empty()) continue;
    uint32_t best_host = ChainGrower::kNone;
    size_t best_at = 0, best_length = 0;
    bool best_reversed = false;
    // Try S as-is (front next to H[i], back next to H[i+1]) and reversed.
    for (int reversed = 0; reversed < 2; ++reversed) {
      const uint32_t first = reversed ? small.back() : small.front();
      const uint32_t last = reversed ? small.front() : small.back();
      for (const uint32_t* n = adj.begin(first); n != adj.end(first); ++n) {
        const uint32_t host = (*chain_of)[*n];
        if (host == s) continue;
        const Chain& h = (*chains)[host];
        const size_t length = h.size() + small.size();
        if (length > target || length < best_length) continue;
        const size_t i = position_in_chain[*n];
        if (i + 1 >= h.size() || !adjacent(adj, last, h[i + 1])) continue;
        if (length > best_length || host < best_host) {
          best_host = host;
          best_at = i + 1;
          best_length = length;
          best_reversed = reversed;
        }
      }
    }
    if (best_host == ChainGrower::kNone) continue;
    Chain& host = (*chains)[best_host];
    if (best_reversed) std::reverse(small.begin(), small.end());
    host.insert(host.begin() + static_cast<std::ptrdiff_t>(best_at), small.begin(), small.end());
    for (size_t i = 0; i < host.size(); ++i) {
      (*chain_of)[host[i]] = best_host;
      position_in_chain[host[i]] = static_cast<uint32_t>(i);
    }
    small.clear();
  }
  chains->erase(std::remove_if(chains->begin(), chains->end(), [](const Chain& c) { return c.empty(); }),
                chains->end());
}

}  // namespace

namespace {

std::vector<Chain> extractCurvesImpl(uint32_t vertex_count, const std::vector<uint32_t>& triangles,
                                     const float* positions, const CurveOptions& options) {
  const uint32_t target = std::max<uint32_t>(options.target_length, 1);  // 0 would allow no chain
  const Adjacency adj = buildAdjacency(vertex_count, triangles);
  const Vec3 axis = sweepAxis(vertex_count, positions);

  ChainGrower grower(vertex_count, adj, positions, target);
  std::vector<std::pair<double, uint32_t>> seeds(vertex_count);
  for (uint32_t v = 0; v < vertex_count; ++v) seeds[v] = {dot(grower.position(v), axis), v};
  std::sort(seeds.begin(), seeds.end());  // by coordinate, then by index

  std::vector<Chain> chains;
  for (const auto& seed : seeds) {
    if (grower.visited(seed.second)) continue;
    chains.push_back(grower.grow(seed.second, axis, static_cast<uint32_t>(chains.size())));
  }
  // No end-to-end joining pass: a chain only stops short when every neighbour of both
  // its ends is taken by an earlier chain, so two short chains never have adjacent ends.
  if (target > 1) insertShortChains(adj, target, kMaxInserted, &grower.chainOf(), &chains);
  return chains;
}

}  // namespace

std::vector<Chain> extractCurves(uint32_t vertex_count, const std::vector<uint32_t>& triangles,
                                 const float* positions, const CurveOptions& options) {
  // codec/ lets no exception escape; the one possible here is running out of memory,
  // reported as an empty result (which fails coversExactlyOnce for a non-empty mesh).
  try {
    return extractCurvesImpl(vertex_count, triangles, positions, options);
  } catch (const std::bad_alloc&) {
    return {};
  }
}

std::vector<Chain> splitChain(const Chain& chain, uint32_t parts) {
  // No empty pieces: more parts than vertices gives one piece per vertex.
  const size_t count = std::min<size_t>(std::max<uint32_t>(parts, 1), chain.size());
  std::vector<Chain> pieces;
  pieces.reserve(count);
  const size_t base = count ? chain.size() / count : 0;
  const size_t extra = count ? chain.size() % count : 0;  // the first `extra` pieces get one more
  size_t start = 0;
  for (size_t i = 0; i < count; ++i) {
    const size_t length = base + (i < extra ? 1 : 0);
    pieces.emplace_back(chain.begin() + start, chain.begin() + start + length);
    start += length;
  }
  return pieces;
}

bool coversExactlyOnce(uint32_t vertex_count, const std::vector<Chain>& chains) {
  std::vector<bool> seen(vertex_count, false);
  size_t covered = 0;
  for (const Chain& chain : chains)
    for (const uint32_t v : chain) {
      if (v >= vertex_count || seen[v]) return false;
      seen[v] = true;
      ++covered;
    }
  return covered == vertex_count;
}

}  // namespace pdeanim
