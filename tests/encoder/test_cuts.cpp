// Clip cuts (codec/cuts.h) and the encoder's knots with a jump (format 2.2 HermiteJump):
// detection finds inserted jumps exactly and nothing in smooth motion; an encode with
// cuts meets the bound on every frame (the cut frames included), uses HermiteJump terms
// and is a 2.2 file; with clip_cuts off, or without cuts in the curves' input, it is the
// 2.1 encoder's output.
#include <gtest/gtest.h>

#include <cmath>

#include "codec/cuts.h"
#include "codec/encode.h"
#include "format/pdeanim_format.h"
#include "codec/encode_file.h"
#include "tools/sim/procedural.h"
#include "tests/encode_fixtures.h"

namespace pdeanim {
namespace {

using testing_fixtures::frameError;

Animation bar(sim::Motion motion, uint32_t frames, double fps) {
  return testing_fixtures::smallBar(motion, frames, 0.0, fps);
}

double diagonal(const Animation& anim) { return frameBounds(anim, 0).diagonal(); }

// Clips laid end to end: from each frame in `at` on, every vertex is rotated about the
// bar's middle by a fixed angle and moved (and, if `bend`, bent: a jump that is not
// rigid), so the pose jumps between frames at-1 and at.
Animation withJumps(Animation anim, const std::vector<uint32_t>& at, bool bend = false) {
  for (size_t k = 0; k < at.size(); ++k) {
    const double ang = 0.35 * (k % 2 == 0 ? 1.0 : -0.8), c = std::cos(ang), s = std::sin(ang);
    for (uint32_t f = at[k]; f < anim.frame_count; ++f) {
      float* p = anim.frame(f);
      for (uint32_t v = 0; v < anim.vertex_count; ++v) {
        const double x = p[3 * v] - 5.0, y = p[3 * v + 1];
        p[3 * v] = static_cast<float>(5.0 + c * x - s * y + 0.3);
        p[3 * v + 1] = static_cast<float>(s * x + c * y);
        p[3 * v + 2] += 0.2f;
        if (bend) p[3 * v + 2] += static_cast<float>((k % 2 == 0 ? 0.6 : -0.5) * (x / 5.0) * (x / 5.0));
      }
    }
  }
  return anim;
}

std::vector<uint32_t> cutFrames(const Animation& anim) {
  std::vector<uint32_t> out;
  for (const CutInfo& c : detectCuts(anim, diagonal(anim))) out.push_back(c.frame);
  return out;
}

TEST(ClipCuts, InsertedJumpsAreFoundExactly) {
  // Low frame rates (large motion between frames) and high ones.
  for (double fps : {10.0, 15.0, 25.0, 60.0}) {
    for (sim::Motion m : {sim::Motion::Bend, sim::Motion::Twist, sim::Motion::Wave}) {
      const Animation anim = withJumps(bar(m, 70, fps), {20, 33, 34, 60});
      // Two adjacent cuts (33 and 34): a one-frame clip.
      EXPECT_EQ(cutFrames(anim), (std::vector<uint32_t>{19, 32, 33, 59})) << "fps " << fps << " motion " << int(m);
    }
  }
}

TEST(ClipCuts, SmoothMotionHasNone) {
  for (double fps : {10.0, 15.0, 25.0, 60.0})
    for (sim::Motion m : {sim::Motion::Rigid, sim::Motion::Bend, sim::Motion::Twist, sim::Motion::Wave})
      EXPECT_TRUE(cutFrames(bar(m, 70, fps)).empty()) << "fps " << fps << " motion " << int(m);
  // A static animation (no motion at all) and one of three frames.
  Animation still = bar(sim::Motion::Rigid, 10, 30.0);
  for (uint32_t f = 1; f < still.frame_count; ++f)
    std::copy(still.frame(0), still.frame(0) + 3 * still.vertex_count, still.frame(f));
  EXPECT_TRUE(cutFrames(still).empty());
  EXPECT_TRUE(cutFrames(bar(sim::Motion::Bend, 3, 30.0)).empty());
}

TEST(ClipCuts, BounceIsNotACut) {
  // A velocity reversal (a bounce, as in the PBD scenes) changes the velocity once: one
  // large second difference, not the opposite pair of a jump.
  Animation anim = bar(sim::Motion::Rigid, 40, 20.0);
  const Animation rest = anim;
  for (uint32_t f = 0; f < anim.frame_count; ++f) {
    const double y = 4.0 - 0.5 * std::fabs(static_cast<double>(f) - 20.0);  // falls, bounces at 20
    for (uint32_t v = 0; v < anim.vertex_count; ++v) anim.frame(f)[3 * v + 1] = rest.frame(0)[3 * v + 1] + static_cast<float>(y);
  }
  EXPECT_TRUE(cutFrames(anim).empty());
}

size_t countJumps(const Encoded& e) {
  size_t n = 0;
  for (const Segment& s : e.segments)
    for (const Term& t : s.terms) n += t.time == TimeKind::HermiteJump;
  return n;
}

TEST(ClipCuts, EncodeWithCutsMeetsTheBoundAtEveryFrame) {
  // Segments of 16 frames: cuts inside segments, next to a segment boundary (frames 31|32
  // and 32|33 around the boundary at 32) and a one-frame clip.
  const Animation anim = withJumps(bar(sim::Motion::Bend, 70, 15.0), {10, 32, 33, 47, 48}, true);
  const struct {
    int parts;
    double rel;
  } cases[] = {{0, 1e-2}, {0, 1e-3}, {1, 1e-3}};
  for (const auto& c : cases) {
    {
      const int parts = c.parts;
      const double rel = c.rel;
      EncodeOptions o;
      o.value_knots = false;  // clip cuts give Hermite chains their jumps
      o.max_error = rel;
      o.parts = parts;
      o.max_segment_frames = 16;
      EncodeResult r;
      const Status st = encodeFile(anim, o, "{}", &r);
      ASSERT_TRUE(st.ok()) << st.toString();
      EXPECT_EQ(r.stats.source_cuts, 5u);
      EXPECT_EQ(r.stats.cuts, (std::vector<uint32_t>{9, 31, 32, 46, 47}));
      Encoded e;
      ASSERT_TRUE(readEncoded(r.bytes.data(), r.bytes.size(), &e).ok());
      EXPECT_GE(r.bytes[10], 3) << "an encoded file interpolates between frames: version 2.3 or later";
      EXPECT_NE(e.header.flags & kHeaderFlagFrameInterpolation, 0u);
      EXPECT_EQ(e.cuts, (std::vector<uint32_t>{9, 31, 32, 46, 47})) << "the source's cuts are the file's 'CUTS'";
      EXPECT_GT(countJumps(e), 0u);
      Evaluator ev;
      ASSERT_TRUE(ev.init(e).ok());
      const double bound = rel * diagonal(anim);
      for (uint32_t f = 0; f < anim.frame_count; ++f) EXPECT_LE(frameError(ev, anim, f), bound) << "frame " << f;
      // Without cuts: no jump (the file may still be 2.2 for its other codings), also
      // within the bound, and larger.
      o.clip_cuts = false;
      EncodeResult plain;
      ASSERT_TRUE(encodeFile(anim, o, "{}", &plain).ok());
      EXPECT_TRUE(plain.stats.cuts.empty());
      Encoded pe;
      ASSERT_TRUE(readEncoded(plain.bytes.data(), plain.bytes.size(), &pe).ok());
      EXPECT_EQ(countJumps(pe), 0u);
      EXPECT_LE(plain.stats.errors.max, bound);
      // Measured: 8579 vs 9154 bytes (parts 0) and 8078 vs 9100 (parts 1) at 1e-3.
      if (rel == 1e-3) {
        EXPECT_LT(r.bytes.size(), plain.bytes.size()) << "parts " << parts;
      }
    }
  }
}

TEST(ClipCuts, RigidJumpsFollowedByMotionFramesNeedNoJumpKnot) {
  // Rigid jumps: with motion frames (automatic part count) the parts follow them, the
  // curves' input has no jump, so no knot gets one and the file is the one without cuts.
  const Animation anim = withJumps(bar(sim::Motion::Bend, 70, 15.0), {10, 32, 33, 47, 48});
  EncodeOptions o;
  o.value_knots = false;  // clip cuts give Hermite chains their jumps
  o.max_error = 1e-3;
  o.max_segment_frames = 16;
  EncodeResult r, plain;
  ASSERT_TRUE(encodeFile(anim, o, "{}", &r).ok());
  o.clip_cuts = false;
  ASSERT_TRUE(encodeFile(anim, o, "{}", &plain).ok());
  EXPECT_EQ(r.stats.source_cuts, 5u);
  EXPECT_GT(r.stats.parts, 0u);
  EXPECT_TRUE(r.stats.cuts.empty());
  // The same file but for 'CUTS', which lists the source's cuts for the interpolation
  // between frames (spec §8.14).
  Encoded a, b;
  ASSERT_TRUE(readEncoded(r.bytes.data(), r.bytes.size(), &a).ok());
  ASSERT_TRUE(readEncoded(plain.bytes.data(), plain.bytes.size(), &b).ok());
  EXPECT_EQ(a.cuts, (std::vector<uint32_t>{9, 31, 32, 46, 47}));  // a jump at frame f is the cut f - 1
  EXPECT_TRUE(b.cuts.empty());
  b.cuts = a.cuts;
  std::vector<uint8_t> rewritten;
  ASSERT_TRUE(writeEncoded(b, WriteOptions(), &rewritten).ok());
  EXPECT_EQ(r.bytes, rewritten);
  EXPECT_LE(r.stats.errors.max, 1e-3 * diagonal(anim));
}

TEST(ClipCuts, NoCutsNoChange) {
  // Smooth motion: no cut is found, so the encode is the same with and without the option.
  const Animation anim = bar(sim::Motion::Twist, 40, 30.0);
  EncodeOptions o;
  o.value_knots = false;  // clip cuts give Hermite chains their jumps
  o.max_error = 1e-3;
  o.parts = 0;
  Encoded a, b;
  ASSERT_TRUE(encode(anim, o, &a, nullptr).ok());
  o.clip_cuts = false;
  ASSERT_TRUE(encode(anim, o, &b, nullptr).ok());
  std::vector<uint8_t> ba, bb;
  ASSERT_TRUE(writeEncoded(a, WriteOptions(), &ba).ok());
  ASSERT_TRUE(writeEncoded(b, WriteOptions(), &bb).ok());
  EXPECT_EQ(ba, bb);
  EXPECT_EQ(countJumps(a), 0u);
}

}  // namespace
}  // namespace pdeanim
