// pdeanim format (internal) — the class coder of "Q_Rans" and "Motion_Rans" (2.4, spec
// §8.15, §8.11): each value's magnitude class min(k, 15) is one symbol of a static rANS
// coder (12-bit frequencies fixed by the format per context, 32-bit state, 16-bit words),
// an escape (15) adds 5 raw bits, and the sign and the bits below the leading one are raw
// bits in a second stream. Layout: "Rans_Size" (varint), "Rans_Words" (u32 state, u16
// words), then the raw bytes to the end of the range.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "format/status.h"

namespace pdeanim {

constexpr int kRansSymbols = 16;   // classes 0..14, 15 = escape
constexpr int kRansProbBits = 12;  // frequencies sum to 4096

// Per context the cumulative frequencies start[0..16] (start[16] = 4096) of a table of
// `contexts` rows of 16 frequencies (each >= 1, summing to 4096).
class RansTable {
 public:
  RansTable(const uint16_t (*frequencies)[kRansSymbols], int contexts);
  const uint16_t* row(int context) const { return start_[static_cast<size_t>(context)].data(); }

 private:
  std::vector<std::array<uint16_t, kRansSymbols + 1>> start_;
};

// Collects the values in coding order, then writes them.
class RansValueWriter {
 public:
  // Value v in the context whose cumulative row is `row`.
  void put(const uint16_t* row, int32_t v);
  // The low `count` (0..32) bits of v as raw bits, highest first, after those before.
  void raw(uint32_t v, int count);
  // Appends "Rans_Size", "Rans_Words" and the raw bits.
  void finish(std::vector<uint8_t>* out);

 private:
  struct Sym {
    uint16_t start, freq;
  };
  std::vector<Sym> syms_;
  std::vector<uint8_t> raw_;
  uint8_t acc_ = 0;
  int used_ = 0;
};

// Reads values in coding order from one range of bytes. Every read is bounds-checked: a
// read past the words or the raw bits reads zeros and makes finish() Corrupt; value()
// returns false on a class above 32 or +2^31 (the caller stops: Corrupt).
class RansValueReader {
 public:
  // Corrupt / Truncated on a bad "Rans_Size" or an initial state below 2^16.
  Status open(const uint8_t* p, size_t size);
  bool value(const uint16_t* row, int32_t* v) {
    const uint32_t slot = x_ & ((1u << kRansProbBits) - 1);
    int s = 0;  // the symbol whose interval holds slot: 15 compares, no branch on data
    for (int i = 1; i < kRansSymbols; ++i) s += slot >= row[i];
    x_ = (row[s + 1] - row[s]) * (x_ >> kRansProbBits) + slot - row[s];
    if (x_ < kLow) {
      if (wp_ < wend_) {
        x_ = (x_ << 16) | (uint32_t{wp_[0]} | uint32_t{wp_[1]} << 8);
        wp_ += 2;
      } else {
        words_overrun_ = true;
        x_ <<= 16;
      }
    }
    int cl = s;
    if (s == kRansSymbols - 1) cl += static_cast<int>(raw(5));
    if (cl > 32) return false;
    if (cl == 0) {
      *v = 0;
      return true;
    }
    const uint32_t neg = raw(1);
    const int e = cl - 1;
    const uint32_t mag = e > 0 ? (1u << e) | raw(e) : 1u;
    if (e == 31 && !neg) return false;
    *v = static_cast<int32_t>(neg ? 0u - mag : mag);
    return true;
  }
  bool overrun() const { return words_overrun_ || bits_overrun_; }
  // Ok when every word and raw byte was read, the state is back at 2^16 and the unread
  // bits of the last raw byte are 0.
  Status finish() const;

  // The next `count` (1..32) raw bits, most significant first.
  uint32_t raw(int count) {
    if (have_ < count) {
      while (have_ <= 56 && rp_ < rend_) {
        window_ |= uint64_t{*rp_++} << (56 - have_);
        have_ += 8;
      }
      if (have_ < count) {  // past the end: zero bits
        bits_overrun_ = true;
        have_ = count;
      }
    }
    const uint32_t v = static_cast<uint32_t>(window_ >> (64 - count));
    window_ <<= count;
    have_ -= count;
    return v;
  }

 private:
  static constexpr uint32_t kLow = 1u << 16;
  uint32_t x_ = 0;
  const uint8_t* wp_ = nullptr;
  const uint8_t* wend_ = nullptr;
  const uint8_t* rp_ = nullptr;
  const uint8_t* rend_ = nullptr;
  uint64_t window_ = 0;
  int have_ = 0;
  bool words_overrun_ = false, bits_overrun_ = false;
};

}  // namespace pdeanim
