#include "codec/cuts.h"

#include <algorithm>
#include <cmath>

namespace pdeanim {
namespace {

constexpr uint32_t kCutWindow = 8;     // neighbouring intervals on each side for the local level
constexpr double kVertexQuantile = 0.9;

double quantile(std::vector<double>* v, double q) {
  if (v->empty()) return 0.0;
  const size_t k = std::min(v->size() - 1, static_cast<size_t>(q * static_cast<double>(v->size() - 1) + 0.5));
  std::nth_element(v->begin(), v->begin() + static_cast<std::ptrdiff_t>(k), v->end());
  return (*v)[k];
}

}  // namespace

std::vector<CutInfo> detectCuts(const Animation& anim, double reference_length, const CutOptions& options) {
  std::vector<CutInfo> cuts;
  const uint32_t frames = anim.frame_count, nv = anim.vertex_count;
  if (frames < 4 || nv == 0) return cuts;
  // accel[f] (1 <= f <= frames-2): the 90th percentile over vertices of |x_{f+1} - 2 x_f + x_{f-1}|.
  // score[f] (1 <= f <= frames-3): the interval (f, f+1)'s jump score.
  std::vector<double> accel(frames, 0.0), score(frames, 0.0), tmp(nv), jmp(nv);
  auto second = [&](uint32_t f, uint32_t v, int a) {
    return static_cast<double>(anim.frame(f + 1)[3 * v + a]) - 2.0 * anim.frame(f)[3 * v + a] + anim.frame(f - 1)[3 * v + a];
  };
  for (uint32_t f = 1; f + 1 < frames; ++f) {
    for (uint32_t v = 0; v < nv; ++v) {
      double a2 = 0.0, b2 = 0.0, ab = 0.0;
      for (int a = 0; a < 3; ++a) {
        const double x = second(f, v, a), y = f + 2 < frames ? second(f + 1, v, a) : 0.0;
        a2 += x * x;
        b2 += y * y;
        ab += x * y;
      }
      tmp[v] = std::sqrt(a2);
      // -a.b / max(|a|, |b|): J for a jump J; at most the smaller second difference next
      // to one (|a| |b| / max(|a|, |b|) = min(|a|, |b|)), 0 for differences of one sign.
      const double big = std::sqrt(std::max(a2, b2));
      jmp[v] = big > 0 ? std::max(0.0, -ab) / big : 0.0;
    }
    accel[f] = quantile(&tmp, kVertexQuantile);
    if (f + 2 < frames) score[f] = quantile(&jmp, kVertexQuantile);
  }
  const double floor = options.min_jump * reference_length;
  std::vector<double> local;
  for (uint32_t f = 1; f + 2 < frames; ++f) {
    if (!(score[f] > floor)) continue;
    // The local level: second differences around the interval, without the two it makes.
    local.clear();
    const uint32_t lo = f > kCutWindow ? f - kCutWindow : 1;
    const uint32_t hi = std::min(frames - 2, f + 1 + kCutWindow);
    for (uint32_t g = lo; g <= hi; ++g)
      if (g != f && g != f + 1) local.push_back(accel[g]);
    const double level = quantile(&local, 0.5);
    if (score[f] > options.ratio * level) cuts.push_back(CutInfo{f, score[f], level});
  }
  return cuts;
}

}  // namespace pdeanim
