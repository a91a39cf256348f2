// pdeanim tools — a small XPBD solver: the built-in PBD source of `pdeanim simulate`.
//
// Extended position-based dynamics (Macklin, Müller & Chentanez 2016, "XPBD: position-
// based simulation of compliant constrained dynamics"): every constraint C(x) = 0 has a
// compliance alpha (inverse stiffness, SI units); per solve
//   dlambda = (-C - alpha~ lambda) / (sum_i w_i |grad_i C|^2 + alpha~),  alpha~ = alpha / h^2,
//   x_i += w_i grad_i C dlambda,  lambda += dlambda,
// with lambda reset to 0 at the start of each substep. Time stepping follows Macklin et
// al. 2019, "Small steps in physics simulation": a frame step is split into many
// substeps of one iteration each (options.iterations > 1 is allowed and accumulates
// lambda over the iterations).
//
// Constraints: distance (cloth edges, tet edges), isometric bending (Bergou et al. 2006;
// Bender et al. 2014's PBD survey), tetrahedral volume (C = V - V_rest). The bending
// energy of two triangles sharing an edge is 1/2 x^T Q x with Q = k k^T (k: the
// stencil's cotangent weights, scaled by sqrt(3 / (2 (A0 + A1)))); here it is the
// constraint C = |sum_i k_i x_i| (C^2 / 2 = that energy), so that with compliance alpha
// the potential C^2 / (2 alpha) is the quadratic isometric bending energy with stiffness
// 1/alpha. (Using the energy itself as C, as the PBD library's non-compliant version
// does, makes the XPBD potential quartic: no resistance to small bends.) Zero for a
// flat rest state: bending constraints assume the stencil is flat at rest. Contacts: a ground plane y >= ground_y and static spheres,
// resolved as zero-compliance inequality constraints after the other constraints, with
// Coulomb-like position friction and a velocity-level restitution (as in Müller et al.
// 2020). Particles with inverse mass 0 are pinned; kinematic groups are moved to a
// prescribed rigid pose every substep.
//
// Each iteration is one symmetric Gauss-Seidel sweep: the constraints in the order they
// were added, then in reverse (a forward sweep alone amplifies rounding noise on fine
// triangle meshes; xpbd.cpp, solveConstraints). Deterministic: one thread, no
// randomness. The same model and calls give bit-identical positions.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

namespace pdeanim::sim {

struct Vec3 {
  double x = 0, y = 0, z = 0;
};

struct DistanceConstraint {
  uint32_t i, j;
  double rest;
  double compliance;  // m/N (alpha of XPBD); 0 = rigid
};

struct BendingConstraint {  // isometric bending on the stencil (edge p0 p1, opposite p2 p3)
  uint32_t p[4];
  double k[4];              // scaled cotangent weights: Q = k k^T (Bergou et al. 2006); sum k = 0
  double compliance;        // 1 / bending stiffness
};

struct VolumeConstraint {
  uint32_t p[4];
  double rest;              // signed rest volume (> 0 for a positively oriented tet)
  double compliance;
};

struct SphereCollider {
  Vec3 center;
  double radius = 1.0;
};

// Particles moved kinematically: at time t (seconds) particle k of the group is at
// pose(t) applied to rest[k]. The pose is a rotation of `angle` radians about the line
// through `pivot` along the unit `axis`, then a translation.
struct RigidPose {
  Vec3 pivot, axis{1, 0, 0}, translation;
  double angle = 0.0;
};
struct KinematicGroup {
  std::vector<uint32_t> particles;
  std::vector<Vec3> rest;
  std::function<RigidPose(double t)> pose;
};

struct XpbdOptions {
  Vec3 gravity{0, -9.81, 0};
  uint32_t substeps = 20;     // per step() call
  uint32_t iterations = 1;    // per substep (Small steps: 1)
  double damping = 0.0;       // 1/s: v *= max(0, 1 - damping h) every substep
  bool ground = true;
  double ground_y = 0.0;
  double friction = 0.3;      // dynamic friction coefficient of contacts (position level)
  double restitution = 0.0;   // normal restitution of contacts (velocity level)
  double contact_margin = 0.0;  // particles are kept this far outside colliders
};

struct XpbdModel {
  std::vector<Vec3> x;            // positions
  std::vector<Vec3> v;            // velocities
  std::vector<double> inv_mass;   // 0 = pinned (or kinematic)
  std::vector<DistanceConstraint> distances;
  std::vector<BendingConstraint> bendings;
  std::vector<VolumeConstraint> volumes;
  std::vector<SphereCollider> spheres;
  std::vector<KinematicGroup> kinematic;

  uint32_t particleCount() const { return static_cast<uint32_t>(x.size()); }
  size_t constraintCount() const { return distances.size() + bendings.size() + volumes.size(); }
};

// Builders: the rest state is read from model.x.
void addDistance(XpbdModel* model, uint32_t i, uint32_t j, double compliance);
void addIsometricBending(XpbdModel* model, uint32_t p0, uint32_t p1, uint32_t p2, uint32_t p3, double compliance);
void addVolume(XpbdModel* model, uint32_t p0, uint32_t p1, uint32_t p2, uint32_t p3, double compliance);

// Signed volume of the tet (a, b, c, d): (b-a).((c-a)x(d-a)) / 6.
double tetVolume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

class XpbdSolver {
 public:
  XpbdSolver(XpbdModel model, const XpbdOptions& options);

  // Advances by dt seconds in options.substeps substeps; time() grows by dt.
  void step(double dt);

  const XpbdModel& model() const { return model_; }
  double time() const { return t_; }

 private:
  void applyKinematic(double t);
  void solveConstraints(double h);
  void solveDistance(size_t c, double inv_h2);
  void solveBending(size_t c, double inv_h2);
  void solveVolume(size_t c, double inv_h2);
  void solveContacts();

  XpbdModel model_;
  XpbdOptions options_;
  double t_ = 0.0;
  std::vector<double> lambda_distance_, lambda_bending_, lambda_volume_;
  std::vector<Vec3> prev_;           // positions at the start of the substep
  std::vector<double> contact_vn_;   // per particle: pre-solve normal speed of its contact (restitution)
  std::vector<Vec3> contact_n_;
  std::vector<uint8_t> in_contact_;
};

}  // namespace pdeanim::sim
