// The runtime Evaluator against a plain reference evaluation of the spec's formulas
// (written out again here, independently of codec/basis.cpp), for every time kind,
// every space kind, HermiteCont continuation, both parameterizations, time policies,
// threads and random access.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <thread>

#include "runtime/evaluate.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

double refTime(TimeKind kind, double m, double tau, int a) {
  switch (kind) {
    case TimeKind::Poly01: return a == 0 ? 1.0 : tau;
    case TimeKind::Exp: return a == 0 ? std::exp(m * (tau - 1.0)) : std::exp(-m * tau);
    case TimeKind::Trig: return a == 0 ? std::cos(m * tau) : std::sin(m * tau);
    case TimeKind::Poly23: return a == 0 ? tau * tau : tau * tau * tau;
    case TimeKind::HermiteStart:
    case TimeKind::HermiteCont:
    case TimeKind::HermiteJump:
      return a == 0 ? 2 * tau * tau * tau - 3 * tau * tau + 1 : tau * tau * tau - 2 * tau * tau + tau;
    case TimeKind::HermiteEnd: return a == 0 ? -2 * tau * tau * tau + 3 * tau * tau : tau * tau * tau - tau * tau;
    case TimeKind::ValueStart:  // Value chains are resolved to Hermite pieces: no term-wise time function
    case TimeKind::ValueKnot:
    case TimeKind::ValueCont:
      break;
  }
  return 0;
}

double refSpace(SpaceKind kind, double k, double u, int b) {
  switch (kind) {
    case SpaceKind::Poly: return std::pow(u, b);
    case SpaceKind::ExpTrig: {
      const double v[4] = {std::exp(k * u - k), std::exp(-k * u), std::cos(k * u), std::sin(k * u)};
      return v[b];
    }
    case SpaceKind::Damped: {
      const double l = k / std::sqrt(2.0);
      const double v[4] = {std::exp(l * u - l) * std::cos(l * u), std::exp(l * u - l) * std::sin(l * u),
                           std::exp(-l * u) * std::cos(l * u), std::exp(-l * u) * std::sin(l * u)};
      return v[b];
    }
  }
  return 0;
}

// One Hermite chain (one curve, axis, basis, segment) written out piece by piece.
struct RefPiece {
  double lo, hi, start[8], end[8];
  bool jump = false;  // start is a HermiteJump's (format 2.2)
};

std::vector<RefPiece> refChain(const Encoded& e, size_t s, size_t c, int a, uint8_t basis) {
  const Segment& seg = e.segments[s];
  std::vector<RefPiece> pieces;
  const Term* start = nullptr;
  const Term* jump = nullptr;
  for (uint32_t i = seg.term_offsets[3 * c + a]; i < seg.term_offsets[3 * c + a + 1]; ++i) {
    const Term& t = seg.terms[i];
    if (t.basis != basis) continue;
    if (t.time == TimeKind::HermiteStart || t.time == TimeKind::HermiteCont) start = &t;
    if (t.time == TimeKind::HermiteJump) jump = &t;
    if (t.time != TimeKind::HermiteEnd) continue;
    RefPiece p;
    if (jump) {
      p.jump = true;
      for (int j = 0; j < 8; ++j) p.start[j] = jump->q[j] * std::pow(2.0, jump->step_exp + (j >= 4 ? 2 : 0));
      jump = nullptr;
    }
    p.lo = pieces.empty() ? 0.0 : pieces.back().hi;
    p.hi = t.m;
    for (int j = 0; j < 8; ++j) p.end[j] = t.q[j] * std::pow(2.0, t.step_exp + (j >= 4 ? 2 : 0));  // slopes: 4x step
    pieces.push_back(p);
  }
  if (pieces.empty()) return pieces;
  if (start->time == TimeKind::HermiteStart) {
    for (int j = 0; j < 8; ++j) pieces[0].start[j] = start->q[j] * std::pow(2.0, start->step_exp + (j >= 4 ? 2 : 0));
  } else {
    const std::vector<RefPiece> prev = refChain(e, s - 1, c, a, basis);
    const double ratio = (pieces[0].hi - pieces[0].lo) * (seg.t1 - seg.t0) /
                         ((prev.back().hi - prev.back().lo) * (e.segments[s - 1].t1 - e.segments[s - 1].t0));
    for (int j = 0; j < 8; ++j) pieces[0].start[j] = prev.back().end[j] * (j >= 4 ? ratio : 1.0);
  }
  for (size_t k = 1; k < pieces.size(); ++k) {
    if (pieces[k].jump) continue;
    const double ratio = (pieces[k].hi - pieces[k].lo) / (pieces[k - 1].hi - pieces[k - 1].lo);
    for (int j = 0; j < 8; ++j) pieces[k].start[j] = pieces[k - 1].end[j] * (j >= 4 ? ratio : 1.0);
  }
  return pieces;
}

