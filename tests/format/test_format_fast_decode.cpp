// The decoders' fast path (format/range_coder.h PaddedRangeDecoder, DecodeBuffers) against
// the reference RangeDecoder: on streams the writer codes, and on truncated, garbled and
// lengthened ones, the same values and the same Status (code and message), never a read
// outside the padded copy (the ASan stage runs these), and buffers reused across streams
// of every size, failed ones included, decode as fresh ones do.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "format/motion_coding.h"
#include "format/payloads.h"
#include "format/pdeanim_format.h"
#include "format/q_coding.h"
#include "format/range_coder.h"
#include "format/term_coding.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

// --- Plain values ---------------------------------------------------------------------

using fixtures::encodeValues;

struct Decoded {
  std::vector<int32_t> values;
  std::string status;
};

Decoded referenceValues(const std::vector<uint8_t>& bytes, size_t count) {
  std::vector<IntContext> ctx(3);
  RangeDecoder rc(bytes.data(), bytes.size());
  Decoded d;
  d.values.assign(count, 0);
  for (size_t i = 0; i < count && !rc.overrun(); ++i) d.values[i] = decodeInt(&rc, &ctx[i % 3]);
  d.status = rc.finish().toString();
  return d;
}

// With Context = PackedIntContext (q, 'MOTN') or IntContext (the term fields).
template <class Context>
Decoded fastValues(const std::vector<uint8_t>& bytes, size_t count, std::vector<uint8_t>* padded) {
  std::vector<Context> ctx(3);
  for (Context& c : ctx) c = Context();
  if constexpr (std::is_same_v<Context, PackedIntContext>)
    for (Context& c : ctx) initContext(&c);
  PaddedRangeDecoder rc(padRangeStream(bytes.data(), bytes.size(), padded), bytes.size());
  Decoded d;
  d.values.assign(count, 0);
  for (size_t i = 0; i < count && !rc.overrun(); ++i) d.values[i] = rc.decodeInt(&ctx[i % 3]);
  d.status = rc.finish().toString();
  return d;
}

std::vector<std::vector<int32_t>> valueStreams() {
  std::mt19937 rng(11);
  std::vector<std::vector<int32_t>> s;
  s.push_back({});
  s.push_back(std::vector<int32_t>(700, 0));
  s.push_back({std::numeric_limits<int32_t>::min(), std::numeric_limits<int32_t>::max(), -1, 1, 0,
               std::numeric_limits<int32_t>::min() + 1, 1 << 30, -(1 << 30)});
  std::vector<int32_t> small, any, geometric;
  std::uniform_int_distribution<int32_t> all(std::numeric_limits<int32_t>::min(), std::numeric_limits<int32_t>::max());
  std::geometric_distribution<int> geo(0.05);
  for (int i = 0; i < 1500; ++i) {
    small.push_back(static_cast<int32_t>(rng() % 7) - 3);
    any.push_back(all(rng));
    geometric.push_back(i % 3 ? geo(rng) : -geo(rng));
  }
  s.push_back(small);
  s.push_back(any);
  s.push_back(geometric);
  return s;
}

