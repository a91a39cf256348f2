#include "tools/sim/xpbd.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace pdeanim::sim {
namespace {

inline Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(double s, const Vec3& a) { return {s * a.x, s * a.y, s * a.z}; }
inline Vec3& operator+=(Vec3& a, const Vec3& b) {
  a.x += b.x, a.y += b.y, a.z += b.z;
  return a;
}
inline double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

// cot of the angle between a and b.
double cotAngle(const Vec3& a, const Vec3& b) {
  const double s = norm(cross(a, b));
  return s > 0.0 ? dot(a, b) / s : 0.0;
}

// Rotates p about the line (pivot, unit axis) by angle (Rodrigues), then translates.
Vec3 applyPose(const RigidPose& pose, const Vec3& p) {
  const Vec3 r = p - pose.pivot;
  const double c = std::cos(pose.angle), s = std::sin(pose.angle);
  const Vec3& k = pose.axis;
  const Vec3 rot = c * r + s * cross(k, r) + ((1.0 - c) * dot(k, r)) * k;
  return pose.pivot + rot + pose.translation;
}

}  // namespace

double tetVolume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return dot(b - a, cross(c - a, d - a)) / 6.0;
}

void addDistance(XpbdModel* m, uint32_t i, uint32_t j, double compliance) {
  m->distances.push_back({i, j, norm(m->x[i] - m->x[j]), compliance});
}

void addIsometricBending(XpbdModel* m, uint32_t p0, uint32_t p1, uint32_t p2, uint32_t p3, double compliance) {
  // Stencil order: the shared edge (p0, p1), then the opposite vertices p2, p3.
  BendingConstraint b;
  b.p[0] = p0, b.p[1] = p1, b.p[2] = p2, b.p[3] = p3;
  b.compliance = compliance;
  const Vec3 x0 = m->x[p0], x1 = m->x[p1], x2 = m->x[p2], x3 = m->x[p3];
  const Vec3 e0 = x1 - x0, e1 = x2 - x0, e2 = x3 - x0, e3 = x2 - x1, e4 = x3 - x1;
  const double c01 = cotAngle(e0, e1), c02 = cotAngle(e0, e2);
  const double c03 = cotAngle(-1.0 * e0, e3), c04 = cotAngle(-1.0 * e0, e4);
  const double a0 = 0.5 * norm(cross(e0, e1)), a1 = 0.5 * norm(cross(e0, e2));
  const double scale = a0 + a1 > 0.0 ? std::sqrt(3.0 / (2.0 * (a0 + a1))) : 0.0;
  const double k[4] = {c03 + c04, c01 + c02, -c01 - c03, -c02 - c04};
  for (int r = 0; r < 4; ++r) b.k[r] = scale * k[r];
  m->bendings.push_back(b);
}

void addVolume(XpbdModel* m, uint32_t p0, uint32_t p1, uint32_t p2, uint32_t p3, double compliance) {
  m->volumes.push_back({{p0, p1, p2, p3}, tetVolume(m->x[p0], m->x[p1], m->x[p2], m->x[p3]), compliance});
}

XpbdSolver::XpbdSolver(XpbdModel model, const XpbdOptions& options) : model_(std::move(model)), options_(options) {
  const size_t n = model_.x.size();
  model_.v.resize(n);
  model_.inv_mass.resize(n, 1.0);
  for (const KinematicGroup& g : model_.kinematic)
    for (uint32_t p : g.particles) model_.inv_mass[p] = 0.0;
  lambda_distance_.assign(model_.distances.size(), 0.0);
  lambda_bending_.assign(model_.bendings.size(), 0.0);
  lambda_volume_.assign(model_.volumes.size(), 0.0);
  prev_.resize(n);
  contact_vn_.assign(n, 0.0);
  contact_n_.resize(n);
  in_contact_.assign(n, 0);
}

void XpbdSolver::applyKinematic(double t) {
  for (const KinematicGroup& g : model_.kinematic) {
    const RigidPose pose = g.pose(t);
    for (size_t k = 0; k < g.particles.size(); ++k) model_.x[g.particles[k]] = applyPose(pose, g.rest[k]);
  }
}

