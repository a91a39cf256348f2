// pdeanim format (internal) — an adaptive binary range coder and the binarization of
// signed integers it codes (spec/pdeanim-format.md, "Range coder" and "Q_Coded").
//
// Hand-written: no Debian-packaged library offers context-modelled binary coding as an
// API (liblzma's and libavcodec's range coders are internal). The coder is LZMA's
// (32-bit range, carry propagation through a cached byte, 12-bit probabilities adapted
// by a shift; the shift grows from 1 to 5 over a context's first bits), with two changes that save bytes and make the end checkable: the
// always-zero first byte of LZMA is not written, and a decoder must consume exactly
// the stream's bytes.
//
// Decoder safety: every read is bounds-checked (a read past the end returns 0 and marks
// the stream overrun), the work per bit is constant, and finish() reports Corrupt on an
// overrun, on bytes left over and on an end state no encoder produces. A decoder never
// fails in the middle; callers bound the number of symbols they decode.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "format/status.h"

namespace pdeanim {

constexpr int kProbBits = 12;                          // P(bit = 0) = p / 4096
constexpr uint16_t kProbInit = 1u << (kProbBits - 1);  // 1/2
constexpr int kProbShiftLimit = 5;                     // spec §8.7 (spec/rationale.md)

// One adaptive probability: P(bit = 0) = p / 4096, and how many bits it has seen
// (capped). The adaptation rate starts fast and slows down: after a bit, p moves by
// (target - p) >> shift, shift = min(1 + n, kProbShiftLimit), target 4096 or 0.
// n is held capped at kProbShiftLimit - 1, where the shift stops growing (the same
// probabilities as counting on).
struct Prob {
  uint16_t p = kProbInit;
  uint8_t n = 0;
  void update(int bit) {
    const uint32_t shift = 1u + n;
    n = static_cast<uint8_t>(n + (n < kProbShiftLimit - 1));
    const uint32_t up = p + (((1u << kProbBits) - p) >> shift), down = p - (p >> shift);
    p = static_cast<uint16_t>(bit ? down : up);
  }
};

class RangeEncoder {
 public:
  // Codes `bit` (0 or 1) with the adaptive probability *prob and updates it.
  void bit(Prob* prob, int bit);
  // Codes the low `count` (0..32) bits of `value`, highest first, at probability 1/2.
  void direct(uint32_t value, int count);
  // Flushes and appends the stream to *out; the encoder is then spent.
  void finish(std::vector<uint8_t>* out);

 private:
  void shiftLow();
  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t pending_ = 1;  // bytes held back for a carry: the cached byte + pending 0xFF bytes
  bool first_ = true;     // the first byte (always 0) is not written
  std::vector<uint8_t> bytes_;
};

class RangeDecoder {
 public:
  // A non-owning view of `size` bytes; reads the first 4 (as 0s past the end).
  RangeDecoder(const uint8_t* data, size_t size);
  // Inline (called once per coded bit): `pdeanim info` of a 530 KB file (armadillo_collide
  // at 1e-3, all of it parsed) went from 166 to 149 ms.
  int bit(Prob* prob) {
    // Branchless: the bit is data, so a branch on it mispredicts about as often as the
    // probability is uncertain.
    const uint32_t bound = (range_ >> kProbBits) * prob->p;
    const int b = code_ >= bound;
    code_ -= b ? bound : 0u;
    range_ = b ? range_ - bound : bound;
    prob->update(b);
    normalize();
    return b;
  }
  uint32_t direct(int count) {
    uint32_t v = 0;
    for (int i = 0; i < count; ++i) {
      range_ >>= 1;
      const uint32_t b = code_ >= range_;
      code_ -= b ? range_ : 0u;
      v = (v << 1) | b;
      normalize();
    }
    return v;
  }
  bool overrun() const { return pos_ > size_; }
  // Ok when the stream was consumed exactly and the final state is one an encoder ends in.
  Status finish() const;
  inline int32_t decodeIntImpl(struct IntContext* ctx);  // decodeInt()

