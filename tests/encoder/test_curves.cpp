// codec/curves: automatic curve extraction, splitChain, coversExactlyOnce. The meshes
// are built here (grids, a subdivided cube, a UV sphere, non-manifold fans).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

#include "codec/curves.h"

namespace pdeanim {
namespace {

struct TestMesh {
  std::vector<float> positions;
  std::vector<uint32_t> triangles;
  uint32_t vertexCount() const { return static_cast<uint32_t>(positions.size() / 3); }
  uint32_t addVertex(double x, double y, double z) {
    positions.push_back(static_cast<float>(x));
    positions.push_back(static_cast<float>(y));
    positions.push_back(static_cast<float>(z));
    return vertexCount() - 1;
  }
  void addTriangle(uint32_t a, uint32_t b, uint32_t c) { triangles.insert(triangles.end(), {a, b, c}); }
};

// width x height vertices in the plane z = 0, vertex (i, j) = index first + j * width + i,
// each quad split along one diagonal. angle rotates the grid in its plane.
void addGrid(TestMesh* mesh, uint32_t width, uint32_t height, double x0 = 0.0, double angle = 0.0) {
  const uint32_t first = mesh->vertexCount();
  const double c = std::cos(angle), s = std::sin(angle);
  for (uint32_t j = 0; j < height; ++j)
    for (uint32_t i = 0; i < width; ++i) mesh->addVertex(x0 + c * i - s * j, s * i + c * j, 0.0);
  for (uint32_t j = 0; j + 1 < height; ++j)
    for (uint32_t i = 0; i + 1 < width; ++i) {
      const uint32_t a = first + j * width + i;
      mesh->addTriangle(a, a + 1, a + width + 1);
      mesh->addTriangle(a, a + width + 1, a + width);
    }
}

// The surface of an n x n x n cube of quads: a closed genus-0 mesh.
TestMesh subdividedCube(int n) {
  TestMesh mesh;
  std::map<std::tuple<int, int, int>, uint32_t> index;
  auto vertex = [&](int x, int y, int z) {
    auto [it, inserted] = index.emplace(std::make_tuple(x, y, z), 0u);
    if (inserted) it->second = mesh.addVertex(x, y, z);
    return it->second;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side <= n; side += n)
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
          uint32_t q[4];
          const int corners[4][2] = {{a, b}, {a + 1, b}, {a + 1, b + 1}, {a, b + 1}};
          for (int k = 0; k < 4; ++k) {
            int p[3];
            p[axis] = side;
            p[(axis + 1) % 3] = corners[k][0];
            p[(axis + 2) % 3] = corners[k][1];
            q[k] = vertex(p[0], p[1], p[2]);
          }
          mesh.addTriangle(q[0], q[1], q[2]);
          mesh.addTriangle(q[0], q[2], q[3]);
        }
  return mesh;
}

// rings x segments UV sphere with two pole vertices.
TestMesh uvSphere(uint32_t rings, uint32_t segments) {
  TestMesh mesh;
  const double pi = std::acos(-1.0);
  const uint32_t south = mesh.addVertex(0, 0, -1);
  for (uint32_t r = 0; r < rings; ++r) {
    const double theta = pi * (r + 1) / (rings + 1);
    for (uint32_t s = 0; s < segments; ++s) {
      const double phi = 2 * pi * s / segments;
      mesh.addVertex(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), -std::cos(theta));
    }
  }
  const uint32_t north = mesh.addVertex(0, 0, 1);
  auto at = [&](uint32_t r, uint32_t s) { return 1 + r * segments + s % segments; };
  for (uint32_t s = 0; s < segments; ++s) {
    mesh.addTriangle(south, at(0, s + 1), at(0, s));
    mesh.addTriangle(north, at(rings - 1, s), at(rings - 1, s + 1));
    for (uint32_t r = 0; r + 1 < rings; ++r) {
      mesh.addTriangle(at(r, s), at(r, s + 1), at(r + 1, s + 1));
      mesh.addTriangle(at(r, s), at(r + 1, s + 1), at(r + 1, s));
    }
  }
  return mesh;
}

std::set<std::pair<uint32_t, uint32_t>> edgeSet(const std::vector<uint32_t>& triangles) {
  std::set<std::pair<uint32_t, uint32_t>> edges;
  for (size_t t = 0; t < triangles.size(); t += 3)
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = triangles[t + e], b = triangles[t + (e + 1) % 3];
      if (a != b) edges.insert({std::min(a, b), std::max(a, b)});
    }
  return edges;
}

