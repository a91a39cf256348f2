#include "format/payloads.h"

#include <meshoptimizer.h>

#include <algorithm>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/motion_coding.h"
#include "format/q_coding.h"
#include "format/validate.h"

namespace pdeanim {
namespace {

Status trailing(const ByteReader& r) {
  return Status(ErrorCode::Corrupt, std::to_string(r.remaining()) + " unexpected bytes at the end of the payload");
}

Status finishReader(const ByteReader& r) {
  if (!r.ok()) return r.status();
  if (!r.atEnd()) return trailing(r);
  return Status();
}

}  // namespace

// --- 'HEAD' -----------------------------------------------------------------------

void encodeHead(const Header& h, std::vector<uint8_t>* out) {
  putLE32(out, h.flags);
  putLE32(out, h.vertex_count);
  putLE32(out, h.triangle_count);
  putLE32(out, h.curve_count);
  putLE32(out, h.segment_count);
  putLE32(out, h.frame_count);
  putF64(out, h.fps);
  putF64(out, h.t_start);
  putF64(out, h.t_end);
  for (float v : h.bbox_min) putF32(out, v);
  for (float v : h.bbox_max) putF32(out, v);
  putF32(out, h.max_error);
  putF32(out, h.error_bound);
  putU8(out, h.u_bits);
  putU8(out, h.param);
  putLE16(out, 0);  // "Reserved"
}

Status decodeHead(const uint8_t* p, size_t size, Header* h) {
  if (size != kHeadPayloadSize)
    return Status(size < kHeadPayloadSize ? ErrorCode::Truncated : ErrorCode::Corrupt,
                  "payload is " + std::to_string(size) + " bytes, 'HEAD' v1.0 is " + std::to_string(kHeadPayloadSize));
  ByteReader r(p, size);
  r.le32(&h->flags);           // "Header_Flags"
  r.le32(&h->vertex_count);    // "Vertex_Count"
  r.le32(&h->triangle_count);  // "Triangle_Count"
  r.le32(&h->curve_count);     // "Curve_Count"
  r.le32(&h->segment_count);   // "Segment_Count"
  r.le32(&h->frame_count);     // "Frame_Count"
  r.f64(&h->fps);              // "Fps"
  r.f64(&h->t_start);          // "T_Start"
  r.f64(&h->t_end);            // "T_End"
  for (float& v : h->bbox_min) r.f32(&v);  // "Bbox_Min"
  for (float& v : h->bbox_max) r.f32(&v);  // "Bbox_Max"
  r.f32(&h->max_error);        // "Max_Error"
  r.f32(&h->error_bound);      // "Error_Bound"
  r.u8(&h->u_bits);            // "U_Bits"
  r.u8(&h->param);             // "Param"
  uint16_t reserved = 0;
  r.le16(&reserved);           // "Reserved"
  PDEANIM_RETURN_IF_ERROR(finishReader(r));
  if (reserved != 0) return Status(ErrorCode::ReservedBitSet, "reserved field at payload byte 82 is not 0");
  return Status();
}

// --- 'TOPO' -----------------------------------------------------------------------

void encodeTopo(const std::vector<uint32_t>& t, std::vector<uint8_t>* out) {
  putU8(out, kTopoMethodDelta);
  uint32_t prev_a = 0;
  for (size_t i = 0; i + 2 < t.size(); i += 3) {
    putVarint(out, deltaEncode(prev_a, t[i]));   // a - previous a
    putVarint(out, deltaEncode(t[i], t[i + 1])); // b - a
    putVarint(out, deltaEncode(t[i], t[i + 2])); // c - a
    prev_a = t[i];
  }
}

namespace {

// The index codec's output version is a process-wide setting of meshoptimizer; set it
// once (thread-safe static initialization). The stream's first byte is checked anyway.
void setMeshoptIndexVersion() {
  static const bool once = [] {
    meshopt_encodeIndexVersion(kTopoMeshoptHeader & 0x0f);
    return true;
  }();
  (void)once;
}

}  // namespace

bool encodeTopoMeshopt(const std::vector<uint32_t>& t, std::vector<uint8_t>* out) {
  if (t.size() % 3 != 0) return false;
  setMeshoptIndexVersion();
  size_t vertex_bound = 0;  // only sizes the worst case
  for (uint32_t v : t) vertex_bound = std::max<size_t>(vertex_bound, size_t{v} + 1);
  std::vector<uint8_t> stream(meshopt_encodeIndexBufferBound(t.size(), vertex_bound));
  const size_t n = meshopt_encodeIndexBuffer(stream.data(), stream.size(), t.data(), t.size());
  if (n == 0 || stream[0] != kTopoMeshoptHeader) return false;
  stream.resize(n);
  std::vector<uint32_t> back(t.size());
  if (meshopt_decodeIndexBuffer(back.data(), back.size(), sizeof(uint32_t), stream.data(), stream.size()) != 0 ||
      back != t)
    return false;
  putU8(out, kTopoMethodMeshopt);
  out->insert(out->end(), stream.begin(), stream.end());
  return true;
}

std::vector<uint32_t> rotateTrianglesForTopo(std::vector<uint32_t> t) {
  if (t.size() % 3 != 0) return t;
  setMeshoptIndexVersion();
  size_t vertex_bound = 0;
  for (uint32_t v : t) vertex_bound = std::max<size_t>(vertex_bound, size_t{v} + 1);
  std::vector<uint8_t> stream(meshopt_encodeIndexBufferBound(t.size(), vertex_bound));
  std::vector<uint32_t> back(t.size());
  for (int pass = 0; pass < 4; ++pass) {
    const size_t n = meshopt_encodeIndexBuffer(stream.data(), stream.size(), t.data(), t.size());
    if (n == 0 || meshopt_decodeIndexBuffer(back.data(), back.size(), sizeof(uint32_t), stream.data(), n) != 0) break;
    if (back == t) break;
    t.swap(back);
  }
  return t;
}

Status decodeTopo(const uint8_t* p, size_t size, const Header& h, bool meshopt_allowed, std::vector<uint32_t>* out,
                  uint8_t* method_out) {
  ByteReader r(p, size);
  uint8_t method = 0;
  r.u8(&method);  // "Topology_Method"
  if (!r.ok()) return r.status();
  if (method_out) *method_out = method;
  const uint64_t count = 3ull * h.triangle_count;  // triangle_count <= limits (validateHeader)
  if (method == kTopoMethodMeshopt) {
    if (!meshopt_allowed)
      return Status(ErrorCode::Corrupt, "topology method 1 (meshoptimizer) in a file before version 2.2");
    // "Meshopt_Stream": the rest of the payload. Its smallest valid size is the header
    // byte, one code byte per triangle and the codeaux table; checked before allocating.
    const size_t stream_size = size - 1;
    if (stream_size < uint64_t{1} + h.triangle_count + kTopoMeshoptTail)
      return Status(ErrorCode::Truncated, "meshoptimizer index stream of " + std::to_string(stream_size) +
                                              " bytes, " + std::to_string(h.triangle_count) + " triangles need at least " +
                                              std::to_string(1 + uint64_t{h.triangle_count} + kTopoMeshoptTail));
    const uint8_t* stream = p + 1;
    if (stream[0] != kTopoMeshoptHeader)
      return Status(ErrorCode::Corrupt, "meshoptimizer index stream header byte " + std::to_string(stream[0]) +
                                            " is not 0xe1 (index codec version 1)");
    // EXT_meshopt_compression: the codeaux table's last two bytes are 0 and no other
    // nibble is 0xf (meshoptimizer's decoder does not check this; a second decoder
    // following the extension's text need not accept such a table).
    const uint8_t* codeaux = stream + stream_size - kTopoMeshoptTail;
    for (size_t i = 0; i < kTopoMeshoptTail; ++i) {
      const bool bad = i >= kTopoMeshoptTail - 2 ? codeaux[i] != 0
                                                 : ((codeaux[i] & 0x0f) == 0x0f || (codeaux[i] >> 4) == 0x0f);
      if (bad)
        return Status(ErrorCode::Corrupt, "meshoptimizer index stream: codeaux table byte " + std::to_string(i) + " (" +
                                              std::to_string(codeaux[i]) + ") is not allowed");
    }
    out->assign(count, 0);
    // Safe on untrusted input (meshoptimizer.h); it also fails unless the stream ends
    // exactly at its codeaux table. Indices are checked against vertex_count afterwards
    // (validateTriangles): the decoder can produce any 32-bit value.
    const int rc = meshopt_decodeIndexBuffer(out->data(), count, sizeof(uint32_t), stream, stream_size);
    if (rc != 0) {
      out->clear();
      return Status(ErrorCode::Corrupt, "meshoptimizer index stream does not decode (meshopt_decodeIndexBuffer " +
                                            std::to_string(rc) + ")");
    }
    return Status();
  }
  if (method != kTopoMethodDelta)
    return Status(ErrorCode::UnsupportedVersion, "topology method " + std::to_string(method) + " is not defined in v2.2");
  if (!r.need(count, "triangle indices")) return r.status();  // one byte per varint at least
  out->assign(count, 0);
  uint32_t prev_a = 0;
  for (uint64_t i = 0; i < count && r.ok(); i += 3) {
    uint32_t za = 0, zb = 0, zc = 0;
    r.varint(&za);
    r.varint(&zb);
    r.varint(&zc);
    const uint32_t a = deltaDecode(prev_a, za);
    (*out)[i] = a;
    (*out)[i + 1] = deltaDecode(a, zb);
    (*out)[i + 2] = deltaDecode(a, zc);
    prev_a = a;
  }
  return finishReader(r);
}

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

// --- 'SEGM' -----------------------------------------------------------------------

// "Q_Prediction" (spec 8.7): within one segment, curve, axis and basis, a Hermite term
// with stored coefficients that follows another one of the same chain stores
// q - predict(q_prev) (32-bit wrap-around), predict() rescaling q_prev to this term's
// step. Returns per term the index of the term it is predicted from, or -1.
std::vector<int64_t> hermitePredictors(const Segment& s) {
  std::vector<int64_t> pred(s.terms.size(), -1);
  for (size_t slot = 0; slot + 1 < s.term_offsets.size(); ++slot) {
    int64_t last[256];
    for (int64_t& v : last) v = -1;
    for (uint32_t i = s.term_offsets[slot]; i < s.term_offsets[slot + 1] && i < s.terms.size(); ++i) {
      const Term& t = s.terms[i];
      if (t.time < TimeKind::HermiteStart) continue;
      if (!timeKindHasCoefficients(t.time)) {  // HermiteCont, ValueCont
        last[t.basis] = -1;
        continue;
      }
      // (2.2) A Value term is predicted from the previous Value term of its chain only.
      const int64_t p = last[t.basis];
      if (p >= 0 && timeKindIsValue(s.terms[static_cast<size_t>(p)].time) == timeKindIsValue(t.time)) pred[i] = p;
      last[t.basis] = static_cast<int64_t>(i);
    }
  }
  return pred;
}

// The prediction of coefficient q (at step s_prev) for a term at step s: q * 2^(s_prev - s)
// as 32-bit wrap-around for a finer step, an arithmetic (floor) shift for a coarser one.
uint32_t predictQ(int32_t q, int s_prev, int s) {
  const int d = s_prev - s;
  if (d >= 0) return d >= 32 ? 0u : static_cast<uint32_t>(q) << d;
  const int r = -d >= 31 ? 31 : -d;
  return static_cast<uint32_t>(q >> r);  // arithmetic shift of a negative value (C++20-defined, gcc/clang always)
}

// "Q_Context" inputs of each term with coefficients, in term order (q_coding.h).
std::vector<QTermInfo> qTermInfo(const Segment& s, const std::vector<int64_t>& pred) {
  std::vector<QTermInfo> info;
  info.reserve(s.terms.size());
  for (size_t slot = 0; slot + 1 < s.term_offsets.size(); ++slot) {
    int64_t last = -1;  // the previous coded term of this curve and axis
    for (uint32_t i = s.term_offsets[slot]; i < s.term_offsets[slot + 1] && i < s.terms.size(); ++i) {
      const Term& t = s.terms[i];
      if (!timeKindHasCoefficients(t.time)) continue;
      QTermInfo q;
      q.neighbour = last;
      q.step = t.step_exp;
      q.group = pred[i] >= 0 ? 0 : (t.time >= TimeKind::HermiteStart ? 1 : 2);
      q.count = static_cast<uint8_t>(timeKindCoefficientCount(t.time));
      last = static_cast<int64_t>(info.size());
      info.push_back(q);
    }
  }
  return info;
}

// Coefficient-major over the terms that store coefficient j (2.2: ValueStart and
// ValueKnot store j = 0..3 only). With all_slots (the range coder's layout) every term
// has 8 slots, the uncoded ones 0; without (byte planes) only the stored values.
std::vector<int32_t> qResiduals(const Segment& s, const std::vector<int64_t>& pred, bool all_slots) {
  std::vector<int32_t> res;
  res.reserve(8 * s.terms.size());
  for (int j = 0; j < 8; ++j)
    for (size_t i = 0; i < s.terms.size(); ++i) {
      const Term& t = s.terms[i];
      if (!timeKindHasCoefficients(t.time)) continue;
      if (j >= timeKindCoefficientCount(t.time)) {
        if (all_slots) res.push_back(0);
        continue;
      }
      uint32_t v = static_cast<uint32_t>(t.q[j]);
      if (pred[i] >= 0) {
        const Term& p = s.terms[static_cast<size_t>(pred[i])];
        v -= predictQ(p.q[j], p.step_exp, t.step_exp);
      }
      res.push_back(static_cast<int32_t>(v));
    }
  return res;
}

void setQFromResiduals(const std::vector<int32_t>& res, const std::vector<int64_t>& pred, Segment* s) {
  size_t n = 0;
  for (const Term& t : s->terms) n += timeKindHasCoefficients(t.time);
  size_t k = 0;
  for (Term& t : s->terms) {
    if (!timeKindHasCoefficients(t.time)) continue;
    for (int j = 0; j < 8; ++j) t.q[j] = res[j * n + k];
    ++k;
  }
  // Undo "Q_Prediction": predictors come earlier in term order, so they are final.
  for (size_t i = 0; i < s->terms.size(); ++i) {
    if (pred[i] < 0) continue;
    const Term& p = s->terms[static_cast<size_t>(pred[i])];
    for (int j = 0; j < 8; ++j)
      s->terms[i].q[j] = static_cast<int32_t>(static_cast<uint32_t>(s->terms[i].q[j]) +
                                              predictQ(p.q[j], p.step_exp, s->terms[i].step_exp));
  }
}

Status decodeSegmentCounts(ByteReader* r, const uint8_t* p, size_t size, uint32_t curve_count, const Limits& limits,
                           Segment* s, uint64_t* total_terms) {
  r->f64(&s->t0);           // "T0"
  r->f64(&s->t1);           // "T1"
  r->le32(&s->frame_begin); // "Frame_Begin"
  r->le32(&s->frame_end);   // "Frame_End"
  const uint64_t slots = 3ull * curve_count;
  if (!r->need(slots, "term counts")) return r->status();
  // First pass over the counts: limits and total, before anything is sized.
  const size_t counts_begin = r->position();
  uint64_t total = 0;
  for (uint64_t i = 0; i < slots; ++i) {
    uint32_t n = 0;
    if (!r->varint(&n)) return r->status();
    if (n > limits.max_terms_per_curve_axis)
      return Status(ErrorCode::LimitExceeded, "curve " + std::to_string(i / 3) + " axis " + std::to_string(i % 3) +
                                                  ": term count " + std::to_string(n) + " exceeds the limit of " +
                                                  std::to_string(limits.max_terms_per_curve_axis));
    total += n;
  }
  s->term_offsets.assign(slots + 1, 0);  // slots <= the bytes checked above
  ByteReader counts(p + counts_begin, size - counts_begin);
  for (uint64_t i = 0; i < slots; ++i) {
    uint32_t n = 0;
    counts.varint(&n);
    s->term_offsets[i + 1] = s->term_offsets[i] + n;  // total < 2^32: slots * max_terms_per_curve_axis
  }
  *total_terms = total;
  return Status();
}

void encodeSegment(const Segment& s, std::vector<uint8_t>* out) { encodeSegment(s, QCoding::Planes, out); }

void encodeSegment(const Segment& s, QCoding coding, std::vector<uint8_t>* out) {
  putF64(out, s.t0);
  putF64(out, s.t1);
  putLE32(out, s.frame_begin);
  putLE32(out, s.frame_end);
  for (size_t i = 0; i + 1 < s.term_offsets.size(); ++i)  // "Term_Counts"
    putVarint(out, s.term_offsets[i + 1] - s.term_offsets[i]);
  for (const Term& t : s.terms) putU8(out, t.basis);  // "Term_Basis"
  for (const Term& t : s.terms) putU8(out, static_cast<uint8_t>(t.time));  // "Term_Time"
  for (const Term& t : s.terms)  // "Term_M"
    if (timeKindHasM(t.time)) putF32(out, t.m);
  for (const Term& t : s.terms)  // "Term_Step"
    if (timeKindHasCoefficients(t.time)) putU8(out, static_cast<uint8_t>(t.step_exp));
  // "Q_Bytes" and "Q_Planes": the zigzag values of all q, coefficient-major (every term's
  // q[0], then every term's q[1], ...), as Q_Bytes byte planes (all low bytes first).
  // Planes, not 8 varints per term, because each plane holds bytes of one kind and
  // similar coefficients are adjacent, which zstd exploits (spec/rationale.md, "Q_Bytes").
  // Or (2.1) "Q_Bytes" 5 and "Q_Stream": the same residuals range coded (q_coding.h).
  const std::vector<int64_t> pred = hermitePredictors(s);
  const std::vector<int32_t> res = qResiduals(s, pred, coding == QCoding::Coded);
  if (coding == QCoding::Coded) {
    putU8(out, kQBytesCoded);
    encodeQStream(res, qTermInfo(s, pred), out);
    return;
  }
  uint32_t all = 0;
  for (int32_t v : res) all |= zigzagEncode(v);
  uint8_t planes = 0;  // the fewest bytes that hold every value
  for (uint32_t v = all; v != 0; v >>= 8) ++planes;
  putU8(out, planes);
  for (uint8_t p = 0; p < planes; ++p)
    for (int32_t v : res) putU8(out, static_cast<uint8_t>(zigzagEncode(v) >> (8 * p)));
}

Status decodeSegment(const uint8_t* p, size_t size, uint32_t curve_count, const Limits& limits, uint16_t version_minor,
                     Segment* s, bool* used_q_stream) {
  const bool q_stream_allowed = version_minor >= 1;
  if (used_q_stream) *used_q_stream = false;
  ByteReader r(p, size);
  uint64_t total = 0;
  PDEANIM_RETURN_IF_ERROR(decodeSegmentCounts(&r, p, size, curve_count, limits, s, &total));
  if (!r.need(total * kMinTermBytes, "terms")) return r.status();
  s->terms.assign(total, Term());
  for (Term& t : s->terms) r.u8(&t.basis);  // "Term_Basis"
  uint64_t with_m = 0, with_q = 0, q_values = 0;
  for (size_t i = 0; i < s->terms.size(); ++i) {  // "Term_Time"
    uint8_t kind = 0;
    r.u8(&kind);
    if (!timeKindDefined(kind))
      return Status(ErrorCode::Corrupt, "term " + std::to_string(i) + ": time kind " + std::to_string(kind) +
                                            " is not 0..6 or 8..10");
    s->terms[i].time = static_cast<TimeKind>(kind);
    if (version_minor < timeKindMinVersionMinor(s->terms[i].time))
      return Status(ErrorCode::Corrupt, "term " + std::to_string(i) + ": time kind " + std::to_string(kind) +
                                            " is defined from version 2." +
                                            std::to_string(timeKindMinVersionMinor(s->terms[i].time)) + ", the file is 2." +
                                            std::to_string(version_minor));
    with_m += timeKindHasM(s->terms[i].time);
    with_q += timeKindHasCoefficients(s->terms[i].time);
    q_values += static_cast<uint64_t>(timeKindCoefficientCount(s->terms[i].time));
  }
  if (!r.need(4 * with_m + with_q + 1, "term M, step and q values")) return r.status();
  for (Term& t : s->terms)  // "Term_M"
    if (timeKindHasM(t.time)) r.f32(&t.m);
  for (Term& t : s->terms) {  // "Term_Step"
    if (!timeKindHasCoefficients(t.time)) continue;
    uint8_t b = 0;
    r.u8(&b);
    t.step_exp = static_cast<int8_t>(b);
  }
  uint8_t planes = 0;
  r.u8(&planes);  // "Q_Bytes"
  if (!r.ok()) return r.status();
  if (planes > 4 && (planes != kQBytesCoded || !q_stream_allowed))
    return Status(ErrorCode::Corrupt, "Q_Bytes " + std::to_string(planes) +
                                          (q_stream_allowed ? " is not 0..4 or 5" : " is not 0..4 (5 is defined from version 2.1)"));
  const std::vector<int64_t> pred = hermitePredictors(*s);
  if (planes == kQBytesCoded) {  // "Q_Stream": the rest of the payload
    if (used_q_stream) *used_q_stream = true;
    std::vector<int32_t> res;
    const uint8_t* stream = nullptr;
    const size_t stream_size = r.remaining();
    r.bytes(stream_size, &stream);
    PDEANIM_RETURN_IF_ERROR(withContext(decodeQStream(stream, stream_size, qTermInfo(*s, pred), &res), "Q_Stream"));
    setQFromResiduals(res, pred, s);
    return finishReader(r);
  } else {
    const uint64_t values = q_values;
    const uint8_t* plane = nullptr;
    if (!r.bytes(static_cast<size_t>(planes * values), &plane)) return r.status();  // "Q_Planes"
    uint32_t top = 0;  // OR of the highest plane: must be non-zero (Q_Bytes minimal)
    size_t k = 0;
    for (int j = 0; j < 8; ++j)
      for (Term& t : s->terms) {
        if (j >= timeKindCoefficientCount(t.time)) continue;
        uint32_t z = 0;
        for (uint8_t p = 0; p < planes; ++p) z |= static_cast<uint32_t>(plane[p * values + k]) << (8 * p);
        if (planes > 0) top |= plane[(planes - 1) * values + k];
        t.q[j] = zigzagDecode(z);
        ++k;
      }
    if (planes > 0 && top == 0) return Status(ErrorCode::Corrupt, "Q_Bytes " + std::to_string(planes) + " is not minimal");
  }
  // Undo "Q_Prediction": predictors come earlier in term order, so they are final.
  for (size_t i = 0; i < s->terms.size(); ++i) {
    if (pred[i] < 0) continue;
    const Term& p = s->terms[static_cast<size_t>(pred[i])];
    for (int j = 0; j < timeKindCoefficientCount(s->terms[i].time); ++j)
      s->terms[i].q[j] = static_cast<int32_t>(static_cast<uint32_t>(s->terms[i].q[j]) +
                                              predictQ(p.q[j], p.step_exp, s->terms[i].step_exp));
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

// --- 'PART' and 'MOTN' (2.0) ------------------------------------------------------

void encodeParts(const Motion& m, std::vector<uint8_t>* out) { encodeParts(m, nullptr, out); }

void encodeParts(const Motion& m, const std::vector<Curve>* curves, std::vector<uint8_t>* out) {
  putLE32(out, m.part_count);                      // "Part_Count"
  for (const auto& c : m.pivot)                    // "Pivots"
    for (float v : c) putF32(out, v);
  if (curves == nullptr) {
    for (uint32_t p : m.vertex_part) putVarint(out, p);  // "Vertex_Parts"
    return;
  }
  // "Vertex_Parts" in chain order (2.2): 0 = the previous point's part, else part + 1.
  uint32_t prev = 0;
  for (const Curve& c : *curves)
    for (uint32_t v : c.vertices) {
      const uint32_t part = m.vertex_part[v];
      putVarint(out, part == prev ? 0 : part + 1);
      prev = part;
    }
}

Status decodeParts(const uint8_t* p, size_t size, const Header& h, Motion* m) {
  return decodeParts(p, size, h, nullptr, m);
}

Status decodeParts(const uint8_t* p, size_t size, const Header& h, const std::vector<Curve>* curves, Motion* m) {
  ByteReader r(p, size);
  *m = Motion();
  r.le32(&m->part_count);
  if (!r.ok()) return r.status();
  if (m->part_count == 0 || m->part_count > h.vertex_count)
    return Status(ErrorCode::Corrupt, "part count " + std::to_string(m->part_count) + " is not in 1..vertex_count " +
                                          std::to_string(h.vertex_count));
  if (!r.need(12ull * m->part_count + h.vertex_count, "pivots and vertex parts")) return r.status();
  m->pivot.resize(m->part_count);
  for (auto& c : m->pivot)
    for (float& v : c) r.f32(&v);
  m->vertex_part.resize(h.vertex_count);
  if (curves == nullptr) {
    for (uint32_t& v : m->vertex_part) r.varint(&v);
    return finishReader(r);
  }
  // Chain order (2.2); the chains are a validated permutation of the vertices.
  uint32_t prev = 0;
  for (const Curve& c : *curves)
    for (uint32_t v : c.vertices) {
      uint32_t z = 0;
      if (!r.varint(&z)) return r.status();
      if (z != 0) {
        if (z - 1 == prev)
          return Status(ErrorCode::Corrupt, "vertex " + std::to_string(v) + ": part " + std::to_string(z - 1) +
                                                " stored explicitly, but it is the previous point's (stored as 0)");
        prev = z - 1;  // < part_count is validateMotion's check, like the vertex-order layout's
      }
      m->vertex_part[v] = prev;
    }
  return finishReader(r);
}

namespace {
// The prediction of knot k of one channel from the knots before it ("Predictor").
inline int64_t predictKnot(const int32_t* q, uint32_t k, uint8_t order) {
  if (order == 0 || k == 0) return 0;
  if (order == 1 || k == 1) return q[3 * (k - 1)];
  return 2 * int64_t(q[3 * (k - 1)]) - q[3 * (k - 2)];
}
// Channel c of part p: c 0..2 rotation axes, 3..5 translation axes; stride 3 in the array.
// (const Motion: a const pointer for the writer; Motion: a writable one for the reader.)
template <class M>
inline auto channel(M& m, uint32_t p, int c) -> decltype(m.rot.data()) {
  return (c < 3 ? m.rot.data() : m.trans.data()) + m.at(p, 0) + (c % 3);
}
}  // namespace

void encodeMotion(const Motion& m, std::vector<uint8_t>* out) { encodeMotion(m, MotionCoding::Varints, out); }

void encodeMotion(const Motion& m, MotionCoding coding, std::vector<uint8_t>* out) {
  putLE32(out, m.knot_count);                          // "Knot_Count"
  putLE32(out, m.knot_step);                           // "Knot_Step"
  putU8(out, static_cast<uint8_t>(m.trans_exp));       // "Trans_Exp"
  for (int8_t e : m.rot_exp) putU8(out, static_cast<uint8_t>(e));  // "Rot_Exps"
  if (coding == MotionCoding::Stream) {  // (2.2) "Motion_Coding" 3, then "Motion_Stream"
    putU8(out, kMotionCodingStream);
    encodeMotionStream(m, out);
    return;
  }
  for (uint32_t p = 0; p < m.part_count; ++p) {
    for (int c = 0; c < 6; ++c) {
      const int32_t* q = channel(m, p, c);
      // The predictor whose residuals take the fewest varint bytes (ties: lower order).
      uint8_t best = 0;
      size_t best_bytes = SIZE_MAX;
      for (uint8_t order = 0; order <= 2; ++order) {
        size_t bytes = 0;
        for (uint32_t k = 0; k < m.knot_count; ++k)
          bytes += varintSize(zigzagEncode(static_cast<int32_t>(q[3 * k] - predictKnot(q, k, order))));
        if (bytes < best_bytes) best_bytes = bytes, best = order;
      }
      putU8(out, best);                                // "Predictor"
      for (uint32_t k = 0; k < m.knot_count; ++k)      // "Residuals"
        putZigzag(out, static_cast<int32_t>(q[3 * k] - predictKnot(q, k, best)));
    }
  }
}

Status decodeMotion(const uint8_t* p, size_t size, const Header& h, Motion* m, bool motion_stream_allowed,
                    bool* used_motion_stream, const Limits& limits) {
  if (used_motion_stream) *used_motion_stream = false;
  ByteReader r(p, size);
  r.le32(&m->knot_count);
  r.le32(&m->knot_step);
  if (!r.ok()) return r.status();
  if (m->knot_step == 0 || m->knot_step > kMotionMaxKnotStep)
    return Status(ErrorCode::Corrupt, "knot step " + std::to_string(m->knot_step) + " is not in 1..2^16");
  if (m->knot_count != motionKnotCount(h.frame_count, m->knot_step))
    return Status(ErrorCode::Corrupt, "knot count " + std::to_string(m->knot_count) + " does not cover " +
                                          std::to_string(h.frame_count) + " frames at a knot every " +
                                          std::to_string(m->knot_step) + " frames");
  const uint64_t values = 3ull * m->part_count * m->knot_count;
  // "Trans_Exp", "Rot_Exps" and one byte of "Predictor" or "Motion_Coding".
  if (!r.need(2 + m->part_count, "motion exponents")) return r.status();
  uint8_t e = 0;
  r.u8(&e);
  m->trans_exp = static_cast<int8_t>(e);
  m->rot_exp.resize(m->part_count);
  for (int8_t& x : m->rot_exp) {
    r.u8(&e);
    x = static_cast<int8_t>(e);
  }
  if (p[r.position()] == kMotionCodingStream && !motion_stream_allowed)
    return Status(ErrorCode::Corrupt, "part 0: predictor 3 (\"Motion_Coding\" 3) is defined from version 2.2");
  if (p[r.position()] == kMotionCodingStream) {  // (2.2) "Motion_Stream"
    r.u8(&e);
    const size_t stream_size = r.remaining();
    // Bounded before allocating: the values' bytes as a raw chunk would be, and the
    // values a stream of this size can code (kMaxCodedValuesPerByte).
    if (8 * values > limits.max_chunk_size)
      return Status(ErrorCode::LimitExceeded, std::to_string(values) + " knot values per channel kind exceed the chunk size limit");
    if (2 * values > kMaxCodedValuesPerByte * stream_size)
      return Status(ErrorCode::Corrupt, "Motion_Stream of " + std::to_string(stream_size) + " bytes cannot hold " +
                                            std::to_string(2 * values) + " knot values");
    if (used_motion_stream) *used_motion_stream = true;
    m->rot.assign(values, 0);
    m->trans.assign(values, 0);
    const uint8_t* stream = nullptr;
    r.bytes(stream_size, &stream);
    return withContext(decodeMotionStream(stream, stream_size, m), "Motion_Stream");
  }
  if (!r.need(6ull * m->part_count + 2 * values, "motion knots")) return r.status();
  m->rot.assign(values, 0);
  m->trans.assign(values, 0);
  for (uint32_t part = 0; part < m->part_count && r.ok(); ++part) {
    for (int c = 0; c < 6 && r.ok(); ++c) {
      int32_t* q = channel(*m, part, c);
      uint8_t order = 0;
      r.u8(&order);
      if (order > 2)
        return Status(ErrorCode::Corrupt, "part " + std::to_string(part) + ": predictor " + std::to_string(order) +
                                              " is not 0, 1 or 2");
      for (uint32_t k = 0; k < m->knot_count; ++k) {
        int32_t d = 0;
        if (!r.zigzag(&d)) break;
        const int64_t v = predictKnot(q, k, order) + d;
        if (v > kMotionMaxQ || v < -kMotionMaxQ)
          return Status(ErrorCode::Corrupt, "part " + std::to_string(part) + " knot " + std::to_string(k) +
                                                ": quantized value " + std::to_string(v) + " exceeds 2^24");
        q[3 * k] = static_cast<int32_t>(v);
      }
    }
  }
  return finishReader(r);
}

// --- 'SEGG' (2.0) -----------------------------------------------------------------

namespace {
// Prediction of value i (frame-major, stride 3V per frame) of a grid segment.
inline int64_t predictGrid(const int32_t* q, size_t i, size_t per_frame, uint8_t order) {
  if (i < per_frame) return i >= 3 ? q[i - 3] : 0;  // first frame: the previous vertex, same axis
  const size_t v = i % per_frame;                   // 3 * vertex + axis
  if (order == 2 && i >= 2 * per_frame) return 2 * int64_t(q[i - per_frame]) - q[i - 2 * per_frame];
  // 3: the previous frame plus the previous vertex's motion since then (neighbours move together).
  if (order == 3 && v >= 3) return int64_t(q[i - per_frame]) + q[i - 3] - q[i - per_frame - 3];
  // 4: order 2 plus the previous vertex's deviation from its own order-2 prediction.
  if (order == 4 && v >= 3 && i >= 2 * per_frame)
    return 2 * int64_t(q[i - per_frame]) - q[i - 2 * per_frame] +
           (int64_t(q[i - 3]) - (2 * int64_t(q[i - per_frame - 3]) - q[i - 2 * per_frame - 3]));
  return q[i - per_frame];
}
}  // namespace

bool gridResidualsFit(const Segment& s, uint32_t vertex_count) {
  const size_t per_frame = 3 * static_cast<size_t>(vertex_count);
  for (size_t i = 0; i < s.grid_q.size(); ++i) {
    const int64_t d = s.grid_q[i] - predictGrid(s.grid_q.data(), i, per_frame, s.grid_predictor);
    if (d < INT32_MIN || d > INT32_MAX) return false;
  }
  return true;
}

void encodeGridSegment(const Segment& s, std::vector<uint8_t>* out) {
  putF64(out, s.t0);
  putF64(out, s.t1);
  putLE32(out, s.frame_begin);
  putLE32(out, s.frame_end);
  putF32(out, s.grid_step);  // "Grid_Step"
  const size_t frames = s.frame_end - s.frame_begin + 1;
  const size_t per_frame = frames ? s.grid_q.size() / frames : 0;
  putU8(out, s.grid_predictor);  // "Grid_Predictor"
  for (size_t i = 0; i < s.grid_q.size(); ++i)  // "Grid_Residuals" (validateEncoded: each fits an int32)
    putZigzag(out, static_cast<int32_t>(s.grid_q[i] - predictGrid(s.grid_q.data(), i, per_frame, s.grid_predictor)));
}

Status decodeGridSegment(const uint8_t* p, size_t size, const Header& h, Segment* s) {
  ByteReader r(p, size);
  r.f64(&s->t0);
  r.f64(&s->t1);
  r.le32(&s->frame_begin);
  r.le32(&s->frame_end);
  r.f32(&s->grid_step);
  uint8_t order = 0;
  r.u8(&order);
  if (!r.ok()) return r.status();
  if (s->frame_begin > s->frame_end || s->frame_end >= h.frame_count)
    return Status(ErrorCode::Corrupt, "frame range [" + std::to_string(s->frame_begin) + ", " +
                                          std::to_string(s->frame_end) + "] is not inside [0, frame_count)");
  if (order < 1 || order > 4)
    return Status(ErrorCode::Corrupt, "grid predictor " + std::to_string(order) + " is not 1 to 4");
  const uint64_t per_frame = 3ull * h.vertex_count;
  const uint64_t values = per_frame * (uint64_t(s->frame_end) - s->frame_begin + 1);
  if (!r.need(values, "grid positions")) return r.status();
  s->grid = true;
  s->grid_predictor = order;
  s->terms.clear();
  s->term_offsets.clear();
  s->grid_q.assign(values, 0);
  for (uint64_t i = 0; i < values; ++i) {
    int32_t d = 0;
    if (!r.zigzag(&d)) break;
    const int64_t v = predictGrid(s->grid_q.data(), i, per_frame, order) + d;
    if (v > kGridMaxQ || v < -kGridMaxQ)
      return Status(ErrorCode::Corrupt, "grid value " + std::to_string(v) + " exceeds 2^30 in magnitude");
    s->grid_q[i] = static_cast<int32_t>(v);
  }
  return finishReader(r);
}

// --- 'SEEK' -----------------------------------------------------------------------

void encodeSeek(const std::vector<SeekEntry>& entries, std::vector<uint8_t>* out) {
  putLE32(out, static_cast<uint32_t>(entries.size()));
  for (const SeekEntry& e : entries) {
    putF64(out, e.t0);
    putF64(out, e.t1);
    putLE64(out, e.offset);
    putLE32(out, e.size);
  }
}

Status decodeSeek(const uint8_t* p, size_t size, const Header& h, std::vector<SeekEntry>* out) {
  ByteReader r(p, size);
  uint32_t n = 0;
  r.le32(&n);  // "Entry_Count"
  if (!r.ok()) return r.status();
  if (n != h.segment_count)
    return Status(ErrorCode::Corrupt, "seek table has " + std::to_string(n) + " entries, segment_count is " +
                                          std::to_string(h.segment_count));
  if (size != 4 + uint64_t(n) * kSeekEntrySize)
    return Status(size < 4 + uint64_t(n) * kSeekEntrySize ? ErrorCode::Truncated : ErrorCode::Corrupt,
                  "payload is " + std::to_string(size) + " bytes, " + std::to_string(n) + " entries need " +
                      std::to_string(4 + uint64_t(n) * kSeekEntrySize));
  out->assign(n, SeekEntry());
  for (SeekEntry& e : *out) {
    r.f64(&e.t0);      // "Seek_T0"
    r.f64(&e.t1);      // "Seek_T1"
    r.le64(&e.offset); // "Seek_Offset"
    r.le32(&e.size);   // "Seek_Size"
  }
  return finishReader(r);
}

}  // namespace pdeanim
