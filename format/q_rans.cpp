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

// The coded values of `residuals` in "Q_Stream" order, each with its Q_Context:
// fn(context, value).
template <class Fn>
void forEachQValue(const std::vector<int32_t>& residuals, const std::vector<QTermInfo>& info, Fn fn) {
  const size_t n = info.size();
  std::vector<uint8_t> cls(8 * n, 0);
  for (int j = 0; j < 8; ++j)
    for (size_t k = 0; k < n; ++k) {
      if (j >= info[k].count) continue;
      const int32_t v = residuals[j * n + k];
      fn(qContextFromClasses(cls.data(), info.data(), n, j, k), v);
      cls[j * n + k] = static_cast<uint8_t>(magnitudeClass(v));
    }
}

}  // namespace

void countQClasses(const std::vector<int32_t>& residuals, const std::vector<QTermInfo>& info,
                   std::vector<std::array<uint64_t, kQClassSymbols>>* counts) {
  if (counts->size() != static_cast<size_t>(kQContextCount)) counts->assign(kQContextCount, {});
  forEachQValue(residuals, info, [&](int context, int32_t v) {
    const int cl = magnitudeClass(v);
    ++(*counts)[static_cast<size_t>(context)][cl < kQClassSymbols - 1 ? cl : kQClassSymbols - 1];
  });
}

const uint16_t* qClassFrequencies(int context) { return kFrequencies[context]; }

void encodeQRans(const std::vector<int32_t>& residuals, const std::vector<QTermInfo>& info,
                 std::vector<uint8_t>* out) {
  const RansTable& t = table();
  RansValueWriter w;
  forEachQValue(residuals, info, [&](int context, int32_t v) { w.put(t.row(context), v); });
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
      if (!rd.value(t.row(qContextFromClasses(cls, in, n, j, k)), &v))
        return Status(ErrorCode::Corrupt, "Q_Rans: a class above 32 or the value +2^31");
      res[j * n + k] = v;
      cls[j * n + k] = static_cast<uint8_t>(magnitudeClass(v));
    }
  return withContext(rd.finish(), "Q_Rans");
}

}  // namespace pdeanim
