// Value-only (Catmull-Rom) knots, format 2.2 (spec 12.6, time kinds 8-10): the 'SEGM'
// round trip with terms of 4 and of 8 values (byte planes and "Q_Stream"), the version
// rule, corrupt chains, and the Evaluator against a direct double-precision Catmull-Rom
// evaluation, C1 at interior knots and across ValueCont.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "runtime/evaluate.h"
#include "format/payloads.h"
#include "format/pdeanim_format.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using fixtures::writeBytes;

uint16_t minorOf(const std::vector<uint8_t>& file) { return static_cast<uint16_t>(file[10] | (file[11] << 8)); }

TEST(FormatValue, RoundTripsInBothCodings) {
  const Encoded e = fixtures::valueEncoded();
  ASSERT_TRUE(validateEncoded(e).ok()) << validateEncoded(e).toString();
  for (QCodingChoice coding : {QCodingChoice::Planes, QCodingChoice::Coded, QCodingChoice::Auto}) {
    for (int level : {0, 19}) {
      const std::vector<uint8_t> bytes = writeBytes(e, level, coding);
      ASSERT_FALSE(bytes.empty());
      EXPECT_EQ(minorOf(bytes), 2u) << "a file with kinds 8-10 is version 2.2";
      Encoded back;
      const Status s = readEncoded(bytes.data(), bytes.size(), &back);
      ASSERT_TRUE(s.ok()) << s.toString();
      EXPECT_TRUE(encodedEqual(back, e));
      // Random access decodes each segment alone.
      RandomAccessReader index;
      ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok());
      for (size_t i = 0; i < e.segments.size(); ++i) {
        Segment seg;
        ASSERT_TRUE(index.loadSegment(i, &seg).ok());
        EXPECT_EQ(seg.terms.size(), e.segments[i].terms.size());
      }
    }
  }
  // Files without them keep their version.
  EXPECT_LE(minorOf(writeBytes(fixtures::tinyEncoded(), 0)), 1u);
}

TEST(FormatValue, PayloadStoresFourValuesPerValueTerm) {
  // Byte planes hold sum J values: 8 per Hermite/other term, 4 per ValueStart/ValueKnot.
  const Encoded e = fixtures::valueEncoded();
  const Segment& s = e.segments[0];
  std::vector<uint8_t> value_payload, hermite_payload;
  encodeSegment(s, QCoding::Planes, &value_payload);
  Segment h = s;  // the same terms as Hermite kinds store 8 values each
  for (Term& t : h.terms) {
    if (t.time == TimeKind::ValueStart) t.time = TimeKind::HermiteStart;
    if (t.time == TimeKind::ValueKnot) t.time = TimeKind::HermiteEnd;
  }
  encodeSegment(h, QCoding::Planes, &hermite_payload);
  uint64_t value_terms = 0;
  for (const Term& t : s.terms) value_terms += t.time == TimeKind::ValueStart || t.time == TimeKind::ValueKnot;
  ASSERT_EQ(value_terms, 3u);
  // Same header fields, so the difference is 4 values per Value term per plane.
  EXPECT_LT(value_payload.size(), hermite_payload.size());
  EXPECT_EQ((hermite_payload.size() - value_payload.size()) % (4 * value_terms), 0u);
  Segment back;
  ASSERT_TRUE(decodeSegment(value_payload.data(), value_payload.size(), 3, Limits(), kFormatVersionMinor, &back).ok());
  for (size_t i = 0; i < s.terms.size(); ++i) EXPECT_EQ(back.terms[i].q, s.terms[i].q) << i;
}

TEST(FormatValue, OlderVersionLabelIsCorrupt) {
  // The version field is outside every checksum: relabel a 2.2 file 2.1 and 2.0.
  for (QCodingChoice coding : {QCodingChoice::Planes, QCodingChoice::Coded}) {
    std::vector<uint8_t> bytes = writeBytes(fixtures::valueEncoded(), 0, coding);
    ASSERT_FALSE(bytes.empty());
    for (uint8_t minor : {1, 0}) {
      if (coding == QCodingChoice::Coded && minor == 0) continue;  // "Q_Bytes" 5 is refused first
      bytes[10] = minor;
      Encoded back;
      EXPECT_EQ(readEncoded(bytes.data(), bytes.size(), &back).code(), ErrorCode::Corrupt) << int(minor);
      RandomAccessReader index;
      if (index.open(bytes.data(), bytes.size()).ok()) {
        Segment seg;
        EXPECT_EQ(index.loadSegment(0, &seg).code(), ErrorCode::Corrupt);
      }
      StreamDecoder dec;
      Status s = dec.feed(bytes.data(), bytes.size());
      if (s.ok()) s = dec.finish();
      EXPECT_EQ(s.code(), ErrorCode::Corrupt) << int(minor);
    }
  }
}

