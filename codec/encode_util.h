// pdeanim codec (internal) — the pieces of the encoder that the paper's mode
// (codec/paper/) builds on: curve preparation, quantization of u and of coefficients,
// the header, and a deterministic parallel loop.
#pragma once

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstring>
#include <cstdint>
#include <thread>
#include <vector>

#include "codec/curves.h"
#include "codec/encode.h"
#include "codec/animation.h"

namespace pdeanim {

// What every encoder does first: the animation checked (BadInput, also for a coordinate
// beyond 2^56, which the format could not store with room for the fitted values), out and
// stats reset, the first frame's bounds (stats->bbox_diagonal).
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

// 2^e as a double for -1022 <= e <= 1023 (built from its bits). x * pow2(e) equals
// std::ldexp(x, e) bit for bit there: both are the correctly rounded x 2^e.
inline double pow2(int e) {
  assert(e >= -1022 && e <= 1023);
  const uint64_t bits = static_cast<uint64_t>(e + 1023) << 52;
  double v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

// x 2^e, bit for bit std::ldexp(x, e): by pow2 where it is exact, else ldexp (faster).
inline double timesPow2(double x, int e) { return e > -1000 && e < 1000 ? x * pow2(e) : std::ldexp(x, e); }

// q = round(c / 2^e); false if |q| would reach 2e9 (the coefficient needs a coarser step).
bool quantize(double c, int e, int32_t* q);

// u in [0,1] to u_bits-bit integers (clamped), as the Evaluator dequantizes them.
void quantizeU(const std::vector<double>& u, uint32_t u_bits, std::vector<uint32_t>* uq);

// The time segments of an animation of frame_count frames: [f, f + segment_frames] from
// frame 0 on (the last may be shorter; neighbours share their end frame), or [0, 0] for a
// single frame. Every encoder places its segments so.
std::vector<std::pair<uint32_t, uint32_t>> segmentSpans(uint32_t frame_count, uint32_t segment_frames);

// Header "Param": 0 if every curve is Chord, 1 if every one is PerAxis, 2 if mixed.
uint8_t headerParam(const std::vector<Curve>& curves);

// The header fields every encoder fills the same way (counts, fps, bbox, errors, param).
Status finishHeader(const Animation& anim, const Bounds& bounds, double bound_abs, double fit_error, Encoded* out);

// The curves to encode: `given` (checked: covers every vertex once, no empty curve), or
// extracted with target length curve_length (0: default_length).
Status prepareCurves(const Animation& anim, const std::vector<Chain>& given, uint32_t curve_length,
                     uint32_t default_length, std::vector<Chain>* chains);

// Value-only (Catmull-Rom) chains (format 2.2, spec 12.6): the trajectory of one space
// coefficient over a segment's frames from its knot values, as the decoder resolves it.
// k: the K + 1 knots in tau (k[0] = 0, k[K] = 1, as the file stores them); tau: each
// frame's tau. free_start (ValueStart): x holds V_0..V_K; otherwise (ValueCont) x holds
// V_1..V_K and the start is the fixed value sv and s-slope se.
struct ValueTable {
  struct Frame {
    int p;                     // the frame's piece [k[p-1], k[p]], 1 <= p <= K
    double h00, h10, h01, h11; // cubic Hermite weights at its local s
  };
  std::vector<double> k;       // knots in tau
  bool free_start = true;
  std::vector<Frame> frames;
  std::vector<double> ratio;   // per piece p >= 2: (k[p] - k[p-1]) / (k[p-1] - k[p-2]) (the start slope's scale)
  int K() const { return static_cast<int>(k.size()) - 1; }
  int freeCount() const { return K() + (free_start ? 1 : 0); }
};
void makeValueTable(const std::vector<double>& k, bool free_start, const std::vector<double>& tau, ValueTable* table);

// The trajectory, for evaluating frames one at a time: the knot values V and the slopes E
// (K + 1 each, E[0] unused) and the first piece's start slope e0 from the values x (and
// the fixed start sv, se), then the trajectory at frame j.
void valueKnotSlopes(const ValueTable& table, const double* x, double sv, double se, double* V, double* E, double* e0);
inline double valueAt(const ValueTable& table, size_t j, const double* V, const double* E, double e0) {
  const ValueTable::Frame& f = table.frames[j];
  const int p = f.p;
  const double es = p == 1 ? e0 : E[p - 1] * table.ratio[p];
  return V[p - 1] * f.h00 + es * f.h10 + V[p] * f.h01 + E[p] * f.h11;
}

// One frame's row of the least-squares design: the trajectory is linear in x, sv and se,
// and a frame of piece p depends on V_{p-2}..V_{p+1} only. col/w: the nonzero weights of
// the free values (at most 4, ascending columns); sv/se: the fixed start's weights.
// Each weight is the trajectory of a unit vector at that frame, computed with the same
// double expressions, so a row equals the reference design (the trajectories of the
// unit vectors) bit for bit.
struct ValueRow {
  int count = 0;
  int col[4] = {};
  double w[4] = {};
  double sv = 0.0, se = 0.0;
};
void valueDesign(const ValueTable& table, std::vector<ValueRow>* rows);

}  // namespace pdeanim
