// The runtime's packed motion knots (codec/motion.h PackedKnots: per part, axis and block
// of knots a minimum and offsets in the fewest bits): the same integers back, and the
// same transforms as the plain Motion arrays, bit for bit.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "runtime/evaluate.h"
#include "runtime/motion.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

// Knot values whose blocks need 1, 2 and 4 bytes: a slow drift, a fast one, jumps near
// the +-2^24 bound, and a last block shorter than the others.
Motion manyKnots(uint32_t parts, uint32_t knots, uint32_t seed) {
  std::mt19937 rng(seed);
  Motion m;
  m.part_count = parts;
  m.knot_count = knots;
  m.knot_step = 1;
  m.rot_exp.assign(parts, -12);
  m.trans_exp = -8;
  for (uint32_t p = 0; p < parts; ++p) m.pivot.push_back({{0.25f * p, -0.5f, 0.125f}});
  m.rot.resize(3ull * parts * knots);
  m.trans.resize(m.rot.size());
  for (uint32_t p = 0; p < parts; ++p)
    for (uint32_t a = 0; a < 3; ++a) {
      int32_t r = static_cast<int32_t>(rng() % 2001) - 1000, t = 0;
      for (uint32_t k = 0; k < knots; ++k) {
        const uint32_t kind = (p + a) % 3;
        r += static_cast<int32_t>(rng() % 21) - 10;                                   // 1 byte
        t += kind == 0 ? static_cast<int32_t>(rng() % 5) - 2                          // 1 byte
                       : kind == 1 ? static_cast<int32_t>(rng() % 4001) - 2000        // 2 bytes
                                   : (k % 7 == 3 ? (1 << 24) - 5 : -(1 << 23)) - t;   // 4 bytes
        m.rot[m.at(p, k) + a] = r;
        m.trans[m.at(p, k) + a] = t;
      }
    }
  return m;
}

TEST(PackedMotion, GivesBackTheStoredValues) {
  for (uint32_t knots : {1u, 2u, 31u, 32u, 33u, 70u}) {
    const Motion m = manyKnots(4, knots, knots);
    PackedKnots rot, trans;
    rot.pack(m.rot, m.part_count, m.knot_count);
    trans.pack(m.trans, m.part_count, m.knot_count);
    for (uint32_t p = 0; p < m.part_count; ++p)
      for (uint32_t k = 0; k < m.knot_count; ++k)
        for (int a = 0; a < 3; ++a) {
          ASSERT_EQ(rot.at(p, k, a), m.rot[m.at(p, k) + a]) << knots << " " << p << " " << k << " " << a;
          ASSERT_EQ(trans.at(p, k, a), m.trans[m.at(p, k) + a]) << knots << " " << p << " " << k << " " << a;
        }
    // Slowly drifting rotations take about a byte a value, not four (over whole blocks).
    if (knots >= 32) {
      EXPECT_LT(rot.bytes(), 2 * m.rot.size()) << knots;
    }
  }
}

TEST(PackedMotion, TransformsEqualThePlainArrays) {
  const Motion m = manyKnots(5, 70, 3);
  PackedKnots rot, trans;
  rot.pack(m.rot, m.part_count, m.knot_count);
  trans.pack(m.trans, m.part_count, m.knot_count);
  std::vector<PartTransform> a, b;
  for (int i = 0; i <= 400; ++i) {
    const double t = 0.5 + i * (69.0 / 30.0) / 400.0 + (i % 3 == 0 ? 1e-7 : 0.0);
    motionAt(m, 0.5, 30.0, t, &a);
    motionAt(m, rot, trans, 0.5, 30.0, t, &b);
    ASSERT_EQ(a.size(), b.size());
    ASSERT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(PartTransform)), 0) << t;
  }
}

// The Evaluator holds packed knots: its fused positions equal the local positions moved
// by the plain arrays' transforms (applyMotion), bit for bit, at any t.
TEST(PackedMotion, EvaluatorMatchesPlainMotion) {
  Encoded e = fixtures::motionEncoded();
  const uint32_t knots = 70;
  Motion m = manyKnots(2, knots, 5);
  m.vertex_part = e.motion.vertex_part;
  for (int32_t& q : m.trans) q /= 4096;  // keep the parts near the scene
  e.motion = m;
  e.header.frame_count = knots;
  e.header.fps = 30.0;
  e.header.t_end = (knots - 1) / 30.0;
  e.segments[0].t1 = e.header.t_end;
  Evaluator ev;
  ASSERT_TRUE(ev.init(e).ok());
  std::vector<float> fused(3 * static_cast<size_t>(e.header.vertex_count)), two(fused.size());
  std::vector<PartTransform> tr;
  for (int i = 0; i <= 200; ++i) {
    const double t = e.header.t_end * i / 200.0;
    ASSERT_TRUE(ev.evaluate(t, fused.data()).ok());
    ASSERT_TRUE(ev.evaluateSegment(0, t / e.header.t_end, two.data()).ok());
    motionAt(m, e.header.t_start, e.header.fps, t, &tr);
    applyMotion(m, tr, two.data());
    ASSERT_EQ(fused, two) << t;
  }
  // Smaller than the plain int32 arrays would be.
  EXPECT_LT(ev.memoryBreakdown().motion, (m.rot.size() + m.trans.size()) * sizeof(int32_t));
}

}  // namespace
}  // namespace pdeanim