std::vector<double> reference(const Encoded& e, double t) {
  size_t s = 0;
  while (s + 1 < e.segments.size() && t >= e.segments[s + 1].t0) ++s;
  const Segment& seg = e.segments[s];
  const double tau = seg.t1 > seg.t0 ? (t - seg.t0) / (seg.t1 - seg.t0) : 0.0;
  std::vector<double> out(3 * e.header.vertex_count, 0.0);
  const double umax = std::pow(2.0, e.header.u_bits) - 1.0;
  for (size_t c = 0; c < e.curves.size(); ++c) {
    const Curve& curve = e.curves[c];
    const size_t n = curve.vertices.size();
    for (int a = 0; a < 3; ++a) {
      auto u_of = [&](size_t i) { return curve.uq[curve.uIndex(a, static_cast<uint32_t>(i))] / umax; };
      for (size_t i = 0; i < n && !curve.offsets.empty(); ++i)
        out[3 * curve.vertices[i] + a] += curve.offsets[a * n + i] * std::pow(2.0, curve.offset_exp);
      for (uint8_t basis = 0; basis < curve.bases[a].size(); ++basis) {
        const std::vector<RefPiece> chain = refChain(e, s, c, a, basis);
        if (chain.empty()) continue;
        size_t k = 0;
        while (k + 1 < chain.size() && tau >= chain[k].hi) ++k;
        const RefPiece& p = chain[k];
        const double x = (tau - p.lo) / (p.hi - p.lo);
        const double h00 = 2 * x * x * x - 3 * x * x + 1, h10 = x * x * x - 2 * x * x + x;
        const double h01 = -2 * x * x * x + 3 * x * x, h11 = x * x * x - x * x;
        const SpaceBasis& sb = curve.bases[a][basis];
        for (size_t i = 0; i < n; ++i)
          for (int b = 0; b < 4; ++b)
            out[3 * curve.vertices[i] + a] += (p.start[b] * h00 + p.start[4 + b] * h10 + p.end[b] * h01 +
                                               p.end[4 + b] * h11) * refSpace(sb.kind, sb.k, u_of(i), b);
      }
      for (uint32_t i = seg.term_offsets[3 * c + a]; i < seg.term_offsets[3 * c + a + 1]; ++i) {
        const Term& term = seg.terms[i];
        if (term.time >= TimeKind::HermiteStart) continue;
        const SpaceBasis& basis = curve.bases[a][term.basis];
        for (size_t v = 0; v < n; ++v) {
          double w = 0;
          for (int ta = 0; ta < 2; ++ta)
            for (int b = 0; b < 4; ++b)
              w += term.q[4 * ta + b] * std::pow(2.0, term.step_exp) * refTime(term.time, term.m, tau, ta) *
                   refSpace(basis.kind, basis.k, u_of(v), b);
          out[3 * curve.vertices[v] + a] += w;
        }
      }
    }
  }
  return out;
}

