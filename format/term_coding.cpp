#include "format/term_coding.h"

#include <cmath>
#include <algorithm>
#include <cstring>
#include <memory>
#include <string>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/payloads.h"
#include "format/q_coding.h"
#include "format/range_coder.h"
#include "format/validate.h"

namespace pdeanim {
namespace {

// "Knot_Grid": the knot of frame offset g in a segment of n = Frame_End - Frame_Begin
// frame intervals, binary32(g / n) with g and n as binary64; 0 if n = 0.
inline uint32_t gridKnotBits(int64_t g, uint32_t n) {
  return n == 0 ? 0u : floatBits(static_cast<float>(static_cast<double>(g) / static_cast<double>(n)));
}
// The frame offset an encoder codes for knot m: round(m * n) if that is a frame offset
// within 2^30 of `prev` (the chain's previous one), else prev (the residual then holds
// the whole knot). Any choice decodes to the same knot; this one makes the residual 0
// for the reference encoder's knots (binary32 of a frame's tau).
inline int64_t gridOffset(float m, uint32_t n, int64_t prev) {
  if (n == 0 || !std::isfinite(m) || std::fabs(m) > 2.0f) return prev;
  const int64_t g = std::llround(static_cast<double>(m) * n);
  return (g - prev > (1 << 30) || prev - g > (1 << 30)) ? prev : g;
}

inline int kindClass(TimeKind k) {
  const int v = static_cast<int>(k);
  return v > 15 ? 15 : v;
}
inline int capClass(int32_t v) {
  const int c = magnitudeClass(v);
  return c > 9 ? 9 : c;
}

// The adaptive contexts of the term fields ("Field_Contexts"), fresh per chunk.
struct FieldContexts {
  IntContext basis[2][17];  // [reference?][no reference: previous term's kind class, 16 none]
  IntContext time[2][17];   // same
  IntContext m_ref, m_piece, m_value, knot_delta[10], knot_residual;
  IntContext step[3];       // [0: reference, 1: previous coded term of the slot, 2: neither]
};

// What the decoder knows when it reaches term i of slot `slot` (= 3c + a): the slot's
// earlier terms and the previous axis's slot of the same curve.
struct SlotState {
  const Term* prev = nullptr;        // the previous term of this slot
  const Term* prev_m = nullptr;      // the previous term with M of this slot
  const Term* prev_coded = nullptr;  // the previous term with coefficients of this slot
  int64_t last_g[256];               // per basis, the chain's last grid offset (0 at the start)
  int32_t last_delta = 0;            // the slot's previous "Knot_Delta"
  std::vector<uint8_t> touched;      // the bases whose last_g is not 0
  void reset() {
    prev = prev_m = prev_coded = nullptr;
    last_delta = 0;
    for (uint8_t b : touched) last_g[b] = 0;
    touched.clear();
  }
};

// The term at the same index of the previous axis of this curve, or null.
inline const Term* referenceTerm(const Segment& s, size_t slot, size_t index) {
  if (slot % 3 == 0) return nullptr;
  const uint32_t begin = s.term_offsets[slot - 1], end = s.term_offsets[slot];
  return index < end - begin ? &s.terms[begin + index] : nullptr;
}

// The prediction of the term count of slot i (i >= 1): the previous axis's count, or
// for x the previous curve's x count.
inline uint32_t countPrediction(const std::vector<uint32_t>& offsets, size_t i) {
  const size_t from = i % 3 == 0 ? i - 3 : i - 1;
  return offsets[from + 1] - offsets[from];
}

inline int32_t basisPrediction(const Term* ref, const Term* prev) {
  if (ref) return ref->basis;
  if (!prev) return 0;
  // After a chain start the chain's first end follows on the same basis; after an end
  // the next basis's chain (the reference encoder's order: S0 E0 S1 E1 ..., E0 E1 ...).
  const bool start = prev->time == TimeKind::HermiteStart || prev->time == TimeKind::HermiteCont;
  return start ? prev->basis : prev->basis + 1;
}

// The coder of one field value: the encoder passes the true value and codes v - pred;
// the decoder decodes the residual and returns pred + residual (both 32-bit wrapping).
struct FieldCoder {
  RangeEncoder* enc = nullptr;
  PaddedRangeDecoder* dec = nullptr;
  int only = -1;  // measurements (segmentStreamFieldBytes): the encoder codes only this field
  uint32_t code(IntContext* ctx, uint32_t value, uint32_t pred, int field) {
    if (enc) {
      if (only >= 0 && field != only) return value;
      encodeInt(enc, ctx, static_cast<int32_t>(value - pred));
      return value;
    }
    return pred + static_cast<uint32_t>(dec->decodeInt(ctx));
  }
};

// Codes (encoder) or decodes (decoder) the term fields of s in term order; the decoder's
// s holds term_offsets and default terms. Returns Corrupt at the first invalid value.
Status codeFields(FieldCoder* fc, Segment* s) {
  FieldContexts* cx = new FieldContexts();  // ~60 KB: not on the stack
  std::unique_ptr<FieldContexts> owner(cx);
  const uint32_t n = s->frame_end >= s->frame_begin ? s->frame_end - s->frame_begin : 0;
  int32_t last_step = 0;                       // the step of the last term with coefficients so far
  uint32_t last_value_m[2] = {0, 0};           // the last M of an Exp, a Trig term so far
  SlotState st;
  std::fill(std::begin(st.last_g), std::end(st.last_g), 0);
  for (size_t slot = 0; slot + 1 < s->term_offsets.size(); ++slot) {
    st.reset();
    const uint32_t begin = s->term_offsets[slot], end = s->term_offsets[slot + 1];
    for (uint32_t i = begin; i < end; ++i) {
      // finish() reports it; the work stays bounded (and within kMaxValuesBetweenChecks: a
      // term codes at most 5 values).
      if (fc->dec && fc->dec->overrun()) return Status();
      Term& t = s->terms[i];
      const Term* ref = referenceTerm(*s, slot, i - begin);
      const int pk = st.prev ? kindClass(st.prev->time) : 16;
      // "Term_Basis"
      const uint32_t basis = fc->code(&cx->basis[ref ? 1 : 0][ref ? 0 : pk], t.basis,
                                      static_cast<uint32_t>(basisPrediction(ref, st.prev)), 0);
      if (basis > 255)
        return Status(ErrorCode::Corrupt, "term " + std::to_string(i) + ": basis index " +
                                              std::to_string(static_cast<int32_t>(basis)) + " is not 0..255");
      t.basis = static_cast<uint8_t>(basis);
      // "Term_Time"
      const uint32_t kind = fc->code(&cx->time[ref ? 1 : 0][ref ? 0 : pk], static_cast<uint32_t>(t.time),
                                     ref ? static_cast<uint32_t>(ref->time) : 0u, 1);
      if (kind >= kTimeKindCount)
        return Status(ErrorCode::Corrupt, "term " + std::to_string(i) + ": time kind " +
                                              std::to_string(static_cast<int32_t>(kind)) + " is not 0.." +
                                              std::to_string(kTimeKindCount - 1));
      t.time = static_cast<TimeKind>(kind);
      // "Term_M": from the reference's M, else another chain's knot of the same piece,
      // else (Exp, Trig) the last M of that kind, else (knots) the frame grid.
      if (timeKindHasM(t.time)) {
        uint32_t bits;
        if (ref && timeKindHasM(ref->time)) {
          bits = fc->code(&cx->m_ref, floatBits(t.m), floatBits(ref->m), 2);
        } else if (st.prev_m && st.prev_m->time == t.time && st.prev_m->basis != t.basis) {
          bits = fc->code(&cx->m_piece, floatBits(t.m), floatBits(st.prev_m->m), 3);
        } else if (t.time == TimeKind::Exp || t.time == TimeKind::Trig) {
          const int w = t.time == TimeKind::Exp ? 0 : 1;
          bits = fc->code(&cx->m_value, floatBits(t.m), last_value_m[w], 4);
        } else {
          // "Knot_Delta" d (frames since the chain's previous knot, in a context of the
          // class of the slot's previous d), then "Knot_Residual" (the knot's bits minus
          // those of the grid knot).
          const int64_t prev_g = st.last_g[t.basis];
          const int64_t g_enc = fc->enc ? gridOffset(t.m, n, prev_g) : 0;
          const int32_t delta = static_cast<int32_t>(
              fc->code(&cx->knot_delta[capClass(st.last_delta)], static_cast<uint32_t>(g_enc - prev_g), 0u, 5));
          st.last_delta = delta;
          bits = fc->code(&cx->knot_residual, floatBits(t.m), gridKnotBits(prev_g + delta, n), 6);
        }
        t.m = bitsFloat(bits);
        if (t.time == TimeKind::Exp) last_value_m[0] = bits;
        if (t.time == TimeKind::Trig) last_value_m[1] = bits;
        st.last_g[t.basis] = gridOffset(t.m, n, st.last_g[t.basis]);
        st.touched.push_back(t.basis);
        st.prev_m = &t;
      }
      // "Term_Step"
      if (timeKindHasCoefficients(t.time)) {
        const bool has_ref = ref && timeKindHasCoefficients(ref->time);
        const int which = has_ref ? 0 : (st.prev_coded ? 1 : 2);
        const int32_t pred = has_ref ? ref->step_exp : (st.prev_coded ? st.prev_coded->step_exp : last_step);
        const uint32_t step_bits = static_cast<uint32_t>(static_cast<int32_t>(t.step_exp));
        const int32_t step = static_cast<int32_t>(fc->code(&cx->step[which], step_bits, static_cast<uint32_t>(pred), 7));
        if (step < -128 || step > 127)
          return Status(ErrorCode::Corrupt, "term " + std::to_string(i) + ": step exponent " + std::to_string(step) +
                                                " is not -128..127");
        t.step_exp = static_cast<int8_t>(step);
        last_step = step;
        st.prev_coded = &t;
      }
      st.prev = &t;
    }
  }
  return Status();
}

// "Stream_Term_Counts" and the term fields (§8.13 items 1 and 2), into a coder the caller owns.
void encodeCountsAndFields(const Segment& s, RangeEncoder* rc) {
  // x from the previous curve's x, y from x, z from y.
  IntContext count_ctx[2];
  for (size_t i = 0; i + 1 < s.term_offsets.size(); ++i) {
    const uint32_t n = s.term_offsets[i + 1] - s.term_offsets[i];
    const uint32_t pred = i >= 3 || i % 3 != 0 ? countPrediction(s.term_offsets, i) : 0;
    encodeInt(rc, &count_ctx[i % 3 == 0 ? 0 : 1], static_cast<int32_t>(n - pred));
  }
  FieldCoder fc;
  fc.enc = rc;
  Segment copy = s;  // codeFields writes back what it codes (the same values)
  codeFields(&fc, &copy);
}

void putFixedPart(const Segment& s, std::vector<uint8_t>* out) {
  putF64(out, s.t0);
  putF64(out, s.t1);
  putLE32(out, s.frame_begin);
  putLE32(out, s.frame_end);
}

}  // namespace

void encodeSegmentStream(const Segment& s, std::vector<uint8_t>* out) {
  putFixedPart(s, out);
  RangeEncoder rc;
  encodeCountsAndFields(s, &rc);
  const std::vector<int64_t> pred = hermitePredictors(s);
  encodeQValues(&rc, qResiduals(s, pred), qTermInfo(s, pred));
  rc.finish(out);
}

void encodeSegmentRans(const Segment& s, std::vector<uint8_t>* out) {
  putFixedPart(s, out);
  RangeEncoder rc;
  encodeCountsAndFields(s, &rc);
  std::vector<uint8_t> fields;
  rc.finish(&fields);
  putVarint(out, static_cast<uint32_t>(fields.size()));
  out->insert(out->end(), fields.begin(), fields.end());
  const std::vector<int64_t> pred = hermitePredictors(s);
  encodeQRans(qResiduals(s, pred), qTermInfo(s, pred), out);
}

size_t segmentStreamFieldBytes(const Segment& s, int only) {
  RangeEncoder rc;
  FieldCoder fc;
  fc.enc = &rc;
  fc.only = only;
  Segment copy = s;
  if (only == 8) {
    IntContext count_ctx[2];
    for (size_t i = 0; i + 1 < s.term_offsets.size(); ++i) {
      const uint32_t n = s.term_offsets[i + 1] - s.term_offsets[i];
      const uint32_t pred = i >= 3 || i % 3 != 0 ? countPrediction(s.term_offsets, i) : 0;
      encodeInt(&rc, &count_ctx[i % 3 == 0 ? 0 : 1], static_cast<int32_t>(n - pred));
    }
  } else if (only == 9) {
    const std::vector<int64_t> pred = hermitePredictors(s);
    encodeQValues(&rc, qResiduals(s, pred), qTermInfo(s, pred));
  } else {
    codeFields(&fc, &copy);
  }
  std::vector<uint8_t> out;
  rc.finish(&out);
  return out.size();
}

bool segmentStreamFits(const Segment& s, const std::vector<uint8_t>& payload) {
  return payload.size() >= kSegmentFixedSize &&
         s.terms.size() <= kMaxCodedTermsPerByte * (payload.size() - kSegmentFixedSize);
}

namespace {

// 'SEGR' (rans = false) or 'SEGQ' (rans = true).
Status decodeTermSegment(const uint8_t* p, size_t size, uint32_t curve_count, const Limits& limits, bool rans,
                         Segment* s, DecodeBuffers* buffers) {
  DecodeBuffers local;
  DecodeBuffers* b = buffers ? buffers : &local;
  const char* what = rans ? "Field_Stream" : "Segment_Stream";
  ByteReader r(p, size);
  r.f64(&s->t0);            // "T0"
  r.f64(&s->t1);            // "T1"
  r.le32(&s->frame_begin);  // "Frame_Begin"
  r.le32(&s->frame_end);    // "Frame_End"
  if (!r.ok()) return r.status();
  // The term-count bound is against every byte after the fixed part (§8.13, §8.15).
  const size_t budget = r.remaining();
  size_t stream_size = budget;
  if (rans) {
    uint32_t field_size = 0;
    if (!r.varint(&field_size)) return withContext(r.status(), "SEGQ: Field_Size");
    if (field_size > r.remaining())
      return Status(ErrorCode::Corrupt, "SEGQ: Field_Size " + std::to_string(field_size) + " exceeds the " +
                                            std::to_string(r.remaining()) + " bytes left");
    stream_size = field_size;
  }
  const uint8_t* stream = nullptr;
  r.bytes(stream_size, &stream);
  PaddedRangeDecoder rc(padRangeStream(stream, stream_size, &b->bytes), stream_size);
  // "Stream_Term_Counts": 3C + 1 offsets (C was checked against the file's 'CRVS'); the
  // running total against the payload's size before any term is allocated.
  const uint64_t slots = 3ull * curve_count;
  s->term_offsets.assign(slots + 1, 0);
  IntContext count_ctx[2];
  for (uint64_t i = 0; i < slots && !rc.overrun(); ++i) {
    const uint32_t pred = i >= 3 || i % 3 != 0 ? countPrediction(s->term_offsets, i) : 0;
    const int64_t n = int64_t(pred) + rc.decodeInt(&count_ctx[i % 3 == 0 ? 0 : 1]);
    if (n < 0 || n > limits.max_terms_per_curve_axis)
      return Status(n < 0 ? ErrorCode::Corrupt : ErrorCode::LimitExceeded,
                    std::string(what) + ": curve " + std::to_string(i / 3) + " axis " + std::to_string(i % 3) +
                        ": term count " + std::to_string(n) + (n < 0 ? " is negative" : " exceeds the limit of " +
                        std::to_string(limits.max_terms_per_curve_axis)));
    const uint64_t total = uint64_t(s->term_offsets[i]) + uint64_t(n);
    if (total > kMaxCodedTermsPerByte * budget)
      return Status(ErrorCode::Corrupt, std::string(what) + ": a payload of " + std::to_string(budget) +
                                            " bytes cannot hold " + std::to_string(total) + " terms (at most " +
                                            std::to_string(kMaxCodedTermsPerByte) + " a byte)");
    s->term_offsets[i + 1] = static_cast<uint32_t>(total);
  }
  if (rc.overrun()) return withContext(rc.finish(), what);
  s->grid = false;
  s->terms.assign(s->term_offsets.back(), Term());
  FieldCoder fc;
  fc.dec = &rc;
  PDEANIM_RETURN_IF_ERROR(withContext(codeFields(&fc, s), what));
  const std::vector<int64_t> pred = hermitePredictors(*s);
  if (rans) {
    PDEANIM_RETURN_IF_ERROR(withContext(rc.finish(), what));
    const uint8_t* q = nullptr;
    const size_t q_size = r.remaining();
    r.bytes(q_size, &q);
    PDEANIM_RETURN_IF_ERROR(withContext(decodeQRans(q, q_size, qTermInfo(*s, pred), b, &b->values), "SEGQ"));
  } else {
    decodeQValues(&rc, qTermInfo(*s, pred), b, &b->values);
    PDEANIM_RETURN_IF_ERROR(withContext(rc.finish(), what));
  }
  setQFromResiduals(b->values, pred, s);
  return Status();
}

}  // namespace

Status decodeSegmentStream(const uint8_t* p, size_t size, uint32_t curve_count, const Limits& limits, Segment* s,
                           DecodeBuffers* buffers) {
  return decodeTermSegment(p, size, curve_count, limits, false, s, buffers);
}

Status decodeSegmentRans(const uint8_t* p, size_t size, uint32_t curve_count, const Limits& limits, Segment* s,
                         DecodeBuffers* buffers) {
  return decodeTermSegment(p, size, curve_count, limits, true, s, buffers);
}

Status decodeCodedSegmentChecked(uint32_t type, const uint8_t* p, size_t size, uint32_t curve_count,
                                 const Limits& limits, uint16_t version_minor, Segment* out, DecodeBuffers* buffers) {
  const bool rans = type == kChunkSegq;
  const uint16_t since = rans ? 4 : 2;
  if (version_minor < since)
    return Status(ErrorCode::Corrupt, std::string(rans ? "'SEGQ'" : "'SEGR'") + " is defined from version 2." +
                                          std::to_string(since) + "; this file is version 2." +
                                          std::to_string(version_minor) + " or 1.0");
  return decodeTermSegment(p, size, curve_count, limits, rans, out, buffers);
}

}  // namespace pdeanim
