// The encoder: the bound holds on every source frame (checked here independently of
// the encoder's own verification), degenerate and bad inputs, determinism across
// thread counts, and paper mode against the Foundation fitter.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "codec/encode.h"
#include "codec/paper/fit.h"
#include "codec/parameterization.h"
#include "format/pdeanim_format.h"
#include "codec/encode_file.h"
#include "codec/paper/paper.h"
#include "tools/sim/procedural.h"
#include "tests/encode_fixtures.h"

namespace pdeanim {
namespace {

using testing_fixtures::decodedMaxError;
using testing_fixtures::smallBar;

// A tiny position-based-dynamics cloth: a 12x12 grid pinned at two corners, falling
// under gravity, distance constraints projected Gauss-Seidel style (Mueller et al.).
Animation pbdCloth(uint32_t frames = 48) {
  const uint32_t n = 12;
  const float spacing = 0.1f;
  Animation anim;
  anim.vertex_count = n * n;
  anim.frame_count = frames;
  anim.fps = 60.0;
  std::vector<float> x(3 * n * n), v(3 * n * n, 0.0f), p(3 * n * n);
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t k = j * n + i;
      x[3 * k] = i * spacing;
      x[3 * k + 1] = 1.0f;
      x[3 * k + 2] = j * spacing;
    }
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t k = j * n + i;
      if (i + 1 < n) edges.push_back({k, k + 1});
      if (j + 1 < n) edges.push_back({k, k + n});
      if (i + 1 < n && j + 1 < n) {
        anim.triangles.insert(anim.triangles.end(), {k, k + n, k + 1, k + 1, k + n, k + n + 1});
        edges.push_back({k, k + n + 1});
      }
    }
  std::vector<float> rest(edges.size());
  for (size_t e = 0; e < edges.size(); ++e) {
    float d2 = 0;
    for (int a = 0; a < 3; ++a) d2 += std::pow(x[3 * edges[e].first + a] - x[3 * edges[e].second + a], 2.0f);
    rest[e] = std::sqrt(d2);
  }
  auto pinned = [&](uint32_t k) { return k == 0 || k == n - 1; };
  const float dt = 1.0f / 60.0f;
  for (uint32_t f = 0; f < frames; ++f) {
    anim.positions.insert(anim.positions.end(), x.begin(), x.end());
    for (int sub = 0; sub < 4; ++sub) {
      const float h = dt / 4;
      for (uint32_t k = 0; k < n * n; ++k) {
        if (!pinned(k)) v[3 * k + 1] -= 9.81f * h;
        for (int a = 0; a < 3; ++a) p[3 * k + a] = pinned(k) ? x[3 * k + a] : x[3 * k + a] + h * v[3 * k + a];
      }
      for (int it = 0; it < 8; ++it)
        for (size_t e = 0; e < edges.size(); ++e) {
          const uint32_t a = edges[e].first, b = edges[e].second;
          float d[3], len = 0;
          for (int c = 0; c < 3; ++c) {
            d[c] = p[3 * b + c] - p[3 * a + c];
            len += d[c] * d[c];
          }
          len = std::sqrt(len);
          if (len < 1e-9f) continue;
          const float wa = pinned(a) ? 0.f : 1.f, wb = pinned(b) ? 0.f : 1.f;
          if (wa + wb == 0) continue;
          const float corr = (len - rest[e]) / (len * (wa + wb));
          for (int c = 0; c < 3; ++c) {
            p[3 * a + c] += wa * corr * d[c];
            p[3 * b + c] -= wb * corr * d[c];
          }
        }
      for (uint32_t k = 0; k < 3 * n * n; ++k) {
        v[k] = (p[k] - x[k]) / h * 0.995f;
        x[k] = p[k];
      }
    }
  }
  return anim;
}

void expectBoundHolds(const Animation& anim, double rel, const char* what) {
  EncodeOptions o;
  o.max_error = rel;
  EncodeResult r;
  const Status st = encodeFile(anim, o, "{}", &r);
  ASSERT_TRUE(st.ok()) << what << ": " << st.toString();
  const double bound = rel * frameBounds(anim, 0).diagonal();
  EXPECT_NEAR(r.stats.bound_abs, bound, 1e-12 * bound);
  const double measured = decodedMaxError(r.bytes, anim);
  EXPECT_LE(measured, bound) << what << " at " << rel;
  EXPECT_NEAR(measured, r.stats.errors.max, 1e-9 + 1e-6 * bound) << what;
  // And the file is smaller than raw float32 frames.
  EXPECT_LT(r.bytes.size(), 12.0 * anim.vertex_count * anim.frame_count) << what;
}

TEST(Encode, BoundHoldsOnSyntheticMotions) {
  const struct {
    sim::Motion motion;
    const char* name;
  } motions[] = {{sim::Motion::Rigid, "rigid"}, {sim::Motion::Bend, "bend"}, {sim::Motion::Twist, "twist"},
                 {sim::Motion::Wave, "wave"}};
  for (const auto& m : motions) {
    const Animation anim = smallBar(m.motion);
    for (double rel : {1e-2, 1e-3, 1e-4}) expectBoundHolds(anim, rel, m.name);
  }
}

