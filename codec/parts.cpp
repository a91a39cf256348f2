#include "codec/parts.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "runtime/motion.h"

namespace pdeanim {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d pos(const Animation& a, uint32_t f, uint32_t v) {
  const float* p = a.frame(f) + 3 * static_cast<size_t>(v);
  return Vector3d(p[0], p[1], p[2]);
}

// Kabsch: the rotation R minimising sum |R (X_i - cx) - (Y_i - cy)|^2.
Matrix3d kabsch(const Matrix3d& h) {
  Eigen::JacobiSVD<Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Matrix3d u = svd.matrixU(), v = svd.matrixV();
  Matrix3d d = Matrix3d::Identity();
  d(2, 2) = (v * u.transpose()).determinant() < 0 ? -1.0 : 1.0;
  return v * d * u.transpose();
}

struct Rigid {
  Matrix3d r = Matrix3d::Identity();
  Vector3d t = Vector3d::Zero();  // x = r (X - c) + c + t
};

// Per part the rest centroid c and, for each listed frame, the best rigid motion.
void fitRigid(const Animation& a, const std::vector<uint32_t>& part, uint32_t parts, const std::vector<uint32_t>& frames,
              std::vector<Vector3d>* centroid, std::vector<Rigid>* out /* [p * frames + s] */) {
  const uint32_t nf = static_cast<uint32_t>(frames.size());
  std::vector<Vector3d> c(parts, Vector3d::Zero());
  std::vector<uint32_t> count(parts, 0);
  for (uint32_t v = 0; v < a.vertex_count; ++v) {
    c[part[v]] += pos(a, 0, v);
    ++count[part[v]];
  }
  for (uint32_t p = 0; p < parts; ++p)
    if (count[p]) c[p] /= count[p];
  out->assign(static_cast<size_t>(parts) * nf, Rigid());
  std::vector<Vector3d> cy(parts);
  std::vector<Matrix3d> h(parts);
  for (uint32_t s = 0; s < nf; ++s) {
    const uint32_t f = frames[s];
    std::fill(cy.begin(), cy.end(), Vector3d::Zero());
    std::fill(h.begin(), h.end(), Matrix3d::Zero());
    for (uint32_t v = 0; v < a.vertex_count; ++v) cy[part[v]] += pos(a, f, v);
    for (uint32_t p = 0; p < parts; ++p)
      if (count[p]) cy[p] /= count[p];
    for (uint32_t v = 0; v < a.vertex_count; ++v) {
      const uint32_t p = part[v];
      h[p] += (pos(a, 0, v) - c[p]) * (pos(a, f, v) - cy[p]).transpose();
    }
    for (uint32_t p = 0; p < parts; ++p) {
      if (!count[p]) continue;
      Rigid& r = (*out)[static_cast<size_t>(p) * nf + s];
      r.r = count[p] >= 3 ? kabsch(h[p]) : Matrix3d::Identity();
      r.t = cy[p] - c[p];
    }
  }
  *centroid = std::move(c);
}

// Drops empty parts, renumbering the rest in order of first vertex.
uint32_t compact(std::vector<uint32_t>* part) {
  std::vector<uint32_t> map(part->size() + 1, UINT32_MAX);
  uint32_t n = 0;
  for (uint32_t& p : *part) {
    if (map[p] == UINT32_MAX) map[p] = n++;
    p = map[p];
  }
  return n;
}

// Quantized knots every `step` frames from per-frame rigid fits (rig[p * frames + f]):
// rotation vectors kept continuous in time (the equivalent vector nearest the previous
// knot's), translations of the centroid.
void buildKnots(const std::vector<Rigid>& rig, uint32_t frames, uint32_t step, Motion* m) {
  const uint32_t parts = m->part_count;
  m->knot_step = step;
  m->knot_count = motionKnotCount(frames, step);
  const uint32_t nk = m->knot_count;
  m->rot.assign(3ull * parts * nk, 0);
  m->trans.assign(3ull * parts * nk, 0);
  const double kPi = 3.14159265358979323846;
  auto quant = [](double v, double s) {
    const double q = std::nearbyint(v / s);
    return static_cast<int32_t>(std::max<double>(-kMotionMaxQ, std::min<double>(kMotionMaxQ, q)));
  };
  for (uint32_t p = 0; p < parts; ++p) {
    const double rstep = std::ldexp(1.0, m->rot_exp[p]), tstep = std::ldexp(1.0, m->trans_exp);
    Vector3d prev = Vector3d::Zero();
    for (uint32_t k = 0; k < nk; ++k) {
      const uint32_t f = std::min(k * step, frames - 1);
      const Rigid& r = rig[static_cast<size_t>(p) * frames + f];
      const Eigen::AngleAxisd aa(r.r);
      Vector3d best = aa.angle() * aa.axis();
      if (aa.angle() > 1e-12) {
        double best_d = (best - prev).norm();
        for (int turn = -3; turn <= 3; ++turn) {
          const Vector3d cand = (aa.angle() + 2 * kPi * turn) * aa.axis();
          const double d = (cand - prev).norm();
          if (d < best_d) best_d = d, best = cand;
        }
      }
      prev = best;
      for (int i = 0; i < 3; ++i) {
        m->rot[m->at(p, k) + i] = quant(best[i], rstep);
        m->trans[m->at(p, k) + i] = quant(r.t[i], tstep);
      }
    }
  }
}

}  // namespace

