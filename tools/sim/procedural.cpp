#include "tools/sim/procedural.h"

#include <cmath>
#include <random>

namespace pdeanim::sim {

bool parseMotion(const std::string& name, Motion* motion) {
  if (name == "rigid") *motion = Motion::Rigid;
  else if (name == "bend") *motion = Motion::Bend;
  else if (name == "twist") *motion = Motion::Twist;
  else if (name == "noise") *motion = Motion::Noise;
  else if (name == "wave") *motion = Motion::Wave;
  else return false;
  return true;
}

BarFrames::BarFrames(const BarOptions& o) : o_(o), rng_(o.seed) {
  const uint32_t rings = std::max<uint32_t>(o.rings, 2), sides = std::max<uint32_t>(o.sides, 3);
  const uint32_t tube = rings * sides;
  vertex_count_ = tube + (o.caps ? 2 : 0);
  frame_count_ = std::max<uint32_t>(o.frames, 1);
  // Rest pose: ring r at x = r/(rings-1)*length, around the x axis.
  rest_.assign(3 * static_cast<size_t>(vertex_count_), 0.0);
  for (uint32_t r = 0; r < rings; ++r)
    for (uint32_t s = 0; s < sides; ++s) {
      const double phi = 2.0 * kPi * s / sides;
      const size_t v = static_cast<size_t>(r) * sides + s;
      rest_[3 * v] = o.length * r / (rings - 1);
      rest_[3 * v + 1] = o.radius * std::cos(phi);
      rest_[3 * v + 2] = o.radius * std::sin(phi);
    }
  if (o.caps) {
    rest_[3 * tube] = 0.0;
    rest_[3 * tube + 1] = rest_[3 * tube + 2] = 0.0;
    rest_[3 * (tube + 1)] = o.length;
    rest_[3 * (tube + 1) + 1] = rest_[3 * (tube + 1) + 2] = 0.0;
  }
  for (uint32_t r = 0; r + 1 < rings; ++r)
    for (uint32_t s = 0; s < sides; ++s) {
      const uint32_t a = r * sides + s, b = r * sides + (s + 1) % sides;
      const uint32_t c = a + sides, d = b + sides;
      triangles_.insert(triangles_.end(), {a, b, d, a, d, c});
    }
  if (o.caps)
    for (uint32_t s = 0; s < sides; ++s) {
      const uint32_t s1 = (s + 1) % sides;
      triangles_.insert(triangles_.end(), {tube, s1, s});
      const uint32_t base = (rings - 1) * sides;
      triangles_.insert(triangles_.end(), {tube + 1, base + s, base + s1});
    }
}

void BarFrames::next(float* out) {
  const BarOptions& o = o_;
  const uint32_t f = next_++;
  const double t = f / o.fps;                       // seconds
  const double s = frame_count_ > 1 ? static_cast<double>(f) / (frame_count_ - 1) : 0.0;
  for (uint32_t v = 0; v < vertex_count_; ++v) {
    double x = rest_[3 * v], y = rest_[3 * v + 1], z = rest_[3 * v + 2];
    const double xi = x / o.length;  // 0..1 along the bar
    switch (o.motion) {
      case Motion::Rigid: {
        const double ang = 1.2 * s;
        const double cx = x * std::cos(ang) - y * std::sin(ang), cy = x * std::sin(ang) + y * std::cos(ang);
        x = cx + 2.0 * s;
        y = cy + 0.5 * std::sin(2.0 * kPi * s);
        z += -1.0 * s;
        break;
      }
      case Motion::Bend: {
        // Cantilever first-mode-like shape, oscillating and decaying.
        const double amp = 1.5 * std::exp(-1.0 * t) * std::cos(2.0 * kPi * 1.1 * t);
        const double shape = xi * xi * (3.0 - xi) / 2.0;
        y += amp * shape;
        x -= 0.5 * amp * amp * xi * xi / o.length;  // keep the length roughly
        break;
      }
      case Motion::Twist: {
        const double ang = 2.0 * kPi * smoothstep(s) * xi;
        const double cy = y * std::cos(ang) - z * std::sin(ang), cz = y * std::sin(ang) + z * std::cos(ang);
        y = cy - 0.8 * std::sin(kPi * xi) * smoothstep(2.0 * s);
        z = cz;
        x *= 1.0 + 0.25 * smoothstep(s);
        break;
      }
      case Motion::Noise: {
        y += 0.8 * std::sin(kPi * xi) * std::sin(2.0 * kPi * s);
        x += o.noise * gauss_(rng_);
        y += o.noise * gauss_(rng_);
        z += o.noise * gauss_(rng_);
        break;
      }
      case Motion::Wave: {
        const double k = 2.0 * kPi / 6.0, w = 2.0 * kPi * 0.8;
        y += 0.6 * std::sin(k * x - w * t) * xi;
        z += 0.3 * std::cos(k * x - w * t) * xi;
        break;
      }
    }
    out[3 * v] = static_cast<float>(x);
    out[3 * v + 1] = static_cast<float>(y);
    out[3 * v + 2] = static_cast<float>(z);
  }
}

Animation makeBar(const BarOptions& o) {
  BarFrames frames(o);
  Animation anim;
  anim.vertex_count = frames.vertexCount();
  anim.frame_count = frames.frameCount();
  anim.fps = o.fps;
  anim.triangles = frames.triangles();
  anim.positions.resize(static_cast<size_t>(anim.frame_count) * anim.vertex_count * 3);
  for (uint32_t f = 0; f < anim.frame_count; ++f) frames.next(anim.frame(f));
  return anim;
}

}  // namespace pdeanim::sim
