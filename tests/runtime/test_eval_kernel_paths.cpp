// The Evaluator's kernel paths agree bit for bit (spec §12.8): a curve of one Value
// chain per axis is evaluated in one pass over its points when it is short and in
// per-axis passes when it is long or when evaluateRange asks for part of the vertices.
// evaluate() and evaluateRange() over two halves must give the same bytes, with and
// without offsets and motion parts, on files holding both short and long curves.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "codec/encode_file.h"
#include "format/pdeanim_format.h"
#include "runtime/evaluate.h"
#include "runtime/evaluate_internal.h"
#include "tests/encode_fixtures.h"
#include "tools/sim/procedural.h"

namespace pdeanim {
namespace {

Encoded barEncoded(sim::Motion motion, int parts, double max_error) {
  return testing_fixtures::encodedBar(motion, parts, max_error, 17, 48, 16);
}

TEST(EvalKernelPaths, ShortAndLongCurvesGiveTheRangedPassesBits) {
  struct Case {
    sim::Motion motion;
    int parts;
    double max_error;
  };
  bool saw_short = false, saw_long = false, saw_offsets = false, saw_parts = false;
  for (const Case& c : {Case{sim::Motion::Noise, -1, 1e-3}, Case{sim::Motion::Noise, 0, 1e-3},
                        Case{sim::Motion::Wave, -1, 1e-2}, Case{sim::Motion::Twist, 0, 1e-2},
                        Case{sim::Motion::Bend, -1, 1e-3}}) {
    const Encoded e = barEncoded(c.motion, c.parts, c.max_error);
    for (const Curve& curve : e.curves) {
      (curve.vertices.size() < 8 ? saw_short : saw_long) = true;
      if (!curve.offsets.empty()) saw_offsets = true;
    }
    if (!e.motion.vertex_part.empty()) saw_parts = true;
    Evaluator ev;
    ASSERT_TRUE(ev.init(e).ok());
    const uint32_t v = ev.vertexCount(), half = v / 2;
    std::vector<float> whole(3 * static_cast<size_t>(v)), ranged(whole.size());
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> pick(ev.timeStart(), ev.timeEnd());
    for (int i = 0; i < 32; ++i) {
      const double t = i < 4 ? ev.timeStart() + i / 24.0 : pick(rng);
      ASSERT_TRUE(ev.evaluate(t, whole.data()).ok());
      std::memset(ranged.data(), 0xA5, ranged.size() * sizeof(float));
      ASSERT_TRUE(ev.core().evaluateRange(t, 0, half, ranged.data()).ok());
      ASSERT_TRUE(ev.core().evaluateRange(t, half, v - half, ranged.data()).ok());
      ASSERT_EQ(std::memcmp(whole.data(), ranged.data(), whole.size() * sizeof(float)), 0)
          << "motion " << int(c.motion) << ", parts " << c.parts << ", bound " << c.max_error << ", t = " << t;
    }
  }
  EXPECT_TRUE(saw_short);
  EXPECT_TRUE(saw_long);
  EXPECT_TRUE(saw_offsets);
  EXPECT_TRUE(saw_parts);
}

}  // namespace
}  // namespace pdeanim
