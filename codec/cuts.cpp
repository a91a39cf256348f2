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

CutDetector::CutDetector(uint32_t vertex_count, double reference_length, const CutOptions& options)
    : nv_(vertex_count), reference_length_(reference_length), options_(options) {
  accel_.push_back(0.0);  // accel[0], score[0]: no interval before the first frame
  score_.push_back(0.0);
}

// Frame f = frames_ - 1 has just arrived: frames f-3 .. f are held, so interval g = f - 2
// gets its second difference (frames g-1, g, g+1) and its jump score (g-1 .. g+2).
void CutDetector::step(bool last) {
  const uint32_t g = last ? frames_ - 2 : frames_ - 3;  // the interval whose values are complete
  const size_t per = 3ull * nv_;
  auto frame = [&](uint32_t f) { return ring_.data() + (f % 4) * per; };
  auto second = [&](uint32_t f, uint32_t v, int a) {
    return static_cast<double>(frame(f + 1)[3 * v + a]) - 2.0 * frame(f)[3 * v + a] + frame(f - 1)[3 * v + a];
  };
  tmp_.resize(nv_);
  jmp_.resize(nv_);
  const bool has_next = !last;  // g + 2 < frames
  for (uint32_t v = 0; v < nv_; ++v) {
    double a2 = 0.0, b2 = 0.0, ab = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double x = second(g, v, a), y = has_next ? second(g + 1, v, a) : 0.0;
      a2 += x * x;
      b2 += y * y;
      ab += x * y;
    }
    tmp_[v] = std::sqrt(a2);
    // -a.b / max(|a|, |b|): J for a jump J; at most the smaller second difference next
    // to one (|a| |b| / max(|a|, |b|) = min(|a|, |b|)), 0 for differences of one sign.
    const double big = std::sqrt(std::max(a2, b2));
    jmp_[v] = big > 0 ? std::max(0.0, -ab) / big : 0.0;
  }
  accel_.push_back(quantile(&tmp_, kVertexQuantile));
  score_.push_back(has_next ? quantile(&jmp_, kVertexQuantile) : 0.0);
}

void CutDetector::addFrame(const float* positions) {
  const size_t per = 3ull * nv_;
  if (ring_.empty()) ring_.resize(4 * per);
  std::copy_n(positions, per, ring_.data() + (frames_ % 4) * per);
  ++frames_;
  if (frames_ >= 4) step(false);
}

std::vector<CutInfo> CutDetector::finish() {
  std::vector<CutInfo> cuts;
  const uint32_t frames = frames_;
  if (frames < 4 || nv_ == 0) return cuts;
  step(true);  // the last interval with a second difference (frames - 2): no jump score
  const double floor = options_.min_jump * reference_length_;
  std::vector<double> local;
  for (uint32_t f = 1; f + 2 < frames; ++f) {
    if (!(score_[f] > floor)) continue;
    // The local level: second differences around the interval, without the two it makes.
    local.clear();
    const uint32_t lo = f > kCutWindow ? f - kCutWindow : 1;
    const uint32_t hi = std::min(frames - 2, f + 1 + kCutWindow);
    for (uint32_t g = lo; g <= hi; ++g)
      if (g != f && g != f + 1) local.push_back(accel_[g]);
    const double level = quantile(&local, 0.5);
    if (score_[f] > options_.ratio * level) cuts.push_back(CutInfo{f, score_[f], level});
  }
  return cuts;
}

std::vector<CutInfo> detectCuts(const Animation& anim, double reference_length, const CutOptions& options) {
  CutDetector d(anim.vertex_count, reference_length, options);
  for (uint32_t f = 0; f < anim.frame_count; ++f) d.addFrame(anim.frame(f));
  return d.finish();
}

}  // namespace pdeanim
