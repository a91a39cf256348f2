// The streaming encoder and the plan / range / join pipeline (codec/plan.h): what it
// reads, that it holds the bound, and that a join is exactly its partials.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "codec/encode_file.h"
#include "codec/parts.h"
#include "codec/plan.h"
#include "tests/encode_fixtures.h"

namespace pdeanim {
namespace {

using testing_fixtures::decodedMaxError;
using testing_fixtures::maxError;
using testing_fixtures::smallBar;

// A source that records how it is read: the largest run of frames one call asks for, and
// every frame asked for at least once.
class CountingSource : public AnimationFrameSource {
 public:
  explicit CountingSource(const Animation& a) : AnimationFrameSource(a), seen_(a.frame_count, 0) {}
  Status readFrames(uint32_t first, uint32_t count, float* out) override {
    largest_ = std::max(largest_, count);
    for (uint32_t f = first; f < first + count && f < seen_.size(); ++f) seen_[f] = 1;
    return AnimationFrameSource::readFrames(first, count, out);
  }
  uint32_t largest_ = 0;
  std::vector<uint8_t> seen_;
};

EncodeOptions options(uint32_t segment_frames = 30) {
  EncodeOptions o;
  o.max_error = 1e-3;
  o.max_segment_frames = segment_frames;
  return o;
}

TEST(Plan, APlanOfEveryFrameAndOneRangeAreTheSingleEncode) {
  // With the static part decided from every frame, a plan and one range over every frame
  // make encodeFile's decisions and continue the chains across segments: the same file.
  const Animation anim = smallBar(sim::Motion::Wave, 97);
  EncodeResult single;
  ASSERT_TRUE(encodeFile(anim, options(), "{}", &single).ok());
  CountingSource source(anim);
  PlanOptions po;
  po.sample_step = 1;
  Encoded plan, whole;
  ASSERT_TRUE(makePlan(&source, options(), po, "{}", &plan).ok());
  CountingSource ranged(anim);
  ASSERT_TRUE(encodeRange(&ranged, plan, 0, anim.frame_count - 1, options(), &whole).ok());
  std::vector<uint8_t> bytes;
  ASSERT_TRUE(writeEncoded(whole, WriteOptions(), &bytes).ok());
  EXPECT_EQ(bytes, single.bytes);
  // A segment at a time: 30-frame segments share their end frames.
  EXPECT_LE(ranged.largest_, 31u);
  // The streaming encoder gives that file.
  EncodeResult streamed;
  ASSERT_TRUE(encodeStreaming(&source, options(), po, "{}", &streamed).ok());
  EXPECT_EQ(streamed.bytes, single.bytes);
}

TEST(Plan, StreamingEncodeOfASampleHoldsTheBoundReadingASegmentAtATime) {
  const Animation anim = smallBar(sim::Motion::Twist, 121);
  CountingSource source(anim);
  PlanOptions po;
  po.sample_step = 4;
  EncodeResult r;
  ASSERT_TRUE(encodeStreaming(&source, options(), po, "{}", &r).ok());
  EXPECT_LE(source.largest_, 31u);
  EXPECT_TRUE(std::all_of(source.seen_.begin(), source.seen_.end(), [](uint8_t s) { return s == 1; }));
  const double bound = 1e-3 * frameBounds(anim, 0).diagonal();
  EXPECT_LE(decodedMaxError(r.bytes, anim), bound);
  EXPECT_LE(r.stats.errors.max, bound);
  // The curves of the sample are checked on every frame: no segment falls back to a
  // grid, and the file stays near encodeFile's.
  EXPECT_EQ(r.stats.grid_segments, 0u);
  EncodeResult single;
  ASSERT_TRUE(encodeFile(anim, options(), "{}", &single).ok());
  EXPECT_LE(static_cast<double>(r.bytes.size()), 1.1 * static_cast<double>(single.bytes.size()));
}

TEST(Plan, CurvesOfASampleAreSplitWhereOtherFramesMissTheirShape) {
  // A bar whose frames outside every 8th bend it in a shape no cubic per curve follows:
  // the sample sees a straight bar, the check on every frame splits its curves.
  Animation anim = smallBar(sim::Motion::Rigid, 33);
  for (uint32_t f = 0; f < anim.frame_count; ++f) {
    if (f % 8 == 0) continue;
    float* p = anim.frame(f);
    for (uint32_t v = 0; v < anim.vertex_count; ++v) p[3 * v + 1] += 0.3f * std::sin(6.0f * p[3 * v]);
  }
  AnimationFrameSource source(anim);
  PlanOptions po;
  po.sample_step = 8;
  EncodeOptions o = options();
  o.parts = 0;
  Encoded plan;
  PlanStats stats;
  ASSERT_TRUE(makePlan(&source, o, po, "{}", &plan, &stats).ok());
  EXPECT_GT(stats.curve_splits, 0u);
  EXPECT_GT(plan.curves.size(), stats.sample.curves);
  Encoded whole;
  EncodeStats range_stats;
  ASSERT_TRUE(encodeRange(&source, plan, 0, anim.frame_count - 1, o, &whole, &range_stats).ok());
  EXPECT_LE(maxError(whole, anim), plan.header.error_bound);
}

TEST(Plan, FrameByFrameMotionFitIsTheWholeFit) {
  const Animation anim = smallBar(sim::Motion::Rigid, 50);
  MotionFitOptions mo;
  mo.parts = 4;
  mo.bound = 1e-3 * frameBounds(anim, 0).diagonal();
  const std::vector<uint32_t> part = partitionVertices(anim, mo);
  Motion whole, frames;
  Animation local;
  ASSERT_TRUE(fitMotion(anim, part, mo, &whole, &local).ok());
  AnimationFrameSource source(anim);
  ASSERT_TRUE(fitMotionFrames(&source, part, mo, &frames).ok());
  EXPECT_EQ(frames.knot_step, whole.knot_step);
  EXPECT_EQ(frames.rot, whole.rot);
  EXPECT_EQ(frames.trans, whole.trans);
  EXPECT_EQ(frames.vertex_part, whole.vertex_part);
  EXPECT_EQ(frames.rot_exp, whole.rot_exp);
  // localFrame is fitMotion's local animation.
  std::vector<float> l(3ull * anim.vertex_count);
  for (uint32_t f : {0u, 17u, 49u}) {
    localFrame(whole, anim.fps, f, anim.vertex_count, anim.frame(f), l.data());
    EXPECT_TRUE(std::equal(l.begin(), l.end(), local.frame(f)));
  }
}

struct Pipeline {
  Animation anim = smallBar(sim::Motion::Bend, 121);
  Encoded plan;
  std::vector<Encoded> partials;
  void run(const std::vector<std::pair<uint32_t, uint32_t>>& ranges) {
    AnimationFrameSource source(anim);
    ASSERT_TRUE(makePlan(&source, options(), PlanOptions(), "{\"plan\":{}}", &plan).ok());
    for (const auto& r : ranges) {
      CountingSource ranged(anim);
      Encoded p;
      ASSERT_TRUE(encodeRange(&ranged, plan, r.first, r.second, options(), &p).ok());
      // A range reads only its own frames.
      for (uint32_t f = 0; f < anim.frame_count; ++f)
        EXPECT_EQ(ranged.seen_[f] != 0, f >= r.first && f <= r.second) << "frame " << f;
      partials.push_back(std::move(p));
    }
  }
};

TEST(Plan, FourRangesJoinToAFileWithinTheBound) {
  Pipeline p;
  p.run({{0, 30}, {30, 60}, {60, 90}, {90, 120}});
  ASSERT_EQ(p.plan.segments.size(), 4u);
  for (const Segment& s : p.plan.segments) EXPECT_TRUE(segmentIsPlaceholder(s));
  std::vector<Encoded> shuffled = {p.partials[2], p.partials[0], p.partials[3], p.partials[1]};
  Encoded joined;
  ASSERT_TRUE(joinPartials(shuffled, &joined).ok());
  const double bound = p.plan.header.error_bound;
  EXPECT_LE(maxError(joined, p.anim), bound);
  // Each segment is its partial's, so the join decodes exactly as the partials did.
  for (size_t g = 0; g < 4; ++g) {
    const Encoded& one = p.partials[g];
    EXPECT_FALSE(segmentIsPlaceholder(one.segments[g]));
    EXPECT_EQ(one.segments[g].terms.size(), joined.segments[g].terms.size());
    EXPECT_EQ(one.segments[g].term_offsets, joined.segments[g].term_offsets);
    float worst = 0;
    for (const Encoded& q : p.partials) worst = std::max(worst, q.header.max_error);
    EXPECT_EQ(joined.header.max_error, worst);
  }
  std::vector<uint8_t> bytes;
  ASSERT_TRUE(writeEncoded(joined, WriteOptions(), &bytes).ok());
  EXPECT_LE(decodedMaxError(bytes, p.anim), bound);
  // Against the whole animation encoded as one range of the same plan: the three
  // restarted chains cost a little.
  Pipeline whole;
  whole.run({{0, 120}});
  std::vector<uint8_t> one;
  ASSERT_TRUE(writeEncoded(whole.partials[0], WriteOptions(), &one).ok());
  EXPECT_LE(static_cast<double>(bytes.size()), 1.25 * static_cast<double>(one.size()));
}

TEST(Plan, JoinRefusesMissingDuplicateAndForeignSegments) {
  Pipeline p;
  p.run({{0, 60}, {60, 120}, {0, 30}});
  Encoded out;
  Status st = joinPartials({p.partials[0]}, &out);
  EXPECT_EQ(st.code(), ErrorCode::InvalidArgument);
  EXPECT_NE(st.message().find("in no partial"), std::string::npos) << st.message();
  st = joinPartials({p.partials[0], p.partials[1], p.partials[2]}, &out);
  EXPECT_EQ(st.code(), ErrorCode::InvalidArgument);
  EXPECT_NE(st.message().find("is in partials"), std::string::npos) << st.message();
  // A partial of another plan (another bound).
  Pipeline other;
  AnimationFrameSource source(other.anim);
  EncodeOptions o = options();
  o.max_error = 2e-3;
  ASSERT_TRUE(makePlan(&source, o, PlanOptions(), "{\"plan\":{}}", &other.plan).ok());
  Encoded foreign;
  ASSERT_TRUE(encodeRange(&source, other.plan, 60, 120, o, &foreign).ok());
  st = joinPartials({p.partials[0], foreign}, &out);
  EXPECT_EQ(st.code(), ErrorCode::InvalidArgument);
  EXPECT_NE(st.message().find("same plan"), std::string::npos) << st.message();
  // A segment that continues its chains, taken without the segment before it.
  Encoded spliced = p.partials[1], last = p.partials[1];
  spliced.segments[3] = p.plan.segments[3];  // segment 2 only
  last.segments[2] = p.plan.segments[2];     // segment 3 only
  ASSERT_TRUE(segmentContinues(last.segments[3]));
  st = joinPartials({p.partials[0], spliced, last}, &out);
  EXPECT_EQ(st.code(), ErrorCode::InvalidArgument);
  EXPECT_NE(st.message().find("continues a segment of another partial"), std::string::npos) << st.message();
}

TEST(Plan, RangesMustBeWholeSegmentsOfTheSource) {
  Pipeline p;
  p.run({});
  AnimationFrameSource source(p.anim);
  Encoded out;
  Status st = encodeRange(&source, p.plan, 10, 60, options(), &out);
  EXPECT_EQ(st.code(), ErrorCode::InvalidArgument);
  EXPECT_NE(st.message().find("not whole segments"), std::string::npos) << st.message();
  const Animation shorter = smallBar(sim::Motion::Bend, 100);
  AnimationFrameSource wrong(shorter);
  st = encodeRange(&wrong, p.plan, 0, 30, options(), &out);
  EXPECT_EQ(st.code(), ErrorCode::InvalidArgument);
  // A partial is not a plan.
  Encoded partial;
  ASSERT_TRUE(encodeRange(&source, p.plan, 0, 30, options(), &partial).ok());
  st = encodeRange(&source, partial, 0, 60, options(), &out);
  EXPECT_EQ(st.code(), ErrorCode::InvalidArgument);
}

}  // namespace
}  // namespace pdeanim