Term* valueTerm(Encoded* e, size_t segment, size_t k) {  // term k of the Value chain (c2 y)
  Segment& s = e->segments[segment];
  return &s.terms[s.term_offsets[7] + k];
}

TEST(FormatValue, CorruptChainsAreRefused) {
  const struct {
    const char* name;
    void (*apply)(Encoded*);
  } mutations[] = {
      {"ValueCont in segment 0", [](Encoded* e) { valueTerm(e, 0, 0)->time = TimeKind::ValueCont; valueTerm(e, 0, 0)->q = {}; valueTerm(e, 0, 0)->step_exp = 0; }},
      {"ValueKnot in a Hermite chain", [](Encoded* e) { valueTerm(e, 0, 0)->time = TimeKind::HermiteStart; }},
      {"HermiteEnd in a Value chain", [](Encoded* e) { valueTerm(e, 0, 1)->time = TimeKind::HermiteEnd; }},
      {"HermiteCont after a Value chain", [](Encoded* e) { valueTerm(e, 1, 0)->time = TimeKind::HermiteCont; }},
      {"ValueKnot first", [](Encoded* e) { valueTerm(e, 0, 0)->time = TimeKind::ValueKnot; valueTerm(e, 0, 0)->m = 0.25f; }},
      {"Value knots not increasing", [](Encoded* e) { valueTerm(e, 0, 1)->m = 1.0f; }},
      {"Value chain ends before 1", [](Encoded* e) { valueTerm(e, 2, 1)->m = 0.5f; }},
      {"ValueKnot with q[4]", [](Encoded* e) { valueTerm(e, 0, 1)->q[4] = 1; }},
      {"ValueCont with step", [](Encoded* e) { valueTerm(e, 1, 0)->step_exp = -3; }},
      {"ValueCont after a one-knot ValueCont chain",
       [](Encoded* e) {  // segment 1's chain becomes ValueCont + 1 knot: segment 2 may not continue it
         Segment& s = e->segments[1];
         s.terms.erase(s.terms.begin() + s.term_offsets[7] + 1);
         for (size_t i = 8; i < s.term_offsets.size(); ++i) --s.term_offsets[i];
       }},
      {"time kind 7", [](Encoded* e) { e->segments[0].terms[1].time = static_cast<TimeKind>(7); }},
      {"time kind 11", [](Encoded* e) { e->segments[0].terms[1].time = static_cast<TimeKind>(11); }},
  };
  for (const auto& m : mutations) {
    Encoded e = fixtures::valueEncoded();
    m.apply(&e);
    EXPECT_EQ(validateEncoded(e).code(), ErrorCode::Corrupt) << m.name;
    std::vector<uint8_t> out;
    EXPECT_FALSE(writeEncoded(e, WriteOptions(), &out).ok()) << m.name;
    Evaluator ev;  // the Evaluator refuses what it can see without validation
    const Status s = ev.init(e);
    const std::string name = m.name;
    if (name != "ValueKnot with q[4]" && name != "ValueCont with step") {  // (ignored fields)
      EXPECT_FALSE(s.ok()) << m.name;
    }
  }
  // The byte decoder refuses undefined kinds on its own.
  Encoded e = fixtures::valueEncoded();
  std::vector<uint8_t> payload;
  encodeSegment(e.segments[0], QCoding::Planes, &payload);
  const size_t kinds = 8 + 8 + 4 + 4 + 9 + e.segments[0].terms.size();  // t0 t1 frames, 9 one-byte counts, bases
  ASSERT_LT(kinds + 1, payload.size());
  ASSERT_EQ(payload[kinds + 1], static_cast<uint8_t>(e.segments[0].terms[1].time));
  payload[kinds + 1] = 7;
  Segment back;
  EXPECT_EQ(decodeSegment(payload.data(), payload.size(), 3, Limits(), true, &back).code(), ErrorCode::Corrupt);
}

