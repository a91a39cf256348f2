// pdeanim format — the payload of 'TOPO' (spec §8.2): the triangles, delta varints or meshoptimizer's index codec.
#include "format/payloads.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <string>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/motion_coding.h"
#include "format/payload_util.h"
#include "format/q_coding.h"
#include "format/validate.h"

namespace pdeanim {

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

}  // namespace pdeanim