std::vector<int> partCandidates(const Animation& anim) {
  const uint32_t v = anim.vertex_count;
  const int coarse = static_cast<int>(std::max(1u, std::min(64u, v / 16)));
  std::vector<int> c = {0, coarse};
  if (v < 2048) c.push_back(std::min<int>(static_cast<int>(v), std::max(2 * coarse, 24)));
  return c;
}

std::vector<uint32_t> partitionVertices(const Animation& a, const MotionFitOptions& o) {
  const uint32_t nv = a.vertex_count;
  const uint32_t parts = std::max(1u, std::min(o.parts, nv));
  std::vector<uint32_t> part(nv, 0);
  if (parts == 1) return part;
  // Sampled frames, evenly spaced, including the first and the last.
  std::vector<uint32_t> frames;
  const uint32_t ns = std::max(2u, std::min(o.sample_frames, a.frame_count));
  for (uint32_t s = 0; s < ns; ++s) {
    const uint32_t f = a.frame_count <= 1 ? 0 : static_cast<uint32_t>((uint64_t(s) * (a.frame_count - 1)) / (ns - 1));
    if (frames.empty() || frames.back() != f) frames.push_back(f);
  }
  const uint32_t nf = static_cast<uint32_t>(frames.size());
  const size_t dim = 3 * nf;
  std::vector<float> feat(static_cast<size_t>(nv) * dim);
  for (uint32_t v = 0; v < nv; ++v)
    for (uint32_t s = 0; s < nf; ++s)
      for (int k = 0; k < 3; ++k) feat[v * dim + 3 * s + k] = a.frame(frames[s])[3 * static_cast<size_t>(v) + k];
  auto dist2 = [&](uint32_t v, const float* c) {
    double d = 0;
    for (size_t i = 0; i < dim; ++i) {
      const double e = feat[v * dim + i] - c[i];
      d += e * e;
    }
    return d;
  };
  // k-means, farthest-point initialisation from vertex 0 (deterministic).
  std::vector<float> centers(parts * dim);
  std::vector<double> nearest(nv, std::numeric_limits<double>::infinity());
  uint32_t pick = 0;
  for (uint32_t p = 0; p < parts; ++p) {
    std::copy(&feat[pick * dim], &feat[pick * dim] + dim, &centers[p * dim]);
    uint32_t far = 0;
    for (uint32_t v = 0; v < nv; ++v) {
      nearest[v] = std::min(nearest[v], dist2(v, &centers[p * dim]));
      if (nearest[v] > nearest[far]) far = v;
    }
    pick = far;
  }
  for (int it = 0; it < 8; ++it) {
    for (uint32_t v = 0; v < nv; ++v) {
      double best = std::numeric_limits<double>::infinity();
      for (uint32_t p = 0; p < parts; ++p) {
        const double d = dist2(v, &centers[p * dim]);
        if (d < best) best = d, part[v] = p;
      }
    }
    std::vector<double> sum(parts * dim, 0.0);
    std::vector<uint32_t> count(parts, 0);
    for (uint32_t v = 0; v < nv; ++v) {
      ++count[part[v]];
      for (size_t i = 0; i < dim; ++i) sum[part[v] * dim + i] += feat[v * dim + i];
    }
    for (uint32_t p = 0; p < parts; ++p)
      if (count[p])
        for (size_t i = 0; i < dim; ++i) centers[p * dim + i] = static_cast<float>(sum[p * dim + i] / count[p]);
  }
  // Rigid reassignment: each vertex to the part whose motion fits it best.
  uint32_t n = compact(&part);
  for (uint32_t it = 0; it < o.iterations; ++it) {
    std::vector<Vector3d> c;
    std::vector<Rigid> rig;
    fitRigid(a, part, n, frames, &c, &rig);
    std::vector<uint32_t> next(nv);
    for (uint32_t v = 0; v < nv; ++v) {
      const Vector3d x0 = pos(a, 0, v);
      double best = std::numeric_limits<double>::infinity();
      next[v] = part[v];
      for (uint32_t p = 0; p < n; ++p) {
        double e = 0;
        for (uint32_t s = 0; s < nf && e < best; ++s) {
          const Rigid& r = rig[static_cast<size_t>(p) * nf + s];
          e += (r.r * (x0 - c[p]) + c[p] + r.t - pos(a, frames[s], v)).squaredNorm();
        }
        if (e < best) best = e, next[v] = p;
      }
    }
    if (next == part) break;
    part = std::move(next);
    n = compact(&part);
  }
  return part;
}

