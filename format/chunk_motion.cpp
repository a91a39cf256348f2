// pdeanim format — the payload of 'PART' and 'MOTN' (spec §8.10, §8.11): motion-frame parts and knots (motion_coding.h).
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
  if (coding == MotionCoding::Rans) {  // (2.4) "Motion_Coding" 4, then "Motion_Rans"
    putU8(out, kMotionCodingRans);
    encodeMotionRans(m, out);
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
                    bool* used_motion_stream, const Limits& limits, DecodeBuffers* buffers, bool motion_rans_allowed,
                    bool* used_motion_rans) {
  if (used_motion_stream) *used_motion_stream = false;
  if (used_motion_rans) *used_motion_rans = false;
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
  if (p[r.position()] == kMotionCodingRans && !motion_rans_allowed)
    return Status(ErrorCode::Corrupt, "part 0: \"Motion_Coding\" 4 is defined from version 2.4");
  if (p[r.position()] == kMotionCodingStream || p[r.position()] == kMotionCodingRans) {
    // (2.2) "Motion_Stream", (2.4) "Motion_Rans"
    const bool rans = p[r.position()] == kMotionCodingRans;
    r.u8(&e);
    const size_t stream_size = r.remaining();
    // Bounded before allocating: the values' bytes as a raw chunk would be, and the
    // values a stream of this size can code (kMaxCodedValuesPerByte).
    if (8 * values > limits.max_chunk_size)
      return Status(ErrorCode::LimitExceeded, std::to_string(values) + " knot values per channel kind exceed the chunk size limit");
    if (2 * values > kMaxCodedValuesPerByte * stream_size)
      return Status(ErrorCode::Corrupt, std::string(rans ? "Motion_Rans" : "Motion_Stream") + " of " +
                                            std::to_string(stream_size) + " bytes cannot hold " +
                                            std::to_string(2 * values) + " knot values");
    if (used_motion_stream && !rans) *used_motion_stream = true;
    if (used_motion_rans && rans) *used_motion_rans = true;
    m->rot.assign(values, 0);
    m->trans.assign(values, 0);
    const uint8_t* stream = nullptr;
    r.bytes(stream_size, &stream);
    if (rans) return withContext(decodeMotionRans(stream, stream_size, m, buffers), "Motion_Rans");
    return withContext(decodeMotionStream(stream, stream_size, m, buffers), "Motion_Stream");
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

}  // namespace pdeanim
