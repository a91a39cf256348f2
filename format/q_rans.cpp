// "Q_Rans" (2.4, spec/pdeanim-format.md §8.15): the q values of a 'SEGQ' chunk. Each value's
// magnitude class is one symbol of a static rANS coder whose frequencies the format fixes
// per "Q_Context" (spec/q_class_frequencies.inc); its sign and the bits below its leading
// one are raw bits in a second stream.
#include <array>
#include <cstring>
#include <string>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/q_coding.h"
#include "format/range_coder.h"
#include "format/rans.h"

namespace pdeanim {
namespace {

// Per context, the 16 frequencies (12-bit, each >= 1, summing to 4096), spec §8.15.
constexpr uint16_t kFrequencies[kQContextCount][kQClassSymbols] = {
#include "spec/q_class_frequencies.inc"
};

const RansTable& table() {
  static const RansTable t(kFrequencies, kQContextCount);
  return t;
}

// Q_Context of value j of coded term k (§8.7): from this term's value j-1 and the
// neighbour's value j at this term's step, as classes in cls[] (the values decoded so far).
inline int qContextOf(const uint8_t* cls, const QTermInfo* in, size_t n, int j, size_t k) {
  int qa = 7, qb = 7;
  if (j > 0) {
    const int a = cls[(j - 1) * n + k];
    qa = a > 6 ? 6 : a;
  }
  const int64_t nb = in[k].neighbour;
  if (nb >= 0) {
    const int c = cls[j * n + static_cast<size_t>(nb)];
    if (c == 0) {
      qb = 0;
    } else {
      const int shifted = c + in[nb].step - in[k].step;
      qb = shifted < 1 ? 1 : (shifted > 6 ? 6 : shifted);
    }
  }
  return (j * 8 + qa) * 8 + qb;
}

}  // namespace

void countQClasses(const std::vector<int32_t>& residuals, const std::vector<QTermInfo>& info,
                   std::vector<std::array<uint64_t, kQClassSymbols>>* counts) {
  const size_t n = info.size();
  if (counts->size() != static_cast<size_t>(kQContextCount)) counts->assign(kQContextCount, {});
  std::vector<uint8_t> cls(8 * n, 0);
  for (int j = 0; j < 8; ++j)
    for (size_t k = 0; k < n; ++k) {
      if (j >= info[k].count) continue;
      const int c = qContextOf(cls.data(), info.data(), n, j, k);
      const int cl = magnitudeClass(residuals[j * n + k]);
      cls[j * n + k] = static_cast<uint8_t>(cl);
      ++(*counts)[static_cast<size_t>(c)][cl < kQClassSymbols - 1 ? cl : kQClassSymbols - 1];
    }
}

const uint16_t* qClassFrequencies(int context) { return kFrequencies[context]; }

void encodeQRans(const std::vector<int32_t>& residuals, const std::vector<QTermInfo>& info,
                 std::vector<uint8_t>* out) {
  const size_t n = info.size();
  const RansTable& t = table();
  RansValueWriter w;
  std::vector<uint8_t> cls(8 * n, 0);
  for (int j = 0; j < 8; ++j)
    for (size_t k = 0; k < n; ++k) {
      if (j >= info[k].count) continue;
      const int32_t v = residuals[j * n + k];
      w.put(t.row(qContextOf(cls.data(), info.data(), n, j, k)), v);
      cls[j * n + k] = static_cast<uint8_t>(magnitudeClass(v));
    }
  w.finish(out);
}

Status decodeQRans(const uint8_t* p, size_t size, const std::vector<QTermInfo>& info, DecodeBuffers* buffers,
                   std::vector<int32_t>* residuals) {
  RansValueReader rd;
  PDEANIM_RETURN_IF_ERROR(withContext(rd.open(p, size), "Q_Rans"));
  const size_t n = info.size();
  residuals->assign(8 * n, 0);
  buffers->cls.assign(8 * n, 0);
  uint8_t* cls = buffers->cls.data();
  int32_t* res = residuals->data();
  const QTermInfo* in = info.data();
  const RansTable& t = table();
  for (int j = 0; j < 8 && !rd.overrun(); ++j)  // an overrun stops early: the work stays bounded by the size
    for (size_t k = 0; k < n; ++k) {
      if (j >= in[k].count) continue;
      int32_t v;
      if (!rd.value(t.row(qContextOf(cls, in, n, j, k)), &v))
        return Status(ErrorCode::Corrupt, "Q_Rans: a class above 32 or the value +2^31");
      res[j * n + k] = v;
      cls[j * n + k] = static_cast<uint8_t>(magnitudeClass(v));
    }
  return withContext(rd.finish(), "Q_Rans");
}

}  // namespace pdeanim