// A random but valid Encoded: every time kind and space kind, both param kinds,
// HermiteCont in every segment after the first.
Encoded makeRandom(uint32_t seed, uint32_t curves = 7, uint32_t segments = 4) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  Encoded e;
  e.header.u_bits = 12;
  uint32_t v = 0;
  std::vector<uint32_t> perm;
  for (uint32_t c = 0; c < curves; ++c) {
    Curve curve;
    const uint32_t n = 1 + rng() % 9;
    for (uint32_t i = 0; i < n; ++i) curve.vertices.push_back(v++);
    curve.param = (c % 2) ? ParamKind::PerAxis : ParamKind::Chord;
    curve.uq.resize(curve.param == ParamKind::Chord ? n : 3 * n);
    for (uint32_t& u : curve.uq) u = rng() % 4096;
    for (int a = 0; a < 3; ++a) {
      curve.bases[a].push_back({SpaceKind::Poly, 0.0f});
      curve.bases[a].push_back({static_cast<SpaceKind>(1 + (c + a) % 2), static_cast<float>(0.5 + 6 * uni(rng))});
    }
    if (c % 3 == 2) {  // static offsets (the detail layer) on some curves
      curve.offset_exp = -6;
      curve.offsets.resize(3 * n);
      for (int32_t& q : curve.offsets) q = static_cast<int32_t>(rng() % 201) - 100;
    }
    e.curves.push_back(curve);
  }
  // Shuffle vertex ids so the output order differs from the curve order.
  std::vector<uint32_t> ids(v);
  for (uint32_t i = 0; i < v; ++i) ids[i] = i;
  std::shuffle(ids.begin(), ids.end(), rng);
  for (Curve& c : e.curves)
    for (uint32_t& x : c.vertices) x = ids[x];
  e.header.vertex_count = v;
  e.header.curve_count = curves;
  e.header.segment_count = segments;
  e.header.fps = 30;
  double t = 0.0;
  for (uint32_t s = 0; s < segments; ++s) {
    Segment seg;
    seg.t0 = t;
    seg.t1 = t + 0.1 + 0.3 * uni(rng);
    t = seg.t1;
    seg.term_offsets.push_back(0);
    for (uint32_t c = 0; c < curves; ++c)
      for (int a = 0; a < 3; ++a) {
        auto add = [&](TimeKind kind, uint8_t basis) {
          Term term;
          term.basis = basis;
          term.time = kind;
          term.m = static_cast<float>(4 * uni(rng));
          term.step_exp = static_cast<int8_t>(-10 + static_cast<int>(rng() % 5));
          if (kind != TimeKind::HermiteCont)
            for (int32_t& q : term.q) q = static_cast<int32_t>(rng() % 2001) - 1000;
          else
            term.step_exp = 0;
          seg.terms.push_back(term);
        };
        // A Hermite chain of 1..3 pieces on basis 0, then a term of another kind.
        add(s == 0 ? TimeKind::HermiteStart : TimeKind::HermiteCont, 0);
        const uint32_t pieces = 1 + (c + a + s) % 3;
        for (uint32_t k = 1; k <= pieces; ++k) {
          add(TimeKind::HermiteEnd, 0);
          seg.terms.back().m = k == pieces ? 1.0f : static_cast<float>(k) / (pieces + 0.5f);
        }
        add(static_cast<TimeKind>((c + a + s) % 4), static_cast<uint8_t>((c + s) % 2));
        seg.term_offsets.push_back(static_cast<uint32_t>(seg.terms.size()));
      }
    e.segments.push_back(seg);
  }
  e.header.t_start = 0.0;
  e.header.t_end = t;
  return e;
}

double maxDiff(const std::vector<float>& got, const std::vector<double>& want) {
  double d = 0;
  for (size_t i = 0; i < got.size(); ++i) d = std::max(d, std::fabs(got[i] - want[i]));
  return d;
}

TEST(Evaluator, MatchesReferenceWithJumps) {
  // Format 2.2 knots with a jump (fixtures::cutsEncoded): the written-out reference
  // starts the piece after a HermiteJump from the jump's coefficients.
  const Encoded e = fixtures::cutsEncoded();
  Evaluator ev;
  ASSERT_TRUE(ev.init(e).ok());
  std::vector<float> pos(3 * e.header.vertex_count);
  for (int k = 0; k <= 200; ++k) {
    const double t = e.header.t_end * k / 200.0;
    ASSERT_TRUE(ev.evaluate(t, pos.data()).ok());
    const std::vector<double> ref = reference(e, t);
    double scale = 1.0;
    for (double x : ref) scale = std::max(scale, std::fabs(x));
    EXPECT_LT(maxDiff(pos, ref), 1e-5 * scale) << "t " << t;
  }
}

