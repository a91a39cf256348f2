#include "codec/parameterization.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace pdeanim {

namespace {

// Uniform spacing i/(N-1): the fallback for chains without length (all points equal).
std::vector<double> uniformParam(size_t count) {
  std::vector<double> u(count, 0.0);
  if (count < 2) return u;
  for (size_t i = 0; i < count; ++i) u[i] = static_cast<double>(i) / static_cast<double>(count - 1);
  return u;
}

}  // namespace

std::vector<double> chordParam(const Chain& chain, const float* frame) {
  const size_t count = chain.size();
  std::vector<double> u(count, 0.0);
  if (count < 2) return u;
  double total = 0.0;
  for (size_t i = 1; i < count; ++i) {
    const float* a = frame + 3 * static_cast<size_t>(chain[i - 1]);
    const float* b = frame + 3 * static_cast<size_t>(chain[i]);
    double s = 0.0;
    for (int c = 0; c < 3; ++c) {
      const double d = static_cast<double>(b[c]) - a[c];
      s += d * d;
    }
    total += std::sqrt(s);
    u[i] = total;  // cumulative length, normalized below
  }
  if (!(total > 0.0) || !std::isfinite(total)) return uniformParam(count);
  for (size_t i = 1; i + 1 < count; ++i) u[i] /= total;
  u[count - 1] = 1.0;  // exact, independent of rounding in the sum
  return u;
}

std::vector<double> paperParam(const Chain& chain, const Animation& anim, const std::vector<uint32_t>& frames) {
  const size_t count = chain.size();
  std::vector<double> u(3 * count, 0.0);
  if (count == 0) return u;
  // An empty frame list means "the first frame": documented fallback, never a crash.
  std::vector<uint32_t> used = frames;
  if (used.empty()) used.push_back(0);
  size_t used_count = 0;
  for (uint32_t f : used) {
    assert(f < anim.frame_count);
    if (f >= anim.frame_count) continue;
    ++used_count;
    const float* p = anim.frame(f);
    std::vector<double> chord;  // computed lazily: only for axes that are flat on this frame
    for (int axis = 0; axis < 3; ++axis) {
      double lo = p[3 * static_cast<size_t>(chain[0]) + axis], hi = lo;
      for (size_t i = 1; i < count; ++i) {
        const double w = p[3 * static_cast<size_t>(chain[i]) + axis];
        lo = std::min(lo, w);
        hi = std::max(hi, w);
      }
      double* ua = u.data() + axis * count;
      if (hi > lo) {
        const double inv = 1.0 / (hi - lo);
        for (size_t i = 0; i < count; ++i)
          ua[i] += std::clamp((p[3 * static_cast<size_t>(chain[i]) + axis] - lo) * inv, 0.0, 1.0);
      } else {
        // Eq. 9 divides by zero here; chord u keeps the points ordered along the curve.
        if (chord.empty()) chord = chordParam(chain, p);
        for (size_t i = 0; i < count; ++i) ua[i] += chord[i];
      }
    }
  }
  if (used_count == 0) return u;
  const double inv = 1.0 / static_cast<double>(used_count);  // Eq. 10: the average over keyframes
  for (double& v : u) v *= inv;
  return u;
}

}  // namespace pdeanim
