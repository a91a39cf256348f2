// The encoder's value-only (Catmull-Rom) time model (EncodeOptions::value_knots, format
// 2.2): the bound holds on every source frame of procedural animations (checked here from
// the decoded file), across segments (ValueCont) and with motion-frame parts; the Hermite
// path stays available and labels its files as before.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "codec/encode.h"
#include "codec/encode_util.h"
#include "codec/lsq.h"
#include "runtime/evaluate.h"
#include "codec/animation.h"
#include "format/pdeanim_format.h"
#include "codec/encode_file.h"
#include "tools/sim/procedural.h"
#include "tests/encode_fixtures.h"

namespace pdeanim {
namespace {

struct Kinds {
  size_t value = 0, hermite = 0, value_cont = 0;
};

Kinds countKinds(const Encoded& e) {
  Kinds k;
  for (const Segment& s : e.segments)
    for (const Term& t : s.terms) {
      k.value += t.time >= TimeKind::ValueStart;
      k.value_cont += t.time == TimeKind::ValueCont;
      k.hermite += t.time >= TimeKind::HermiteStart && t.time <= TimeKind::HermiteCont;
    }
  return k;
}

using testing_fixtures::maxError;

Animation bar(sim::Motion motion, uint32_t frames) { return testing_fixtures::smallBar(motion, frames); }

// The value fitter's fast pieces against their definitions, bit for bit (the encoder's
// output must not change with them): knot sets of a segment of `frames` frames, the
// knots in tau as the file stores them (floats), tau per frame as the Evaluator.
struct KnotCase {
  std::vector<double> k, tau;
  bool free_start;
};

std::vector<KnotCase> knotCases() {
  std::mt19937 rng(7);
  std::vector<KnotCase> cases;
  for (uint32_t frames : {2u, 3u, 5u, 17u, 121u})
    for (int trial = 0; trial < 12; ++trial) {
      const uint32_t f0 = 13, f1 = f0 + frames - 1;
      const double fps = 30.0;
      auto tau = [&](uint32_t f) { return (f / fps - f0 / fps) / (f1 / fps - f0 / fps); };
      std::vector<uint32_t> knots = {f0};
      for (uint32_t f = f0 + 1; f < f1; ++f)
        if (rng() % 4 == 0 || trial == 0) knots.push_back(f);  // trial 0: a knot at every frame
      knots.push_back(f1);
      KnotCase c;
      c.free_start = trial % 2 == 0;
      for (size_t i = 0; i < knots.size(); ++i)
        c.k.push_back(i == 0 ? 0.0 : i + 1 == knots.size() ? 1.0 : static_cast<double>(static_cast<float>(tau(knots[i]))));
      for (uint32_t f = f0; f <= f1; ++f) c.tau.push_back(tau(f));
      cases.push_back(c);
    }
  return cases;
}

// The trajectory at every frame of `table` from the codec's valueKnotSlopes and valueAt
// (what ValueFitter::fit evaluates frame by frame).
void valueTrajectory(const ValueTable& table, const double* x, double sv, double se, double* out,
                     std::vector<double>* scratch) {
  const int Kn = table.K();
  scratch->resize(2 * (static_cast<size_t>(Kn) + 1));
  double* V = scratch->data();
  double* E = V + Kn + 1;
  double e0 = 0.0;
  valueKnotSlopes(table, x, sv, se, V, E, &e0);
  for (size_t j = 0; j < table.frames.size(); ++j) out[j] = valueAt(table, j, V, E, e0);
}

// The trajectory evaluated directly from its definition (spec 12.6.1), frame by frame:
// the reference the codec's table, slopes and design are checked against.
void valueTrajectoryReference(const std::vector<double>& k, bool free_start, const std::vector<double>& tau,
                              const double* x, double sv, double se, double* out) {
  const int Kn = static_cast<int>(k.size()) - 1;
  std::vector<double> V(Kn + 1), E(Kn + 1);  // E[i]: s-slope at knot i for the piece ending there
  const int k0 = free_start ? 0 : 1;
  if (!free_start) V[0] = sv;
  for (int i = k0; i <= Kn; ++i) V[i] = x[i - k0];
  double e0 = free_start ? (V[1] - V[0]) / (k[1] - k[0]) * (k[1] - k[0]) : se;
  for (int i = 1; i <= Kn; ++i) {
    const int lo = i - 1, hi = i < Kn ? i + 1 : Kn;
    E[i] = (V[hi] - V[lo]) / (k[hi] - k[lo]) * (k[i] - k[i - 1]);
  }
  int p = 1;
  for (size_t j = 0; j < tau.size(); ++j) {
    const double t = tau[j];
    while (p < Kn && t >= k[p]) ++p;
    const double lo = k[p - 1], hi = k[p];
    const double s = (t - lo) / (hi - lo);
    const double r = 1.0 - s;
    const double h00 = (1.0 + 2.0 * s) * r * r, h10 = s * r * r, h01 = s * s * (3.0 - 2.0 * s), h11 = s * s * (s - 1.0);
    const double es = p == 1 ? e0 : E[p - 1] * ((hi - lo) / (lo - k[p - 2]));
    out[j] = V[p - 1] * h00 + es * h10 + V[p] * h01 + E[p] * h11;
  }
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(EncodeValue, FastTrajectoryEqualsReferenceBitForBit) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> value(-3.0, 3.0);
  std::vector<double> scratch;
  for (const KnotCase& c : knotCases()) {
    ValueTable table;
    makeValueTable(c.k, c.free_start, c.tau, &table);
    ASSERT_EQ(table.frames.size(), c.tau.size());
    std::vector<double> x(table.freeCount());
    for (double& v : x) v = value(rng);
    const double sv = value(rng), se = value(rng);
    std::vector<double> fast(c.tau.size()), ref(c.tau.size());
    valueTrajectory(table, x.data(), sv, se, fast.data(), &scratch);
    valueTrajectoryReference(c.k, c.free_start, c.tau, x.data(), sv, se, ref.data());
    for (size_t j = 0; j < ref.size(); ++j)
      ASSERT_TRUE(sameBits(fast[j], ref[j])) << "frame " << j << " of " << ref.size() << ": " << fast[j] << " vs " << ref[j];
  }
}

TEST(EncodeValue, FastDesignEqualsUnitTrajectoriesBitForBit) {
  size_t checked = 0;
  for (const KnotCase& c : knotCases()) {
    ValueTable table;
    makeValueTable(c.k, c.free_start, c.tau, &table);
    std::vector<ValueRow> rows;
    valueDesign(table, &rows);
    const int nf = table.freeCount();
    const size_t frames = c.tau.size();
    ASSERT_EQ(rows.size(), frames);
    // The reference design: column c is the trajectory of the unit vector e_c (the fixed
    // start's value and slope last, ValueCont only).
    std::vector<double> x(nf, 0.0), col(frames);
    for (int cc = 0; cc < nf + 2; ++cc) {
      if (cc >= nf && c.free_start) break;
      if (cc < nf) x[cc] = 1.0;
      valueTrajectoryReference(c.k, c.free_start, c.tau, x.data(), cc == nf ? 1.0 : 0.0, cc == nf + 1 ? 1.0 : 0.0,
                               col.data());
      if (cc < nf) x[cc] = 0.0;
      for (size_t j = 0; j < frames; ++j) {
        const ValueRow& row = rows[j];
        double got = 0.0;
        bool listed = false;
        if (cc == nf) {
          got = row.sv;
          listed = true;
        } else if (cc == nf + 1) {
          got = row.se;
          listed = true;
        } else {
          for (int i = 0; i < row.count; ++i)
            if (row.col[i] == cc) {
              got = row.w[i];
              listed = true;
            }
        }
        if (cc < nf) {  // exactly the nonzeros are listed
          ASSERT_EQ(listed, col[j] != 0.0) << "column " << cc << " frame " << j;
        }
        if (col[j] != 0.0 || got != 0.0) {
          ASSERT_TRUE(sameBits(got, col[j])) << "column " << cc << " frame " << j;
        }
        ++checked;
      }
    }
    for (const ValueRow& row : rows)
      for (int i = 1; i < row.count; ++i) ASSERT_LT(row.col[i - 1], row.col[i]);
  }
  EXPECT_GT(checked, 1000u);
}

TEST(EncodeValue, Pow2StepEqualsLdexp) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> mantissa(-2.0e9, 2.0e9);
  for (int e = -1022; e <= 1023; e += (e > -80 && e < 80) ? 1 : 37) {
    for (int i = 0; i < 20; ++i) {
      const double x = i == 0 ? 1.0 : std::nearbyint(mantissa(rng));
      ASSERT_TRUE(sameBits(x * pow2(e), std::ldexp(x, e))) << x << " e " << e;
    }
  }
  for (int e = -60; e < 10; ++e)
    for (int i = 0; i < 50; ++i) {
      const double c = std::ldexp(mantissa(rng), -40);
      int32_t q = 0;
      const bool ok = quantize(c, e, &q);
      const double v = std::ldexp(c, -e);
      ASSERT_EQ(ok, std::fabs(v) < 2.0e9);
      if (ok) {
        ASSERT_EQ(q, static_cast<int32_t>(std::llround(v)));
      }
    }
}

// The banded Cholesky of EncodeOptions::value_fast_refit solves what a dense solver does.
TEST(EncodeValue, BandedCholeskySolvesTheBandedSystem) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n : {1, 2, 4, 9, 40})
    for (int bw : {0, 1, 3}) {
      // A = sum of outer products of banded rows (as the value design) + a ridge.
      std::vector<double> A(static_cast<size_t>(n) * n, 0.0);
      for (int r = 0; r < 3 * n; ++r) {
        const int c0 = static_cast<int>(rng() % n);
        std::vector<std::pair<int, double>> row;
        for (int c = c0; c <= std::min(n - 1, c0 + bw); ++c) row.push_back({c, u(rng)});
        for (auto& x : row)
          for (auto& y : row) A[static_cast<size_t>(x.first) * n + y.first] += x.second * y.second;
      }
      for (int i = 0; i < n; ++i) A[static_cast<size_t>(i) * n + i] += 1e-3;
      const int w = bw + 1, nrhs = 3;
      std::vector<double> band(static_cast<size_t>(n) * w, 0.0), b(static_cast<size_t>(n) * nrhs), x;
      for (int i = 0; i < n; ++i)
        for (int d = 0; d <= bw && d <= i; ++d) band[static_cast<size_t>(i) * w + d] = A[static_cast<size_t>(i) * n + (i - d)];
      for (double& v : b) v = u(rng);
      x = b;
      ASSERT_TRUE(choleskyBanded(n, bw, band.data()));
      solveCholeskyBanded(n, bw, band.data(), x.data(), nrhs);
      for (int i = 0; i < n; ++i)
        for (int r = 0; r < nrhs; ++r) {
          double ax = 0.0;
          for (int j = 0; j < n; ++j) ax += A[static_cast<size_t>(i) * n + j] * x[static_cast<size_t>(j) * nrhs + r];
          EXPECT_NEAR(ax, b[static_cast<size_t>(i) * nrhs + r], 1e-9) << "n " << n << " bw " << bw;
        }
    }
  double not_pd[2] = {-1.0, 0.0};  // bw 0, n 2: diag(-1, 0)
  EXPECT_FALSE(choleskyBanded(2, 0, not_pd));
}