// --- Evaluation ---------------------------------------------------------------------

// One curve of one vertex (S = 1, u, u^2, u^3 at u = 0: only S_0 counts), one Value chain
// per axis over `segments` segments of `knots` knots each; positions = the chain values.
Encoded valueChainFile(uint32_t segments, uint32_t knots, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int32_t> val(-4000, 4000);
  Encoded e;
  Header& h = e.header;
  h.vertex_count = 1;
  h.curve_count = 1;
  h.segment_count = segments;
  h.fps = 10.0;
  h.frame_count = 10 * segments + 1;
  h.t_start = 0.0;
  h.t_end = static_cast<double>(segments);
  h.u_bits = 8;
  Curve c;
  c.vertices.assign(1, 0);
  c.uq = {0};
  for (auto& axis : c.bases) axis = {SpaceBasis{SpaceKind::Poly, 0.0f}};
  e.curves = {c};
  for (uint32_t g = 0; g < segments; ++g) {
    Segment s;
    s.t0 = g;
    s.t1 = g + 1.0;
    s.frame_begin = 10 * g;
    s.frame_end = 10 * (g + 1);
    s.term_offsets.assign(1, 0);
    const uint32_t kn = (g % 2 == 1) ? knots + 1 : knots;  // vary the knot count
    for (int a = 0; a < 3; ++a) {
      if (g == 0) {
        Term t;
        t.time = TimeKind::ValueStart;
        t.step_exp = -10;
        t.q[0] = val(rng);
        s.terms.push_back(t);
      } else {
        Term t;
        t.time = TimeKind::ValueCont;
        s.terms.push_back(t);
      }
      for (uint32_t k = 1; k <= kn; ++k) {
        Term t;
        t.time = TimeKind::ValueKnot;
        t.step_exp = static_cast<int8_t>(-10 - static_cast<int>(g % 3));
        t.q[0] = val(rng);
        t.m = k == kn ? 1.0f : static_cast<float>((k + 0.3 * std::sin(k + g + a)) / kn);
        s.terms.push_back(t);
      }
      s.term_offsets.push_back(static_cast<uint32_t>(s.terms.size()));
    }
    e.segments.push_back(s);
  }
  return e;
}

// Direct Catmull-Rom on the chain of axis a, in seconds: knots and values over all
// segments, slopes per the spec's rule (continued across ValueCont in time units).
double directValue(const Encoded& e, int a, double t) {
  // Walk the segments, carrying V_K and the time-slope at the chain's end.
  double prev_v = 0, prev_slope_t = 0;
  for (size_t g = 0; g < e.segments.size(); ++g) {
    const Segment& s = e.segments[g];
    const double d = s.t1 - s.t0;
    std::vector<double> k = {0.0}, v;
    const Term* first = &s.terms[s.term_offsets[a]];
    v.push_back(first->time == TimeKind::ValueStart ? std::ldexp(first->q[0], first->step_exp) : prev_v);
    for (uint32_t i = s.term_offsets[a] + 1; i < s.term_offsets[a + 1]; ++i) {
      k.push_back(s.terms[i].m);
      v.push_back(std::ldexp(s.terms[i].q[0], s.terms[i].step_exp));
    }
    const size_t K = k.size() - 1;
    std::vector<double> D(K + 1);  // tau-slopes
    D[0] = first->time == TimeKind::ValueStart ? (v[1] - v[0]) / k[1] : prev_slope_t * d;
    for (size_t i = 1; i < K; ++i) D[i] = (v[i + 1] - v[i - 1]) / (k[i + 1] - k[i - 1]);
    D[K] = (v[K] - v[K - 1]) / (k[K] - k[K - 1]);
    const bool last = g + 1 == e.segments.size();
    if (t < s.t1 || last) {
      const double tau = (t - s.t0) / d;
      size_t i = 0;
      while (i + 1 < K && tau >= k[i + 1]) ++i;
      const double dk = k[i + 1] - k[i], x = (tau - k[i]) / dk;
      const double h00 = 2 * x * x * x - 3 * x * x + 1, h10 = x * x * x - 2 * x * x + x;
      const double h01 = -2 * x * x * x + 3 * x * x, h11 = x * x * x - x * x;
      return v[i] * h00 + dk * D[i] * h10 + v[i + 1] * h01 + dk * D[i + 1] * h11;
    }
    prev_v = v[K];
    prev_slope_t = D[K] / d;
  }
  return 0;
}

