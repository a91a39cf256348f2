// pdeanim tools — procedural animations: `pdeanim simulate --motion` (the XPBD scenes of
// tools/sim/scenes.h are the default input of `pdeanim demo`)
// and the synthetic inputs of the tests (the project stands alone without shared data).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "codec/animation.h"

namespace pdeanim::sim {

constexpr double kPi = 3.14159265358979323846;

// 0 below 0, 1 above 1, 3x^2 - 2x^3 between: the ease-in/out of driven motions.
inline double smoothstep(double x) {
  x = x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
  return x * x * (3.0 - 2.0 * x);
}

enum class Motion : uint8_t {
  Rigid = 0,    // rotation + translation of the whole mesh
  Bend = 1,     // the bar bends up and down like a cantilever beam's first mode
  Twist = 2,    // one end twists 360 degrees about the bar axis (like bar_twist)
  Noise = 3,    // a smooth motion plus per-vertex random jitter
  Wave = 4,     // a travelling wave along the bar (beam-like dynamics)
};

struct BarOptions {
  uint32_t rings = 41;        // cross sections along the bar (x)
  uint32_t sides = 12;        // vertices per cross section (a closed tube)
  double length = 10.0, radius = 0.75;
  uint32_t frames = 60;
  double fps = 60.0;
  Motion motion = Motion::Twist;
  double noise = 0.0;         // jitter amplitude for Motion::Noise (scene units)
  uint32_t seed = 1;
  bool caps = true;           // close the tube ends with a centre vertex
};

// A closed tube (with caps: a closed surface) deforming with the given motion.
Animation makeBar(const BarOptions& options);

// makeBar's frames one at a time, in order (for inputs too large to hold: the scale
// benchmark's), the same values.
class BarFrames {
 public:
  explicit BarFrames(const BarOptions& options);
  uint32_t vertexCount() const { return vertex_count_; }
  uint32_t frameCount() const { return frame_count_; }
  const std::vector<uint32_t>& triangles() const { return triangles_; }
  void next(float* out);  // the next frame: vertexCount() * 3 floats

 private:
  BarOptions o_;
  uint32_t vertex_count_ = 0, frame_count_ = 0, next_ = 0;
  std::vector<double> rest_;
  std::vector<uint32_t> triangles_;
  std::mt19937 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
};

// Parses a motion name: rigid, bend, twist, noise, wave.
bool parseMotion(const std::string& name, Motion* motion);

}  // namespace pdeanim::sim
