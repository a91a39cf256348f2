// The error measures of a decoder against the source (codec/encode.h, ErrorStats).
#include <algorithm>
#include <cmath>

#include "codec/encode.h"
#include "runtime/evaluate.h"

namespace pdeanim {

void ErrorAccumulator::addFrame(const float* src, const float* dec, uint32_t vertex_count) {
  double mean_src[3] = {0, 0, 0};
  for (uint32_t v = 0; v < vertex_count; ++v)
    for (int a = 0; a < 3; ++a) mean_src[a] += src[3 * v + a];
  for (double& m : mean_src) m /= vertex_count;
  double fmax = 0, fsum = 0;
  for (uint32_t v = 0; v < vertex_count; ++v) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const double d = static_cast<double>(dec[3 * v + a]) - src[3 * v + a];
      const double m = src[3 * v + a] - mean_src[a];
      d2 += d * d;
      dev2_ += m * m;
    }
    const double d = std::sqrt(d2);
    fmax = std::max(fmax, d);
    fsum += d;
    sum2_ += d2;
  }
  sum_ += fsum;
  count_ += vertex_count;
  stats_.frame_max.push_back(fmax);
  stats_.frame_mean.push_back(fsum / vertex_count);
  stats_.max = std::max(stats_.max, fmax);
}

ErrorStats ErrorAccumulator::finish() const {
  ErrorStats s = stats_;
  s.mean = count_ > 0 ? sum_ / count_ : 0.0;
  s.rms = count_ > 0 ? std::sqrt(sum2_ / count_) : 0.0;
  s.karni_gotsman = dev2_ > 0 ? 100.0 * std::sqrt(sum2_) / std::sqrt(dev2_) : 0.0;
  return s;
}

Status measureError(const Evaluator& evaluator, const Animation& anim, ErrorStats* stats, double t_offset) {
  if (evaluator.vertexCount() != anim.vertex_count)
    return Status(ErrorCode::InvalidArgument, "vertex count of the decoded file and the source differ");
  std::vector<float> pos(static_cast<size_t>(anim.vertex_count) * 3);
  ErrorAccumulator acc;
  for (uint32_t f = 0; f < anim.frame_count; ++f) {
    PDEANIM_RETURN_IF_ERROR(evaluator.evaluate(t_offset + f / anim.fps, pos.data()));
    acc.addFrame(anim.frame(f), pos.data(), anim.vertex_count);
  }
  *stats = acc.finish();
  return Status();
}

}  // namespace pdeanim
