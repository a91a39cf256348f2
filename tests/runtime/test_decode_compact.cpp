// The Evaluator's compact storage (each chain's values quantized on one exponent in
// int16, int32 or double; Value chains' Catmull-Rom slopes computed at evaluation; knots
// shared per curve; Poly blocks without S_0) against the resolved form it replaced: every
// chain resolved first into Hermite pieces of 8 doubles (format 2.2's first evaluator,
// written out again here in its operation order), then evaluated. Bit for bit, for
// narrow, wide and very wide q, Value and Hermite chains, Cont across segments, jumps,
// shared and distinct knots.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "runtime/basis.h"
#include "runtime/evaluate.h"
#include "runtime/evaluate_internal.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

// One chain resolved: per piece its upper knot and 8 end coefficients, the chain's
// start, and per piece an optional jump start.
struct RChain {
  bool value = false, last_stored = false;
  std::vector<float> knots;
  std::vector<double> coef;  // 8 a piece
  double start[8] = {};
  std::vector<std::vector<double>> jump;  // per piece: empty or 8 values
  double endCoef(size_t k, int j) const { return coef[8 * k + j]; }
  double knotLo(size_t k) const { return k == 0 ? 0.0 : knots[k - 1]; }
};
using RSegment = std::vector<std::vector<RChain>>;  // per curve-axis, chains by basis order

RSegment resolve(const Segment& seg, const RSegment* prev, double d_prev, size_t slots) {
  RSegment out(slots);
  const double d = seg.t1 - seg.t0;
  for (size_t ca = 0; ca < slots; ++ca) {
    for (uint8_t basis = 0; basis < 8; ++basis) {
      const Term* start = nullptr;
      std::vector<const Term*> ends, jumps;
      const Term* pending = nullptr;
      for (uint32_t i = seg.term_offsets[ca]; i < seg.term_offsets[ca + 1]; ++i) {
        const Term& t = seg.terms[i];
        if (t.basis != basis) continue;
        if (t.time == TimeKind::HermiteStart || t.time == TimeKind::HermiteCont || t.time == TimeKind::ValueStart ||
            t.time == TimeKind::ValueCont)
          start = &t;
        else if (t.time == TimeKind::HermiteEnd || t.time == TimeKind::ValueKnot) {
          ends.push_back(&t);
          jumps.push_back(pending);
          pending = nullptr;
        } else if (t.time == TimeKind::HermiteJump) {
          pending = &t;
        }
      }
      if (!start) continue;
      RChain c;
      c.value = timeKindIsValue(start->time);
      const bool cont = start->time == TimeKind::HermiteCont || start->time == TimeKind::ValueCont;
      if (cont) {
        const RChain* pc = &(*prev)[ca][basis];  // makeChains: a chain on every basis
        const size_t last = pc->knots.size() - 1;
        const double prev_len = (pc->knots[last] - pc->knotLo(last)) * d_prev;
        const double ratio = prev_len > 0 ? static_cast<double>(ends[0]->m) * d / prev_len : 0.0;
        for (int b = 0; b < 4; ++b) {
          c.start[b] = pc->endCoef(last, b);
          c.start[4 + b] = pc->endCoef(last, 4 + b) * ratio;
        }
      } else if (!c.value) {
        for (int j = 0; j < 8; ++j) c.start[j] = start->coef(j);
      }
      if (c.value) {  // format 2.2's resolveValueChain
        const size_t K = ends.size();
        std::vector<double> k(K + 1), v(4 * (K + 1));
        k[0] = 0.0;
        for (int b = 0; b < 4; ++b) v[b] = start->time == TimeKind::ValueStart ? start->coef(b) : c.start[b];
        for (size_t i = 1; i <= K; ++i) {
          k[i] = static_cast<double>(ends[i - 1]->m);
          for (int b = 0; b < 4; ++b) v[4 * i + b] = ends[i - 1]->coef(b);
        }
        if (start->time == TimeKind::ValueStart)
          for (int b = 0; b < 4; ++b) {
            c.start[b] = v[b];
            c.start[4 + b] = (v[4 + b] - v[b]) / (k[1] - k[0]) * (k[1] - k[0]);
          }
        for (size_t i = 1; i <= K; ++i) {
          c.knots.push_back(ends[i - 1]->m);
          const size_t lo = i - 1, hi = i < K ? i + 1 : K;
          for (int b = 0; b < 4; ++b) c.coef.push_back(v[4 * i + b]);
          for (int b = 0; b < 4; ++b) c.coef.push_back((v[4 * hi + b] - v[4 * lo + b]) / (k[hi] - k[lo]) * (k[i] - k[i - 1]));
          c.jump.emplace_back();
        }
      } else {
        for (size_t e = 0; e < ends.size(); ++e) {
          c.knots.push_back(ends[e]->m);
          for (int j = 0; j < 8; ++j) c.coef.push_back(ends[e]->coef(j));
          c.jump.emplace_back();
          if (jumps[e])
            for (int j = 0; j < 8; ++j) c.jump.back().push_back(jumps[e]->coef(j));
        }
      }
      out[ca].push_back(c);
    }
  }
  return out;
}