// value_fast_refit: the chains still meet the bound (checked from the decoded file), and
// the fit is the same least squares: the file stays within a few percent of the exact one.
TEST(EncodeValue, FastRefitMeetsTheBound) {
  for (sim::Motion motion : {sim::Motion::Bend, sim::Motion::Wave}) {
    const Animation anim = bar(motion, 50);
    for (double rel : {1e-2, 1e-3}) {
      size_t bytes[2] = {};
      for (bool fast : {false, true}) {
        EncodeOptions o;
        o.max_error = rel;
        o.max_segment_frames = 16;
        o.grid_fallback = false;
        o.value_fast_refit = fast;
        Encoded enc;
        EncodeStats stats;
        ASSERT_TRUE(encode(anim, o, &enc, &stats).ok());
        EXPECT_EQ(stats.attempts, 1u);  // met by the value chains, no Hermite fallback
        EXPECT_GT(countKinds(enc).value, 0u);
        std::vector<uint8_t> out;
        ASSERT_TRUE(writeEncoded(enc, WriteOptions(), &out).ok());
        Encoded back;
        ASSERT_TRUE(readEncoded(out.data(), out.size(), &back).ok());
        EXPECT_LE(maxError(back, anim), rel * frameBounds(anim, 0).diagonal()) << "fast " << fast << " rel " << rel;
        bytes[fast] = out.size();
      }
      EXPECT_LT(std::fabs(double(bytes[1]) - double(bytes[0])), 0.03 * bytes[0]) << bytes[0] << " " << bytes[1];
    }
  }
}