TEST(EvaluatorValue, AgreesWithDirectCatmullRom) {
  const Encoded e = valueChainFile(4, 5, 7);
  ASSERT_TRUE(validateEncoded(e).ok()) << validateEncoded(e).toString();
  Evaluator ev;
  ASSERT_TRUE(ev.init(e).ok());
  float p[3];
  double worst = 0;
  for (uint32_t g = 0; g < e.segments.size(); ++g)
    for (int j = 0; j <= 200; ++j) {
      const double tau = j / 200.0;
      ASSERT_TRUE(ev.evaluateSegment(g, tau, p).ok());
      for (int a = 0; a < 3; ++a) {
        const double want = directValue(e, a, g + tau);
        worst = std::max(worst, std::fabs(p[a] - want));
        EXPECT_NEAR(p[a], want, 1e-5 * std::max(1.0, std::fabs(want))) << "segment " << g << " tau " << tau << " axis " << a;
      }
    }
  EXPECT_GT(worst, 0.0);  // float32 output: not bit-equal to binary64, but close
  // Random access (setSegment with the previous segment) gives the same numbers.
  Evaluator ra;
  ASSERT_TRUE(ra.initStatic(e).ok());
  for (uint32_t g = 0; g < e.segments.size(); ++g)
    ASSERT_TRUE(ra.setSegment(g, e.segments[g], g > 0 ? &e.segments[g - 1] : nullptr).ok());
  float q[3];
  for (uint32_t g = 0; g < e.segments.size(); ++g)
    for (double tau : {0.0, 0.1, 0.55, 0.9, 1.0}) {
      ASSERT_TRUE(ev.evaluateSegment(g, tau, p).ok());
      ASSERT_TRUE(ra.evaluateSegment(g, tau, q).ok());
      for (int a = 0; a < 3; ++a) EXPECT_EQ(p[a], q[a]);
    }
}

TEST(EvaluatorValue, IsC1AtKnotsAndAcrossValueCont) {
  const Encoded e = valueChainFile(3, 4, 3);
  Evaluator ev;
  ASSERT_TRUE(ev.init(e).ok());
  const double h = 1e-4;
  auto at = [&](uint32_t g, double tau, int a) {
    float p[3];
    EXPECT_TRUE(ev.evaluateSegment(g, tau, p).ok());
    return static_cast<double>(p[a]);
  };
  for (uint32_t g = 0; g < e.segments.size(); ++g) {
    const Segment& s = e.segments[g];
    for (int a = 0; a < 3; ++a) {
      for (uint32_t i = s.term_offsets[a] + 1; i + 1 < s.term_offsets[a + 1]; ++i) {  // interior knots
        const double k = s.terms[i].m;
        const double left = (at(g, k, a) - at(g, k - h, a)) / h, right = (at(g, k + h, a) - at(g, k, a)) / h;
        EXPECT_NEAR(left, right, 0.02 * std::max(1.0, std::fabs(left)) + 0.05) << "kink at knot " << k;
      }
      if (g == 0) continue;
      // C0 and C1 (in seconds; durations are 1 here) across the segment boundary.
      EXPECT_EQ(at(g - 1, 1.0, a), at(g, 0.0, a));
      const double left = (at(g - 1, 1.0, a) - at(g - 1, 1.0 - h, a)) / h, right = (at(g, h, a) - at(g, 0.0, a)) / h;
      EXPECT_NEAR(left, right, 0.02 * std::max(1.0, std::fabs(left)) + 0.05) << "kink at segment " << g;
    }
  }
}

TEST(EvaluatorValue, HugeValuesAreRefused) {
  // Invariant 12: resolved slopes count in the bound (knots close together amplify).
  Encoded e = valueChainFile(1, 3, 1);
  Segment& s = e.segments[0];
  s.terms[1].m = 1e-7f;
  s.terms[2].m = 2e-7f;
  s.terms[1].q[0] = 1 << 20;
  s.terms[1].step_exp = 100;
  s.terms[2].q[0] = -(1 << 20);
  s.terms[2].step_exp = 100;
  Evaluator ev;
  EXPECT_EQ(ev.init(e).code(), ErrorCode::Corrupt);
}

}  // namespace
}  // namespace pdeanim
