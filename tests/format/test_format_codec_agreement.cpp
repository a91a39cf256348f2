// What the format accepts, the codec's Evaluator evaluates: the format's invariants and
// limits must not be looser than the evaluator's, and the spec's worked example
// ("Worked example") must evaluate to the numbers the spec prints.
#include <gtest/gtest.h>

#include "runtime/evaluate.h"
#include "format/pdeanim_format.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

TEST(FormatCodecAgreement, EvaluatorAcceptsTheFixtures) {
  for (const Encoded& e : {fixtures::minimalEncoded(), fixtures::tinyEncoded(), fixtures::largerEncoded()}) {
    ASSERT_TRUE(validateEncoded(e).ok());
    const std::vector<uint8_t> bytes = fixtures::writeBytes(e, 19);
    Encoded back;
    ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok());
    Evaluator ev;
    const Status s = ev.init(back);
    EXPECT_TRUE(s.ok()) << s.toString();
    std::vector<float> p(3 * back.header.vertex_count);
    for (double t : {back.header.t_start, 0.3, 0.5, 1.1, back.header.t_end})
      EXPECT_TRUE(ev.evaluate(t, p.data()).ok()) << t;
  }
}

TEST(FormatCodecAgreement, WorkedExampleOfTheSpec) {
  // spec/pdeanim-format.md, "Worked example": x = u + tau/2, y = u^2, z = 0 at t = 0.5.
  std::vector<uint8_t> bytes;
  ASSERT_TRUE(readFile(std::string(PDEANIM_TEST_DATA_DIR) + "/v1.0/minimal.pdeanim", &bytes).ok());
  Encoded e;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &e).ok());
  Evaluator ev;
  ASSERT_TRUE(ev.init(e).ok());
  float p[9];
  ASSERT_TRUE(ev.evaluate(0.5, p).ok());
  const double u1 = 128.0 / 255.0;
  const double expected[9] = {0.25, 0, 0, u1 + 0.25, u1 * u1, 0, 1.25, 1, 0};
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(p[i], expected[i], 1e-6) << i;
}

}  // namespace
}  // namespace pdeanim