// The extractCurves contract: exact cover, consecutive vertices share an edge, no empty
// chains, lengths <= target.
void expectValidChains(const TestMesh& mesh, const std::vector<Chain>& chains, uint32_t target) {
  EXPECT_TRUE(coversExactlyOnce(mesh.vertexCount(), chains));
  const auto edges = edgeSet(mesh.triangles);
  for (const Chain& chain : chains) {
    ASSERT_FALSE(chain.empty());
    EXPECT_LE(chain.size(), target);
    for (size_t i = 1; i < chain.size(); ++i) {
      const auto edge = std::make_pair(std::min(chain[i - 1], chain[i]), std::max(chain[i - 1], chain[i]));
      EXPECT_TRUE(edges.count(edge)) << "chain step " << chain[i - 1] << " -> " << chain[i] << " is not an edge";
    }
  }
}

std::vector<Chain> extract(const TestMesh& mesh, uint32_t target) {
  CurveOptions options;
  options.target_length = target;
  return extractCurves(mesh.vertexCount(), mesh.triangles, mesh.positions.data(), options);
}

double fullLengthFraction(const std::vector<Chain>& chains, uint32_t target) {
  size_t full = 0;
  for (const Chain& c : chains) full += c.size() == target;
  return chains.empty() ? 0.0 : static_cast<double>(full) / chains.size();
}

// Fraction of chains whose vertices all lie on one grid row (j constant).
double straightRowFraction(const std::vector<Chain>& chains, uint32_t width) {
  size_t straight = 0;
  for (const Chain& c : chains) {
    bool same_row = true;
    for (const uint32_t v : c) same_row = same_row && v / width == c[0] / width;
    straight += same_row;
  }
  return chains.empty() ? 0.0 : static_cast<double>(straight) / chains.size();
}

TEST(CurvesTest, GridRowsAreFullLengthAndStraight) {
  TestMesh mesh;
  addGrid(&mesh, 12, 8);
  const auto chains = extract(mesh, 12);
  expectValidChains(mesh, chains, 12);
  EXPECT_GE(fullLengthFraction(chains, 12), 0.8);
  EXPECT_GE(straightRowFraction(chains, 12), 0.8);
  EXPECT_EQ(chains.size(), 8u);  // exactly the rows
}

TEST(CurvesTest, SquareGridGivesRows) {
  // A square grid has no principal axis (equal top variances): the coordinate-axis
  // fallback applies and the chains must still be rows.
  TestMesh mesh;
  addGrid(&mesh, 16, 16);
  const auto chains = extract(mesh, 16);
  expectValidChains(mesh, chains, 16);
  EXPECT_GE(fullLengthFraction(chains, 16), 0.8);
  EXPECT_GE(straightRowFraction(chains, 16), 0.8);
}

TEST(CurvesTest, RotatedElongatedGridFollowsPrincipalAxis) {
  TestMesh mesh;
  addGrid(&mesh, 30, 6, 0.0, 0.6);  // rows 30 long, rotated 0.6 rad in the plane
  const auto chains = extract(mesh, 30);
  expectValidChains(mesh, chains, 30);
  EXPECT_GE(fullLengthFraction(chains, 30), 0.8);
  EXPECT_GE(straightRowFraction(chains, 30), 0.8);
}

TEST(CurvesTest, GridLongerThanTargetGivesMostlyFullChains) {
  TestMesh mesh;
  addGrid(&mesh, 40, 10);
  const auto chains = extract(mesh, 10);
  expectValidChains(mesh, chains, 10);
  EXPECT_GE(fullLengthFraction(chains, 10), 0.9);
}

TEST(CurvesTest, ClosedCubeIsCoveredOnce) {
  const TestMesh mesh = subdividedCube(8);  // 386 vertices
  for (uint32_t target : {1u, 5u, 12u, 40u}) {
    const auto chains = extract(mesh, target);
    expectValidChains(mesh, chains, target);
    if (target == 12) {
      EXPECT_GE(fullLengthFraction(chains, 12), 0.6);
      // Few tiny chains: mean length close to the target.
      EXPECT_GE(static_cast<double>(mesh.vertexCount()) / chains.size(), 9.0);
    }
  }
}