// Each stream whole, cut short at many lengths, with bytes changed and with bytes added:
// both decoders agree on every value and on the Status.
template <class Context>
void expectSameAsReference(const char* what) {
  std::vector<uint8_t> padded;  // one buffer for every stream: reused
  std::mt19937 rng(5);
  for (const std::vector<int32_t>& values : valueStreams()) {
    const std::vector<uint8_t> bytes = encodeValues(values);
    const size_t n = values.size();
    {
      const Decoded ref = referenceValues(bytes, n), fast = fastValues<Context>(bytes, n, &padded);
      ASSERT_EQ(ref.status, Status().toString()) << what;
      EXPECT_EQ(fast.values, values) << what;
      EXPECT_EQ(fast.status, ref.status) << what;
    }
    std::vector<std::vector<uint8_t>> variants;
    for (size_t keep = 0; keep < bytes.size(); keep += keep < 40 ? 1 : 1 + bytes.size() / 40)
      variants.emplace_back(bytes.begin(), bytes.begin() + static_cast<long>(keep));
    for (int trial = 0; trial < 40 && !bytes.empty(); ++trial) {
      std::vector<uint8_t> bad = bytes;
      bad[rng() % bad.size()] ^= static_cast<uint8_t>(1 + rng() % 255);
      variants.push_back(bad);
    }
    for (size_t extra : {1, 7, 300}) {
      std::vector<uint8_t> longer = bytes;
      for (size_t i = 0; i < extra; ++i) longer.push_back(static_cast<uint8_t>(rng()));
      variants.push_back(longer);
    }
    for (const std::vector<uint8_t>& v : variants) {
      // More values than the stream holds too: the decoders read past the end alike.
      for (size_t count : {n, n + 3, 2 * n + 50}) {
        const Decoded ref = referenceValues(v, count), fast = fastValues<Context>(v, count, &padded);
        EXPECT_EQ(fast.values, ref.values) << what << ": " << v.size() << " of " << bytes.size() << " bytes";
        EXPECT_EQ(fast.status, ref.status) << what << ": " << v.size() << " of " << bytes.size() << " bytes";
      }
    }
  }
}

TEST(FormatFastDecode, ValuesAndStatusAsTheReferenceWithPackedContexts) {
  expectSameAsReference<PackedIntContext>("packed contexts");
}

TEST(FormatFastDecode, ValuesAndStatusAsTheReferenceWithIntContexts) {
  expectSameAsReference<IntContext>("IntContext");
}

TEST(FormatFastDecode, DecodingFarPastTheEndReadsNothingMore) {
  // A caller that never checks overrun(): decodeInt stops reading within the padding
  // (ASan: the padded copy is exactly size + kRangePadding bytes), finish() is Corrupt.
  for (size_t size : {size_t(0), size_t(1), size_t(5), size_t(64)}) {
    std::mt19937 rng(static_cast<uint32_t>(size));
    std::vector<uint8_t> stream(size), padded;
    for (uint8_t& b : stream) b = static_cast<uint8_t>(rng());
    PaddedRangeDecoder rc(padRangeStream(stream.data(), stream.size(), &padded), stream.size());
    ASSERT_EQ(padded.size(), size + kRangePadding);
    PackedIntContext ctx;
    initContext(&ctx);
    for (int i = 0; i < 5000; ++i) (void)rc.decodeInt(&ctx);
    EXPECT_TRUE(rc.overrun());
    EXPECT_EQ(rc.finish().code(), ErrorCode::Corrupt);
  }
}

// --- "Q_Stream" -----------------------------------------------------------------------

struct QCase {
  std::vector<QTermInfo> info;
  std::vector<int32_t> res;
};

std::vector<QCase> qCases() {
  std::vector<QCase> cases;
  // The q values of the fixtures' segments, as the writer codes them.
  for (const Encoded& e : {fixtures::tinyEncoded(), fixtures::largerEncoded(), fixtures::valueEncoded()})
    for (const Segment& s : e.segments) {
      if (s.grid) continue;
      const std::vector<int64_t> pred = hermitePredictors(s);
      cases.push_back({qTermInfo(s, pred), qResiduals(s, pred)});
    }
  // Random terms of every step and neighbour, small and large values, 4 or 8 values each.
  std::mt19937 rng(3);
  for (size_t n : {size_t(1), size_t(17), size_t(400), size_t(3)}) {
    QCase c;
    c.info.resize(n);
    for (size_t k = 0; k < n; ++k) {
      c.info[k].neighbour = k > 0 && rng() % 4 ? static_cast<int64_t>(rng() % k) : -1;
      c.info[k].step = static_cast<int8_t>(static_cast<int>(rng() % 256) - 128);
      c.info[k].count = rng() % 3 ? 8 : 4;
    }
    c.res.assign(8 * n, 0);
    for (int j = 0; j < 8; ++j)
      for (size_t k = 0; k < n; ++k)
        if (j < c.info[k].count)
          c.res[j * n + k] = n == 17 ? static_cast<int32_t>(rng()) : static_cast<int32_t>(rng() % 2001) - 1000;
    cases.push_back(c);
  }
  return cases;
}

