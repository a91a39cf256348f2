// pdeanim format — the payload of The curves' static chunks: 'CRVS' (spec §8.3), 'PARM' (§8.4), 'DETL' (§8.5).
#include "format/payloads.h"

#include <algorithm>
#include <string>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/motion_coding.h"
#include "format/payload_util.h"
#include "format/q_coding.h"
#include "format/validate.h"

namespace pdeanim {

// --- 'CRVS' -----------------------------------------------------------------------

MeshNeighbours meshNeighbours(const std::vector<uint32_t>& triangles, uint32_t vertex_count) {
  MeshNeighbours m;
  m.begin.assign(static_cast<size_t>(vertex_count) + 1, 0);
  // Each corner contributes its two other corners (when they differ from it).
  auto forEachPair = [&](auto&& f) {
    for (size_t i = 0; i + 2 < triangles.size(); i += 3)
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = triangles[i + k], b = triangles[i + (k + 1) % 3];
        if (a == b) continue;
        f(a, b);
        f(b, a);
      }
  };
  forEachPair([&](uint32_t a, uint32_t) { ++m.begin[a + 1]; });
  for (uint32_t v = 0; v < vertex_count; ++v) m.begin[v + 1] += m.begin[v];
  std::vector<uint32_t> fill(m.begin.begin(), m.begin.end() - 1);
  m.list.resize(m.begin[vertex_count]);
  forEachPair([&](uint32_t a, uint32_t b) { m.list[fill[a]++] = b; });
  // Sort and deduplicate each vertex's list in place, then compact.
  uint32_t write = 0;
  for (uint32_t v = 0; v < vertex_count; ++v) {
    const uint32_t lo = m.begin[v], hi = m.begin[v + 1];
    std::sort(m.list.begin() + lo, m.list.begin() + hi);
    const uint32_t start = write;
    for (uint32_t i = lo; i < hi; ++i)
      if (i == lo || m.list[i] != m.list[i - 1]) m.list[write++] = m.list[i];
    m.begin[v] = start;
  }
  m.begin[vertex_count] = write;
  m.list.resize(write);
  return m;
}

void encodeCurves(const std::vector<Curve>& curves, std::vector<uint8_t>* out) {
  encodeCurves(curves, nullptr, 0, out);
}

void encodeCurves(const std::vector<Curve>& curves, const std::vector<uint32_t>* triangles, uint32_t vertex_count,
                  std::vector<uint8_t>* out) {
  for (const Curve& c : curves) putVarint(out, static_cast<uint32_t>(c.vertices.size()));  // "Chain_Lengths"
  uint32_t prev_start = 0;
  for (const Curve& c : curves) {  // "Chain_Starts"
    putVarint(out, deltaEncode(prev_start, c.vertices[0]));
    prev_start = c.vertices[0];
  }
  if (triangles == nullptr) {
    for (const Curve& c : curves)  // "Chain_Steps"
      for (size_t n = 1; n < c.vertices.size(); ++n) putVarint(out, deltaEncode(c.vertices[n - 1], c.vertices[n]));
  } else {
    // "Chain_Steps" as neighbour ranks (2.2): every start is visited first, then the
    // steps curve by curve; a step to the r-th unvisited neighbour (ascending) of the
    // previous point is r + 1, any other step 0 and the vertex delta.
    const MeshNeighbours nb = meshNeighbours(*triangles, vertex_count);
    std::vector<uint8_t> visited(vertex_count, 0);
    for (const Curve& c : curves) visited[c.vertices[0]] = 1;
    for (const Curve& c : curves)
      for (size_t n = 1; n < c.vertices.size(); ++n) {
        const uint32_t u = c.vertices[n - 1], w = c.vertices[n];
        uint32_t rank = 0;
        bool found = false;
        for (uint32_t i = nb.begin[u]; i < nb.begin[u + 1]; ++i) {
          const uint32_t x = nb.list[i];
          if (visited[x]) continue;
          if (x == w) {
            found = true;
            break;
          }
          ++rank;
        }
        if (found) {
          putVarint(out, rank + 1);
        } else {
          putVarint(out, 0);
          putVarint(out, deltaEncode(u, w));
        }
        visited[w] = 1;
      }
  }
  for (const Curve& c : curves)  // "Basis_Counts"
    for (const auto& axis : c.bases) putVarint(out, static_cast<uint32_t>(axis.size()));
  for (const Curve& c : curves)  // "Basis_Kinds"
    for (const auto& axis : c.bases)
      for (const SpaceBasis& b : axis) putU8(out, static_cast<uint8_t>(b.kind));
  for (const Curve& c : curves)  // "Basis_K": only for kinds that use K
    for (const auto& axis : c.bases)
      for (const SpaceBasis& b : axis)
        if (b.kind != SpaceKind::Poly) putF32(out, b.k);
}