// Format 2.2's first evaluateCurves, with S_b(u) as floats from spaceFunctions.
std::vector<float> evaluateResolved(const Encoded& e, const std::vector<RSegment>& rs, double t) {
  t = std::min(std::max(t, e.header.t_start), e.header.t_end);
  size_t s = 0;
  while (s + 1 < e.segments.size() && t >= e.segments[s + 1].t0) ++s;
  const Segment& seg = e.segments[s];
  const double tau = seg.t1 > seg.t0 ? (t - seg.t0) / (seg.t1 - seg.t0) : 0.0;
  const double u_scale = 1.0 / static_cast<double>((1u << e.header.u_bits) - 1u);
  std::vector<float> out(3 * static_cast<size_t>(e.header.vertex_count));
  for (size_t c = 0; c < e.curves.size(); ++c) {
    const Curve& curve = e.curves[c];
    const uint32_t n = static_cast<uint32_t>(curve.vertices.size());
    for (uint32_t a = 0; a < 3; ++a) {
      double kd[8][4] = {};
      for (const RChain& ch : rs[s][3 * c + a]) {
        const size_t k = static_cast<size_t>(std::upper_bound(ch.knots.begin(), ch.knots.end() - 1, tau) - ch.knots.begin());
        const double hi = ch.knots[k], lo = ch.knotLo(k);
        const double x = (tau - lo) / (hi - lo);
        const double r = 1.0 - x;
        const double hs[2] = {(1.0 + 2.0 * x) * r * r, x * r * r};
        const double he[2] = {x * x * (3.0 - 2.0 * x), x * x * (x - 1.0)};
        double start[8];
        if (k == 0) {
          for (int j = 0; j < 8; ++j) start[j] = ch.start[j];
        } else if (!ch.jump[k].empty()) {
          for (int j = 0; j < 8; ++j) start[j] = ch.jump[k][j];
        } else {
          const double ratio = (hi - lo) / (lo - ch.knotLo(k - 1));
          for (int b = 0; b < 4; ++b) {
            start[b] = ch.endCoef(k - 1, b);
            start[4 + b] = ch.endCoef(k - 1, 4 + b) * ratio;
          }
        }
        const size_t basis = &ch - rs[s][3 * c + a].data();
        for (int b = 0; b < 4; ++b)
          kd[basis][b] += start[b] * hs[0] + start[4 + b] * hs[1] + ch.endCoef(k, b) * he[0] + ch.endCoef(k, 4 + b) * he[1];
      }
      std::vector<float> w(n, 0.0f);
      if (!curve.offsets.empty())
        for (uint32_t i = 0; i < n; ++i) w[i] = static_cast<float>(std::ldexp(static_cast<double>(curve.offsets[a * n + i]), curve.offset_exp));
      for (size_t beta = 0; beta < curve.bases[a].size(); ++beta) {
        const float k0 = static_cast<float>(kd[beta][0]), k1 = static_cast<float>(kd[beta][1]);
        const float k2 = static_cast<float>(kd[beta][2]), k3 = static_cast<float>(kd[beta][3]);
        for (uint32_t i = 0; i < n; ++i) {
          double sd[4];
          spaceFunctions(curve.bases[a][beta].kind, curve.bases[a][beta].k, curve.uq[curve.uIndex(a, i)] * u_scale, sd);
          const float s0 = static_cast<float>(sd[0]), s1 = static_cast<float>(sd[1]);
          const float s2 = static_cast<float>(sd[2]), s3 = static_cast<float>(sd[3]);
          w[i] += k0 * s0 + k1 * s1 + k2 * s2 + k3 * s3;
        }
      }
      for (uint32_t i = 0; i < n; ++i) out[3 * static_cast<size_t>(curve.vertices[i]) + a] = w[i];
    }
  }
  return out;
}