void XpbdSolver::solveDistance(size_t c, double inv_h2) {
  std::vector<Vec3>& x = model_.x;
  const std::vector<double>& w = model_.inv_mass;
  const DistanceConstraint& d = model_.distances[c];
  const double wsum = w[d.i] + w[d.j];
  if (wsum == 0.0) return;
  const Vec3 e = x[d.i] - x[d.j];
  const double len = norm(e);
  if (len < 1e-12) return;
  const Vec3 n = (1.0 / len) * e;
  const double alpha = d.compliance * inv_h2;
  const double dl = (-(len - d.rest) - alpha * lambda_distance_[c]) / (wsum + alpha);
  lambda_distance_[c] += dl;
  x[d.i] += (w[d.i] * dl) * n;
  x[d.j] += (-w[d.j] * dl) * n;
}

void XpbdSolver::solveBending(size_t c, double inv_h2) {
  std::vector<Vec3>& x = model_.x;
  const std::vector<double>& w = model_.inv_mass;
  const BendingConstraint& b = model_.bendings[c];
  Vec3 sum;  // sum_i k_i x_i: zero when the stencil is flat
  for (int r = 0; r < 4; ++r) sum += b.k[r] * x[b.p[r]];
  const double len = norm(sum);
  if (len < 1e-12) return;
  const Vec3 n = (1.0 / len) * sum;  // grad_i C = k_i n
  double denom = 0.0;
  for (int r = 0; r < 4; ++r) denom += w[b.p[r]] * b.k[r] * b.k[r];
  const double alpha = b.compliance * inv_h2;
  if (denom + alpha < 1e-18) return;
  const double dl = (-len - alpha * lambda_bending_[c]) / (denom + alpha);
  lambda_bending_[c] += dl;
  for (int r = 0; r < 4; ++r) x[b.p[r]] += (w[b.p[r]] * b.k[r] * dl) * n;
}

void XpbdSolver::solveVolume(size_t c, double inv_h2) {
  std::vector<Vec3>& x = model_.x;
  const std::vector<double>& w = model_.inv_mass;
  const VolumeConstraint& t = model_.volumes[c];
  const Vec3 &x0 = x[t.p[0]], &x1 = x[t.p[1]], &x2 = x[t.p[2]], &x3 = x[t.p[3]];
  Vec3 grad[4];
  grad[1] = (1.0 / 6.0) * cross(x2 - x0, x3 - x0);
  grad[2] = (1.0 / 6.0) * cross(x3 - x0, x1 - x0);
  grad[3] = (1.0 / 6.0) * cross(x1 - x0, x2 - x0);
  grad[0] = -1.0 * (grad[1] + grad[2] + grad[3]);
  const double vol = dot(x1 - x0, cross(x2 - x0, x3 - x0)) / 6.0;
  double denom = 0.0;
  for (int r = 0; r < 4; ++r) denom += w[t.p[r]] * dot(grad[r], grad[r]);
  const double alpha = t.compliance * inv_h2;
  if (denom + alpha < 1e-18) return;
  const double dl = (-(vol - t.rest) - alpha * lambda_volume_[c]) / (denom + alpha);
  lambda_volume_[c] += dl;
  for (int r = 0; r < 4; ++r) x[t.p[r]] += (w[t.p[r]] * dl) * grad[r];
}

// One symmetric Gauss-Seidel sweep: every constraint in the order added, then again in
// reverse. A forward sweep alone is not enough: on a triangle mesh (whose constraint
// graph has odd cycles) the iteration matrix of one Gauss-Seidel sweep has eigenvalues
// with negative real part, and the velocity update v = (x - x_prev) / h feeds each
// substep's correction into the next prediction, so such a mode grows by up to
// |mu + sqrt(mu^2 - mu)| > 1 per substep (a rigid flat 128 x 128 cloth with 1e-9 of
// in-plane noise and no gravity reached metres within 40 frames). The symmetric sweep's
// iteration matrix is similar to a symmetric one with eigenvalues in [0, 1), for which
// that growth factor is sqrt(mu) < 1.
void XpbdSolver::solveConstraints(double h) {
  const double inv_h2 = 1.0 / (h * h);
  const size_t nd = model_.distances.size(), nb = model_.bendings.size(), nv = model_.volumes.size();
  for (size_t c = 0; c < nd; ++c) solveDistance(c, inv_h2);
  for (size_t c = 0; c < nb; ++c) solveBending(c, inv_h2);
  for (size_t c = 0; c < nv; ++c) solveVolume(c, inv_h2);
  for (size_t c = nv; c-- > 0;) solveVolume(c, inv_h2);
  for (size_t c = nb; c-- > 0;) solveBending(c, inv_h2);
  for (size_t c = nd; c-- > 0;) solveDistance(c, inv_h2);
}