Status decodeCurves(const uint8_t* p, size_t size, const Header& h, const Limits& limits, std::vector<Curve>* out) {
  return decodeCurves(p, size, h, limits, nullptr, out);
}

Status decodeCurves(const uint8_t* p, size_t size, const Header& h, const Limits& limits,
                    const std::vector<uint32_t>* triangles, std::vector<Curve>* out) {
  ByteReader r(p, size);
  const uint32_t cc = h.curve_count;  // <= limits (validateHeader) and <= vertex_count
  if (!r.need(2ull * cc, "chain lengths and starts")) return r.status();
  out->assign(cc, Curve());
  uint64_t total = 0;
  for (uint32_t c = 0; c < cc; ++c) {  // "Chain_Lengths"
    uint32_t n = 0;
    if (!r.varint(&n)) return r.status();
    if (n == 0) return Status(ErrorCode::Corrupt, "curve " + std::to_string(c) + " has length 0");
    total += n;
    if (total > h.vertex_count)
      return Status(ErrorCode::Corrupt, "chain lengths add up to more than vertex_count " + std::to_string(h.vertex_count));
  }
  if (total != h.vertex_count)
    return Status(ErrorCode::Corrupt, "chain lengths add up to " + std::to_string(total) + ", vertex_count is " +
                                          std::to_string(h.vertex_count));
  // Re-read the lengths now that their sum is known to be sane, and size the chains.
  ByteReader lengths(p, size);
  for (uint32_t c = 0; c < cc; ++c) {
    uint32_t n = 0;
    lengths.varint(&n);
    (*out)[c].vertices.assign(n, 0);
  }
  uint32_t prev_start = 0;
  for (uint32_t c = 0; c < cc; ++c) {  // "Chain_Starts"
    uint32_t z = 0;
    r.varint(&z);
    prev_start = deltaDecode(prev_start, z);
    (*out)[c].vertices[0] = prev_start;
  }
  if (!r.need(total - cc, "chain steps")) return r.status();
  if (triangles == nullptr) {
    for (uint32_t c = 0; c < cc && r.ok(); ++c) {  // "Chain_Steps"
      auto& v = (*out)[c].vertices;
      for (size_t n = 1; n < v.size(); ++n) {
        uint32_t z = 0;
        r.varint(&z);
        v[n] = deltaDecode(v[n - 1], z);
      }
    }
  } else {
    // Neighbour ranks (2.2). Each visited vertex is checked here (the walk needs it):
    // a vertex on two curves is Corrupt before validateChains sees the chains.
    if (!r.ok()) return r.status();
    const uint32_t vc = h.vertex_count;
    const MeshNeighbours nb = meshNeighbours(*triangles, vc);
    std::vector<uint8_t> visited(vc, 0);
    for (uint32_t c = 0; c < cc; ++c) {
      const uint32_t s0 = (*out)[c].vertices[0];
      if (s0 >= vc || visited[s0])
        return Status(ErrorCode::Corrupt, "curve " + std::to_string(c) + ": start vertex " + std::to_string(s0) +
                                              (s0 >= vc ? " >= vertex_count" : " starts another curve too"));
      visited[s0] = 1;
    }
    for (uint32_t c = 0; c < cc && r.ok(); ++c) {  // "Chain_Steps"
      auto& v = (*out)[c].vertices;
      for (size_t n = 1; n < v.size(); ++n) {
        const uint32_t u = v[n - 1];
        uint32_t z = 0;
        if (!r.varint(&z)) return r.status();
        uint32_t w = 0;
        if (z == 0) {
          uint32_t d = 0;
          if (!r.varint(&d)) return r.status();
          w = deltaDecode(u, d);
          if (w >= vc)
            return Status(ErrorCode::Corrupt, "curve " + std::to_string(c) + ": point " + std::to_string(n) +
                                                  " is vertex " + std::to_string(w) + " >= vertex_count");
          for (uint32_t i = nb.begin[u]; i < nb.begin[u + 1]; ++i)
            if (nb.list[i] == w && !visited[w])
              return Status(ErrorCode::Corrupt, "curve " + std::to_string(c) + ": point " + std::to_string(n) +
                                                    " is an unvisited neighbour stored as a delta (it has a rank)");
        } else {
          uint32_t rank = z - 1;
          bool found = false;
          for (uint32_t i = nb.begin[u]; i < nb.begin[u + 1]; ++i) {
            if (visited[nb.list[i]]) continue;
            if (rank == 0) {
              w = nb.list[i];
              found = true;
              break;
            }
            --rank;
          }
          if (!found)
            return Status(ErrorCode::Corrupt, "curve " + std::to_string(c) + ": point " + std::to_string(n) +
                                                  ": neighbour rank " + std::to_string(z - 1) + " but vertex " +
                                                  std::to_string(u) + " has fewer unvisited neighbours");
        }
        if (visited[w])
          return Status(ErrorCode::Corrupt, "curve " + std::to_string(c) + ": vertex " + std::to_string(w) +
                                                " lies on an earlier curve or point");
        visited[w] = 1;
        v[n] = w;
      }
    }
  }
  if (!r.ok()) return r.status();
  const size_t basis_begin = r.position();
  if (!r.need(3ull * cc, "basis counts")) return r.status();
  uint64_t basis_total = 0;
  for (uint32_t c = 0; c < cc; ++c) {  // "Basis_Counts"
    for (int a = 0; a < 3; ++a) {
      uint32_t n = 0;
      if (!r.varint(&n)) return r.status();
      if (n > limits.max_bases_per_curve_axis || n > 256)
        return Status(ErrorCode::LimitExceeded, "curve " + std::to_string(c) + ": basis count " + std::to_string(n) +
                                                    " exceeds the limit");
      basis_total += n;
    }
  }
  if (!r.need(basis_total, "basis kinds")) return r.status();
  // Counts are sane for the bytes left: size the basis arrays from a second pass.
  ByteReader counts(p + basis_begin, size - basis_begin);
  for (uint32_t c = 0; c < cc; ++c)
    for (int a = 0; a < 3; ++a) {
      uint32_t n = 0;
      counts.varint(&n);
      (*out)[c].bases[a].resize(n);
    }
  uint64_t with_k = 0;
  for (uint32_t c = 0; c < cc; ++c)  // "Basis_Kinds"
    for (auto& axis : (*out)[c].bases)
      for (SpaceBasis& b : axis) {
        uint8_t kind = 0;
        r.u8(&kind);
        if (kind >= kSpaceKindCount)
          return Status(ErrorCode::Corrupt, "curve " + std::to_string(c) + ": space kind " + std::to_string(kind) +
                                                " is not 0..2");
        b.kind = static_cast<SpaceKind>(kind);
        if (b.kind != SpaceKind::Poly) ++with_k;
      }
  if (!r.need(4 * with_k, "basis K values")) return r.status();
  for (uint32_t c = 0; c < cc; ++c)  // "Basis_K"
    for (auto& axis : (*out)[c].bases)
      for (SpaceBasis& b : axis)
        if (b.kind != SpaceKind::Poly) r.f32(&b.k);
  return finishReader(r);
}


