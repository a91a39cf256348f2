#include "format/motion_coding.h"

#include <string>
#include <utility>

#include "format/range_coder.h"
#include "format/rans.h"

namespace pdeanim {
namespace {

// "Motion_Prediction" π_k of knot k of one channel (stride 3 in the knot array), in 64 bits.
inline int64_t predictStreamKnot(const int32_t* q, uint32_t k, int order) {
  if (order == 0 || k == 0) return 0;
  const int64_t a = q[3 * (k - 1)];
  if (order == 1 || k == 1) return a;
  const int64_t b = q[3 * (k - 2)];
  if (order == 2) return 2 * a - b;
  return a + ((a - b) >> 1);  // 3: damped second order (arithmetic shift: floor)
}

constexpr int kClassNone = 9;  // magnitude classes are capped at 8; 9: nothing known
inline int capClass(int32_t v) {
  const int c = magnitudeClass(v);
  return c > 8 ? 8 : c;
}

// Residual contexts: 2 kinds x 4 predictors x 10 x 10.
constexpr int kMotionContexts = kMotionContextCount;

// "Motion_Context" of residual k of channel c: from the residuals coded before it.
// a: this channel's residual k-1; b: residual k of the previous channel of the same kind
// (r_y after r_x, ...) of this part; n: residual k of the same channel of the previous part.
inline int motionContext(int c, int order, int a, int b, int n) {
  const int base = (c < 3 ? 0 : 1) * kMotionStreamPredictors + order;
  // b and n together: their rounded mean when both are known.
  int d = kClassNone;
  if (b != kClassNone && n != kClassNone)
    d = (b + n + 1) / 2;
  else if (b != kClassNone)
    d = b;
  else if (n != kClassNone)
    d = n;
  return (base * 10 + a) * 10 + d;
}

// The writer's predictor choice: the smallest sum of (1 + 2 * magnitude class) over the
// nonzero residuals (an estimate of the coded bits; the coder's cost is not known in
// advance because its probabilities adapt).
int choosePredictor(const int32_t* q, uint32_t knots) {
  int best = 0;
  uint64_t best_cost = UINT64_MAX;
  for (int order = 0; order < kMotionStreamPredictors; ++order) {
    uint64_t cost = 0;
    for (uint32_t k = 0; k < knots; ++k) {
      const int32_t d = static_cast<int32_t>(q[3 * k] - predictStreamKnot(q, k, order));
      if (d != 0) cost += 1 + 2 * static_cast<uint64_t>(magnitudeClass(d));
    }
    if (cost < best_cost) best_cost = cost, best = order;
  }
  return best;
}

// "Motion_Rans" frequencies per Motion_Context (spec §8.11, 2.4).
constexpr uint16_t kMotionFrequencies[kMotionContexts][kRansSymbols] = {
#include "spec/motion_class_frequencies.inc"
};
const RansTable& motionTable() {
  static const RansTable t(kMotionFrequencies, kMotionContexts);
  return t;
}

template <class M>
inline auto channelOf(M& m, uint32_t p, int c) -> decltype(m.rot.data()) {
  return (c < 3 ? m.rot.data() : m.trans.data()) + m.at(p, 0) + (c % 3);
}

// The coded values of m in "Motion_Stream" order: per part and channel its predictor
// (on_predictor(kind, order)), then its K residuals (on_residual(context, d)).
template <class OnPredictor, class OnResidual>
void forEachMotionValue(const Motion& m, OnPredictor on_predictor, OnResidual on_residual) {
  const uint32_t K = m.knot_count;
  // Residuals of the current and the previous part, [channel][knot].
  std::vector<int32_t> cur(6 * static_cast<size_t>(K)), prev(6 * static_cast<size_t>(K));
  for (uint32_t p = 0; p < m.part_count; ++p) {
    for (int c = 0; c < 6; ++c) {
      const int32_t* q = channelOf(m, p, c);
      const int order = choosePredictor(q, K);
      on_predictor(c < 3 ? 0 : 1, order);
      for (uint32_t k = 0; k < K; ++k) {
        const int32_t d = static_cast<int32_t>(q[3 * k] - predictStreamKnot(q, k, order));
        const int a = k > 0 ? capClass(cur[c * K + k - 1]) : kClassNone;
        const int b = c % 3 != 0 ? capClass(cur[(c - 1) * K + k]) : kClassNone;
        const int n = p > 0 ? capClass(prev[c * K + k]) : kClassNone;
        on_residual(motionContext(c, order, a, b, n), d);
        cur[c * K + k] = d;
      }
    }
    cur.swap(prev);
  }
}

// Decodes m's knots in "Motion_Stream" order from `source` (a Motion_Stream or a
// Motion_Rans reader): predictor(kind, &order) and residual(context, &d) return false
// on a value the format does not allow; overrun() stops the loops early, so the work
// stays bounded by the stream's size; finish() gives the stream's end Status.
template <class Source>
Status decodeMotionValues(Source* source, Motion* m, DecodeBuffers* bf) {
  const uint32_t K = m->knot_count;
  // The capped classes of the residuals of the current and the previous part, [channel][knot]
  // (what motionContext() reads, kept instead of the residuals).
  const size_t part = 6 * static_cast<size_t>(K);
  bf->cls.assign(2 * part, 0);
  uint8_t* cur = bf->cls.data();
  uint8_t* prev = cur + part;
  for (uint32_t p = 0; p < m->part_count && !source->overrun(); ++p) {
    for (int c = 0; c < 6 && !source->overrun(); ++c) {
      int32_t* q = channelOf(*m, p, c);
      int32_t order = 0;
      if (!source->predictor(c < 3 ? 0 : 1, &order))
        return Status(ErrorCode::Corrupt, "part " + std::to_string(p) + " channel " + std::to_string(c) +
                                              ": predictor " + std::to_string(order) + " is not 0..3");
      uint8_t* row = cur + c * K;
      const uint8_t* same_kind = c % 3 != 0 ? cur + (c - 1) * K : nullptr;
      const uint8_t* before = p > 0 ? prev + c * K : nullptr;
      for (uint32_t k = 0; k < K && !source->overrun(); ++k) {
        const int a = k > 0 ? row[k - 1] : kClassNone;
        const int b = same_kind ? same_kind[k] : kClassNone;
        const int n = before ? before[k] : kClassNone;
        int32_t d = 0;
        if (!source->residual(motionContext(c, order, a, b, n), &d))
          return Status(ErrorCode::Corrupt, "part " + std::to_string(p) + " knot " + std::to_string(k) +
                                                ": a class above 32 or the value +2^31");
        const int64_t v = predictStreamKnot(q, k, order) + d;
        if (v > kMotionMaxQ || v < -kMotionMaxQ)
          return Status(ErrorCode::Corrupt, "part " + std::to_string(p) + " knot " + std::to_string(k) +
                                                ": quantized value " + std::to_string(v) + " exceeds 2^24");
        q[3 * k] = static_cast<int32_t>(v);
        row[k] = static_cast<uint8_t>(capClass(d));
      }
    }
    std::swap(cur, prev);
  }
  return source->finish();
}

// "Motion_Stream": the residual contexts, then the two "Motion_Predictor" contexts.
struct StreamSource {
  PaddedRangeDecoder rc;
  DecodeBuffers* bf;
  bool predictor(int kind, int32_t* order) {
    *order = rc.decodeInt(bf->context(static_cast<size_t>(kMotionContexts + kind)));
    return *order >= 0 && *order < kMotionStreamPredictors;
  }
  bool residual(int context, int32_t* d) {
    *d = rc.decodeInt(bf->context(static_cast<size_t>(context)));
    return true;
  }
  bool overrun() const { return rc.overrun(); }
  Status finish() const { return rc.finish(); }
};

// "Motion_Rans" (2.4): the predictor as 2 raw bits.
struct RansSource {
  RansValueReader rd;
  const RansTable* table;
  bool predictor(int, int32_t* order) {
    *order = static_cast<int32_t>(rd.raw(2));
    return true;
  }
  bool residual(int context, int32_t* d) { return rd.value(table->row(context), d); }
  bool overrun() const { return rd.overrun(); }
  Status finish() const { return rd.finish(); }
};

}  // namespace

void encodeMotionStream(const Motion& m, std::vector<uint8_t>* out) {
  std::vector<IntContext> ctx(kMotionContexts);
  IntContext pred_ctx[2];
  RangeEncoder rc;
  forEachMotionValue(
      m, [&](int kind, int order) { encodeInt(&rc, &pred_ctx[kind], order); },  // "Motion_Predictor"
      [&](int context, int32_t d) { encodeInt(&rc, &ctx[static_cast<size_t>(context)], d); });
  rc.finish(out);
}

void encodeMotionRans(const Motion& m, std::vector<uint8_t>* out) {
  const RansTable& t = motionTable();
  RansValueWriter w;
  forEachMotionValue(
      m, [&](int, int order) { w.raw(static_cast<uint32_t>(order), 2); },  // "Motion_Predictor"
      [&](int context, int32_t d) { w.put(t.row(context), d); });
  w.finish(out);
}

void countMotionClasses(const Motion& m, std::vector<std::array<uint64_t, 16>>* counts, uint64_t* raw_bits) {
  if (counts->size() != static_cast<size_t>(kMotionContexts)) counts->assign(kMotionContexts, {});
  forEachMotionValue(
      m, [](int, int) {},
      [&](int context, int32_t d) {
        const int cl = magnitudeClass(d);
        ++(*counts)[static_cast<size_t>(context)][cl < 15 ? cl : 15];
        *raw_bits += (cl >= 15 ? 5 : 0) + static_cast<uint64_t>(cl);
      });
}

Status decodeMotionStream(const uint8_t* data, size_t size, Motion* m, DecodeBuffers* buffers) {
  DecodeBuffers local;
  DecodeBuffers* bf = buffers ? buffers : &local;
  bf->resetContexts(kMotionContexts + 2);
  StreamSource source{PaddedRangeDecoder(padRangeStream(data, size, &bf->bytes), size), bf};
  return decodeMotionValues(&source, m, bf);
}

Status decodeMotionRans(const uint8_t* data, size_t size, Motion* m, DecodeBuffers* buffers) {
  DecodeBuffers local;
  DecodeBuffers* bf = buffers ? buffers : &local;
  RansSource source{RansValueReader(), &motionTable()};
  PDEANIM_RETURN_IF_ERROR(source.rd.open(data, size));
  return decodeMotionValues(&source, m, bf);
}

}  // namespace pdeanim
