// pdeanim format — the payload of 'SEGM' (spec §8.7): a segment's terms and q values (byte planes or range coded, q_coding.h).
#include "format/payloads.h"

#include <algorithm>
#include <string>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/motion_coding.h"
#include "format/payload_util.h"
#include "format/q_coding.h"
#include "format/range_coder.h"
#include "format/validate.h"

namespace pdeanim {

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
                     Segment* s, bool* used_q_stream, DecodeBuffers* buffers) {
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
    DecodeBuffers local;
    DecodeBuffers* b = buffers ? buffers : &local;
    const uint8_t* stream = nullptr;
    const size_t stream_size = r.remaining();
    r.bytes(stream_size, &stream);
    PDEANIM_RETURN_IF_ERROR(
        withContext(decodeQStream(stream, stream_size, qTermInfo(*s, pred), b, &b->values), "Q_Stream"));
    setQFromResiduals(b->values, pred, s);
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

}  // namespace pdeanim
