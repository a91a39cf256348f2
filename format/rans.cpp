#include "format/rans.h"

#include <string>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/range_coder.h"

namespace pdeanim {

RansTable::RansTable(const uint16_t (*frequencies)[kRansSymbols], int contexts) : start_(static_cast<size_t>(contexts)) {
  for (int c = 0; c < contexts; ++c) {
    start_[c][0] = 0;
    for (int s = 0; s < kRansSymbols; ++s) start_[c][s + 1] = static_cast<uint16_t>(start_[c][s] + frequencies[c][s]);
  }
}

void RansValueWriter::raw(uint32_t v, int count) {  // the low `count` bits, highest first
  for (int i = count - 1; i >= 0; --i) {
    acc_ = static_cast<uint8_t>(acc_ | (((v >> i) & 1u) << (7 - used_)));
    if (++used_ == 8) {
      raw_.push_back(acc_);
      acc_ = 0;
      used_ = 0;
    }
  }
}

void RansValueWriter::put(const uint16_t* row, int32_t v) {
  const int cl = magnitudeClass(v);
  const int s = cl < kRansSymbols - 1 ? cl : kRansSymbols - 1;
  syms_.push_back({row[s], static_cast<uint16_t>(row[s + 1] - row[s])});
  if (s == kRansSymbols - 1) raw(static_cast<uint32_t>(cl - s), 5);
  if (cl == 0) return;
  const uint32_t mag = v < 0 ? 0u - static_cast<uint32_t>(v) : static_cast<uint32_t>(v);
  raw(v < 0 ? 1u : 0u, 1);
  raw(mag, cl - 1);  // the bits below the leading one
}

void RansValueWriter::finish(std::vector<uint8_t>* out) {
  constexpr uint32_t kLow = 1u << 16;
  // rANS codes backwards: the decoder reads the symbols in coding order.
  uint32_t x = kLow;
  std::vector<uint16_t> words;
  for (size_t i = syms_.size(); i-- > 0;) {
    const Sym& sy = syms_[i];
    const uint64_t limit = (uint64_t{kLow >> kRansProbBits} << 16) * sy.freq;
    if (x >= limit) {
      words.push_back(static_cast<uint16_t>(x));
      x >>= 16;
    }
    x = ((x / sy.freq) << kRansProbBits) + (x % sy.freq) + sy.start;
  }
  putVarint(out, static_cast<uint32_t>(4 + 2 * words.size()));
  putLE32(out, x);
  for (size_t i = words.size(); i-- > 0;) putLE16(out, words[i]);
  out->insert(out->end(), raw_.begin(), raw_.end());
  if (used_) out->push_back(acc_);
}

Status RansValueReader::open(const uint8_t* p, size_t size) {
  ByteReader r(p, size);
  uint32_t rans_size = 0;
  if (!r.varint(&rans_size)) return withContext(r.status(), "Rans_Size");
  if (rans_size < 4 || rans_size % 2 != 0 || rans_size > r.remaining())
    return Status(ErrorCode::Corrupt, "Rans_Size " + std::to_string(rans_size) + " is not 4 + 2k bytes within the " +
                                          std::to_string(r.remaining()) + " left");
  const uint8_t* words = nullptr;
  r.bytes(rans_size, &words);
  x_ = loadLE32(words);
  if (x_ < kLow) return Status(ErrorCode::Corrupt, "the rANS state starts below 2^16");
  wp_ = words + 4;
  wend_ = words + rans_size;
  const size_t raw_size = r.remaining();
  r.bytes(raw_size, &rp_);
  rend_ = rp_ + raw_size;
  return Status();
}

Status RansValueReader::finish() const {
  if (words_overrun_) return Status(ErrorCode::Corrupt, "the rANS words end before the values");
  if (bits_overrun_) return Status(ErrorCode::Corrupt, "the raw bits end before the values");
  if (wp_ != wend_) return Status(ErrorCode::Corrupt, "rANS words left after the last value");
  if (x_ != kLow) return Status(ErrorCode::Corrupt, "the final rANS state is not 2^16");
  const int pad = have_ % 8;
  const bool zero_pad = pad == 0 || (window_ >> (64 - pad)) == 0;
  if (rp_ - static_cast<std::ptrdiff_t>(have_ / 8) != rend_ || !zero_pad)
    return Status(ErrorCode::Corrupt, "raw bytes left after the last value, or nonzero padding");
  return Status();
}

}  // namespace pdeanim
