#include "runtime/motion.h"

#include <cmath>

namespace pdeanim {

void rotationFromVector(const double v[3], double r[9]) {
  const double t2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
  const double t = std::sqrt(t2);
  // a = sin t / t, b = (1 - cos t) / t^2; their series below t = 1e-4 (error < 1e-17).
  double a, b;
  if (t < 1e-4) {
    a = 1.0 - t2 / 6.0;
    b = 0.5 - t2 / 24.0;
  } else {
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / t2;
  }
  const double x = v[0], y = v[1], z = v[2];
  // R = I + a K + b K^2, K = [v]x.
  r[0] = 1.0 - b * (y * y + z * z);
  r[1] = -a * z + b * x * y;
  r[2] = a * y + b * x * z;
  r[3] = a * z + b * x * y;
  r[4] = 1.0 - b * (x * x + z * z);
  r[5] = -a * x + b * y * z;
  r[6] = -a * y + b * x * z;
  r[7] = a * x + b * y * z;
  r[8] = 1.0 - b * (x * x + y * y);
}

double motionKnotCoordinate(const Motion& m, double t_start, double fps, double t) {
  if (m.knot_count <= 1 || !std::isfinite(t)) return 0.0;
  double s = (t - t_start) * fps / m.knot_step;
  const double last = static_cast<double>(m.knot_count - 1);
  if (!(s > 0.0)) return 0.0;
  if (s > last) return last;
  const double r = std::nearbyint(s);
  if (std::fabs(s - r) < 1e-9) s = r;
  return s;
}

namespace {

// The knot values of Motion::rot or Motion::trans, as stored.
struct PlainKnots {
  const Motion& m;
  const std::vector<int32_t>& q;
  int32_t at(uint32_t p, uint32_t k, int a) const { return q[m.at(p, k) + a]; }
};

// Channel value at knot k (axis a): rotation vector (rot) or translation (trans).
template <typename Q>
inline double knotValue(const Q& q, const Motion&, uint32_t p, uint32_t k, int a, double step) {
  return q.at(p, k, a) * step;
}

// Catmull-Rom value of one channel at knot interval k, local u in [0, 1).
template <typename Q>
double interpolate(const Q& q, const Motion& m, uint32_t p, uint32_t k, double u, int a, double step) {
  const uint32_t n = m.knot_count;
  const double v0 = knotValue(q, m, p, k, a, step);
  if (n == 1 || u == 0.0) return v0;
  const double v1 = knotValue(q, m, p, k + 1, a, step);
  // Tangents (per knot interval): central differences inside, one-sided at the ends.
  const double m0 = k == 0 ? v1 - v0 : 0.5 * (v1 - knotValue(q, m, p, k - 1, a, step));
  const double m1 = k + 2 >= n ? v1 - v0 : 0.5 * (knotValue(q, m, p, k + 2, a, step) - v0);
  const double u2 = u * u, u3 = u2 * u;
  const double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
  return h00 * v0 + h10 * m0 + h01 * v1 + h11 * m1;
}

template <typename Q>
void motionAtImpl(const Motion& m, const Q& rot, const Q& trans, double t_start, double fps, double t,
                  std::vector<PartTransform>* out) {
  out->resize(m.part_count);
  if (m.part_count == 0) return;
  const double s = motionKnotCoordinate(m, t_start, fps, t);
  uint32_t k = static_cast<uint32_t>(s);
  if (m.knot_count >= 2 && k > m.knot_count - 2) k = m.knot_count - 2;
  if (m.knot_count < 2) k = 0;
  const double u = s - k;
  const double tstep = std::ldexp(1.0, m.trans_exp);
  for (uint32_t p = 0; p < m.part_count; ++p) {
    const double rstep = std::ldexp(1.0, m.rot_exp[p]);
    double v[3], tr[3], r[9];
    for (int a = 0; a < 3; ++a) {
      v[a] = interpolate(rot, m, p, k, u, a, rstep);
      tr[a] = interpolate(trans, m, p, k, u, a, tstep);
    }
    rotationFromVector(v, r);
    PartTransform& x = (*out)[p];
    const double c[3] = {m.pivot[p][0], m.pivot[p][1], m.pivot[p][2]};
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) x.m[3 * i + j] = static_cast<float>(r[3 * i + j]);
      x.o[i] = static_cast<float>(c[i] + tr[i] - (r[3 * i] * c[0] + r[3 * i + 1] * c[1] + r[3 * i + 2] * c[2]));
    }
  }
}

}  // namespace