 private:
  uint8_t next() {
    const uint8_t b = pos_ < size_ ? data_[pos_] : 0;
    if (pos_ <= size_) ++pos_;  // saturates at size_ + 1: "overrun"
    return b;
  }
  void normalize() {
    while (range_ < (1u << 24)) {
      range_ <<= 8;
      code_ = (code_ << 8) | next();
    }
  }
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint32_t code_ = 0;
  bool invalid_ = false;  // a value no encoder writes (+2^31)
};

// --- Signed integers ("Value binarization") ---------------------------------------

// The adaptive probabilities of one context of the signed-integer binarization.
struct IntContext {
  Prob zero;         // v != 0
  Prob sign;         // v < 0
  Prob exp[31];      // unary exponent bins 0..30
  Prob mant[32][3];  // the two bits below the leading one, per exponent
};

// Codes any int32 v: "Nonzero" bit; if nonzero, "Exponent" e = floor(log2 |v|) (|v| as
// uint32, so INT32_MIN has e = 31) as e one-bits and a zero-bit unless e = 31, bin i in
// exp[i]; "Sign"; then the e bits of |v| below its leading one, highest first: the
// first two in mant[e] (a binary tree: mant[e][0], then mant[e][1 + first]), the rest
// direct.
void encodeInt(RangeEncoder* rc, IntContext* ctx, int32_t v);
inline int32_t decodeInt(RangeDecoder* rc, IntContext* ctx);

// The magnitude class of a value, 0..32: 0 for 0, else 1 + floor(log2 |v|).
inline int magnitudeClass(int32_t v) {
  const uint32_t m = v < 0 ? 0u - static_cast<uint32_t>(v) : static_cast<uint32_t>(v);
  return m == 0 ? 0 : 32 - __builtin_clz(m);
}

inline int32_t RangeDecoder::decodeIntImpl(IntContext* ctx) {
  if (!bit(&ctx->zero)) return 0;
  int e = 0;
  while (e < 31 && bit(&ctx->exp[e])) ++e;  // at most 31 bins
  const int negative = bit(&ctx->sign);
  uint32_t m = 1;
  if (e >= 1) {
    const int b1 = bit(&ctx->mant[e][0]);
    m = (m << 1) | static_cast<uint32_t>(b1);
    if (e >= 2) {
      m = (m << 1) | static_cast<uint32_t>(bit(&ctx->mant[e][1 + b1]));
      if (e > 2) m = (m << (e - 2)) | direct(e - 2);
    }
  }
  if (e == 31 && !negative) invalid_ = true;
  return static_cast<int32_t>(negative ? 0u - m : m);
}

inline int32_t decodeInt(RangeDecoder* rc, IntContext* ctx) { return rc->decodeIntImpl(ctx); }

// --- The decoders' fast path: the same bits, the same values, the same Status ----------
//
// What loads a segment or the motion knots decodes with (format/q_coding.cpp,
// term_coding.cpp, motion_coding.cpp); RangeDecoder above is the reference it is tested
// against. It reads the stream from a copy followed by kRangePadding zero bytes
// (padRangeStream), so the hot loop has no bounds check: a byte past the stream reads 0
// as RangeDecoder's next() does, and overrun() / finish() compare the position with the
// stream's size as RangeDecoder does (finish() gives the same Status).
//
// Reads stay inside the padded copy whatever the bytes are: p stays in 1..4095 (spec §8.7
// "Probabilities"), so after a context bit range >= 2^24 / 4096 = 2^12 and normalizing
// reads at most 2 bytes; after a direct bit range >= 2^23 and it reads at most 1. One
// value is at most 35 context bits and 29 direct bits: <= kMaxValueBytes. decodeInt
// decodes nothing once the position is within kMaxValueBytes of the copy's end (a stream
// that far overrun is Corrupt whatever else is decoded), so reads never pass it; callers
// stop at overrun() every few values (at most kMaxValuesBetweenChecks values apart) so
// that limit is never reached on the way to the reference's Status.
constexpr size_t kMaxValueBytes = 2 * 35 + 29;
constexpr size_t kMaxValuesBetweenChecks = 8;
constexpr size_t kRangePadding = 4 + (kMaxValuesBetweenChecks + 1) * kMaxValueBytes;

// The stream as the fast decoder reads it: `size` bytes then kRangePadding zero bytes in
// *buffer (reused from call to call: its capacity is kept). Returns the copy.
const uint8_t* padRangeStream(const uint8_t* data, size_t size, std::vector<uint8_t>* buffer);

// One adaptive probability as the fast decoder holds it: Prob's p | n << 12 (n <= 4).
using PackedProb = uint16_t;
// IntContext with PackedProb: 258 bytes instead of 516.
struct PackedIntContext {
  PackedProb zero, sign, exp[31], mant[32][3];
};
inline void initContext(PackedIntContext* c) {
  PackedProb* p = &c->zero;
  for (size_t i = 0; i < sizeof(PackedIntContext) / sizeof(PackedProb); ++i) p[i] = kProbInit;
}
static_assert(sizeof(PackedIntContext) == 129 * sizeof(PackedProb), "PackedIntContext is an array of PackedProb");

// What a fast decode keeps from one stream to the next (its capacity; one call at a time).
struct DecodeBuffers {
  std::vector<uint8_t> bytes;         // the padded copy of the stream (padRangeStream)
  std::vector<PackedIntContext> ctx;  // the contexts this stream has used, in order of first use
  std::vector<uint16_t> slot;         // per context: its place in ctx + 1, 0 before its first use
  std::vector<uint8_t> cls;           // magnitude classes of the values decoded so far
  std::vector<int32_t> values;        // the decoded values of a stream (q residuals)
  // `count` (<= 65535) fresh contexts for a new stream. A short stream uses few of them,
  // so each is made and initialised at its first use (context()): the memory and the
  // work follow the contexts used, not the 512 or 802 a stream may use.
  void resetContexts(size_t count) {
    ctx.clear();
    ctx.reserve(count);  // no reallocation while decoding (the pages are touched only when used)
    slot.assign(count, 0);
  }
  PackedIntContext* context(size_t i) {
    if (slot[i] == 0) {
      ctx.emplace_back();
      initContext(&ctx.back());
      slot[i] = static_cast<uint16_t>(ctx.size());
    }
    return &ctx[slot[i] - 1u];
  }
  size_t heldBytes() const {
    return bytes.capacity() + ctx.capacity() * sizeof(PackedIntContext) + slot.capacity() * sizeof(uint16_t) +
           cls.capacity() + values.capacity() * sizeof(int32_t);
  }
};

class PaddedRangeDecoder {
 public:
  // `data` holds `size` stream bytes followed by kRangePadding zero bytes (padRangeStream).
  PaddedRangeDecoder(const uint8_t* data, size_t size)
      : base_(data), p_(data), size_(size), stop_(data + size + kRangePadding - kMaxValueBytes) {
    for (int i = 0; i < 4; ++i) code_ = (code_ << 8) | *p_++;
  }
  int bit(PackedProb* st) {
    const uint32_t s = *st, p = s & 0xFFFu, n = s >> 12;
    const uint32_t bound = (range_ >> kProbBits) * p;
    const int b = code_ >= bound;
    // Branchless (the bit is data): both updates computed, one selected; Prob::update's.
    const uint32_t shift = 1u + n, next_n = n + (n < kProbShiftLimit - 1);
    const uint32_t up = p + (((1u << kProbBits) - p) >> shift), down = p - (p >> shift);
    code_ -= b ? bound : 0u;
    range_ = b ? range_ - bound : bound;
    *st = static_cast<PackedProb>((b ? down : up) | (next_n << 12));
    normalize2();
    return b;
  }
  int bit(Prob* prob) {
    const uint32_t bound = (range_ >> kProbBits) * prob->p;
    const int b = code_ >= bound;
    code_ -= b ? bound : 0u;
    range_ = b ? range_ - bound : bound;
    prob->update(b);
    normalize2();
    return b;
  }
  uint32_t direct(int count) {
    uint32_t v = 0;
    for (int i = 0; i < count; ++i) {
      range_ >>= 1;
      const uint32_t b = code_ >= range_;
      code_ -= b ? range_ : 0u;
      v = (v << 1) | b;
      if (range_ < (1u << 24)) {  // range >= 2^23: one byte
        range_ <<= 8;
        code_ = (code_ << 8) | *p_++;
      }
    }
    return v;
  }
  // decodeInt's binarization with either kind of context.
  template <class Context>
  int32_t decodeInt(Context* ctx) {
    if (p_ >= stop_) return 0;  // far past the stream (see above): nothing more is read
    if (!bit(&ctx->zero)) return 0;
    int e = 0;
    while (e < 31 && bit(&ctx->exp[e])) ++e;
    const int negative = bit(&ctx->sign);
    uint32_t m = 1;
    if (e >= 1) {
      const int b1 = bit(&ctx->mant[e][0]);
      m = (m << 1) | static_cast<uint32_t>(b1);
      if (e >= 2) {
        m = (m << 1) | static_cast<uint32_t>(bit(&ctx->mant[e][1 + b1]));
        if (e > 2) m = (m << (e - 2)) | direct(e - 2);
      }
    }
    if (e == 31 && !negative) invalid_ = true;
    return static_cast<int32_t>(negative ? 0u - m : m);
  }
  bool overrun() const { return static_cast<size_t>(p_ - base_) > size_; }
  // As RangeDecoder::finish().
  Status finish() const;

 private:
  void normalize2() {  // after a context bit range >= 2^12: at most two bytes
    if (range_ < (1u << 24)) {
      range_ <<= 8;
      code_ = (code_ << 8) | *p_++;
      if (range_ < (1u << 24)) {
        range_ <<= 8;
        code_ = (code_ << 8) | *p_++;
      }
    }
  }
  const uint8_t* base_;
  const uint8_t* p_;
  size_t size_;
  const uint8_t* stop_;
  uint32_t range_ = 0xFFFFFFFFu;
  uint32_t code_ = 0;
  bool invalid_ = false;
};

}  // namespace pdeanim
