// Knots held a byte each (EvaluatorOptions::packed_knots, the default): a segment whose
// knots take at most 256 distinct values holds an index per knot into a table of them.
// The positions are those of the knots held as binary32, bit for bit, at frame times,
// between them and beyond the ends, in whole and windowed segments and across segments
// whose chains continue; the knots take fewer bytes.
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

Encoded barEncoded(sim::Motion motion, int parts, double max_error) {  // three segments: continued chains
  return testing_fixtures::encodedBar(motion, parts, max_error, 15, 72, 24);
}

std::vector<double> times(const Evaluator& ev) {
  std::vector<double> t;
  for (int f = 0; f < 72; f += 5) t.push_back(ev.timeStart() + f / 24.0);  // frame times (fps 24 or not: any t)
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> pick(ev.timeStart() - 0.1, ev.timeEnd() + 0.1);
  for (int i = 0; i < 24; ++i) t.push_back(pick(rng));
  t.push_back(ev.timeEnd());
  return t;
}

TEST(PackedKnots, SamePositionsAsBinary32KnotsInFewerBytes) {
  struct Case {
    sim::Motion motion;
    int parts;
    double max_error;
  };
  for (const Case& c : {Case{sim::Motion::Noise, -1, 1e-3}, Case{sim::Motion::Wave, 0, 1e-3},
                        Case{sim::Motion::Twist, -1, 1e-2}}) {
    const Encoded e = barEncoded(c.motion, c.parts, c.max_error);
    ASSERT_GE(e.segments.size(), 2u);
    EvaluatorOptions plain;
    plain.packed_knots = false;
    Evaluator packed, binary32;
    ASSERT_TRUE(packed.init(e).ok());
    ASSERT_TRUE(binary32.init(e, plain).ok());
    EXPECT_LT(packed.memoryBreakdown().knots, binary32.memoryBreakdown().knots);
    const uint32_t v = packed.vertexCount();
    std::vector<float> a(3 * static_cast<size_t>(v)), b(a.size());
    for (double t : times(packed)) {
      ASSERT_TRUE(packed.evaluate(t, a.data()).ok());
      ASSERT_TRUE(binary32.evaluate(t, b.data()).ok());
      ASSERT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0)
          << "motion " << int(c.motion) << ", bound " << c.max_error << ", t = " << t;
    }
    // A window of each segment (its knots packed again): the same positions inside it.
    for (uint32_t s = 0; s < e.segments.size(); ++s) {
      const Segment& seg = e.segments[s];
      if (seg.grid) continue;
      const double lo = seg.t0 + 0.3 * (seg.t1 - seg.t0), hi = seg.t0 + 0.55 * (seg.t1 - seg.t0);
      ASSERT_TRUE(packed.core().windowSegment(s, lo, hi).ok());
      ASSERT_TRUE(binary32.core().windowSegment(s, lo, hi).ok());
      EXPECT_LE(packed.memoryBreakdown().knots, binary32.memoryBreakdown().knots);
      for (int i = 0; i <= 8; ++i) {
        const double t = lo + (hi - lo) * i / 8.0;
        ASSERT_TRUE(packed.evaluate(t, a.data()).ok());
        ASSERT_TRUE(binary32.evaluate(t, b.data()).ok());
        ASSERT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0) << "segment " << s << " window, t = " << t;
      }
    }
  }
}

}  // namespace
}  // namespace pdeanim