TEST(Encode, BoundHoldsWithNoise) {
  const Animation anim = smallBar(sim::Motion::Noise, 30, 0.01);
  for (double rel : {1e-2, 1e-3}) expectBoundHolds(anim, rel, "noise");
}

TEST(Encode, BoundHoldsOnPbdCloth) {
  const Animation anim = pbdCloth();
  for (double rel : {1e-2, 1e-3, 1e-4}) expectBoundHolds(anim, rel, "pbd cloth");
}

TEST(Encode, BoundInSceneUnits) {
  const Animation anim = smallBar(sim::Motion::Bend, 24);
  EncodeOptions o;
  o.max_error_abs = 0.002;
  EncodeResult r;
  ASSERT_TRUE(encodeFile(anim, o, "{}", &r).ok());
  EXPECT_DOUBLE_EQ(r.stats.bound_abs, 0.002);
  EXPECT_LE(decodedMaxError(r.bytes, anim), 0.002);
}

TEST(Encode, DeterministicAcrossThreadCounts) {
  const Animation anim = smallBar(sim::Motion::Twist, 30);
  std::vector<uint8_t> reference;
  for (uint32_t threads : {1u, 2u, 3u, 8u}) {
    EncodeOptions o;
    o.threads = threads;
    EncodeResult r;
    ASSERT_TRUE(encodeFile(anim, o, "{}", &r).ok());
    if (reference.empty())
      reference = r.bytes;
    else
      EXPECT_EQ(r.bytes, reference) << threads << " threads";
  }
}

TEST(Encode, DegenerateInputs) {
  // One frame.
  Animation one = smallBar(sim::Motion::Bend, 1);
  expectBoundHolds(one, 1e-3, "one frame");
  // A static animation.
  Animation still = smallBar(sim::Motion::Bend, 10);
  for (uint32_t f = 1; f < still.frame_count; ++f)
    std::copy(still.frame(0), still.frame(0) + 3 * still.vertex_count, still.frame(f));
  expectBoundHolds(still, 1e-3, "static");
  // One vertex, no triangles, moving.
  Animation single;
  single.vertex_count = 1;
  single.frame_count = 20;
  for (uint32_t f = 0; f < 20; ++f) single.positions.insert(single.positions.end(), {float(f) * 0.1f, std::sin(f * 0.3f), 0.0f});
  EncodeOptions o;
  o.max_error_abs = 1e-3;
  EncodeResult r;
  ASSERT_TRUE(encodeFile(single, o, "{}", &r).ok());
  EXPECT_LE(decodedMaxError(r.bytes, single), 1e-3);
  // Zero-size bounding box on the first frame: falls back to the animation's extent.
  Animation point = single;
  for (uint32_t f = 0; f < 20; ++f) point.frame(f)[0] = point.frame(f)[1] = 0.0f;
  point.frame(19)[2] = 1.0f;
  o = EncodeOptions();
  ASSERT_TRUE(encodeFile(point, o, "{}", &r).ok());
  EXPECT_LE(decodedMaxError(r.bytes, point), 1e-3 * 1.0 + 1e-12);
  // Isolated vertices (on no triangle) and a non-manifold edge.
  Animation nm = smallBar(sim::Motion::Wave, 20);
  const uint32_t base = nm.vertex_count;
  nm.vertex_count += 3;
  std::vector<float> pos;
  for (uint32_t f = 0; f < nm.frame_count; ++f) {
    const float* p = nm.frame(0) + static_cast<size_t>(f) * base * 3;  // old layout
    pos.insert(pos.end(), p, p + 3 * base);
    pos.insert(pos.end(), {5.0f, 3.0f + 0.01f * f, 0.0f, 5.0f, 4.0f, 1.0f, -2.0f, 0.0f, 0.5f * f / 20.0f});
  }
  nm.positions = pos;
  nm.triangles.insert(nm.triangles.end(), {0, 1, base});  // third triangle on edge (0,1)
  expectBoundHolds(nm, 1e-3, "isolated + non-manifold");
}