TEST(CurvesTest, UvSphereIsCoveredOnce) {
  const TestMesh mesh = uvSphere(15, 24);
  for (uint32_t target : {3u, 12u, 70u}) {
    const auto chains = extract(mesh, target);
    expectValidChains(mesh, chains, target);
  }
  const auto chains = extract(mesh, 12);
  EXPECT_GE(static_cast<double>(mesh.vertexCount()) / chains.size(), 8.0);
}

TEST(CurvesTest, TwoSeparateGrids) {
  TestMesh mesh;
  addGrid(&mesh, 10, 5);
  addGrid(&mesh, 10, 7, 100.0);
  const auto chains = extract(mesh, 10);
  expectValidChains(mesh, chains, 10);
  EXPECT_EQ(chains.size(), 12u);
  for (const Chain& c : chains) {
    const bool first_grid = c[0] < 50;
    for (const uint32_t v : c) EXPECT_EQ(v < 50, first_grid);  // never crosses components
  }
}

TEST(CurvesTest, IsolatedVerticesBecomeSingleChains) {
  TestMesh mesh;
  const uint32_t lonely_a = mesh.addVertex(-5, 0, 0);
  addGrid(&mesh, 6, 4);
  const uint32_t lonely_b = mesh.addVertex(50, 50, 0);
  const auto chains = extract(mesh, 6);
  expectValidChains(mesh, chains, 6);
  size_t singles = 0;
  for (const Chain& c : chains)
    if (c.size() == 1 && (c[0] == lonely_a || c[0] == lonely_b)) ++singles;
  EXPECT_EQ(singles, 2u);
  // No triangles at all: every vertex is its own chain.
  TestMesh points;
  for (int i = 0; i < 5; ++i) points.addVertex(i, 0, 0);
  const auto single = extract(points, 12);
  EXPECT_EQ(single.size(), 5u);
  expectValidChains(points, single, 12);
}

TEST(CurvesTest, NonManifoldFanAndDegenerateTriangles) {
  // Three triangles sharing edge 0-1, plus degenerate ones and a repeated triangle.
  TestMesh mesh;
  mesh.addVertex(0, 0, 0);
  mesh.addVertex(1, 0, 0);
  mesh.addVertex(0.5, 1, 0);
  mesh.addVertex(0.5, -1, 0);
  mesh.addVertex(0.5, 0, 1);
  mesh.addVertex(2, 0, 0);
  mesh.addTriangle(0, 1, 2);
  mesh.addTriangle(1, 0, 3);
  mesh.addTriangle(0, 1, 4);
  mesh.addTriangle(0, 1, 2);  // duplicate
  mesh.addTriangle(1, 5, 5);  // degenerate: only edge 1-5
  mesh.addTriangle(4, 4, 4);  // degenerate: no edge
  for (uint32_t target : {1u, 2u, 3u, 4u, 6u}) {
    const auto chains = extract(mesh, target);
    expectValidChains(mesh, chains, target);
  }
  // Non-manifold edge inside a bigger mesh: a fin on a grid.
  TestMesh finned;
  addGrid(&finned, 8, 8);
  const uint32_t apex = finned.addVertex(3.5, 3, 2);
  finned.addTriangle(3 * 8 + 3, 3 * 8 + 4, apex);  // third triangle on edge (3,3)-(4,3)
  const auto chains = extract(finned, 8);
  expectValidChains(finned, chains, 8);
}

TEST(CurvesTest, CoincidentVerticesAndNullPositions) {
  TestMesh mesh;
  addGrid(&mesh, 5, 5);
  std::fill(mesh.positions.begin(), mesh.positions.end(), 1.0f);  // every edge has length 0
  expectValidChains(mesh, extract(mesh, 5), 5);
  CurveOptions options;
  options.target_length = 5;
  const auto chains = extractCurves(mesh.vertexCount(), mesh.triangles, nullptr, options);
  expectValidChains(mesh, chains, 5);
}

TEST(CurvesTest, TargetZeroMeansOne) {
  TestMesh mesh;
  addGrid(&mesh, 3, 3);
  const auto chains = extract(mesh, 0);
  EXPECT_EQ(chains.size(), 9u);
  expectValidChains(mesh, chains, 1);
}

TEST(CurvesTest, EmptyMesh) {
  CurveOptions options;
  EXPECT_TRUE(extractCurves(0, {}, nullptr, options).empty());
}

TEST(CurvesTest, Deterministic) {
  const TestMesh mesh = uvSphere(20, 31);
  EXPECT_EQ(extract(mesh, 12), extract(mesh, 12));
  EXPECT_EQ(extract(mesh, 70), extract(mesh, 70));
}