void motionAt(const Motion& m, double t_start, double fps, double t, std::vector<PartTransform>* out) {
  motionAtImpl(m, PlainKnots{m, m.rot}, PlainKnots{m, m.trans}, t_start, fps, t, out);
}

void motionAt(const Motion& m, const PackedKnots& rot, const PackedKnots& trans, double t_start, double fps, double t,
              std::vector<PartTransform>* out) {
  motionAtImpl(m, rot, trans, t_start, fps, t, out);
}

void PackedKnots::pack(const std::vector<int32_t>& values, uint32_t part_count, uint32_t knot_count) {
  pack(values, part_count, knot_count, 0, knot_count);
}

void PackedKnots::pack(const std::vector<int32_t>& values, uint32_t part_count, uint32_t knot_count, uint32_t first,
                       uint32_t count) {
  blocks_.clear();
  bytes_.clear();
  first_ = first;
  count_ = count;
  blocks_per_channel_ = (count + kBlockKnots - 1) / kBlockKnots;
  const uint32_t end = first + count;  // <= knot_count
  for (uint32_t p = 0; p < part_count; ++p)
    for (uint32_t a = 0; a < 3; ++a)
      for (uint32_t k0 = first; k0 < end; k0 += kBlockKnots) {
        const uint32_t k1 = std::min(end, k0 + kBlockKnots);
        auto value = [&](uint32_t k) { return values[(static_cast<size_t>(p) * knot_count + k) * 3 + a]; };
        int64_t lo = value(k0), hi = lo;
        for (uint32_t k = k0; k < k1; ++k) lo = std::min<int64_t>(lo, value(k)), hi = std::max<int64_t>(hi, value(k));
        uint32_t w = 0;
        while (w < 31 && (int64_t(1) << w) <= hi - lo) ++w;  // <= 26 for |v| <= kMotionMaxQ
        blocks_.push_back({static_cast<int32_t>(lo), static_cast<uint32_t>(bytes_.size()) << 5 | w});
        uint64_t acc = 0;
        uint32_t bits = 0;
        for (uint32_t k = k0; k < k1; ++k) {  // LSB first
          acc |= static_cast<uint64_t>(value(k) - lo) << bits;
          bits += w;
          for (; bits >= 8; bits -= 8, acc >>= 8) bytes_.push_back(static_cast<uint8_t>(acc));
        }
        if (bits > 0) bytes_.push_back(static_cast<uint8_t>(acc));
      }
  bytes_.resize(bytes_.size() + 8, 0);  // at() reads 8 bytes at a value's first byte
  bytes_.shrink_to_fit();
  blocks_.shrink_to_fit();
}


void applyMotion(const Motion& m, const std::vector<PartTransform>& tr, float* positions) {
  if (m.part_count == 0) return;
  const size_t n = m.vertex_part.size();
  for (size_t v = 0; v < n; ++v) {
    const PartTransform& x = tr[m.vertex_part[v]];
    float* p = positions + 3 * v;
    const float l0 = p[0], l1 = p[1], l2 = p[2];
    p[0] = x.m[0] * l0 + x.m[1] * l1 + x.m[2] * l2 + x.o[0];
    p[1] = x.m[3] * l0 + x.m[4] * l1 + x.m[5] * l2 + x.o[1];
    p[2] = x.m[6] * l0 + x.m[7] * l1 + x.m[8] * l2 + x.o[2];
  }
}

}  // namespace pdeanim