TEST(Evaluator, MatchesReferenceForEveryKind) {
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    const Encoded e = makeRandom(seed);
    Evaluator ev;
    ASSERT_TRUE(ev.init(e).ok());
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> uni(0.0, e.header.t_end);
    std::vector<float> pos(3 * e.header.vertex_count);
    for (int k = 0; k < 50; ++k) {
      const double t = k == 0 ? 0.0 : (k == 1 ? e.header.t_end : uni(rng));
      ASSERT_TRUE(ev.evaluate(t, pos.data()).ok());
      const std::vector<double> ref = reference(e, t);
      double scale = 1.0;
      for (double x : ref) scale = std::max(scale, std::fabs(x));
      EXPECT_LT(maxDiff(pos, ref), 1e-5 * scale) << "seed " << seed << " t " << t;
    }
  }
}

TEST(Evaluator, HermiteContinuationIsContinuousAtSegmentBoundaries) {
  // Only Hermite terms: the motion must be C0 across segments (C1 is checked by slope).
  Encoded e = makeRandom(11);
  for (Segment& s : e.segments) {
    std::vector<Term> kept;
    std::vector<uint32_t> offs = {0};
    for (size_t i = 0; i + 1 < s.term_offsets.size(); ++i) {
      for (uint32_t j = s.term_offsets[i]; j < s.term_offsets[i + 1]; ++j)
        if (s.terms[j].time >= TimeKind::HermiteStart) kept.push_back(s.terms[j]);
      offs.push_back(static_cast<uint32_t>(kept.size()));
    }
    s.terms = kept;
    s.term_offsets = offs;
  }
  Evaluator ev;
  ASSERT_TRUE(ev.init(e).ok());
  std::vector<float> a(3 * e.header.vertex_count), b(a.size()), a1(a.size()), a2(a.size()), b1(a.size()), b2(a.size());
  const double h = 1e-3;
  for (uint32_t s = 1; s < e.segments.size(); ++s) {
    // C0: the end of segment s-1 and the start of segment s are the same numbers.
    ASSERT_TRUE(ev.evaluateSegment(s - 1, 1.0, a.data()).ok());
    ASSERT_TRUE(ev.evaluateSegment(s, 0.0, b.data()).ok());
    EXPECT_EQ(a, b) << "jump at segment " << s;
    // C1: second-order one-sided slopes, in seconds, agree.
    ASSERT_TRUE(ev.evaluateSegment(s - 1, 1.0 - h, a1.data()).ok());
    ASSERT_TRUE(ev.evaluateSegment(s - 1, 1.0 - 2 * h, a2.data()).ok());
    ASSERT_TRUE(ev.evaluateSegment(s, h, b1.data()).ok());
    ASSERT_TRUE(ev.evaluateSegment(s, 2 * h, b2.data()).ok());
    const double d_prev = e.segments[s - 1].t1 - e.segments[s - 1].t0, d = e.segments[s].t1 - e.segments[s].t0;
    for (size_t i = 0; i < a.size(); ++i) {
      const double left = (3.0 * a[i] - 4.0 * a1[i] + a2[i]) / (2 * h * d_prev);
      const double right = (-3.0 * b[i] + 4.0 * b1[i] - b2[i]) / (2 * h * d);
      EXPECT_NEAR(left, right, 0.01 * std::max(1.0, std::fabs(left)) + 0.2) << "kink at segment " << s;
    }
  }
}