TEST(CurvesTest, HundredThousandVerticesIsFast) {
  TestMesh mesh;
  addGrid(&mesh, 317, 317);  // 100,489 vertices
  // Jitter so the mesh is not perfectly regular (every step has a real choice).
  for (size_t i = 0; i < mesh.positions.size(); ++i)
    mesh.positions[i] += 0.2f * static_cast<float>(std::sin(static_cast<double>(i) * 12.9898) * 0.5);
  const auto start = std::chrono::steady_clock::now();
  const auto chains = extract(mesh, 12);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("extractCurves: %u vertices, %zu chains, %.3f s\n", mesh.vertexCount(), chains.size(), seconds);
  // Not a speed target (those live in benchmarks): a guard against a quadratic
  // algorithm, which would take minutes here; ~0.1 s is normal.
  EXPECT_LT(seconds, 10.0);
  EXPECT_TRUE(coversExactlyOnce(mesh.vertexCount(), chains));
  EXPECT_GE(static_cast<double>(mesh.vertexCount()) / chains.size(), 9.0);
}

TEST(CurvesTest, HighDegreeFanIsFast) {
  // One centre vertex shared by 100k triangles: neighbour scans around it must not make
  // the extraction quadratic.
  TestMesh mesh;
  const uint32_t rim = 100000;
  const uint32_t centre = mesh.addVertex(0, 0, 0);
  const double pi = std::acos(-1.0);
  for (uint32_t i = 0; i < rim; ++i) mesh.addVertex(std::cos(2 * pi * i / rim), std::sin(2 * pi * i / rim), 0);
  for (uint32_t i = 0; i < rim; ++i) mesh.addTriangle(centre, 1 + i, 1 + (i + 1) % rim);
  const auto start = std::chrono::steady_clock::now();
  const auto chains = extract(mesh, 12);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("extractCurves fan: %zu chains, %.3f s\n", chains.size(), seconds);
  EXPECT_LT(seconds, 10.0);  // a guard against quadratic neighbour scans, not a speed target
  expectValidChains(mesh, chains, 12);
}

TEST(SplitChainTest, NearlyEqualConsecutivePieces) {
  Chain chain(10);
  for (uint32_t i = 0; i < 10; ++i) chain[i] = 100 + i;
  const auto pieces = splitChain(chain, 3);
  ASSERT_EQ(pieces.size(), 3u);
  EXPECT_EQ(pieces[0], (Chain{100, 101, 102, 103}));
  EXPECT_EQ(pieces[1], (Chain{104, 105, 106}));
  EXPECT_EQ(pieces[2], (Chain{107, 108, 109}));
  EXPECT_EQ(splitChain(chain, 1), std::vector<Chain>{chain});
  EXPECT_EQ(splitChain(chain, 0), std::vector<Chain>{chain});  // parts < 1 treated as 1
  const auto many = splitChain(chain, 25);  // no empty pieces
  ASSERT_EQ(many.size(), 10u);
  for (uint32_t i = 0; i < 10; ++i) EXPECT_EQ(many[i], Chain{100 + i});
  EXPECT_TRUE(splitChain(Chain{}, 3).empty());
  for (uint32_t parts = 1; parts <= 10; ++parts) {
    Chain joined;
    size_t min_size = 100, max_size = 0;
    for (const Chain& p : splitChain(chain, parts)) {
      joined.insert(joined.end(), p.begin(), p.end());
      min_size = std::min(min_size, p.size());
      max_size = std::max(max_size, p.size());
    }
    EXPECT_EQ(joined, chain);
    EXPECT_LE(max_size - min_size, 1u);
  }
}

TEST(CoversExactlyOnceTest, DetectsGapsDuplicatesAndRange) {
  EXPECT_TRUE(coversExactlyOnce(4, {{0, 1}, {3, 2}}));
  EXPECT_TRUE(coversExactlyOnce(4, {{0, 1}, {}, {3, 2}}));
  EXPECT_FALSE(coversExactlyOnce(4, {{0, 1}, {3}}));        // 2 missing
  EXPECT_FALSE(coversExactlyOnce(4, {{0, 1, 2}, {3, 1}}));  // 1 twice
  EXPECT_FALSE(coversExactlyOnce(4, {{0, 1, 2, 3, 4}}));    // 4 out of range
  EXPECT_TRUE(coversExactlyOnce(0, {}));
}

}  // namespace
}  // namespace pdeanim
