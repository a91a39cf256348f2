// pdeanim codec — the motion-frame part of the closed-form model (spec "Motion frames"),
// written once: the encoder computes the residual its curves carry with exactly these
// transforms, and the runtime Evaluator applies them.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "format/encoded.h"

namespace pdeanim {

// One part's transform at one time: x = M l + o, M row-major, in float as the runtime
// applies it (o = c + T - M c, computed in double, then rounded).
struct PartTransform {
  float m[9];
  float o[3];
};

// R = exp([v]x) (Rodrigues), row-major, in double.
void rotationFromVector(const double v[3], double r[9]);

// The knot coordinate s = (t - t_start) * fps / knot_step of time t, clamped to [0, knot_count - 1]
// and snapped to the nearest integer when within 1e-9 of it (so a source frame time
// always lands exactly on its knot).
double motionKnotCoordinate(const Motion& motion, double t_start, double fps, double t);

// The transforms of every part at time t (Catmull-Rom interpolation of the rotation
// vectors and translations between knots). out gets part_count entries.
void motionAt(const Motion& motion, double t_start, double fps, double t, std::vector<PartTransform>* out);
// Motion knot values held for random access in fewer bytes (the runtime's copy): per
// part, axis and block of kBlockKnots knots, the block's smallest value and each value's
// offset from it in the fewest bits that hold the block's range (at most 26: |v| <=
// kMotionMaxQ), bit-packed. at() gives back exactly the stored integers.
//
// A slice holds only knots [first, first + count) (a runtime holding the knots of the
// segment it plays): at() must then be asked only for those (covers() says which).
class PackedKnots {
 public:
  // Block length: shorter blocks pay more headers, longer ones wider values
  // (spec/rationale.md, "Runtime constants").
  static constexpr uint32_t kBlockKnots = 64;
  // values: [part][knot][axis], as Motion::rot and Motion::trans (|v| <= kMotionMaxQ),
  // fewer than kMaxValues of them.
  static constexpr size_t kMaxValues = size_t(1) << 25;  // keeps byte offsets below 2^27
  void pack(const std::vector<int32_t>& values, uint32_t part_count, uint32_t knot_count);
  // Only knots [first, first + count) of the same values (first + count <= knot_count).
  void pack(const std::vector<int32_t>& values, uint32_t part_count, uint32_t knot_count, uint32_t first,
            uint32_t count);
  // Knots [lo, hi] are held.
  bool covers(uint32_t lo, uint32_t hi) const { return lo >= first_ && hi >= lo && hi - first_ < count_; }
  int32_t at(uint32_t part, uint32_t knot, int axis) const {
    knot -= first_;
    const Block& b = blocks_[(static_cast<size_t>(part) * 3 + static_cast<size_t>(axis)) * blocks_per_channel_ +
                             knot / kBlockKnots];
    const uint32_t w = b.at & 31u;
    const uint32_t bit = (knot % kBlockKnots) * w;
    const uint8_t* p = bytes_.data() + (b.at >> 5) + (bit >> 3);  // 8 bytes readable (padding)
    uint64_t x;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    std::memcpy(&x, p, sizeof x);  // one load (the bytes are little-endian)
#else
    x = 0;
    for (int k = 7; k >= 0; --k) x = x << 8 | p[k];
#endif
    const uint32_t off = static_cast<uint32_t>((x >> (bit & 7u)) & ((uint64_t(1) << w) - 1));
    return static_cast<int32_t>(static_cast<uint32_t>(b.min) + off);  // the stored value (no overflow in uint32)
  }
  bool empty() const { return blocks_.empty(); }
  uint32_t firstKnot() const { return first_; }
  uint32_t knotCount() const { return count_; }
  size_t bytes() const { return blocks_.size() * sizeof(Block) + bytes_.size(); }

 private:
  struct Block {
    int32_t min;
    uint32_t at;  // byte offset << 5 | bits per value (0..26)
  };
  std::vector<Block> blocks_;
  std::vector<uint8_t> bytes_;
  uint32_t blocks_per_channel_ = 0;
  uint32_t first_ = 0, count_ = 0;  // the knots held
};

// The same with the knot values held apart (motion's own rot and trans are not read).
void motionAt(const Motion& motion, const PackedKnots& rot, const PackedKnots& trans, double t_start, double fps,
              double t, std::vector<PartTransform>* out);

// positions (vertex_count * 3 floats) hold the curves' local positions l; replaces them
// by x = M l + o of each vertex's part.
void applyMotion(const Motion& motion, const std::vector<PartTransform>& transforms, float* positions);

}  // namespace pdeanim
