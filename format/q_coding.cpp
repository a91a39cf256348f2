#include "format/q_coding.h"

#include <string>

#include "format/range_coder.h"

namespace pdeanim {
namespace {

// The neighbour's class at this term's step: a residual r at step s' is r * 2^(s' - s)
// at step s, one class per factor 2.
inline int neighbourClass(const std::vector<int32_t>& res, const std::vector<QTermInfo>& info, size_t n, int j,
                          size_t k) {
  const int64_t nb = info[k].neighbour;
  if (nb < 0) return -1;
  const int c = magnitudeClass(res[j * n + static_cast<size_t>(nb)]);
  if (c == 0) return 0;
  const int shifted = c + info[static_cast<size_t>(nb)].step - info[k].step;
  return shifted < 1 ? 1 : shifted;
}

// "Q_Context" of value j of coded term k (spec §8.7), from the values before it in coding
// order: (j * 8 + A) * 8 + B, with A the magnitude class of this term's value j-1 and B the
// neighbour's value j at this term's step, each capped at 6, 7 when there is none.
constexpr int kQContexts = 8 * 64;
inline int qContext(const std::vector<int32_t>& res, const std::vector<QTermInfo>& info, size_t n, int j, size_t k) {
  const int a = j > 0 ? magnitudeClass(res[(j - 1) * n + k]) : -1;
  const int b = neighbourClass(res, info, n, j, k);
  const int qa = a < 0 ? 7 : (a > 6 ? 6 : a), qb = b < 0 ? 7 : (b > 6 ? 6 : b);
  return (j * 8 + qa) * 8 + qb;
}

}  // namespace

void encodeQValues(RangeEncoder* rc, const std::vector<int32_t>& residuals, const std::vector<QTermInfo>& info) {
  const size_t n = info.size();
  std::vector<IntContext> ctx(kQContexts);
  for (int j = 0; j < 8; ++j)
    for (size_t k = 0; k < n; ++k)
      if (j < info[k].count)  // 2.2: ValueStart/ValueKnot code j = 0..3 only
        encodeInt(rc, &ctx[static_cast<size_t>(qContext(residuals, info, n, j, k))], residuals[j * n + k]);
}

void decodeQValues(RangeDecoder* rc, const std::vector<QTermInfo>& info, std::vector<int32_t>* residuals) {
  const size_t n = info.size();
  residuals->assign(8 * n, 0);
  std::vector<IntContext> ctx(kQContexts);
  for (int j = 0; j < 8 && !rc->overrun(); ++j)
    for (size_t k = 0; k < n && !rc->overrun(); ++k)  // an overrun stops early: the work stays bounded by size
      if (j < info[k].count)
        (*residuals)[j * n + k] =
            decodeInt(rc, &ctx[static_cast<size_t>(qContext(*residuals, info, n, j, k))]);
}

void decodeQValues(PaddedRangeDecoder* rc, const std::vector<QTermInfo>& info, DecodeBuffers* sc,
                   std::vector<int32_t>* residuals) {
  // qContext() from the classes of the values decoded so far (kept in a byte per value,
  // not recomputed); a context is initialised when it is first used (most of the 512
  // are not, in a short stream).
  const size_t n = info.size();
  residuals->assign(8 * n, 0);
  sc->cls.assign(8 * n, 0);
  sc->resetContexts(kQContexts);
  int32_t* res = residuals->data();
  uint8_t* cls = sc->cls.data();
  const QTermInfo* in = info.data();
  // A local copy of the decoder, so that its state stays in registers (through rc, every
  // byte it reads, a char, could alias it: the compiler would store and reload it).
  PaddedRangeDecoder d = *rc;
  for (int j = 0; j < 8; ++j) {
    for (size_t k = 0; k < n; ++k) {
      if (j >= in[k].count) continue;
      if (d.overrun()) break;  // stops early: the work stays bounded by the size
      const int32_t v = d.decodeInt(sc->context(static_cast<size_t>(qContextFromClasses(cls, in, n, j, k))));
      res[j * n + k] = v;
      cls[j * n + k] = static_cast<uint8_t>(magnitudeClass(v));
    }
  }
  *rc = d;
}

Status decodeQStream(const uint8_t* p, size_t size, const std::vector<QTermInfo>& info, DecodeBuffers* scratch,
                     std::vector<int32_t>* residuals) {
  PaddedRangeDecoder rc(padRangeStream(p, size, &scratch->bytes), size);
  decodeQValues(&rc, info, scratch, residuals);
  return rc.finish();
}

void encodeQStream(const std::vector<int32_t>& residuals, const std::vector<QTermInfo>& info,
                   std::vector<uint8_t>* out) {
  RangeEncoder rc;
  encodeQValues(&rc, residuals, info);
  rc.finish(out);
}

Status decodeQStream(const uint8_t* p, size_t size, const std::vector<QTermInfo>& info,
                     std::vector<int32_t>* residuals) {
  RangeDecoder rc(p, size);
  decodeQValues(&rc, info, residuals);
  return rc.finish();
}

}  // namespace pdeanim
