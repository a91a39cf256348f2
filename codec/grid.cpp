#include "codec/grid.h"

#include <cmath>

namespace pdeanim {

double detectSourceGrid(const Animation& a) {
  const size_t n = a.positions.size();
  if (n == 0) return 0.0;
  for (int k = 0; k >= -24; --k) {
    const double g = std::ldexp(1.0, k);
    bool all = true;
    for (size_t i = 0; i < n && all; ++i) {
      const double q = a.positions[i] / g;
      all = q == std::nearbyint(q) && std::fabs(q) <= kGridMaxQ;
    }
    if (all) return g;
  }
  return 0.0;
}

double gridStepForBound(double bound, double source_grid) {
  const double allowed = std::ldexp(1.0, static_cast<int>(std::floor(std::log2(bound * 2.0 / std::sqrt(3.0)))));
  if (source_grid > 0 && source_grid >= allowed) return source_grid;  // lossless on the source's own grid
  return allowed;
}

Status makeGridSegment(const Animation& a, uint32_t f0, uint32_t f1, double t0, double t1, double step, Segment* out) {
  if (!(step >= kGridMinStep && step <= kGridMaxStep) || f1 < f0 || f1 >= a.frame_count)
    return Status(ErrorCode::InvalidArgument, "makeGridSegment: bad step or frame range");
  *out = Segment();
  out->grid = true;
  out->t0 = t0;
  out->t1 = t1;
  out->frame_begin = f0;
  out->frame_end = f1;
  out->grid_step = static_cast<float>(step);
  const double s = out->grid_step;
  const size_t per = 3 * static_cast<size_t>(a.vertex_count);
  out->grid_q.resize(per * (f1 - f0 + 1));
  for (uint32_t f = f0; f <= f1; ++f) {
    const float* p = a.frame(f);
    for (size_t i = 0; i < per; ++i) {
      const double q = std::nearbyint(p[i] / s);
      if (!(std::fabs(q) <= kGridMaxQ))
        return Status(ErrorCode::InvalidArgument, "makeGridSegment: a coordinate is too large for the grid");
      out->grid_q[(f - f0) * per + i] = static_cast<int32_t>(q);
    }
  }
  return Status();
}

}  // namespace pdeanim