enum class QMode { Tiny, TinyFar, Narrow, Wide, VeryWide };  // TinyFar: Tiny around q = +-100000

// Random curves with one chain per basis (2 bases an axis; Value or Hermite per curve),
// 1..5 pieces, knots shared by the curve's chains on even curves, HermiteJump starts,
// Cont starts after the first segment, and per-term step exponents. one_basis: one basis
// an axis (Poly, ExpTrig or Damped, the kinds differing between axes on odd curves) and
// Value chains on 3 curves of 4: the Evaluator's path for curves of one Value chain per axis.
Encoded makeChains(uint32_t seed, QMode mode, uint32_t curves = 8, uint32_t segments = 4, bool one_basis = false) {
  std::mt19937 rng(seed);
  Encoded e;
  e.header.u_bits = 12;
  e.header.fps = 30;
  uint32_t v = 0;
  for (uint32_t c = 0; c < curves; ++c) {
    Curve curve;
    const uint32_t n = 1 + rng() % 6;
    for (uint32_t i = 0; i < n; ++i) curve.vertices.push_back(v++);
    curve.param = (c % 3 == 1) ? ParamKind::PerAxis : ParamKind::Chord;
    curve.uq.resize(curve.param == ParamKind::Chord ? n : 3 * n);
    for (uint32_t& u : curve.uq) u = rng() % 4096;
    for (int a = 0; a < 3; ++a) {
      if (one_basis) {
        const SpaceKind kinds[3] = {SpaceKind::Poly, SpaceKind::ExpTrig, SpaceKind::Damped};
        const uint32_t kind = (c / 2 + (c % 2 ? a : 0)) % 3;
        curve.bases[a].push_back({kinds[kind], kind == 0 ? 0.0f : 1.5f});
        continue;
      }
      curve.bases[a].push_back({SpaceKind::Poly, 0.0f});
      curve.bases[a].push_back({c % 2 ? SpaceKind::Damped : SpaceKind::ExpTrig, 1.5f});
    }
    if (c % 4 == 3) {
      curve.offset_exp = -7;
      curve.offsets.resize(3 * n);
      for (int32_t& q : curve.offsets) q = static_cast<int32_t>(rng() % 301) - 150;
    }
    e.curves.push_back(curve);
  }
  e.header.vertex_count = v;
  e.header.curve_count = curves;
  e.header.segment_count = segments;
  auto randomQ = [&](int j) -> int32_t {
    const int32_t narrow = static_cast<int32_t>(rng() % 2001) - 1000;
    if (mode == QMode::Tiny) return narrow / 16;  // ranges within 255: a byte a value
    if (mode == QMode::TinyFar) return (j % 2 ? 100000 : -100000) + narrow / 16;  // the same over int32 bases
    if (mode == QMode::Narrow) return narrow;
    if (mode == QMode::Wide) return j % 3 == 0 ? narrow * 997 : narrow;  // beyond int16 after one exponent
    return j % 3 == 0 ? narrow * 1000003 : narrow;  // with exponents 20 apart: beyond int32
  };
  double t = 0.0;
  for (uint32_t s = 0; s < segments; ++s) {
    Segment seg;
    seg.t0 = t;
    seg.t1 = t + 0.2 + 0.1 * (rng() % 5);
    t = seg.t1;
    seg.term_offsets.push_back(0);
    for (uint32_t c = 0; c < curves; ++c) {
      const bool value = one_basis ? c % 4 != 1 : c % 2 == 0;
      std::vector<float> shared;
      const uint32_t pieces_shared = 1 + rng() % 5;
      for (uint32_t p = 1; p <= pieces_shared; ++p)
        shared.push_back(p == pieces_shared ? 1.0f : static_cast<float>(p) / (pieces_shared + 0.37f));
      for (int a = 0; a < 3; ++a) {
        for (uint8_t basis = 0; basis < (one_basis ? 1 : 2); ++basis) {
          std::vector<float> knots = shared;
          if (c % 4 >= 2 && (basis == 1 || a == 2)) {  // distinct knots on some chains
            knots.clear();
            const uint32_t pieces = 2 + rng() % 4;  // >= 2: a ValueCont may follow
            for (uint32_t p = 1; p <= pieces; ++p) knots.push_back(p == pieces ? 1.0f : static_cast<float>(p) / (pieces + 0.61f));
          }
          if (value && knots.size() < 2 && s + 1 < segments) knots = {0.45f, 1.0f};
          const int base_exp = mode == QMode::VeryWide ? -30 : -10;
          auto term = [&](TimeKind kind, float m) {
            Term x;
            x.basis = basis;
            x.time = kind;
            x.m = m;
            const bool zero = kind == TimeKind::HermiteCont || kind == TimeKind::ValueCont;
            x.step_exp = zero ? 0 : static_cast<int8_t>(base_exp + static_cast<int>(rng() % (mode == QMode::VeryWide ? 21 : mode == QMode::Tiny || mode == QMode::TinyFar ? 1 : 4)));
            const int count = timeKindIsValue(kind) ? 4 : 8;
            if (!zero)
              for (int j = 0; j < count; ++j) x.q[j] = randomQ(j);
            seg.terms.push_back(x);
          };
          term(s == 0 ? (value ? TimeKind::ValueStart : TimeKind::HermiteStart)
                      : (value ? TimeKind::ValueCont : TimeKind::HermiteCont), 0.0f);
          for (size_t p = 0; p < knots.size(); ++p) {
            if (!value && p >= 1 && rng() % 3 == 0) term(TimeKind::HermiteJump, 0.0f);
            term(value ? TimeKind::ValueKnot : TimeKind::HermiteEnd, knots[p]);
          }
        }
        seg.term_offsets.push_back(static_cast<uint32_t>(seg.terms.size()));
      }
    }
    e.segments.push_back(seg);
  }
  e.header.t_start = 0.0;
  e.header.t_end = t;
  return e;
}

