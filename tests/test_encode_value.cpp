// The encoder's value-only (Catmull-Rom) time model (EncodeOptions::value_knots, format
// 2.2): the bound holds on every source frame of procedural animations (checked here from
// the decoded file), across segments (ValueCont) and with motion-frame parts; the Hermite
// path stays available and labels its files as before.
#include <gtest/gtest.h>

#include <cmath>

#include "codec/encode.h"
#include "codec/evaluate.h"
#include "codec/pdeanim_codec.h"
#include "format/pdeanim_format.h"
#include "tools/encode_pipeline.h"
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
        EXPECT_EQ(bytes[10], 2u);  // version 2.2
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
  // With the other 2.2 codings off, the Hermite file is a 2.1 / 2.0 file.
  std::vector<uint8_t> bytes;
  WriteOptions wo;
  wo.chain_coding = ChainCoding::Deltas;
  wo.part_order = PartOrder::Vertices;
  wo.motn_coding = MotnCoding::Varints;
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
  ASSERT_TRUE(encodeVerified(anim, o, "{}", &r).ok());
  Encoded back;
  ASSERT_TRUE(readEncoded(r.bytes.data(), r.bytes.size(), &back).ok());
  EXPECT_LE(maxError(back, anim), 1e-3 * frameBounds(anim, 0).diagonal());
}

}  // namespace
}  // namespace pdeanim