void XpbdSolver::solveContacts() {
  std::vector<Vec3>& x = model_.x;
  const double margin = options_.contact_margin;
  // One contact per particle: the deepest of the ground and the spheres.
  for (uint32_t p = 0; p < x.size(); ++p) {
    if (model_.inv_mass[p] == 0.0) continue;
    double depth = 0.0;
    Vec3 n;
    if (options_.ground) {
      const double d = options_.ground_y + margin - x[p].y;
      if (d > depth) depth = d, n = {0, 1, 0};
    }
    for (const SphereCollider& s : model_.spheres) {
      const Vec3 r = x[p] - s.center;
      const double len = norm(r);
      const double d = s.radius + margin - len;
      if (d > depth && len > 1e-12) depth = d, n = (1.0 / len) * r;
    }
    if (depth <= 0.0) continue;
    x[p] += depth * n;
    // Friction: remove up to mu * depth of the tangential motion of this substep.
    const Vec3 dx = x[p] - prev_[p];
    const Vec3 dt = dx - dot(dx, n) * n;
    const double tl = norm(dt);
    if (tl > 0.0) {
      const double remove = std::min(1.0, options_.friction * depth / tl);
      x[p] += (-remove) * dt;
    }
    if (!in_contact_[p]) {
      in_contact_[p] = 1;
      contact_n_[p] = n;
      contact_vn_[p] = dot(model_.v[p], n);
    }
  }
}

void XpbdSolver::step(double dt) {
  const uint32_t substeps = std::max<uint32_t>(options_.substeps, 1);
  const double h = dt / substeps;
  std::vector<Vec3>& x = model_.x;
  std::vector<Vec3>& v = model_.v;
  const std::vector<double>& w = model_.inv_mass;
  const double damp = std::max(0.0, 1.0 - options_.damping * h);
  const double g_norm = norm(options_.gravity);
  for (uint32_t s = 0; s < substeps; ++s) {
    const double t1 = t_ + h;
    for (size_t p = 0; p < x.size(); ++p) {
      prev_[p] = x[p];
      if (w[p] == 0.0) continue;
      v[p] += h * options_.gravity;
      x[p] += h * v[p];
    }
    applyKinematic(t1);
    std::fill(lambda_distance_.begin(), lambda_distance_.end(), 0.0);
    std::fill(lambda_bending_.begin(), lambda_bending_.end(), 0.0);
    std::fill(lambda_volume_.begin(), lambda_volume_.end(), 0.0);
    std::fill(in_contact_.begin(), in_contact_.end(), 0);
    for (uint32_t it = 0; it < std::max<uint32_t>(options_.iterations, 1); ++it) {
      solveConstraints(h);
      solveContacts();
    }
    for (size_t p = 0; p < x.size(); ++p) {
      v[p] = (1.0 / h) * (x[p] - prev_[p]);
      if (w[p] == 0.0) continue;
      v[p] = damp * v[p];
      if (in_contact_[p] && options_.restitution > 0.0) {
        // Müller et al. 2020: the normal speed after the solve becomes -e times the
        // approaching speed before it; slow contacts (resting) get e = 0.
        const double vn_pre = contact_vn_[p];
        const double vn = dot(v[p], contact_n_[p]);
        const double target = vn_pre < -2.0 * g_norm * h ? -options_.restitution * vn_pre : std::max(vn, 0.0);
        if (vn_pre < 0.0) v[p] += (target - vn) * contact_n_[p];
      }
    }
    t_ = t1;
  }
}

}  // namespace pdeanim::sim