TEST(FormatFastDecode, QStreamsAsTheReference) {
  DecodeBuffers buffers;  // reused by every stream, large and small, good and bad
  std::mt19937 rng(9);
  for (const QCase& c : qCases()) {
    std::vector<uint8_t> bytes;
    encodeQStream(c.res, c.info, &bytes);
    std::vector<int32_t> ref, fast;
    ASSERT_TRUE(decodeQStream(bytes.data(), bytes.size(), c.info, &ref).ok());
    const Status s = decodeQStream(bytes.data(), bytes.size(), c.info, &buffers, &fast);
    ASSERT_TRUE(s.ok()) << s.toString();
    EXPECT_EQ(fast, c.res);
    std::vector<std::vector<uint8_t>> variants;
    for (size_t keep = 0; keep < bytes.size(); keep += 1 + bytes.size() / 30)
      variants.emplace_back(bytes.begin(), bytes.begin() + static_cast<long>(keep));
    for (int trial = 0; trial < 30 && !bytes.empty(); ++trial) {
      std::vector<uint8_t> bad = bytes;
      bad[rng() % bad.size()] ^= static_cast<uint8_t>(1 + rng() % 255);
      variants.push_back(bad);
    }
    std::vector<uint8_t> longer = bytes;
    longer.push_back(0);
    variants.push_back(longer);
    for (const std::vector<uint8_t>& v : variants) {
      const Status sr = decodeQStream(v.data(), v.size(), c.info, &ref);
      const Status sf = decodeQStream(v.data(), v.size(), c.info, &buffers, &fast);
      EXPECT_EQ(sf.toString(), sr.toString()) << v.size() << " of " << bytes.size() << " bytes";
      if (sr.ok()) {
        EXPECT_EQ(fast, ref);
      }
    }
  }
}

// --- "Motion_Stream" ------------------------------------------------------------------

// The reference: spec §8.11 read with the bounds-checked RangeDecoder, contexts from the
// residuals themselves (format/motion_coding.cpp before the fast path).
int64_t predictKnot(const int32_t* q, uint32_t k, int order) {
  if (order == 0 || k == 0) return 0;
  const int64_t a = q[3 * (k - 1)];
  if (order == 1 || k == 1) return a;
  const int64_t b = q[3 * (k - 2)];
  if (order == 2) return 2 * a - b;
  return a + ((a - b) >> 1);
}
int capped(int32_t v) { return std::min(magnitudeClass(v), 8); }
int contextOf(int c, int order, int a, int b, int n) {
  const int base = (c < 3 ? 0 : 1) * 4 + order;
  int d = 9;
  if (b != 9 && n != 9) d = (b + n + 1) / 2;
  else if (b != 9) d = b;
  else if (n != 9) d = n;
  return (base * 10 + a) * 10 + d;
}
Status referenceMotionStream(const uint8_t* data, size_t size, Motion* m) {
  const uint32_t K = m->knot_count;
  std::vector<IntContext> ctx(2 * 4 * 10 * 10);
  IntContext pred_ctx[2];
  std::vector<int32_t> cur(6 * static_cast<size_t>(K)), prev(6 * static_cast<size_t>(K));
  RangeDecoder rc(data, size);
  for (uint32_t p = 0; p < m->part_count && !rc.overrun(); ++p) {
    for (int c = 0; c < 6 && !rc.overrun(); ++c) {
      int32_t* q = (c < 3 ? m->rot.data() : m->trans.data()) + m->at(p, 0) + (c % 3);
      const int32_t order = decodeInt(&rc, &pred_ctx[c < 3 ? 0 : 1]);
      if (order < 0 || order >= 4)
        return Status(ErrorCode::Corrupt, "part " + std::to_string(p) + " channel " + std::to_string(c) +
                                              ": predictor " + std::to_string(order) + " is not 0..3");
      for (uint32_t k = 0; k < K && !rc.overrun(); ++k) {
        const int a = k > 0 ? capped(cur[c * K + k - 1]) : 9;
        const int b = c % 3 != 0 ? capped(cur[(c - 1) * K + k]) : 9;
        const int n = p > 0 ? capped(prev[c * K + k]) : 9;
        const int32_t d = decodeInt(&rc, &ctx[static_cast<size_t>(contextOf(c, order, a, b, n))]);
        const int64_t v = predictKnot(q, k, order) + d;
        if (v > kMotionMaxQ || v < -kMotionMaxQ)
          return Status(ErrorCode::Corrupt, "part " + std::to_string(p) + " knot " + std::to_string(k) +
                                                ": quantized value " + std::to_string(v) + " exceeds 2^24");
        q[3 * k] = static_cast<int32_t>(v);
        cur[c * K + k] = d;
      }
    }
    cur.swap(prev);
  }
  return rc.finish();
}