TEST(Evaluator, TimePoliciesClampAndLoop) {
  const Encoded e = makeRandom(3);
  Evaluator clamp, loop;
  ASSERT_TRUE(clamp.init(e).ok());
  EvaluatorOptions lo;
  lo.policy = TimePolicy::Loop;
  ASSERT_TRUE(loop.init(e, lo).ok());
  std::vector<float> x(3 * e.header.vertex_count), y(x.size());
  const double dur = e.header.t_end - e.header.t_start;
  ASSERT_TRUE(clamp.evaluate(-5.0, x.data()).ok());
  ASSERT_TRUE(clamp.evaluate(0.0, y.data()).ok());
  EXPECT_EQ(x, y);
  ASSERT_TRUE(clamp.evaluate(e.header.t_end + 3.0, x.data()).ok());
  ASSERT_TRUE(clamp.evaluate(e.header.t_end, y.data()).ok());
  EXPECT_EQ(x, y);
  ASSERT_TRUE(loop.evaluate(0.3 * dur + 2 * dur, x.data()).ok());
  ASSERT_TRUE(loop.evaluate(0.3 * dur, y.data()).ok());
  EXPECT_LT(maxDiff(x, std::vector<double>(y.begin(), y.end())), 1e-3);
  EXPECT_FALSE(clamp.evaluate(std::nan(""), x.data()).ok());
}

TEST(Evaluator, ThreadsGiveIdenticalResults) {
  const Encoded e = makeRandom(5, 8200, 3);  // enough curves for the threads to start
  Evaluator one, four;
  ASSERT_TRUE(one.init(e).ok());
  EvaluatorOptions o;
  o.threads = 4;
  ASSERT_TRUE(four.init(e, o).ok());
  std::vector<float> x(3 * e.header.vertex_count), y(x.size());
  for (double t : {0.0, 0.2, 0.45, e.header.t_end}) {
    ASSERT_TRUE(one.evaluate(t, x.data()).ok());
    ASSERT_TRUE(four.evaluate(t, y.data()).ok());
    EXPECT_EQ(x, y);
  }
  // One const evaluator shared by two threads.
  std::vector<float> r1(x.size()), r2(x.size());
  std::thread a([&] { for (int i = 0; i < 20; ++i) (void)one.evaluate(0.37, r1.data()); });
  std::thread b([&] { for (int i = 0; i < 20; ++i) (void)one.evaluate(0.37, r2.data()); });
  a.join();
  b.join();
  EXPECT_EQ(r1, r2);
}

TEST(Evaluator, RandomAccessAndStreamingAvailability) {
  const Encoded e = makeRandom(8);
  Evaluator full, partial;
  ASSERT_TRUE(full.init(e).ok());
  ASSERT_TRUE(partial.initStatic(e).ok());
  std::vector<float> x(3 * e.header.vertex_count), y(x.size());
  const double t = 0.5 * (e.segments[2].t0 + e.segments[2].t1);
  EXPECT_EQ(partial.evaluate(t, y.data()).code(), ErrorCode::NotAvailable);
  // Segment 2 continues segment 1: without it, it cannot be resolved.
  EXPECT_EQ(partial.setSegment(2, e.segments[2], nullptr).code(), ErrorCode::NotAvailable);
  ASSERT_TRUE(partial.setSegment(2, e.segments[2], &e.segments[1]).ok());
  ASSERT_TRUE(full.evaluate(t, x.data()).ok());
  ASSERT_TRUE(partial.evaluate(t, y.data()).ok());
  EXPECT_EQ(x, y);
  EXPECT_EQ(partial.evaluate(e.segments[0].t0, y.data()).code(), ErrorCode::NotAvailable);
  EXPECT_GT(full.memoryBytes(), 0u);
}

TEST(Evaluator, RejectsInconsistentInput) {
  Encoded e = makeRandom(9);
  Evaluator ev;
  Encoded bad = e;
  bad.curves[0].vertices[0] = bad.curves[1].vertices[0];  // a vertex twice
  EXPECT_EQ(ev.init(bad).code(), ErrorCode::Corrupt);
  bad = e;
  bad.segments[1].terms[0].basis = 7;
  EXPECT_EQ(ev.init(bad).code(), ErrorCode::Corrupt);
  bad = e;
  bad.segments[1].terms[1].m = 0.0f;  // a knot that does not increase
  EXPECT_EQ(ev.init(bad).code(), ErrorCode::Corrupt);
  bad = e;
  bad.segments[0].terms[0].time = TimeKind::HermiteCont;  // nothing to continue in segment 0
  EXPECT_FALSE(ev.init(bad).ok());
  bad = e;
  bad.segments[2].term_offsets.pop_back();
  EXPECT_EQ(ev.init(bad).code(), ErrorCode::Corrupt);
}