std::vector<RSegment> resolveAll(const Encoded& e) {
  std::vector<RSegment> rs;
  for (size_t s = 0; s < e.segments.size(); ++s) {
    const double d_prev = s > 0 ? e.segments[s - 1].t1 - e.segments[s - 1].t0 : 0.0;
    rs.push_back(resolve(e.segments[s], s > 0 ? &rs[s - 1] : nullptr, d_prev, 3 * e.curves.size()));
  }
  return rs;
}

void expectBitIdentical(const Encoded& e, const char* what) {
  Evaluator ev;
  const Status init = ev.init(e);
  ASSERT_TRUE(init.ok()) << what << ": " << init.toString();
  const std::vector<RSegment> rs = resolveAll(e);
  std::vector<float> got(3 * static_cast<size_t>(e.header.vertex_count));
  std::mt19937 rng(5);
  std::vector<double> times;
  for (int i = 0; i <= 300; ++i) times.push_back(e.header.t_end * i / 300.0);
  for (const Segment& s : e.segments) times.push_back(s.t0);  // segment starts and every knot
  for (const Segment& s : e.segments)
    for (const Term& t : s.terms)
      if (t.time == TimeKind::HermiteEnd || t.time == TimeKind::ValueKnot) times.push_back(s.t0 + t.m * (s.t1 - s.t0));
  for (int i = 0; i < 300; ++i) times.push_back(std::uniform_real_distribution<double>(0, e.header.t_end)(rng));
  for (double t : times) {
    ASSERT_TRUE(ev.evaluate(t, got.data()).ok());
    const std::vector<float> want = evaluateResolved(e, rs, t);
    for (size_t i = 0; i < got.size(); ++i)
      ASSERT_EQ(std::memcmp(&got[i], &want[i], sizeof(float)), 0) << what << " t " << t << " value " << i << ": " << got[i]
                                                                   << " vs " << want[i];
  }
}

TEST(EvaluatorCompact, TinyChainsEvaluateLikeTheResolvedForm) {
  for (uint32_t seed = 31; seed <= 34; ++seed) expectBitIdentical(makeChains(seed, QMode::Tiny), "tiny");
  for (uint32_t seed = 35; seed <= 36; ++seed) expectBitIdentical(makeChains(seed, QMode::TinyFar), "tiny, far");
}