TEST(EncodeValue, BoundHoldsOnEveryFrameAcrossSegments) {
  for (sim::Motion motion : {sim::Motion::Bend, sim::Motion::Wave, sim::Motion::Twist}) {
    const Animation anim = bar(motion, 50);
    for (int parts : {0, -1}) {
      for (double rel : {1e-2, 1e-3}) {
        EncodeOptions o;
        o.max_error = rel;
        o.max_segment_frames = 16;  // 4 segments: chains continue (ValueCont)
        o.parts = parts;
        o.grid_fallback = false;
        Encoded enc;
        EncodeStats stats;
        ASSERT_TRUE(encode(anim, o, &enc, &stats).ok());
        const Kinds k = countKinds(enc);
        EXPECT_GT(k.value, 0u);
        EXPECT_EQ(k.hermite, 0u);
        EXPECT_GT(k.value_cont, 0u);
        std::vector<uint8_t> bytes;
        ASSERT_TRUE(writeEncoded(enc, WriteOptions(), &bytes).ok());
        // 2.3 (frame interpolation), or 2.4 where the writer kept a 'SEGQ' for a segment.
        EXPECT_TRUE(bytes[10] == 3u || bytes[10] == 4u) << int(bytes[10]);
        Encoded back;
        ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok());
        const double bound = rel * frameBounds(anim, 0).diagonal();
        EXPECT_LE(maxError(back, anim), bound) << "parts " << parts << " rel " << rel;
      }
    }
  }
}