TEST(Evaluator, NormalsAreUnitAndOutward) {
  // A unit tetrahedron-like closed mesh of one 4-point curve evaluated as a constant.
  Encoded e;
  e.header.vertex_count = 4;
  e.header.curve_count = 1;
  e.header.segment_count = 1;
  e.header.u_bits = 8;
  e.header.fps = 1;
  e.header.t_end = 1;
  e.triangles = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  Curve c;
  c.vertices = {0, 1, 2, 3};
  c.param = ParamKind::PerAxis;
  // x: vertex 1 at 1; y: vertex 2 at 1; z: vertex 3 at 1 (u values 0 or 255).
  c.uq = {0, 255, 0, 0, 0, 0, 255, 0, 0, 0, 0, 255};
  for (int a = 0; a < 3; ++a) c.bases[a] = {SpaceBasis{SpaceKind::Poly, 0}};
  e.curves = {c};
  Segment s;
  s.t0 = 0;
  s.t1 = 1;
  s.term_offsets = {0, 1, 2, 3};
  Term term;
  term.time = TimeKind::Poly01;
  term.q = {0, 1, 0, 0, 0, 0, 0, 0};  // w = u
  s.terms = {term, term, term};
  e.segments = {s};
  Evaluator ev;
  ASSERT_TRUE(ev.init(e).ok());
  std::vector<float> p(12), n(12);
  ASSERT_TRUE(ev.evaluate(0.5, p.data(), n.data()).ok());
  EXPECT_FLOAT_EQ(p[3], 1.0f);
  EXPECT_FLOAT_EQ(p[7], 1.0f);
  EXPECT_FLOAT_EQ(p[11], 1.0f);
  for (int v = 0; v < 4; ++v) {
    const float len = std::sqrt(n[3 * v] * n[3 * v] + n[3 * v + 1] * n[3 * v + 1] + n[3 * v + 2] * n[3 * v + 2]);
    EXPECT_NEAR(len, 1.0f, 1e-5);
  }
  // Vertex 0 is the corner at the origin: its normal points away from the others.
  EXPECT_LT(n[0] + n[1] + n[2], 0.0f);
}

// The piece search (a fixed-step binary search) against the spec's rule "the first piece
// whose upper knot exceeds tau, or the last", for chains short and long: mid-piece, the
// value (A + E) / 2 names the piece (end values 100 p, slopes 0); at a knot, its value.
TEST(Evaluator, LongHermiteChainsFindTheirPiece) {
  for (uint32_t pieces : {1u, 2u, 3u, 7u, 8u, 9u, 16u, 17u, 33u, 100u}) {
    Encoded e;
    e.header.u_bits = 12;
    e.header.vertex_count = 1;
    e.header.curve_count = 1;
    e.header.segment_count = 1;
    e.header.fps = 30;
    e.header.t_end = 1;
    Curve c;
    c.vertices = {0};
    c.uq = {0};  // u = 0: S = (1, 0, 0, 0)
    for (int a = 0; a < 3; ++a) c.bases[a] = {SpaceBasis{SpaceKind::Poly, 0}};
    e.curves = {c};
    Segment s;
    s.t0 = 0;
    s.t1 = 1;
    s.term_offsets = {0};
    std::vector<float> knots;
    for (int a = 0; a < 3; ++a) {
      Term start;
      start.time = TimeKind::HermiteStart;
      s.terms.push_back(start);  // value 0
      for (uint32_t p = 1; p <= pieces; ++p) {
        Term end;
        end.time = TimeKind::HermiteEnd;
        end.m = p == pieces ? 1.0f : static_cast<float>(p) / static_cast<float>(pieces);
        end.q[0] = static_cast<int32_t>(100 * p + a);
        s.terms.push_back(end);
        if (a == 0) knots.push_back(end.m);
      }
      s.term_offsets.push_back(static_cast<uint32_t>(s.terms.size()));
    }
    e.segments = {s};
    Evaluator ev;
    ASSERT_TRUE(ev.init(e).ok());
    float x[3];
    for (uint32_t p = 1; p <= pieces; ++p) {
      const double lo = p == 1 ? 0.0 : knots[p - 2], hi = knots[p - 1];
      ASSERT_TRUE(ev.evaluate(0.5 * (lo + hi), x).ok());
      for (int a = 0; a < 3; ++a)
        EXPECT_EQ(x[a], p == 1 ? 0.5f * (100 + a) : static_cast<float>(100 * p - 50 + a)) << pieces << " " << p;
      ASSERT_TRUE(ev.evaluate(hi, x).ok());
      EXPECT_EQ(x[0], static_cast<float>(100 * p)) << pieces << " " << p;
    }
  }
}