TEST(EvaluatorCompact, NarrowChainsEvaluateLikeTheResolvedForm) {
  for (uint32_t seed = 1; seed <= 4; ++seed) expectBitIdentical(makeChains(seed, QMode::Narrow), "narrow");
}

TEST(EvaluatorCompact, WideChainsEvaluateLikeTheResolvedForm) {
  for (uint32_t seed = 11; seed <= 14; ++seed) expectBitIdentical(makeChains(seed, QMode::Wide), "wide");
}

TEST(EvaluatorCompact, CurvesOfOneValueChainPerAxisEvaluateLikeTheResolvedForm) {
  for (QMode mode : {QMode::Tiny, QMode::TinyFar, QMode::Narrow, QMode::Wide, QMode::VeryWide})
    for (uint32_t seed = 41; seed <= 43; ++seed) expectBitIdentical(makeChains(seed, mode, 12, 4, true), "one basis");
}

// Poly blocks keep their points' quantized u (16 bits, or 32 above 16 u bits) and compute
// u, u^2, u^3 at evaluation: the same floats as the stored blocks of other kinds.
TEST(EvaluatorCompact, PolyBlocksFromWideUEvaluateLikeTheResolvedForm) {
  for (uint32_t seed = 51; seed <= 53; ++seed) {
    Encoded e = makeChains(seed, QMode::Narrow, 12, 3, seed % 2 == 1);
    e.header.u_bits = 20;
    for (Curve& c : e.curves)
      for (uint32_t& u : c.uq) u = u * 256 + (u % 256);
    expectBitIdentical(e, "20-bit u");
  }
}

// Offsets are held as int16 q when every q of the curve fits and q 2^e is exact in
// binary32, else as floats: both as the resolved form's binary32(q 2^e).
TEST(EvaluatorCompact, NarrowAndWideOffsetsEvaluateLikeTheResolvedForm) {
  Encoded e = makeChains(61, QMode::Narrow, 16, 3, true);
  uint32_t c = 0;
  for (Curve& curve : e.curves) {
    const uint32_t n = static_cast<uint32_t>(curve.vertices.size());
    curve.offsets.assign(3 * n, 0);
    for (uint32_t i = 0; i < 3 * n; ++i) curve.offsets[i] = static_cast<int32_t>((i * 2654435761u + c) % 601) - 300;
    switch (c++ % 4) {
      case 0: curve.offset_exp = -9; break;                                  // narrow
      case 1: curve.offset_exp = -9; curve.offsets[0] = 40000; break;        // one q beyond int16: floats
      case 2: curve.offset_exp = -128; break;                                // 2^e not a normal binary32: floats
      default: curve.offset_exp = 40; curve.offsets[1] = 32767; break;       // narrow, large values
    }
  }
  expectBitIdentical(e, "offsets");
}

TEST(EvaluatorCompact, VeryWideChainsEvaluateLikeTheResolvedForm) {
  for (uint32_t seed = 21; seed <= 24; ++seed) expectBitIdentical(makeChains(seed, QMode::VeryWide), "very wide");
}

// Values within 255 of each other are held as bytes over a base, narrow ones in int16,
// wide ones in int32, very wide ones as doubles: the same structure takes more bytes as
// the values widen (and evaluates alike, above).
TEST(EvaluatorCompact, StorageWidensOnlyAsTheValuesNeed) {
  Evaluator tiny, far, narrow, wide, very;
  ASSERT_TRUE(tiny.init(makeChains(3, QMode::Tiny)).ok());
  ASSERT_TRUE(far.init(makeChains(3, QMode::TinyFar)).ok());
  ASSERT_TRUE(narrow.init(makeChains(3, QMode::Narrow)).ok());
  EXPECT_LT(tiny.memoryBreakdown().pieces, far.memoryBreakdown().pieces);  // int16 bases, then int32 ones
  EXPECT_LT(tiny.memoryBreakdown().pieces, narrow.memoryBreakdown().pieces);
  ASSERT_TRUE(wide.init(makeChains(3, QMode::Wide)).ok());
  ASSERT_TRUE(very.init(makeChains(3, QMode::VeryWide)).ok());
  EXPECT_LT(narrow.memoryBreakdown().pieces, wide.memoryBreakdown().pieces);
  EXPECT_LT(wide.memoryBreakdown().pieces, very.memoryBreakdown().pieces);
  EXPECT_EQ(narrow.memoryBreakdown().knots, wide.memoryBreakdown().knots);
}

