// Shared fixtures of the encoder tests (test_encode, test_encode_value, test_cuts, test_plan) and of
// the runtime tests that need encoder output: a small procedural bar, one encoded, and the largest
// error of a decoded file against its source, computed from scratch with the runtime Evaluator.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "codec/encode_file.h"
#include "runtime/evaluate.h"
#include "format/pdeanim_format.h"
#include "tools/sim/procedural.h"

namespace pdeanim {
namespace testing_fixtures {

// A 21 x 8 tube (178 vertices with caps) in the given motion.
inline Animation smallBar(sim::Motion motion, uint32_t frames = 40, double noise = 0.0, double fps = 60.0) {
  sim::BarOptions o;
  o.motion = motion;
  o.rings = 21;
  o.sides = 8;
  o.frames = frames;
  o.noise = noise;
  o.fps = fps;
  return sim::makeBar(o);
}

// A rings x 8 tube of `frames` frames in the given motion (noise 2e-3 for Motion::Noise)
// through encodeFile with `parts` and segments of segment_frames, read back.
// The file encodedBar reads back.
inline std::vector<uint8_t> encodedBarBytes(sim::Motion motion, int parts, double max_error, uint32_t rings,
                                           uint32_t frames, uint32_t segment_frames) {
  sim::BarOptions b;
  b.rings = rings;
  b.sides = 8;
  b.frames = frames;
  b.motion = motion;
  b.noise = motion == sim::Motion::Noise ? 2e-3 : 0.0;
  const Animation anim = sim::makeBar(b);
  EncodeOptions o;
  o.max_error = max_error;
  o.max_segment_frames = segment_frames;
  o.parts = parts;
  EncodeResult r;
  EXPECT_TRUE(encodeFile(anim, o, "{}", &r).ok());
  return r.bytes;
}

inline Encoded encodedBar(sim::Motion motion, int parts, double max_error, uint32_t rings, uint32_t frames,
                          uint32_t segment_frames) {
  const std::vector<uint8_t> bytes = encodedBarBytes(motion, parts, max_error, rings, frames, segment_frames);
  Encoded e;
  EXPECT_TRUE(readEncoded(bytes.data(), bytes.size(), &e).ok());
  return e;
}

// Largest Euclidean vertex error of source frame f (evaluated at t = f / fps).
inline double frameError(const Evaluator& ev, const Animation& anim, uint32_t f) {
  std::vector<float> pos(3 * static_cast<size_t>(anim.vertex_count));
  EXPECT_TRUE(ev.evaluate(f / anim.fps, pos.data()).ok());
  const float* src = anim.frame(f);
  double worst = 0;
  for (uint32_t v = 0; v < anim.vertex_count; ++v) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) d2 += std::pow(double(pos[3 * v + a]) - src[3 * v + a], 2);
    worst = std::max(worst, std::sqrt(d2));
  }
  return worst;
}

// The largest over every source frame.
inline double maxError(const Encoded& enc, const Animation& anim) {
  Evaluator ev;
  EXPECT_TRUE(ev.init(enc).ok());
  double worst = 0;
  for (uint32_t f = 0; f < anim.frame_count; ++f) worst = std::max(worst, frameError(ev, anim, f));
  return worst;
}

// The same for a file's bytes (read with the format's reader first).
inline double decodedMaxError(const std::vector<uint8_t>& bytes, const Animation& anim) {
  Encoded enc;
  EXPECT_TRUE(readEncoded(bytes.data(), bytes.size(), &enc).ok());
  return maxError(enc, anim);
}

}  // namespace testing_fixtures
}  // namespace pdeanim