namespace {

// The motion of partition m->vertex_part (compacted, m->part_count parts) from the
// per-frame rigid fits rig[p * nk + f] of nk frames and the parts' rest centroids c:
// quantization steps, knot spacing and knots. Needs the first frame alone (frame0,
// vertex-major xyz); the frames' rigid fits carry the rest.
void motionFromFits(const float* frame0, uint32_t nv, double fps, uint32_t nk, const std::vector<Vector3d>& c,
                    const std::vector<Rigid>& rig, const MotionFitOptions& o, Motion* m) {
  const uint32_t parts = m->part_count;
  auto x0At = [&](uint32_t v) { return Vector3d(frame0[3 * v], frame0[3 * v + 1], frame0[3 * v + 2]); };
  // Steps: translation step_fraction * bound; rotation the same at the part's radius.
  auto floorExp = [](double step) {
    return static_cast<int8_t>(std::max(kMotionMinExp, std::min(kMotionMaxExp, int(std::floor(std::log2(step))))));
  };
  m->trans_exp = floorExp(o.step_fraction * o.bound);
  std::vector<double> radius(parts, 0.0);
  m->pivot.resize(parts);
  for (uint32_t p = 0; p < parts; ++p)
    for (int k = 0; k < 3; ++k) m->pivot[p][k] = static_cast<float>(c[p][k]);
  for (uint32_t v = 0; v < nv; ++v) {
    const uint32_t p = m->vertex_part[v];
    const Vector3d cp(m->pivot[p][0], m->pivot[p][1], m->pivot[p][2]);
    radius[p] = std::max(radius[p], (x0At(v) - cp).norm());
  }
  m->rot_exp.resize(parts);
  for (uint32_t p = 0; p < parts; ++p) m->rot_exp[p] = floorExp(o.step_fraction * o.bound / std::max(radius[p], o.bound));

  // Knot spacing: the longest whose interpolated motion stays within knot_tolerance *
  // bound of the per-frame rigid fits (the curves carry whatever it leaves).
  std::vector<uint32_t> steps;
  if (o.knot_step > 0) {
    steps = {std::min(o.knot_step, kMotionMaxKnotStep)};
  } else {
    for (uint32_t st : {8u, 4u, 2u, 1u})
      if (st == 1 || st < nk) steps.push_back(st);
  }
  std::vector<PartTransform> tr;
  for (uint32_t st : steps) {
    buildKnots(rig, nk, st, m);
    if (st == 1 || steps.size() == 1) break;
    double dev = 0;
    for (uint32_t f = 0; f < nk && dev <= o.knot_tolerance * o.bound; ++f) {
      motionAt(*m, 0.0, fps, f / fps, &tr);
      for (uint32_t v = 0; v < nv; ++v) {
        const uint32_t p = m->vertex_part[v];
        const Rigid& r = rig[static_cast<size_t>(p) * nk + f];
        const Vector3d x0 = x0At(v);
        const Vector3d fit = r.r * (x0 - c[p]) + c[p] + r.t;
        const PartTransform& x = tr[p];
        for (int i = 0; i < 3; ++i) {
          const double e = x.m[3 * i] * x0[0] + x.m[3 * i + 1] * x0[1] + x.m[3 * i + 2] * x0[2] + x.o[i] - fit[i];
          dev = std::max(dev, std::fabs(e));
        }
      }
    }
    if (dev <= o.knot_tolerance * o.bound) break;
  }
}

Status checkMotionOptions(const MotionFitOptions& o, size_t partition_size, uint32_t vertex_count) {
  if (!(o.bound > 0) || !std::isfinite(o.bound))
    return Status(ErrorCode::InvalidArgument, "fitMotion: the bound must be positive and finite");
  if (partition_size != vertex_count) return Status(ErrorCode::InvalidArgument, "fitMotion: partition size");
  return Status();
}

}  // namespace

