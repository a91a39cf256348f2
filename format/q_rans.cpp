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

namespace pdeanim {
namespace {

constexpr uint32_t kRansLow = 1u << 16;  // the state stays in [2^16, 2^32) between symbols
constexpr uint32_t kRansTotal = 1u << kQRansProbBits;

// Per context, the 16 frequencies (12-bit, each >= 1, summing to 4096), spec §8.15.
constexpr uint16_t kFrequencies[kQContextCount][kQClassSymbols] = {
#include "spec/q_class_frequencies.inc"
};

struct CumulativeTable {
  // start[c][s]: the sum of the frequencies of symbols below s (start[c][16] = 4096).
  std::array<std::array<uint16_t, kQClassSymbols + 1>, kQContextCount> start;
  CumulativeTable() {
    for (int c = 0; c < kQContextCount; ++c) {
      start[c][0] = 0;
      for (int s = 0; s < kQClassSymbols; ++s) start[c][s + 1] = static_cast<uint16_t>(start[c][s] + kFrequencies[c][s]);
    }
  }
};
const CumulativeTable& cumulative() {
  static const CumulativeTable t;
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

// Raw bits, most significant first within each byte (§8.15 "Q_Raw").
class BitWriter {
 public:
  void put(uint32_t v, int count) {  // the low `count` (0..32) bits of v, highest first
    for (int i = count - 1; i >= 0; --i) {
      acc_ = static_cast<uint8_t>(acc_ | (((v >> i) & 1u) << (7 - used_)));
      if (++used_ == 8) flush();
    }
  }
  void finish(std::vector<uint8_t>* out) {
    if (used_) flush();
    out->insert(out->end(), bytes_.begin(), bytes_.end());
  }

 private:
  void flush() {
    bytes_.push_back(acc_);
    acc_ = 0;
    used_ = 0;
  }
  std::vector<uint8_t> bytes_;
  uint8_t acc_ = 0;
  int used_ = 0;
};

// Reads raw bits from [p, end): a 64-bit window, refilled a byte at a time; a read past
// the end reads zero bits and marks the stream overrun.
class BitReader {
 public:
  BitReader(const uint8_t* p, const uint8_t* end) : p_(p), end_(end) {}
  uint32_t get(int count) {  // count 1..32
    if (have_ < count) {
      refill();
      if (have_ < count) {  // past the end: zero bits
        overrun_ = true;
        have_ = count;
      }
    }
    const uint32_t v = static_cast<uint32_t>(window_ >> (64 - count));
    window_ <<= count;
    have_ -= count;
    return v;
  }
  bool overrun() const { return overrun_; }
  // Bytes consumed (whole or in part), and whether the unread bits of the last one are 0.
  size_t consumed(const uint8_t* begin) const { return static_cast<size_t>(p_ - begin) - static_cast<size_t>(have_ / 8); }
  bool paddingZero() const {
    const int pad = have_ % 8;
    return pad == 0 || (window_ >> (64 - pad)) == 0;
  }

 private:
  void refill() {
    while (have_ <= 56 && p_ < end_) {
      window_ |= uint64_t{*p_++} << (56 - have_);
      have_ += 8;
    }
  }
  const uint8_t* p_;
  const uint8_t* end_;
  uint64_t window_ = 0;
  int have_ = 0;
  bool overrun_ = false;
};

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
  const CumulativeTable& t = cumulative();
  struct Sym {
    uint16_t start, freq;
  };
  std::vector<Sym> syms;
  BitWriter raw;
  std::vector<uint8_t> cls(8 * n, 0);
  for (int j = 0; j < 8; ++j)
    for (size_t k = 0; k < n; ++k) {
      if (j >= info[k].count) continue;
      const int c = qContextOf(cls.data(), info.data(), n, j, k);
      const int32_t v = residuals[j * n + k];
      const int cl = magnitudeClass(v);
      cls[j * n + k] = static_cast<uint8_t>(cl);
      const int s = cl < kQClassSymbols - 1 ? cl : kQClassSymbols - 1;
      syms.push_back({t.start[c][s], kFrequencies[c][s]});
      if (s == kQClassSymbols - 1) raw.put(static_cast<uint32_t>(cl - s), 5);
      if (cl == 0) continue;
      const uint32_t mag = v < 0 ? 0u - static_cast<uint32_t>(v) : static_cast<uint32_t>(v);
      raw.put(v < 0 ? 1u : 0u, 1);
      raw.put(mag, cl - 1);  // the bits below the leading one
    }
  // rANS codes backwards: the decoder reads the symbols in coding order.
  uint32_t x = kRansLow;
  std::vector<uint16_t> words;
  for (size_t i = syms.size(); i-- > 0;) {
    const Sym& sy = syms[i];
    const uint64_t limit = (uint64_t{kRansLow >> kQRansProbBits} << 16) * sy.freq;
    if (x >= limit) {
      words.push_back(static_cast<uint16_t>(x));
      x >>= 16;
    }
    x = ((x / sy.freq) << kQRansProbBits) + (x % sy.freq) + sy.start;
  }
  std::vector<uint8_t> rans;
  putLE32(&rans, x);
  for (size_t i = words.size(); i-- > 0;) putLE16(&rans, words[i]);
  putVarint(out, static_cast<uint32_t>(rans.size()));
  out->insert(out->end(), rans.begin(), rans.end());
  raw.finish(out);
}

Status decodeQRans(const uint8_t* p, size_t size, const std::vector<QTermInfo>& info, DecodeBuffers* buffers,
                   std::vector<int32_t>* residuals) {
  ByteReader r(p, size);
  uint32_t rans_size = 0;
  if (!r.varint(&rans_size)) return withContext(r.status(), "Q_Rans: Rans_Size");
  if (rans_size < 4 || rans_size % 2 != 0 || rans_size > r.remaining())
    return Status(ErrorCode::Corrupt, "Q_Rans: Rans_Size " + std::to_string(rans_size) + " is not 4 + 2k bytes within the " +
                                          std::to_string(r.remaining()) + " left");
  const uint8_t* rp = nullptr;
  r.bytes(rans_size, &rp);
  const uint8_t* raw_begin = nullptr;
  const size_t raw_size = r.remaining();
  r.bytes(raw_size, &raw_begin);
  uint32_t x = loadLE32(rp);
  if (x < kRansLow) return Status(ErrorCode::Corrupt, "Q_Rans: initial state below 2^16");
  const uint8_t* wp = rp + 4;
  const uint8_t* wend = rp + rans_size;
  BitReader bits(raw_begin, raw_begin + raw_size);
  const size_t n = info.size();
  residuals->assign(8 * n, 0);
  buffers->cls.assign(8 * n, 0);
  uint8_t* cls = buffers->cls.data();
  int32_t* res = residuals->data();
  const QTermInfo* in = info.data();
  const CumulativeTable& t = cumulative();
  bool words_overrun = false;
  for (int j = 0; j < 8; ++j) {
    for (size_t k = 0; k < n; ++k) {
      if (j >= in[k].count) continue;
      const int c = qContextOf(cls, in, n, j, k);
      const uint16_t* st = t.start[static_cast<size_t>(c)].data();
      const uint32_t slot = x & (kRansTotal - 1);
      int s = 0;  // the symbol whose interval holds slot: 15 compares, no branch on data
      for (int i = 1; i < kQClassSymbols; ++i) s += slot >= st[i];
      x = (st[s + 1] - st[s]) * (x >> kQRansProbBits) + slot - st[s];
      if (x < kRansLow) {
        if (wp < wend) {
          x = (x << 16) | loadLE16(wp);
          wp += 2;
        } else {
          words_overrun = true;
          x <<= 16;
        }
      }
      int cl = s;
      if (s == kQClassSymbols - 1) cl += static_cast<int>(bits.get(5));
      int32_t v = 0;
      if (cl > 32) {
        return Status(ErrorCode::Corrupt, "Q_Rans: magnitude class " + std::to_string(cl) + " above 32");
      } else if (cl != 0) {
        const uint32_t neg = bits.get(1);
        const int e = cl - 1;
        const uint32_t mag = e > 0 ? (1u << e) | bits.get(e) : 1u;
        if (e == 31 && !neg) return Status(ErrorCode::Corrupt, "Q_Rans: the value +2^31");
        v = static_cast<int32_t>(neg ? 0u - mag : mag);
      }
      res[j * n + k] = v;
      cls[j * n + k] = static_cast<uint8_t>(cl);
    }
    if (words_overrun || bits.overrun()) break;  // the work stays bounded by the size
  }
  if (words_overrun) return Status(ErrorCode::Corrupt, "Q_Rans: the rANS words end before the values");
  if (bits.overrun()) return Status(ErrorCode::Corrupt, "Q_Rans: the raw bits end before the values");
  if (wp != wend) return Status(ErrorCode::Corrupt, "Q_Rans: rANS words left after the last value");
  if (x != kRansLow) return Status(ErrorCode::Corrupt, "Q_Rans: the final state is not 2^16");
  if (bits.consumed(raw_begin) != raw_size || !bits.paddingZero())
    return Status(ErrorCode::Corrupt, "Q_Rans: raw bytes left after the last value, or nonzero padding");
  return Status();
}

}  // namespace pdeanim