// evaluate() keeps no state between calls (scratch is per thread, sized per call): any
// order of times, and evaluators of different sizes used in turn on one thread, give the
// results of a fresh evaluation, bit for bit.
TEST(Evaluator, MonotoneAndRandomTimesGiveIdenticalResults) {
  const Encoded big = makeRandom(21, 40, 5), small = makeRandom(22, 3, 2);
  Evaluator ev, other;
  ASSERT_TRUE(ev.init(big).ok());
  ASSERT_TRUE(other.init(small).ok());
  const size_t n = 3 * static_cast<size_t>(big.header.vertex_count);
  std::vector<double> times;
  for (int i = 0; i <= 200; ++i) times.push_back(big.header.t_end * i / 200.0);
  std::vector<std::vector<float>> monotone;
  for (double t : times) {
    Evaluator fresh;
    ASSERT_TRUE(fresh.init(big).ok());
    monotone.emplace_back(n);
    ASSERT_TRUE(fresh.evaluate(t, monotone.back().data()).ok());
  }
  std::mt19937 rng(3);
  std::vector<float> x(n), y(3 * static_cast<size_t>(small.header.vertex_count));
  for (int round = 0; round < 2; ++round)
    for (size_t i = 0; i < times.size(); ++i) {
      const size_t k = round == 0 ? i : rng() % times.size();
      ASSERT_TRUE(ev.evaluate(times[k], x.data()).ok());
      EXPECT_EQ(x, monotone[k]) << times[k];
      ASSERT_TRUE(other.evaluate(times[k] * 0.3, y.data()).ok());
    }
}

// The same coefficients written as q 2^16 with step exponents 16 lower are the same
// values: the evaluator keeps each chain on one exponent in the narrowest exact integer
// form, so both files evaluate bit for bit alike and are held in the same bytes.
TEST(Evaluator, WideAndNarrowChainsEvaluateAlike) {
  const Encoded narrow = makeRandom(31, 9, 4);
  Encoded wide = narrow;
  for (Segment& seg : wide.segments)
    for (uint32_t c = 0; c < wide.header.curve_count; c += 2)
      for (uint32_t i = seg.term_offsets[3 * c]; i < seg.term_offsets[3 * c + 3]; ++i) {
        Term& t = seg.terms[i];
        if (t.time != TimeKind::HermiteStart && t.time != TimeKind::HermiteEnd) continue;
        for (int32_t& q : t.q) q *= 65536;
        t.step_exp = static_cast<int8_t>(t.step_exp - 16);
      }
  Evaluator a, b;
  ASSERT_TRUE(a.init(narrow).ok());
  ASSERT_TRUE(b.init(wide).ok());
  EXPECT_EQ(b.memoryBytes(), a.memoryBytes());
  std::vector<float> x(3 * static_cast<size_t>(narrow.header.vertex_count)), y(x.size());
  for (int i = 0; i <= 100; ++i) {
    const double t = narrow.header.t_end * i / 100.0;
    ASSERT_TRUE(a.evaluate(t, x.data()).ok());
    ASSERT_TRUE(b.evaluate(t, y.data()).ok());
    EXPECT_EQ(x, y) << t;
  }
}

}  // namespace
}  // namespace pdeanim
