// pdeanim format (internal) — "Q_Coded" (2.1): the quantized coefficient residuals of
// one 'SEGM' chunk, range coded with adaptive contexts (spec/pdeanim-format.md, 'SEGM').
//
// The residuals are the same numbers the byte planes hold (after "Q_Prediction", in
// coefficient-major order: every coded term's q[0], then every term's q[1], ...), as
// signed int32. Each value is coded with the binarization of range_coder.h in one of
// kQContexts contexts chosen from what a decoder already holds (qContext()).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "format/status.h"

namespace pdeanim {

// What the context of a coded term's values depends on.
struct QTermInfo {
  int64_t neighbour = -1;  // the coded term before it in the same curve and axis, or -1
  int8_t step = 0;         // "Term_Step"
  uint8_t group = 0;       // 0: predicted Hermite term, 1: other Hermite term, 2: other time kinds
  uint8_t count = 8;       // values the term stores (j < count): 4 for ValueStart/ValueKnot (2.2)
};

// "Q_Context" of value j of coded term k (spec §8.7) from the magnitude classes of the
// values decoded before it, kept in cls[j' * n + k'] (n = coded terms): this term's value
// j-1 and the neighbour's value j at this term's step.
inline int qContextFromClasses(const uint8_t* cls, const QTermInfo* in, size_t n, int j, size_t k) {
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

// Appends the coded stream of `residuals` (8 * info.size() values, coefficient-major:
// residuals[j * n + k]; value j of term k is coded only if j < info[k].count, the others
// must be 0 and count as 0 where a context reads them).
void encodeQStream(const std::vector<int32_t>& residuals, const std::vector<QTermInfo>& info,
                   std::vector<uint8_t>* out);
// The same values coded with / decoded from a coder the caller owns (2.2 'SEGR': the
// term fields come first in the same stream). decodeQValues stops early on an overrun.
class RangeEncoder;
class RangeDecoder;
void encodeQValues(RangeEncoder* rc, const std::vector<int32_t>& residuals, const std::vector<QTermInfo>& info);
void decodeQValues(RangeDecoder* rc, const std::vector<QTermInfo>& info, std::vector<int32_t>* residuals);
// Decodes exactly `size` bytes into 8 * info.size() residuals; Corrupt on a stream that
// is not exactly the coding of that many values.
Status decodeQStream(const uint8_t* p, size_t size, const std::vector<QTermInfo>& info,
                     std::vector<int32_t>* residuals);

// The fast path (range_coder.h PaddedRangeDecoder): the same values and Status as the
// functions above, with the buffers kept in *buffers from one stream to the next.
class PaddedRangeDecoder;
struct DecodeBuffers;
void decodeQValues(PaddedRangeDecoder* rc, const std::vector<QTermInfo>& info, DecodeBuffers* buffers,
                   std::vector<int32_t>* residuals);
Status decodeQStream(const uint8_t* p, size_t size, const std::vector<QTermInfo>& info, DecodeBuffers* buffers,
                     std::vector<int32_t>* residuals);

// --- "Q_Rans" (2.4, 'SEGQ', spec §8.15) ---------------------------------------------
//
// The same residuals in the same order and "Q_Context"s; each value's magnitude class
// (0..14, 15 an escape followed by 5 raw bits) is a symbol of a static rANS coder with
// the format's fixed frequencies per context, its sign and the bits below its leading one
// raw bits. A decode is a table read and a multiply per value: no adaptation.
constexpr int kQContextCount = 8 * 64;
constexpr int kQClassSymbols = 16;
constexpr int kQRansProbBits = 12;
// Appends Rans_Size, the rANS words and the raw bits of `residuals` (as encodeQStream).
void encodeQRans(const std::vector<int32_t>& residuals, const std::vector<QTermInfo>& info,
                 std::vector<uint8_t>* out);
// Decodes exactly `size` bytes into 8 * info.size() residuals; Corrupt on bytes that are
// not exactly the coding of that many values.
Status decodeQRans(const uint8_t* p, size_t size, const std::vector<QTermInfo>& info, DecodeBuffers* buffers,
                   std::vector<int32_t>* residuals);
// The class symbols of `residuals` counted per context, added to *counts (resized to
// kQContextCount): what the format's frequencies were trained from (research/).
void countQClasses(const std::vector<int32_t>& residuals, const std::vector<QTermInfo>& info,
                   std::vector<std::array<uint64_t, kQClassSymbols>>* counts);
// The format's 16 frequencies of one context (spec/q_class_frequencies.inc).
const uint16_t* qClassFrequencies(int context);

}  // namespace pdeanim
