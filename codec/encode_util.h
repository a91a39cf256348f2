// pdeanim codec (internal) — the pieces of the encoder that the paper's mode
// (codec/paper/) builds on: curve preparation, quantization of u and of coefficients,
// the header, and a deterministic parallel loop.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include "codec/curves.h"
#include "codec/encode.h"
#include "codec/pdeanim_codec.h"

namespace pdeanim {

// What every encoder does first: the animation checked (BadInput), out and stats reset,
// the first frame's bounds (stats->bbox_diagonal).
Status startEncode(const Animation& anim, Encoded* out, EncodeStats* stats, Bounds* first);

// The counts in stats (curves, segments, terms) of an encoded result.
void countResult(const Encoded& out, EncodeStats* stats);

// body(i) for i < count on up to `threads` threads (results must not depend on the order).
template <class F>
void parallelFor(uint32_t count, uint32_t threads, F&& body) {
  threads = std::max<uint32_t>(1, std::min(threads, count));
  if (threads == 1) {
    for (uint32_t i = 0; i < count; ++i) body(i);
    return;
  }
  std::atomic<uint32_t> next{0};
  std::vector<std::thread> pool;
  for (uint32_t k = 0; k < threads; ++k)
    pool.emplace_back([&] {
      for (uint32_t i = next++; i < count; i = next++) body(i);
    });
  for (std::thread& t : pool) t.join();
}

// q = round(c / 2^e); false if |q| would reach 2e9 (the coefficient needs a coarser step).
bool quantize(double c, int e, int32_t* q);

// u in [0,1] to u_bits-bit integers (clamped), as the Evaluator dequantizes them.
void quantizeU(const std::vector<double>& u, uint32_t u_bits, std::vector<uint32_t>* uq);

// The header fields every encoder fills the same way (counts, fps, bbox, errors, param).
Status finishHeader(const Animation& anim, const Bounds& bounds, double bound_abs, double fit_error, Encoded* out);

// The curves to encode: `given` (checked: covers every vertex once, no empty curve), or
// extracted with target length curve_length (0: default_length).
Status prepareCurves(const Animation& anim, const std::vector<Chain>& given, uint32_t curve_length,
                     uint32_t default_length, std::vector<Chain>* chains);

}  // namespace pdeanim
