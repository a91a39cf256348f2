#include "format/q_coding.h"

#include <string>

#include "format/range_coder.h"

namespace pdeanim {
namespace {

constexpr int kMagClasses = 13;  // 0..11: expected magnitude class (capped), 12: nothing known

inline int clampClass(int c) { return c < 0 ? 0 : (c > 11 ? 11 : c); }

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

// "Q_Context" of value j of coded term k: from the values before it in coding order.
// The format's (variant 7): (j * 8 + A) * 8 + B, with A the magnitude class of this
// term's value j-1 and B the neighbour's value j at this term's step, each capped at 6,
// 7 when there is none. Variants 0-6 and 8 are what scripts/q_study.cpp compared it to.
inline int qContext(int variant, const std::vector<int32_t>& res, const std::vector<QTermInfo>& info, size_t n, int j,
                    size_t k) {
  if (variant == 7) {
    const int a = j > 0 ? magnitudeClass(res[(j - 1) * n + k]) : -1;
    const int b = neighbourClass(res, info, n, j, k);
    const int qa = a < 0 ? 7 : (a > 6 ? 6 : a), qb = b < 0 ? 7 : (b > 6 ? 6 : b);
    return (j * 8 + qa) * 8 + qb;
  }
  if (variant == 0) return j;
  if (variant == 1) return j * 3 + info[k].group;
  const int a = j > 0 ? magnitudeClass(res[(j - 1) * n + k]) : -1;  // this term's previous value
  const int b = neighbourClass(res, info, n, j, k);                 // the neighbour's same value
  if (variant == 2) return j * kMagClasses + (a >= 0 ? clampClass(a) : 12);
  if (variant == 5) {
    const int qa = a < 0 ? 5 : (a > 4 ? 4 : a), qb = b < 0 ? 5 : (b > 4 ? 4 : b);
    return (j * 6 + qa) * 6 + qb;
  }
  if (variant == 6) {  // a from q[j-1] and q[j-4] (same space function, other time function)
    int a2 = a;
    if (j >= 4) a2 = (a + magnitudeClass(res[(j - 4) * n + k]) + 1) / 2;
    const int qa = a2 < 0 ? 5 : (a2 > 4 ? 4 : a2), qb = b < 0 ? 5 : (b > 4 ? 4 : b);
    return (j * 6 + qa) * 6 + qb;
  }
  if (variant == 8) {
    const int qa = a < 0 ? 5 : (a > 4 ? 4 : a), qb = b < 0 ? 5 : (b > 4 ? 4 : b);
    return ((j * 6 + qa) * 6 + qb) * 2 + (info[k].group == 0);
  }
  int mag;
  if (a >= 0 && b >= 0)
    mag = clampClass((a + b + 1) / 2);
  else if (a >= 0 || b >= 0)
    mag = clampClass(a >= 0 ? a : b);
  else
    mag = 12;
  if (variant == 3) return j * kMagClasses + mag;
  return (j * 3 + info[k].group) * kMagClasses + mag;  // variant 4
}

}  // namespace

int qContextCount(int variant) {
  switch (variant) {
    case 0: return 8;
    case 1: return 24;
    case 2: case 3: return 8 * kMagClasses;
    case 5: case 6: return 8 * 36;
    case 7: return 8 * 64;
    case 8: return 8 * 72;
    default: return 24 * kMagClasses;
  }
}

void encodeQValues(RangeEncoder* rc, const std::vector<int32_t>& residuals, const std::vector<QTermInfo>& info,
                   int variant) {
  const size_t n = info.size();
  std::vector<IntContext> ctx(static_cast<size_t>(qContextCount(variant)));
  for (int j = 0; j < 8; ++j)
    for (size_t k = 0; k < n; ++k)
      if (j < info[k].count)  // 2.2: ValueStart/ValueKnot code j = 0..3 only
        encodeInt(rc, &ctx[static_cast<size_t>(qContext(variant, residuals, info, n, j, k))], residuals[j * n + k]);
}

void decodeQValues(RangeDecoder* rc, const std::vector<QTermInfo>& info, std::vector<int32_t>* residuals) {
  const size_t n = info.size();
  residuals->assign(8 * n, 0);
  std::vector<IntContext> ctx(static_cast<size_t>(qContextCount(kQVariantFormat)));
  for (int j = 0; j < 8 && !rc->overrun(); ++j)
    for (size_t k = 0; k < n && !rc->overrun(); ++k)  // an overrun stops early: the work stays bounded by size
      if (j < info[k].count)
        (*residuals)[j * n + k] =
            decodeInt(rc, &ctx[static_cast<size_t>(qContext(kQVariantFormat, *residuals, info, n, j, k))]);
}

void encodeQStream(const std::vector<int32_t>& residuals, const std::vector<QTermInfo>& info,
                   std::vector<uint8_t>* out, int variant) {
  RangeEncoder rc;
  encodeQValues(&rc, residuals, info, variant);
  rc.finish(out);
}

Status decodeQStream(const uint8_t* p, size_t size, const std::vector<QTermInfo>& info,
                     std::vector<int32_t>* residuals) {
  RangeDecoder rc(p, size);
  decodeQValues(&rc, info, residuals);
  return rc.finish();
}

}  // namespace pdeanim