// --- 'PARM' -----------------------------------------------------------------------

void encodeParams(const std::vector<Curve>& curves, std::vector<uint8_t>* out) {
  for (const Curve& c : curves) putU8(out, static_cast<uint8_t>(c.param));  // "Param_Kinds"
  for (const Curve& c : curves) {  // "U_Deltas": each array (one per axis for PerAxis) from 0
    const size_t n = c.vertices.size();
    const size_t arrays = c.param == ParamKind::Chord ? 1 : 3;
    for (size_t a = 0; a < arrays; ++a) {
      uint32_t prev = 0;
      for (size_t i = 0; i < n; ++i) {
        const uint32_t u = c.uq[a * n + i];
        putVarint(out, deltaEncode(prev, u));
        prev = u;
      }
    }
  }
}

Status decodeParams(const uint8_t* p, size_t size, std::vector<Curve>* curves) {
  ByteReader r(p, size);
  if (!r.need(curves->size(), "param kinds")) return r.status();
  uint64_t total = 0;
  for (size_t c = 0; c < curves->size(); ++c) {  // "Param_Kinds"
    uint8_t kind = 0;
    r.u8(&kind);
    if (kind > 1)
      return Status(ErrorCode::Corrupt, "curve " + std::to_string(c) + ": param kind " + std::to_string(kind) + " is not 0 or 1");
    Curve& curve = (*curves)[c];
    curve.param = static_cast<ParamKind>(kind);
    total += curve.vertices.size() * (kind == 0 ? 1 : 3);
  }
  if (!r.need(total, "u values")) return r.status();
  for (Curve& c : *curves) {  // "U_Deltas"
    const size_t n = c.vertices.size();
    const size_t arrays = c.param == ParamKind::Chord ? 1 : 3;
    c.uq.assign(arrays * n, 0);
    for (size_t a = 0; a < arrays; ++a) {
      uint32_t prev = 0;
      for (size_t i = 0; i < n; ++i) {
        uint32_t z = 0;
        r.varint(&z);
        prev = deltaDecode(prev, z);
        c.uq[a * n + i] = prev;
      }
    }
    if (!r.ok()) return r.status();
  }
  return finishReader(r);
}