TEST(Encode, BadInputsAreClearErrors) {
  Animation anim = smallBar(sim::Motion::Bend, 5);
  Encoded out;
  EncodeStats stats;
  Animation nan = anim;
  nan.positions[17] = std::numeric_limits<float>::quiet_NaN();
  Status st = encode(nan, EncodeOptions(), &out, &stats);
  EXPECT_EQ(st.code(), ErrorCode::BadInput);
  EXPECT_NE(st.message().find("non-finite"), std::string::npos) << st.message();
  Animation inf = anim;
  inf.positions[3] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(encode(inf, EncodeOptions(), &out, &stats).code(), ErrorCode::BadInput);
  Animation mismatch = anim;
  mismatch.positions.resize(mismatch.positions.size() - 3);  // cache has one vertex fewer
  EXPECT_EQ(encode(mismatch, EncodeOptions(), &out, &stats).code(), ErrorCode::BadInput);
  Animation bad_tri = anim;
  bad_tri.triangles[4] = anim.vertex_count;
  EXPECT_EQ(encode(bad_tri, EncodeOptions(), &out, &stats).code(), ErrorCode::BadInput);
  EncodeOptions bad_curves;
  bad_curves.curves = {{0, 1, 2}};  // does not cover the mesh
  EXPECT_EQ(encode(anim, bad_curves, &out, &stats).code(), ErrorCode::InvalidArgument);
  // Coordinates the format cannot store are bad input for every encoder entry point,
  // not only for encodeFile.
  Animation huge = anim;
  for (float& v : huge.positions) v *= std::ldexp(1.0f, 57);
  st = encode(huge, EncodeOptions(), &out, &stats);
  EXPECT_EQ(st.code(), ErrorCode::BadInput);
  EXPECT_NE(st.message().find("2^56"), std::string::npos) << st.message();
  EXPECT_EQ(encodePaper(huge, PaperOptions(), &out, &stats).code(), ErrorCode::BadInput);
}

TEST(Encode, PaperModeReproducesTheFitter) {
  const Animation anim = smallBar(sim::Motion::Bend, 30);
  // Explicit curves: the rings' rows along the bar (one curve per side).
  PaperOptions o;
  const uint32_t sides = 8, rings = 21;
  for (uint32_t s = 0; s < sides; ++s) {
    Chain c;
    for (uint32_t r = 0; r < rings; ++r) c.push_back(r * sides + s);
    o.curves.push_back(c);
  }
  o.curves.push_back({rings * sides});
  o.curves.push_back({rings * sides + 1});
  o.keyframe_a = 3;
  o.keyframe_b = 25;
  Encoded enc;
  EncodeStats stats;
  ASSERT_TRUE(encodePaper(anim, o, &enc, &stats).ok());
  ASSERT_EQ(enc.segments.size(), 1u);
  ASSERT_EQ(enc.curves.size(), o.curves.size());
  const std::vector<uint32_t> keys = {3, 25};
  const Chain& chain = o.curves[2];
  const std::vector<double> u = paperParam(chain, anim, keys);
  const Curve& curve = enc.curves[2];
  ASSERT_EQ(curve.vertices, chain);
  for (int a = 0; a < 3; ++a) {
    const size_t n = chain.size();
    std::vector<double> ua(n), samples(2 * n);
    for (size_t i = 0; i < n; ++i) {
      ua[i] = curve.uq[curve.uIndex(a, static_cast<uint32_t>(i))] * (1.0 / 65535.0);  // as the encoder
      EXPECT_NEAR(ua[i], u[a * n + i], 1.0 / 65535.0);
      samples[i] = anim.frame(3)[3 * chain[i] + a];
      samples[n + i] = anim.frame(25)[3 * chain[i] + a];
    }
    const double tau[2] = {0, 1};
    const AxisFit fit = fitAxis(ua.data(), static_cast<int>(n), tau, 2, samples.data(), FitOptions());
    const Term& t = enc.segments[0].terms[enc.segments[0].term_offsets[3 * 2 + a]];
    EXPECT_EQ(paperForm(t.time, curve.bases[a][0].kind), fit.form);
    EXPECT_FLOAT_EQ(t.m, static_cast<float>(fit.m));
    EXPECT_FLOAT_EQ(curve.bases[a][0].k, static_cast<float>(fit.k));
  }
  // The paper's mode reports its error honestly on every frame (no bound).
  EncodeResult r;
  ASSERT_TRUE(encodePaperFile(anim, o, "{}", &r).ok());
  EXPECT_GT(r.stats.errors.max, 0.0);
  EXPECT_EQ(r.stats.errors.frame_max.size(), anim.frame_count);
}

}  // namespace
}  // namespace pdeanim

namespace pdeanim {
namespace {

TEST(Encode, PdeSpaceBasisOptionKeepsTheBound) {
  // The optional second space basis ExpTrig(K) (the PDE's e^{±Ku}, cos Ku, sin Ku) on
  // curves a cubic cannot follow: the bound still holds and some curve uses it.
  const Animation anim = smallBar(sim::Motion::Wave, 30);
  EncodeOptions o;
  o.max_error = 1e-4;
  o.pde_space_basis = true;
  o.curve_length = 21;
  EncodeResult r;
  ASSERT_TRUE(encodeFile(anim, o, "{}", &r).ok());
  EXPECT_LE(decodedMaxError(r.bytes, anim), 1e-4 * frameBounds(anim, 0).diagonal());
  EXPECT_GT(r.stats.pde_curves, 0u);
  Encoded enc;
  ASSERT_TRUE(readEncoded(r.bytes.data(), r.bytes.size(), &enc).ok());
  bool has_exptrig = false;
  for (const Curve& c : enc.curves) has_exptrig |= c.bases[0].size() == 2 && c.bases[0][1].kind == SpaceKind::ExpTrig;
  EXPECT_TRUE(has_exptrig);
}

}  // namespace
}  // namespace pdeanim