// The chains of a curve with the same knots hold them once: a file whose every chain has
// its curve's knots holds fewer knot bytes than the same with distinct knots per chain.
TEST(EvaluatorCompact, ChainsOfACurveShareTheirKnots) {
  Encoded shared = makeChains(7, QMode::Narrow, 4, 2);
  Encoded distinct = shared;
  for (Segment& seg : distinct.segments)
    for (Term& t : seg.terms)
      if ((t.time == TimeKind::HermiteEnd || t.time == TimeKind::ValueKnot) && t.basis == 1 && t.m < 1.0f)
        t.m = std::nextafter(t.m, 0.0f);  // basis-1 chains: knots a hair lower
  Evaluator a, b;
  ASSERT_TRUE(a.init(shared).ok());
  ASSERT_TRUE(b.init(distinct).ok());
  EXPECT_LT(a.memoryBreakdown().knots, b.memoryBreakdown().knots);
  expectBitIdentical(distinct, "distinct knots");
}

// Random access: a segment installed with setSegment from a stripped copy of its
// predecessor evaluates exactly as in the fully built evaluator (Cont starts of Value and
// Hermite chains).
TEST(EvaluatorCompact, SetSegmentMatchesInit) {
  const Encoded e = makeChains(9, QMode::Wide, 6, 4);
  Evaluator full, lazy;
  ASSERT_TRUE(full.init(e).ok());
  ASSERT_TRUE(lazy.initStatic(e).ok());
  std::vector<float> x(3 * static_cast<size_t>(e.header.vertex_count)), y(x.size());
  for (uint32_t s : {2u, 0u, 3u, 1u}) {
    ASSERT_TRUE(lazy.setSegment(s, e.segments[s], s > 0 ? &e.segments[s - 1] : nullptr).ok());
    for (int i = 0; i <= 20; ++i) {
      const double t = e.segments[s].t0 + (e.segments[s].t1 - e.segments[s].t0) * i / 20.0 * 0.999;
      ASSERT_TRUE(full.evaluate(t, x.data()).ok());
      ASSERT_TRUE(lazy.evaluate(t, y.data()).ok());
      EXPECT_EQ(x, y) << s << " " << t;
    }
    lazy.core().dropSegment(s);
  }
}

// Grid segments are held as a base per value and 16-bit offsets when every value's range
// fits, else as int32: the same q times 2^17 with the step 2^17 smaller are the same
// positions, held wide, and evaluate bit for bit alike.
TEST(EvaluatorCompact, GridSegmentsNarrowAndWideEvaluateAlike) {
  Encoded narrow = fixtures::gridEncoded();
  Segment& g = narrow.segments[0];
  const std::vector<int32_t> two = g.grid_q;  // frames 0, 1: add frames 2..5 (x moving on)
  for (int f = 2; f <= 5; ++f)
    for (size_t i = 0; i < 9; ++i) g.grid_q.push_back(two[9 + i] + (i % 3 == 0 ? 4 * (f - 1) : 0));
  g.frame_end = 5;
  narrow.header.frame_count = 6;
  narrow.header.fps = 6.0 / (narrow.header.t_end - narrow.header.t_start);
  Encoded wide = narrow;
  for (int32_t& q : wide.segments[0].grid_q) q *= 1 << 17;
  wide.segments[0].grid_step = narrow.segments[0].grid_step / (1 << 17);
  Evaluator a, b;
  ASSERT_TRUE(a.init(narrow).ok());
  ASSERT_TRUE(b.init(wide).ok());
  EXPECT_LT(a.memoryBreakdown().grid, b.memoryBreakdown().grid);
  std::vector<float> x(3 * static_cast<size_t>(narrow.header.vertex_count)), y(x.size());
  for (int i = 0; i <= 50; ++i) {
    const double t = narrow.header.t_start + (narrow.header.t_end - narrow.header.t_start) * i / 50.0;
    ASSERT_TRUE(a.evaluate(t, x.data()).ok());
    ASSERT_TRUE(b.evaluate(t, y.data()).ok());
    EXPECT_EQ(x, y) << t;
  }
}

}  // namespace
}  // namespace pdeanim