TEST(EncodeValue, HermitePathStaysAvailable) {
  const Animation anim = bar(sim::Motion::Bend, 30);
  EncodeOptions o;
  o.max_error = 1e-3;
  o.value_knots = false;
  Encoded enc;
  EncodeStats stats;
  ASSERT_TRUE(encode(anim, o, &enc, &stats).ok());
  const Kinds k = countKinds(enc);
  EXPECT_EQ(k.value, 0u);
  EXPECT_GT(k.hermite, 0u);
  // With the other 2.2 codings off and without the 2.3 frame interpolation, the Hermite
  // file is a 2.1 / 2.0 file.
  enc.header.flags &= ~kHeaderFlagFrameInterpolation;
  enc.cuts.clear();
  std::vector<uint8_t> bytes;
  WriteOptions wo;
  wo.chain_coding = ChainCoding::Deltas;
  wo.part_order = PartOrder::Vertices;
  wo.motn_coding = MotionCodingChoice::Varints;
  wo.segr_coding = SegrCoding::Never;
  wo.topo_coding = TopoCoding::Delta;
  ASSERT_TRUE(writeEncoded(enc, wo, &bytes).ok());
  EXPECT_LE(bytes[10], 1u);
  EXPECT_LE(maxError(enc, anim), 1e-3 * frameBounds(anim, 0).diagonal());
}

TEST(EncodeValue, PipelineBoundHolds) {
  const Animation anim = bar(sim::Motion::Wave, 40);
  EncodeOptions o;
  o.max_error = 1e-3;
  EncodeResult r;
  ASSERT_TRUE(encodeFile(anim, o, "{}", &r).ok());
  Encoded back;
  ASSERT_TRUE(readEncoded(r.bytes.data(), r.bytes.size(), &back).ok());
  EXPECT_LE(maxError(back, anim), 1e-3 * frameBounds(anim, 0).diagonal());
}

}  // namespace
}  // namespace pdeanim