// --- 'DETL' -----------------------------------------------------------------------

void encodeDetail(const std::vector<Curve>& curves, std::vector<uint8_t>* out) {
  for (const Curve& c : curves) putU8(out, c.offsets.empty() ? 0 : 1);  // "Offset_Flags"
  for (const Curve& c : curves)  // "Offset_Exps"
    if (!c.offsets.empty()) putU8(out, static_cast<uint8_t>(c.offset_exp));
  for (const Curve& c : curves)  // "Offsets"
    for (int32_t v : c.offsets) putZigzag(out, v);
}

Status decodeDetail(const uint8_t* p, size_t size, std::vector<Curve>* curves) {
  ByteReader r(p, size);
  if (!r.need(curves->size(), "offset flags")) return r.status();
  uint64_t with = 0, values = 0;
  std::vector<uint8_t> flags(curves->size());
  for (size_t c = 0; c < curves->size(); ++c) {  // "Offset_Flags"
    r.u8(&flags[c]);
    if (flags[c] > 1)
      return Status(ErrorCode::Corrupt, "curve " + std::to_string(c) + ": offset flag " + std::to_string(flags[c]) +
                                            " is not 0 or 1");
    if (flags[c]) {
      ++with;
      values += 3 * (*curves)[c].vertices.size();
    }
  }
  if (!r.need(with + values, "offsets")) return r.status();
  for (size_t c = 0; c < curves->size(); ++c) {  // "Offset_Exps"
    Curve& curve = (*curves)[c];
    curve.offset_exp = 0;
    curve.offsets.clear();
    if (!flags[c]) continue;
    uint8_t e = 0;
    r.u8(&e);
    curve.offset_exp = static_cast<int8_t>(e);
  }
  for (size_t c = 0; c < curves->size(); ++c) {  // "Offsets"
    if (!flags[c]) continue;
    Curve& curve = (*curves)[c];
    curve.offsets.assign(3 * curve.vertices.size(), 0);
    for (int32_t& v : curve.offsets) r.zigzag(&v);
    if (!r.ok()) break;
  }
  return finishReader(r);
}

}  // namespace pdeanim
