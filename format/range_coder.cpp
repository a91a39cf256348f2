#include "format/range_coder.h"

#include <cstring>
#include <string>

namespace pdeanim {

namespace {

Status finishRange(bool invalid, size_t pos, size_t size, uint32_t code, uint32_t range) {
  if (invalid) return Status(ErrorCode::Corrupt, "range-coded stream: +2^31 is not a coded value (INT32_MIN has sign 1)");
  if (pos > size) return Status(ErrorCode::Corrupt, "range-coded stream: reads past its " + std::to_string(size) + " bytes");
  if (pos < size)
    return Status(ErrorCode::Corrupt, "range-coded stream: " + std::to_string(size - pos) + " bytes left after the last value");
  if (code >= range) return Status(ErrorCode::Corrupt, "range-coded stream: final state is not one an encoder ends in");
  return Status();
}

}  // namespace

static_assert(kProbBits == 12 && kProbShiftLimit == 5, "the probability model is part of the format");

// --- Encoder ----------------------------------------------------------------------

void RangeEncoder::shiftLow() {
  // low_ < 2^33: bit 32 is a carry into the bytes held back.
  if (static_cast<uint32_t>(low_) < 0xFF000000u || (low_ >> 32) != 0) {
    const uint8_t carry = static_cast<uint8_t>(low_ >> 32);
    uint8_t b = cache_;
    do {
      if (first_)
        first_ = false;  // the first byte is always 0 (the interval never leaves [0, 1)): not written
      else
        bytes_.push_back(static_cast<uint8_t>(b + carry));
      b = 0xFF;
    } while (--pending_ != 0);
    cache_ = static_cast<uint8_t>(low_ >> 24);
  }
  ++pending_;
  low_ = (low_ & 0x00FFFFFFu) << 8;
}

void RangeEncoder::bit(Prob* prob, int bit) {
  const uint32_t bound = (range_ >> kProbBits) * prob->p;
  if (bit == 0) {
    range_ = bound;
  } else {
    low_ += bound;
    range_ -= bound;
  }
  prob->update(bit);
  while (range_ < (1u << 24)) {
    range_ <<= 8;
    shiftLow();
  }
}

void RangeEncoder::direct(uint32_t value, int count) {
  for (int i = count - 1; i >= 0; --i) {
    range_ >>= 1;
    if ((value >> i) & 1u) low_ += range_;
    while (range_ < (1u << 24)) {
      range_ <<= 8;
      shiftLow();
    }
  }
}

void RangeEncoder::finish(std::vector<uint8_t>* out) {
  // Five shifts write every byte of low_ (the final value lies in [low, low + range)).
  for (int i = 0; i < 5; ++i) shiftLow();
  out->insert(out->end(), bytes_.begin(), bytes_.end());
  bytes_.clear();
}

// --- Decoder ----------------------------------------------------------------------

RangeDecoder::RangeDecoder(const uint8_t* data, size_t size) : data_(data), size_(size) {
  for (int i = 0; i < 4; ++i) code_ = (code_ << 8) | next();
}

Status RangeDecoder::finish() const { return finishRange(invalid_, pos_, size_, code_, range_); }

// --- The fast path ------------------------------------------------------------------

const uint8_t* padRangeStream(const uint8_t* data, size_t size, std::vector<uint8_t>* buffer) {
  buffer->resize(size + kRangePadding);
  if (size) std::memcpy(buffer->data(), data, size);
  std::memset(buffer->data() + size, 0, kRangePadding);
  return buffer->data();
}

Status PaddedRangeDecoder::finish() const {
  return finishRange(invalid_, static_cast<size_t>(p_ - base_), size_, code_, range_);
}

// --- Signed integers --------------------------------------------------------------

void encodeInt(RangeEncoder* rc, IntContext* ctx, int32_t v) {
  rc->bit(&ctx->zero, v != 0);  // "Nonzero"
  if (v == 0) return;
  const uint32_t m = v < 0 ? 0u - static_cast<uint32_t>(v) : static_cast<uint32_t>(v);
  const int e = 31 - __builtin_clz(m);
  for (int i = 0; i < e; ++i) rc->bit(&ctx->exp[i], 1);  // "Exponent"
  if (e < 31) rc->bit(&ctx->exp[e], 0);
  rc->bit(&ctx->sign, v < 0);  // "Sign"
  if (e >= 1) {                // "Mantissa"
    const int b1 = (m >> (e - 1)) & 1;
    rc->bit(&ctx->mant[e][0], b1);
    if (e >= 2) {
      rc->bit(&ctx->mant[e][1 + b1], (m >> (e - 2)) & 1);
      rc->direct(m, e - 2);
    }
  }
}

}  // namespace pdeanim
