#include "tools/sim/scenes.h"

#include "tools/sim/procedural.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <utility>

namespace pdeanim::sim {
namespace {


Vec3 sub(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
double dot3(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 cross3(const Vec3& a, const Vec3& b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

// A regular lattice of cubic cells (edge h) from `origin`; `keep` selects cells.
struct Lattice {
  Vec3 origin;
  double h = 1.0;
  uint32_t nx = 1, ny = 1, nz = 1;  // cells
  std::vector<uint8_t> keep;        // per cell, x fastest
  std::vector<int32_t> particle;    // per grid node: particle index or -1
  std::vector<std::array<uint32_t, 4>> tets;
  std::vector<int32_t> cell_first_tet;  // per cell: index of its first of 6 tets, or -1

  uint32_t cellIndex(uint32_t i, uint32_t j, uint32_t k) const { return i + nx * (j + ny * k); }
  uint32_t gridIndex(uint32_t i, uint32_t j, uint32_t k) const { return i + (nx + 1) * (j + (ny + 1) * k); }
};

// Adds the lattice's particles (masses from density rho), tets, edge and volume
// constraints to the model. edge_modulus E: an edge of rest length l gets compliance
// 1/(E l) (a spring lattice of Young's modulus ~E); bulk modulus K: a tet of rest
// volume V gets compliance V/K (energy K/2 (dV/V)^2 V).
void buildLattice(Lattice* lat, double rho, double edge_modulus, double bulk_modulus, XpbdModel* model) {
  const uint32_t gx = lat->nx + 1, gy = lat->ny + 1, gz = lat->nz + 1;
  lat->particle.assign(static_cast<size_t>(gx) * gy * gz, -1);
  for (uint32_t k = 0; k < lat->nz; ++k)
    for (uint32_t j = 0; j < lat->ny; ++j)
      for (uint32_t i = 0; i < lat->nx; ++i) {
        if (!lat->keep[lat->cellIndex(i, j, k)]) continue;
        for (uint32_t b = 0; b < 8; ++b) lat->particle[lat->gridIndex(i + (b & 1), j + ((b >> 1) & 1), k + (b >> 2))] = 0;
      }
  const uint32_t first = model->particleCount();
  uint32_t count = 0;
  for (uint32_t k = 0; k < gz; ++k)
    for (uint32_t j = 0; j < gy; ++j)
      for (uint32_t i = 0; i < gx; ++i) {
        int32_t& p = lat->particle[lat->gridIndex(i, j, k)];
        if (p < 0) continue;
        p = static_cast<int32_t>(first + count++);
        model->x.push_back({lat->origin.x + i * lat->h, lat->origin.y + j * lat->h, lat->origin.z + k * lat->h});
      }
  std::vector<double> mass(count, 0.0);
  // Freudenthal split: the 6 monotone paths 0 -> 7 through the cube's corners (corner
  // bit 0 = +x, bit 1 = +y, bit 2 = +z).
  static const int kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  lat->cell_first_tet.assign(static_cast<size_t>(lat->nx) * lat->ny * lat->nz, -1);
  for (uint32_t k = 0; k < lat->nz; ++k)
    for (uint32_t j = 0; j < lat->ny; ++j)
      for (uint32_t i = 0; i < lat->nx; ++i) {
        if (!lat->keep[lat->cellIndex(i, j, k)]) continue;
        lat->cell_first_tet[lat->cellIndex(i, j, k)] = static_cast<int32_t>(lat->tets.size());
        auto node = [&](int bits) {
          return static_cast<uint32_t>(lat->particle[lat->gridIndex(i + (bits & 1), j + ((bits >> 1) & 1), k + (bits >> 2))]);
        };
        for (const auto& perm : kPerm) {
          const int b1 = 1 << perm[0], b2 = b1 | (1 << perm[1]);
          std::array<uint32_t, 4> t = {node(0), node(b1), node(b2), node(7)};
          if (tetVolume(model->x[t[0]], model->x[t[1]], model->x[t[2]], model->x[t[3]]) < 0) std::swap(t[2], t[3]);
          lat->tets.push_back(t);
        }
      }
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (const auto& t : lat->tets) {
    const double vol = tetVolume(model->x[t[0]], model->x[t[1]], model->x[t[2]], model->x[t[3]]);
    for (uint32_t p : t) mass[p - first] += rho * vol / 4.0;
    addVolume(model, t[0], t[1], t[2], t[3], vol / bulk_modulus);
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) edges.emplace_back(std::min(t[a], t[b]), std::max(t[a], t[b]));
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  for (const auto& e : edges) {
    const Vec3 d = sub(model->x[e.first], model->x[e.second]);
    addDistance(model, e.first, e.second, 1.0 / (edge_modulus * std::sqrt(dot3(d, d))));
  }
  model->inv_mass.resize(model->x.size(), 0.0);
  for (uint32_t p = 0; p < count; ++p) model->inv_mass[first + p] = 1.0 / mass[p];
}

// The boundary triangles of the lattice's tets (faces used by one tet), oriented
// outwards, in the order of a sorted face key (deterministic).
std::vector<uint32_t> latticeBoundary(const Lattice& lat, const XpbdModel& model) {
  std::map<std::array<uint32_t, 3>, std::pair<int, std::array<uint32_t, 3>>> faces;
  for (const auto& t : lat.tets)
    for (int f = 0; f < 4; ++f) {
      std::array<uint32_t, 3> tri = {t[(f + 1) % 4], t[(f + 2) % 4], t[(f + 3) % 4]};
      const Vec3 n = cross3(sub(model.x[tri[1]], model.x[tri[0]]), sub(model.x[tri[2]], model.x[tri[0]]));
      if (dot3(n, sub(model.x[t[f]], model.x[tri[0]])) > 0) std::swap(tri[1], tri[2]);
      std::array<uint32_t, 3> key = tri;
      std::sort(key.begin(), key.end());
      auto& entry = faces[key];
      entry.first += 1;
      entry.second = tri;
    }
  std::vector<uint32_t> out;
  for (const auto& kv : faces)
    if (kv.second.first == 1) out.insert(out.end(), kv.second.second.begin(), kv.second.second.end());
  return out;
}

// Output = the lattice boundary: the boundary particles (in particle order) with
// weight 1; triangles renumbered to them.
void embedBoundary(const Lattice& lat, Scene* scene) {
  std::vector<uint32_t> tris = latticeBoundary(lat, scene->model);
  std::vector<int32_t> remap(scene->model.particleCount(), -1);
  for (uint32_t p : tris) remap[p] = 0;
  uint32_t n = 0;
  for (uint32_t p = 0; p < remap.size(); ++p)
    if (remap[p] == 0) {
      remap[p] = static_cast<int32_t>(n++);
      scene->surface.node.insert(scene->surface.node.end(), {p, p, p, p});
      scene->surface.weight.insert(scene->surface.weight.end(), {1.0, 0.0, 0.0, 0.0});
    }
  for (uint32_t& p : tris) p = static_cast<uint32_t>(remap[p]);
  scene->triangles = std::move(tris);
}

// Barycentric coordinates of p in the tet (a, b, c, d).
std::array<double, 4> barycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const double v = tetVolume(a, b, c, d);
  std::array<double, 4> w = {tetVolume(p, b, c, d) / v, tetVolume(a, p, c, d) / v, tetVolume(a, b, p, d) / v, 0.0};
  w[3] = 1.0 - w[0] - w[1] - w[2];
  return w;
}

// Embeds arbitrary points: each in the tet of its lattice cell that contains it best
// (largest smallest barycentric coordinate). Every point must lie in a kept cell.
void embedPoints(const Lattice& lat, const XpbdModel& model, const std::vector<Vec3>& points, Embedding* out) {
  for (const Vec3& p : points) {
    auto cellOf = [&](double c, double o, uint32_t n) {
      const double f = std::floor((c - o) / lat.h);
      return static_cast<uint32_t>(std::min<double>(std::max(f, 0.0), n - 1));
    };
    const uint32_t ci = lat.cellIndex(cellOf(p.x, lat.origin.x, lat.nx), cellOf(p.y, lat.origin.y, lat.ny),
                                      cellOf(p.z, lat.origin.z, lat.nz));
    const int32_t t0 = lat.cell_first_tet[ci];
    std::array<double, 4> best_w = {1, 0, 0, 0};
    std::array<uint32_t, 4> best_t = {0, 0, 0, 0};
    double best = -1e300;
    for (int32_t t = t0; t0 >= 0 && t < t0 + 6; ++t) {
      const auto& tet = lat.tets[static_cast<size_t>(t)];
      const auto w = barycentric(p, model.x[tet[0]], model.x[tet[1]], model.x[tet[2]], model.x[tet[3]]);
      const double m = std::min(std::min(w[0], w[1]), std::min(w[2], w[3]));
      if (m > best) best = m, best_w = w, best_t = tet;
    }
    out->node.insert(out->node.end(), best_t.begin(), best_t.end());
    out->weight.insert(out->weight.end(), best_w.begin(), best_w.end());
  }
}

Scene makeTwistBar(uint32_t r) {
  Scene s;
  s.kind = SceneKind::TwistBar;
  const double length = 10.0, side = 1.5;
  Lattice lat;
  lat.h = side / r;
  lat.ny = lat.nz = r;
  lat.nx = static_cast<uint32_t>(std::lround(length / lat.h));
  lat.origin = {0.0, -side / 2, -side / 2};
  lat.keep.assign(static_cast<size_t>(lat.nx) * lat.ny * lat.nz, 1);
  const double rho = 33.0, edge_modulus = 2e4, bulk_modulus = 2e5;
  buildLattice(&lat, rho, edge_modulus, bulk_modulus, &s.model);
  s.tetrahedra = static_cast<uint32_t>(lat.tets.size());
  // x = 0 end pinned; x = L end kinematic.
  KinematicGroup end;
  for (uint32_t k = 0; k <= lat.nz; ++k)
    for (uint32_t j = 0; j <= lat.ny; ++j) {
      const uint32_t p0 = static_cast<uint32_t>(lat.particle[lat.gridIndex(0, j, k)]);
      s.model.inv_mass[p0] = 0.0;
      s.pinned.push_back(p0);
      const uint32_t p1 = static_cast<uint32_t>(lat.particle[lat.gridIndex(lat.nx, j, k)]);
      end.particles.push_back(p1);
      end.rest.push_back(s.model.x[p1]);
    }
  const double bar_length = lat.nx * lat.h;
  end.pose = [bar_length](double t) {
    RigidPose pose;
    const double a = smoothstep(t / 3.0);
    pose.pivot = {bar_length, 0.0, 0.0};
    pose.axis = {1.0, 0.0, 0.0};
    pose.angle = 2.0 * kPi * a;
    pose.translation = {2.5 * a, 0.0, 0.0};
    return pose;
  };
  s.model.kinematic.push_back(std::move(end));
  s.options.substeps = 20;
  s.options.ground = false;
  s.options.damping = 0.3;
  embedBoundary(lat, &s);
  s.default_frames = 241;  // t = 0 .. 4 s
  s.method = "XPBD tetrahedra (edge distance + volume constraints), small steps (1 iteration per substep)";
  s.description =
      "Soft box bar 10 x 1.5 x 1.5 (regular tet lattice, 6 tets per cell) under gravity. The x=0 end is pinned; "
      "the x=10 end particles are moved kinematically: rotated 360 degrees about the bar axis and pulled 2.5 "
      "units along it (25% stretch) with a smoothstep over 3 s, then held. Output surface: the lattice boundary.";
  s.model_source = "procedural regular tetrahedral lattice (pdeanim tools/sim/scenes.cpp)";
  s.details = {"cells " + std::to_string(lat.nx) + "x" + std::to_string(lat.ny) + "x" + std::to_string(lat.nz) +
                   ", cell size " + std::to_string(lat.h),
               "density 33, edge compliance 1/(2e4 l), volume compliance V/2e5, damping 0.3/s, 20 substeps per frame"};
  return s;
}

Scene makeDrop(uint32_t r) {
  Scene s;
  s.kind = SceneKind::Drop;
  const double radius = 1.0;
  const Vec3 center = {0.0, 3.0, 0.0};
  Lattice lat;
  lat.h = 2.0 * radius / r;
  lat.nx = lat.ny = lat.nz = r;
  lat.origin = {center.x - radius, center.y - radius, center.z - radius};
  lat.keep.assign(static_cast<size_t>(r) * r * r, 0);
  // Keep the cells the ball touches (closest point of the cell within the radius).
  for (uint32_t k = 0; k < r; ++k)
    for (uint32_t j = 0; j < r; ++j)
      for (uint32_t i = 0; i < r; ++i) {
        const double lo[3] = {lat.origin.x + i * lat.h, lat.origin.y + j * lat.h, lat.origin.z + k * lat.h};
        const double c[3] = {center.x, center.y, center.z};
        double d2 = 0.0;
        for (int a = 0; a < 3; ++a) {
          const double q = std::min(std::max(c[a], lo[a]), lo[a] + lat.h);
          d2 += (q - c[a]) * (q - c[a]);
        }
        if (d2 <= radius * radius * (1.0 + 1e-9)) lat.keep[lat.cellIndex(i, j, k)] = 1;
      }
  const double rho = 100.0, edge_modulus = 3e4, bulk_modulus = 1e6;
  buildLattice(&lat, rho, edge_modulus, bulk_modulus, &s.model);
  s.tetrahedra = static_cast<uint32_t>(lat.tets.size());
  // The embedded surface: a UV sphere of radius 0.98 (inside the touched cells).
  const uint32_t rings = 3 * r, sectors = 6 * r;
  std::vector<Vec3> pts;
  pts.push_back({center.x, center.y + 0.98 * radius, center.z});
  for (uint32_t i = 1; i < rings; ++i) {
    const double th = kPi * i / rings;
    for (uint32_t j = 0; j < sectors; ++j) {
      const double ph = 2.0 * kPi * j / sectors;
      pts.push_back({center.x + 0.98 * radius * std::sin(th) * std::cos(ph), center.y + 0.98 * radius * std::cos(th),
                     center.z + 0.98 * radius * std::sin(th) * std::sin(ph)});
    }
  }
  pts.push_back({center.x, center.y - 0.98 * radius, center.z});
  const uint32_t south = static_cast<uint32_t>(pts.size() - 1);
  auto ring = [&](uint32_t i, uint32_t j) { return 1 + (i - 1) * sectors + j % sectors; };
  for (uint32_t j = 0; j < sectors; ++j) s.triangles.insert(s.triangles.end(), {0, ring(1, j + 1), ring(1, j)});
  for (uint32_t i = 1; i + 1 < rings; ++i)
    for (uint32_t j = 0; j < sectors; ++j) {
      const uint32_t a = ring(i, j), b = ring(i, j + 1), c = ring(i + 1, j), d = ring(i + 1, j + 1);
      s.triangles.insert(s.triangles.end(), {a, b, c, b, d, c});
    }
  for (uint32_t j = 0; j < sectors; ++j)
    s.triangles.insert(s.triangles.end(), {south, ring(rings - 1, j), ring(rings - 1, j + 1)});
  embedPoints(lat, s.model, pts, &s.surface);
  // Initial motion: sideways and a little spin.
  s.model.v.assign(s.model.x.size(), Vec3{});
  for (uint32_t p = 0; p < s.model.particleCount(); ++p) {
    const Vec3 rel = sub(s.model.x[p], center);
    s.model.v[p] = {1.0 + 1.0 * rel.y, -1.0 * rel.x, 0.0};  // 1 m/s sideways, rolling spin
  }
  s.options.substeps = 20;
  s.options.ground = true;
  s.options.ground_y = 0.0;
  s.options.friction = 0.4;
  s.options.restitution = 0.5;
  s.options.damping = 0.1;
  s.default_frames = 181;  // t = 0 .. 3 s
  s.method = "XPBD tetrahedra (edge distance + volume constraints), small steps; particle-vs-ground contacts "
             "with friction 0.4 and restitution 0.5";
  s.description =
      "Soft ball (radius 1) dropped from height 3 (centre) with a sideways velocity and spin onto the ground "
      "plane y=0; it squashes, bounces and rolls. Simulation mesh: the lattice cells the ball touches (6 tets "
      "per cell); output surface: a UV sphere of radius 0.98 embedded by barycentric coordinates.";
  s.model_source = "procedural (pdeanim tools/sim/scenes.cpp)";
  s.details = {"lattice " + std::to_string(r) + "^3 cells over the ball's box, cell size " + std::to_string(lat.h),
               "density 100, edge compliance 1/(3e4 l), volume compliance V/1e6, damping 0.1/s, 20 substeps per frame"};
  return s;
}

Scene makeCloth(uint32_t r) {
  Scene s;
  s.kind = SceneKind::Cloth;
  const double size = 10.0, tilt = 0.08;
  const Vec3 offset = {0.3, 7.0, -0.2};
  const uint32_t n = r + 1;
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) {
      const double u = size * (static_cast<double>(i) / r - 0.5), w = size * (static_cast<double>(j) / r - 0.5);
      // Tilted about the z axis so the cloth does not land symmetrically.
      s.model.x.push_back({offset.x + u * std::cos(tilt), offset.y + u * std::sin(tilt), offset.z + w});
    }
  auto id = [n](uint32_t i, uint32_t j) { return i + n * j; };
  for (uint32_t j = 0; j < r; ++j)
    for (uint32_t i = 0; i < r; ++i) {
      const uint32_t a = id(i, j), b = id(i + 1, j), c = id(i, j + 1), d = id(i + 1, j + 1);
      s.triangles.insert(s.triangles.end(), {a, c, b, b, c, d});  // normals +y
    }
  const double total_mass = 1.0;
  s.model.inv_mass.assign(s.model.x.size(), static_cast<double>(n) * n / total_mass);
  // Edges (stretch + shear diagonals) and the isometric bending of each interior edge.
  std::map<std::pair<uint32_t, uint32_t>, std::vector<uint32_t>> opposite;
  for (size_t t = 0; t < s.triangles.size(); t += 3)
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = s.triangles[t + e], b = s.triangles[t + (e + 1) % 3], o = s.triangles[t + (e + 2) % 3];
      opposite[{std::min(a, b), std::max(a, b)}].push_back(o);
    }
  const double stretch_compliance = 0.0, shear_compliance = 1e-3, bending_compliance = 3.0;
  for (const auto& kv : opposite) {
    // The quad diagonals resist shear only: softer, so that the sheet can take the
    // Gaussian curvature of the sphere without every triangle being rigid (locking).
    const bool diagonal = kv.first.first % n != kv.first.second % n && kv.first.first / n != kv.first.second / n;
    addDistance(&s.model, kv.first.first, kv.first.second, diagonal ? shear_compliance : stretch_compliance);
  }
  for (const auto& kv : opposite)
    if (kv.second.size() == 2)
      addIsometricBending(&s.model, kv.first.first, kv.first.second, kv.second[0], kv.second[1], bending_compliance);
  s.model.spheres.push_back({{0.0, 3.0, 0.0}, 2.5});
  s.options.substeps = 20;
  s.options.ground = true;
  s.options.ground_y = 0.0;
  s.options.friction = 0.2;
  s.options.contact_margin = 0.02;
  // Damping 1/s: with less, the free corners of the inextensible cloth whip (seen at
  // > 100 m/s with 0.2/s and the cloth hanging from two corners).
  s.options.damping = 1.0;
  for (uint32_t p = 0; p < s.model.particleCount(); ++p) {
    s.surface.node.insert(s.surface.node.end(), {p, p, p, p});
    s.surface.weight.insert(s.surface.weight.end(), {1.0, 0.0, 0.0, 0.0});
  }
  s.default_frames = 151;  // t = 0 .. 2.5 s
  s.method = "XPBD cloth: distance constraints on every triangle edge (compliance 0, the quad diagonals 1e-3) + "
             "isometric bending (compliance 3), small steps; particle-vs-sphere and -ground contacts, friction 0.2";
  s.description =
      "Square cloth 10 x 10 released flat at height 7, slightly tilted, falling onto a static sphere of radius "
      "2.5 (centre (0,3,0), top at 5.5) above the ground plane y=0; it wraps the sphere and its rim folds onto "
      "the ground. Output: the cloth.";
  s.model_source = "procedural square grid (pdeanim tools/sim/scenes.cpp)";
  s.details = {"grid " + std::to_string(n) + "x" + std::to_string(n) + " particles, total mass 1",
               "contact margin 0.02, damping 1/s, 20 substeps per frame"};
  return s;
}

}  // namespace

bool parseScene(const std::string& name, SceneKind* kind) {
  if (name == "twist-bar") *kind = SceneKind::TwistBar;
  else if (name == "drop") *kind = SceneKind::Drop;
  else if (name == "cloth") *kind = SceneKind::Cloth;
  else return false;
  return true;
}

const char* sceneName(SceneKind kind) {
  switch (kind) {
    case SceneKind::TwistBar: return "twist-bar";
    case SceneKind::Drop: return "drop";
    case SceneKind::Cloth: return "cloth";
  }
  return "?";
}

uint32_t defaultResolution(SceneKind kind) {
  switch (kind) {
    case SceneKind::TwistBar: return 6;
    case SceneKind::Drop: return 8;
    case SceneKind::Cloth: return 50;
  }
  return 8;
}

Scene makeScene(SceneKind kind, uint32_t resolution) {
  const uint32_t r = resolution ? resolution : defaultResolution(kind);
  switch (kind) {
    case SceneKind::TwistBar: return makeTwistBar(std::max<uint32_t>(r, 1));
    case SceneKind::Drop: return makeDrop(std::max<uint32_t>(r, 2));
    case SceneKind::Cloth: return makeCloth(std::max<uint32_t>(r, 2));
  }
  return makeTwistBar(r);
}

void surfacePositions(const Scene& scene, const XpbdModel& model, float* out) {
  const uint32_t n = scene.surface.vertexCount();
  for (uint32_t k = 0; k < n; ++k) {
    double p[3] = {0, 0, 0};
    for (int j = 0; j < 4; ++j) {
      const double w = scene.surface.weight[4 * size_t{k} + j];
      if (w == 0.0) continue;
      const Vec3& x = model.x[scene.surface.node[4 * size_t{k} + j]];
      p[0] += w * x.x, p[1] += w * x.y, p[2] += w * x.z;
    }
    for (int a = 0; a < 3; ++a) out[3 * size_t{k} + a] = static_cast<float>(p[a]);
  }
}

SimulateResult simulateScene(const Scene& scene, const SimulateOptions& options) {
  SimulateResult r;
  const uint32_t frames = options.frames ? options.frames : scene.default_frames;
  const uint32_t stride = std::max<uint32_t>(options.frame_stride, 1);
  const uint32_t stored = 1 + (frames - 1) / stride;
  Animation& anim = r.anim;
  anim.vertex_count = scene.surface.vertexCount();
  anim.frame_count = stored;
  anim.fps = options.fps / stride;
  anim.triangles = scene.triangles;
  anim.positions.resize(static_cast<size_t>(stored) * anim.vertex_count * 3);
  r.substeps_per_frame = scene.options.substeps;
  const auto start = std::chrono::steady_clock::now();
  XpbdSolver solver(scene.model, scene.options);
  surfacePositions(scene, solver.model(), anim.frame(0));
  for (uint32_t f = 1; f < stored; ++f) {
    solver.step(stride / options.fps);
    surfacePositions(scene, solver.model(), anim.frame(f));
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace pdeanim::sim