Status fitMotion(const Animation& a, const std::vector<uint32_t>& vertex_part, const MotionFitOptions& o, Motion* m,
                 Animation* local) {
  PDEANIM_RETURN_IF_ERROR(checkMotionOptions(o, vertex_part.size(), a.vertex_count));
  *m = Motion();
  m->vertex_part = vertex_part;
  m->part_count = compact(&m->vertex_part);
  const uint32_t nk = a.frame_count;
  std::vector<uint32_t> frames(nk);
  for (uint32_t f = 0; f < nk; ++f) frames[f] = f;
  std::vector<Vector3d> c;
  std::vector<Rigid> rig;
  fitRigid(a, m->vertex_part, m->part_count, frames, &c, &rig);
  motionFromFits(a.frame(0), a.vertex_count, a.fps, nk, c, rig, o, m);
  // The local animation, with the transforms exactly as the runtime evaluates them.
  *local = a;
  for (uint32_t f = 0; f < nk; ++f) localFrame(*m, a.fps, f, a.vertex_count, a.frame(f), local->frame(f));
  return Status();
}

Status fitMotionFrames(FrameSource* source, const std::vector<uint32_t>& vertex_part, const MotionFitOptions& o,
                       Motion* m, const std::function<void(const float*)>& each_frame) {
  const uint32_t nv = source->vertexCount(), nk = source->frameCount();
  PDEANIM_RETURN_IF_ERROR(checkMotionOptions(o, vertex_part.size(), nv));
  *m = Motion();
  m->vertex_part = vertex_part;
  m->part_count = compact(&m->vertex_part);
  const uint32_t parts = m->part_count;
  // A two-frame animation (the first frame, frame f) per frame: the fits of fitRigid's
  // frame list, one frame at a time.
  Animation pair;
  pair.vertex_count = nv;
  pair.frame_count = 2;
  pair.fps = source->fps();
  pair.positions.resize(6ull * nv);
  PDEANIM_RETURN_IF_ERROR(source->readFrames(0, 1, pair.frame(0)));
  std::vector<Vector3d> c;
  std::vector<Rigid> rig(static_cast<size_t>(parts) * nk), one;
  for (uint32_t f = 0; f < nk; ++f) {
    PDEANIM_RETURN_IF_ERROR(source->readFrames(f, 1, pair.frame(1)));
    if (each_frame) each_frame(pair.frame(1));
    fitRigid(pair, m->vertex_part, parts, {1u}, &c, &one);
    for (uint32_t p = 0; p < parts; ++p) rig[static_cast<size_t>(p) * nk + f] = one[p];
  }
  motionFromFits(pair.frame(0), nv, pair.fps, nk, c, rig, o, m);
  return Status();
}

void localFrame(const Motion& m, double fps, uint32_t f, uint32_t vertex_count, const float* src, float* out) {
  std::vector<PartTransform> tr;
  motionAt(m, 0.0, fps, f / fps, &tr);
  for (uint32_t v = 0; v < vertex_count; ++v) {
    const PartTransform& x = tr[m.vertex_part[v]];
    double d[3];
    for (int i = 0; i < 3; ++i) d[i] = static_cast<double>(src[3 * v + i]) - x.o[i];
    for (int j = 0; j < 3; ++j)  // l = M^T d (M orthonormal to float precision)
      out[3 * v + j] = static_cast<float>(x.m[j] * d[0] + x.m[3 + j] * d[1] + x.m[6 + j] * d[2]);
  }
}

}  // namespace pdeanim