Motion motionOf(uint32_t parts, uint32_t knots, uint32_t seed) {
  std::mt19937 rng(seed);
  Motion m;
  m.part_count = parts;
  m.knot_count = knots;
  m.knot_step = 1;
  m.rot.resize(3ull * parts * knots);
  m.trans.resize(m.rot.size());
  for (uint32_t p = 0; p < parts; ++p)
    for (int a = 0; a < 3; ++a) {
      int32_t r = static_cast<int32_t>(rng() % 2000) - 1000, t = static_cast<int32_t>(rng() % 2000) - 1000;
      for (uint32_t k = 0; k < knots; ++k) {  // smooth walks, with a jump now and then
        r += static_cast<int32_t>(rng() % 21) - 10 + (rng() % 50 == 0 ? 100000 : 0);
        t += static_cast<int32_t>(rng() % 7) - 3;
        m.rot[m.at(p, k) + a] = r;
        m.trans[m.at(p, k) + a] = t;
      }
    }
  return m;
}

TEST(FormatFastDecode, MotionStreamsAsTheReference) {
  DecodeBuffers buffers;
  std::mt19937 rng(13);
  for (const Motion& m : {motionOf(3, 40, 1), motionOf(1, 1, 2), motionOf(12, 200, 3), motionOf(2, 7, 4)}) {
    std::vector<uint8_t> bytes;
    encodeMotionStream(m, &bytes);
    auto blank = [&] {
      Motion b;
      b.part_count = m.part_count;
      b.knot_count = m.knot_count;
      b.rot.assign(m.rot.size(), 0);
      b.trans.assign(m.trans.size(), 0);
      return b;
    };
    Motion ref = blank(), fast = blank();
    ASSERT_TRUE(referenceMotionStream(bytes.data(), bytes.size(), &ref).ok());
    const Status s = decodeMotionStream(bytes.data(), bytes.size(), &fast, &buffers);
    ASSERT_TRUE(s.ok()) << s.toString();
    EXPECT_EQ(fast.rot, m.rot);
    EXPECT_EQ(fast.trans, m.trans);
    std::vector<std::vector<uint8_t>> variants;
    for (size_t keep = 0; keep < bytes.size(); keep += 1 + bytes.size() / 30)
      variants.emplace_back(bytes.begin(), bytes.begin() + static_cast<long>(keep));
    for (int trial = 0; trial < 30; ++trial) {
      std::vector<uint8_t> bad = bytes;
      bad[rng() % bad.size()] ^= static_cast<uint8_t>(1 + rng() % 255);
      variants.push_back(bad);
    }
    for (const std::vector<uint8_t>& v : variants) {
      ref = blank();
      fast = blank();
      const Status sr = referenceMotionStream(v.data(), v.size(), &ref);
      const Status sf = decodeMotionStream(v.data(), v.size(), &fast, &buffers);
      EXPECT_EQ(sf.toString(), sr.toString()) << v.size() << " of " << bytes.size() << " bytes";
      EXPECT_EQ(fast.rot, ref.rot);  // up to where both stopped, the same values
      EXPECT_EQ(fast.trans, ref.trans);
    }
  }
}

// --- "Segment_Stream" -----------------------------------------------------------------

bool sameSegment(const Segment& a, const Segment& b) {
  if (a.term_offsets != b.term_offsets || a.terms.size() != b.terms.size()) return false;
  for (size_t i = 0; i < a.terms.size(); ++i) {
    const Term &x = a.terms[i], &y = b.terms[i];
    if (x.basis != y.basis || x.time != y.time || floatBits(x.m) != floatBits(y.m) || x.step_exp != y.step_exp ||
        x.q != y.q)
      return false;
  }
  return a.frame_begin == b.frame_begin && a.frame_end == b.frame_end;
}

TEST(FormatFastDecode, SegmentStreamsWithReusedBuffersAsWithFreshOnes) {
  DecodeBuffers buffers;
  std::mt19937 rng(17);
  for (const Encoded& e : {fixtures::largerEncoded(), fixtures::tinyEncoded(), fixtures::valueEncoded()}) {
    for (const Segment& seg : e.segments) {
      if (seg.grid) continue;
      std::vector<uint8_t> payload;
      encodeSegmentStream(seg, &payload);
      const uint32_t curves = e.header.curve_count;
      Segment fresh, reused;
      ASSERT_TRUE(decodeSegmentStream(payload.data(), payload.size(), curves, Limits(), &reused, &buffers).ok());
      EXPECT_TRUE(sameSegment(reused, seg));
      // A bad stream between two good ones: the buffers it leaves behind change nothing.
      for (int trial = 0; trial < 20; ++trial) {
        std::vector<uint8_t> bad = payload;
        if (trial % 2) bad.resize(kSegmentFixedSize + rng() % (bad.size() - kSegmentFixedSize));
        else bad[kSegmentFixedSize + rng() % (bad.size() - kSegmentFixedSize)] ^= static_cast<uint8_t>(1 + rng() % 255);
        fresh = Segment();
        reused = Segment();
        const Status sf = decodeSegmentStream(bad.data(), bad.size(), curves, Limits(), &fresh);
        const Status sr = decodeSegmentStream(bad.data(), bad.size(), curves, Limits(), &reused, &buffers);
        EXPECT_EQ(sr.toString(), sf.toString());
        if (sf.ok()) {
          EXPECT_TRUE(sameSegment(reused, fresh));
        }
        reused = Segment();
        ASSERT_TRUE(decodeSegmentStream(payload.data(), payload.size(), curves, Limits(), &reused, &buffers).ok());
        EXPECT_TRUE(sameSegment(reused, seg));
      }
    }
  }
}

TEST(FormatFastDecode, ReaderLoadsWithAScratchAsWithout) {
  WriteOptions o;
  o.segr_coding = SegrCoding::Always;  // every segment a 'SEGR', the knots a "Motion_Stream"
  o.motn_coding = MotionCodingChoice::Stream;
  for (const Encoded& e : {fixtures::largerEncoded(), fixtures::streamsEncoded()}) {
    std::vector<uint8_t> file;
    ASSERT_TRUE(writeEncoded(e, o, &file).ok());
    RandomAccessReader r;
    ASSERT_TRUE(r.open(file.data(), file.size()).ok());
    DecodeScratch scratch;
    for (int round = 0; round < 2; ++round) {
      for (size_t i = r.segmentCount(); i-- > 0;) {  // backwards, then again: every size after every other
        Segment a, b;
        ASSERT_TRUE(r.loadSegment(i, &a).ok());
        ASSERT_TRUE(r.loadSegment(i, &b, &scratch).ok());
        EXPECT_TRUE(sameSegment(a, b)) << i;
        EXPECT_TRUE(sameSegment(b, e.segments[i])) << i;
      }
      if (e.header.flags & kHeaderFlagMotion) {
        Motion a, b;
        ASSERT_TRUE(r.loadMotionKnots(&a).ok());
        ASSERT_TRUE(r.loadMotionKnots(&b, &scratch).ok());
        EXPECT_EQ(b.rot, e.motion.rot);
        EXPECT_EQ(b.trans, e.motion.trans);
        EXPECT_EQ(a.rot, b.rot);
        EXPECT_EQ(a.trans, b.trans);
      }
    }
    EXPECT_GT(scratch.heldBytes(), kRangePadding);
    scratch.release();
    EXPECT_EQ(scratch.heldBytes(), 0u);
  }
}

}  // namespace
}  // namespace pdeanim
