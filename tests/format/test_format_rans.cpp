// Format 2.4: 'SEGQ', whose q values are "Q_Rans" (static rANS of the magnitude class with
// the format's frequencies, sign and low bits raw; spec §8.15): the frequency table, round
// trips on random and extreme values, every truncation and damage is a clean error, the
// chunk and the writer's choice, the version rules, and the 2.4 golden file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "format/motion_coding.h"
#include "format/payloads.h"
#include "format/pdeanim_format.h"
#include "format/q_coding.h"
#include "format/range_coder.h"
#include "format/term_coding.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

TEST(FormatRans, EveryContextsFrequenciesSumTo4096) {
  for (int c = 0; c < kQContextCount; ++c) {
    const uint16_t* f = qClassFrequencies(c);
    uint32_t sum = 0;
    for (int s = 0; s < kQClassSymbols; ++s) {
      EXPECT_GE(f[s], 1u) << "context " << c << " symbol " << s;  // every value is codable
      sum += f[s];
    }
    EXPECT_EQ(sum, 1u << kQRansProbBits) << "context " << c;
  }
}

// Terms in a few slots (neighbour: the previous term of the slot), random steps, 4 or 8
// values, residuals from small to the int32 extremes (escape classes 15..32 included).
struct QCase {
  std::vector<QTermInfo> info;
  std::vector<int32_t> res;
};
QCase randomCase(std::mt19937& rng, size_t n, int spread) {
  QCase c;
  c.info.resize(n);
  std::vector<int64_t> last(5, -1);
  for (size_t k = 0; k < n; ++k) {
    const size_t slot = rng() % 5;
    c.info[k].neighbour = last[slot];
    last[slot] = static_cast<int64_t>(k);
    c.info[k].step = static_cast<int8_t>(static_cast<int>(rng() % 9) - 4);
    c.info[k].count = rng() % 3 == 0 ? 4 : 8;
  }
  c.res.assign(8 * n, 0);
  for (int j = 0; j < 8; ++j)
    for (size_t k = 0; k < n; ++k) {
      if (j >= c.info[k].count) continue;
      const int pick = static_cast<int>(rng() % 16);
      int32_t v;
      if (pick == 0) v = std::numeric_limits<int32_t>::min();
      else if (pick == 1) v = std::numeric_limits<int32_t>::max();
      else if (pick < 6) v = 0;
      else v = static_cast<int32_t>(rng() % (2u << spread)) - (1 << spread);
      c.res[j * n + k] = v;
    }
  return c;
}

TEST(FormatRans, RoundTripsRandomAndExtremeValues) {
  std::mt19937 rng(11);
  DecodeBuffers buffers;
  for (int trial = 0; trial < 200; ++trial) {
    const QCase c = randomCase(rng, 1 + rng() % 300, 1 + trial % 30);
    std::vector<uint8_t> bytes;
    encodeQRans(c.res, c.info, &bytes);
    std::vector<int32_t> back;
    const Status s = decodeQRans(bytes.data(), bytes.size(), c.info, &buffers, &back);
    ASSERT_TRUE(s.ok()) << trial << ": " << s.toString();
    EXPECT_EQ(back, c.res) << trial;
  }
  // No value at all: Rans_Size 4, the state 2^16, no raw byte.
  std::vector<uint8_t> empty;
  encodeQRans({}, {}, &empty);
  EXPECT_EQ(empty, (std::vector<uint8_t>{4, 0, 0, 1, 0}));
  std::vector<int32_t> back;
  EXPECT_TRUE(decodeQRans(empty.data(), empty.size(), {}, &buffers, &back).ok());
}

TEST(FormatRans, TruncationsExtraBytesAndDamageAreCleanErrors) {
  std::mt19937 rng(12);
  DecodeBuffers buffers;
  const QCase c = randomCase(rng, 120, 12);
  std::vector<uint8_t> bytes;
  encodeQRans(c.res, c.info, &bytes);
  std::vector<int32_t> back;
  for (size_t n = 0; n < bytes.size(); ++n) {
    const Status s = decodeQRans(bytes.data(), n, c.info, &buffers, &back);
    EXPECT_FALSE(s.ok()) << "prefix " << n;
    EXPECT_TRUE(s.code() == ErrorCode::Corrupt || s.code() == ErrorCode::Truncated) << n << ": " << s.toString();
  }
  std::vector<uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_EQ(decodeQRans(longer.data(), longer.size(), c.info, &buffers, &back).code(), ErrorCode::Corrupt);
  // A nonzero padding bit in the last raw byte (the raw stream ends mid-byte here).
  size_t raw_bits = 0;
  for (int j = 0; j < 8; ++j)
    for (size_t k = 0; k < c.info.size(); ++k) {
      if (j >= c.info[k].count) continue;
      const int cl = magnitudeClass(c.res[j * c.info.size() + k]);
      raw_bits += (cl >= kQClassSymbols - 1 ? 5 : 0) + (cl ? static_cast<size_t>(cl) : 0);
    }
  if (raw_bits % 8 != 0) {
    std::vector<uint8_t> padded = bytes;
    padded.back() |= 1;
    EXPECT_EQ(decodeQRans(padded.data(), padded.size(), c.info, &buffers, &back).code(), ErrorCode::Corrupt);
  }
  // Flipped bytes: Ok (other values) or Corrupt, never anything else (ASan: no stray read).
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<uint8_t> g = bytes;
    g[rng() % g.size()] ^= static_cast<uint8_t>(1u << (rng() % 8));
    const Status s = decodeQRans(g.data(), g.size(), c.info, &buffers, &back);
    if (!s.ok()) {
      EXPECT_TRUE(s.code() == ErrorCode::Corrupt || s.code() == ErrorCode::Truncated) << s.toString();
    }
  }
}

bool sameTerms(const Segment& a, const Segment& b) {
  if (a.term_offsets != b.term_offsets || a.terms.size() != b.terms.size()) return false;
  for (size_t i = 0; i < a.terms.size(); ++i) {
    const Term &x = a.terms[i], &y = b.terms[i];
    if (x.basis != y.basis || x.time != y.time || std::memcmp(&x.m, &y.m, 4) != 0 || x.step_exp != y.step_exp ||
        x.q != y.q)
      return false;
  }
  return a.frame_begin == b.frame_begin && a.frame_end == b.frame_end;
}

std::vector<uint8_t> writeSegq(const Encoded& e, int zstd_level, RansCoding q = RansCoding::Auto) {
  WriteOptions o;
  o.zstd_level = zstd_level;
  o.motn_coding = MotionCodingChoice::Stream;
  o.segr_coding = SegrCoding::Always;
  o.rans_coding = q;
  std::vector<uint8_t> out;
  if (!writeEncoded(e, o, &out).ok()) out.clear();
  return out;
}

TEST(FormatRans, SegqRoundTripsFixturesAndNeedsVersion24) {
  for (const Encoded& e : {fixtures::tinyEncoded(), fixtures::largerEncoded(), fixtures::streamsEncoded(),
                           fixtures::valueEncoded()}) {
    for (const Segment& seg : e.segments) {
      if (seg.grid) continue;
      std::vector<uint8_t> payload;
      encodeSegmentRans(seg, &payload);
      Segment back;
      const Status st = decodeSegmentRans(payload.data(), payload.size(), e.header.curve_count, Limits(), &back);
      ASSERT_TRUE(st.ok()) << st.toString();
      EXPECT_TRUE(sameTerms(back, seg));
      // Every prefix is a clean error.
      for (size_t n = 0; n < payload.size(); ++n) {
        Segment s;
        EXPECT_FALSE(decodeSegmentRans(payload.data(), n, e.header.curve_count, Limits(), &s).ok()) << n;
      }
    }
    const std::vector<uint8_t> file = writeSegq(e, 0);
    ASSERT_FALSE(file.empty());
    EXPECT_EQ(file[10], 4);
    EXPECT_GT(fixtures::chunkOffset(file, kChunkSegq), 0u);
    EXPECT_EQ(fixtures::chunkOffset(file, kChunkSegr), 0u);
    Encoded back;
    const Status s = readEncoded(file.data(), file.size(), &back);
    ASSERT_TRUE(s.ok()) << s.toString();
    EXPECT_TRUE(encodedEqual(back, e));
    // Random access and the stream decoder read it too.
    RandomAccessReader index;
    ASSERT_TRUE(index.open(file.data(), file.size()).ok());
    for (size_t i = 0; i < e.segments.size(); ++i) {
      Segment seg;
      ASSERT_TRUE(index.loadSegment(i, &seg).ok());
      EXPECT_TRUE(sameTerms(seg, e.segments[i]));
    }
    StreamDecoder dec;
    ASSERT_TRUE(dec.feed(file.data(), file.size()).ok());
    EXPECT_TRUE(dec.finish().ok());
    // Labelled 2.3: 'SEGQ' is Corrupt there (and a "Motion_Coding" 4 'MOTN' in the static
    // part, which random access reads at open).
    std::vector<uint8_t> old = file;
    old[10] = 3;
    EXPECT_EQ(readEncoded(old.data(), old.size(), &back).code(), ErrorCode::Corrupt);
    Segment seg;
    const Status opened = index.open(old.data(), old.size());
    if (e.motion.empty()) {
      ASSERT_TRUE(opened.ok()) << opened.toString();
      EXPECT_EQ(index.loadSegment(0, &seg).code(), ErrorCode::Corrupt);
    } else {
      EXPECT_EQ(opened.code(), ErrorCode::Corrupt) << opened.toString();
    }
  }
  // A 2.4 label on a file without 'SEGQ': Corrupt (it must say 2.3 or lower).
  std::vector<uint8_t> f = writeSegq(fixtures::tinyEncoded(), 0, RansCoding::Never);
  ASSERT_LE(f[10], 3);
  f[10] = 4;
  Encoded back;
  EXPECT_EQ(readEncoded(f.data(), f.size(), &back).code(), ErrorCode::Corrupt);
}

TEST(FormatRans, WriterKeepsTheSmallerSegmentChunk) {
  // 'SEGQ' takes 'SEGR''s place among the candidates: the file is never bigger than with
  // byte planes alone, and a 'SEGQ' is kept only where it is the smallest chunk.
  for (const Encoded& e : {fixtures::tinyEncoded(), fixtures::largerEncoded(), fixtures::streamsEncoded()})
    for (int level : {0, 19}) {
      WriteOptions planes, chosen;
      planes.zstd_level = chosen.zstd_level = level;
      planes.segm_q_coding = QCodingChoice::Planes;
      planes.segr_coding = SegrCoding::Never;
      std::vector<uint8_t> a, b;
      ASSERT_TRUE(writeEncoded(e, planes, &a).ok());
      ASSERT_TRUE(writeEncoded(e, chosen, &b).ok());
      EXPECT_LE(b.size(), a.size());
      Encoded back;
      ASSERT_TRUE(readEncoded(b.data(), b.size(), &back).ok());
      EXPECT_TRUE(encodedEqual(back, e));
    }
}

TEST(FormatRans, MotionRansAloneMakesA24File) {
  // "Motion_Coding" 4 without any 'SEGQ' (every segment byte planes): a valid 2.4 file;
  // with the 2.4 codings off the same content is 2.2 ("Motion_Coding" 3).
  const Encoded e = fixtures::motionEncoded();
  WriteOptions o;
  o.zstd_level = 0;
  o.motn_coding = MotionCodingChoice::Stream;
  o.segr_coding = SegrCoding::Never;
  std::vector<uint8_t> f;
  ASSERT_TRUE(writeEncoded(e, o, &f).ok());
  EXPECT_EQ(f[10], 4);
  EXPECT_EQ(fixtures::chunkOffset(f, kChunkSegq), 0u);
  const size_t motn = fixtures::chunkOffset(f, kChunkMotn);
  ASSERT_GT(motn, 0u);
  EXPECT_EQ(f[motn + kChunkHeaderSize + 9 + e.motion.part_count], kMotionCodingRans);  // after "Rot_Exps"
  // The test fixtures' chunk splicer labels such a file as the writer does.
  EXPECT_EQ(fixtures::joinFile(fixtures::splitFile(f)), f);
  Encoded back;
  ASSERT_TRUE(readEncoded(f.data(), f.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, e));
  RandomAccessReader index;
  ASSERT_TRUE(index.open(f.data(), f.size()).ok());
  Motion knots;
  ASSERT_TRUE(index.loadMotionKnots(&knots).ok());
  EXPECT_EQ(knots.rot, e.motion.rot);
  EXPECT_EQ(knots.trans, e.motion.trans);
  o.rans_coding = RansCoding::Never;
  std::vector<uint8_t> v22;
  ASSERT_TRUE(writeEncoded(e, o, &v22).ok());
  EXPECT_EQ(v22[10], 2);
  EXPECT_EQ(v22[motn + kChunkHeaderSize + 9 + e.motion.part_count], kMotionCodingStream);
}

// motionEncoded() over 400 frames: 3 parts, a knot a frame, smooth rotations and
// translations with small noise (so that no coding wins by default).
Encoded longMotionEncoded() {
  Encoded e = fixtures::motionEncoded();
  Header& h = e.header;
  h.frame_count = 400;
  h.fps = 50.0;
  h.t_end = h.t_start + (h.frame_count - 1) / h.fps;
  e.segments[0].frame_end = h.frame_count - 1;
  e.segments[0].t1 = h.t_end;
  Motion& m = e.motion;
  m.part_count = 3;
  m.vertex_part = {0, 1, 2};
  m.pivot = {{{0.0f, 0.0f, 0.0f}}, {{1.0f, 1.0f, 0.0f}}, {{0.5f, 0.0f, 0.0f}}};
  m.rot_exp = {-12, -12, -12};
  m.trans_exp = -10;
  m.knot_step = 1;
  m.knot_count = motionKnotCount(h.frame_count, 1);
  m.rot.resize(m.at(m.part_count, 0));
  m.trans.resize(m.rot.size());
  std::mt19937 rng(3);
  for (uint32_t p = 0; p < m.part_count; ++p)
    for (uint32_t k = 0; k < m.knot_count; ++k)
      for (int a = 0; a < 3; ++a) {
        const double x = 0.02 * k + p + 0.7 * a;
        m.rot[m.at(p, k) + a] = static_cast<int32_t>(std::lround(3000 * std::sin(x))) + static_cast<int32_t>(rng() % 5) - 2;
        m.trans[m.at(p, k) + a] = static_cast<int32_t>(std::lround(800 * std::cos(1.3 * x))) + static_cast<int32_t>(rng() % 3) - 1;
      }
  return e;
}

// The 'MOTN' chunk's stored size in a file written with these options.
uint32_t motnSize(const Encoded& e, MotionCodingChoice motn, RansCoding rans, int level) {
  WriteOptions o;
  o.zstd_level = level;
  o.motn_coding = motn;
  o.rans_coding = rans;
  std::vector<uint8_t> f;
  if (!writeEncoded(e, o, &f).ok()) return 0;
  const size_t at = fixtures::chunkOffset(f, kChunkMotn);
  return at ? loadLE32(f.data() + at + 8) : 0;
}

TEST(FormatRans, WriterKeepsTheSmallestMotn) {
  // Auto offers varints, "Motion_Stream" and "Motion_Rans" and keeps the smallest chunk.
  for (const Encoded& e : {fixtures::motionEncoded(), fixtures::streamsEncoded(), longMotionEncoded()})
    for (int level : {0, 19}) {
      const uint32_t varints = motnSize(e, MotionCodingChoice::Varints, RansCoding::Auto, level);
      const uint32_t stream = motnSize(e, MotionCodingChoice::Stream, RansCoding::Never, level);
      const uint32_t rans = motnSize(e, MotionCodingChoice::Stream, RansCoding::Auto, level);
      ASSERT_GT(varints, 0u);
      ASSERT_GT(stream, 0u);
      ASSERT_GT(rans, 0u);
      EXPECT_EQ(motnSize(e, MotionCodingChoice::Auto, RansCoding::Auto, level), std::min({varints, stream, rans}))
          << varints << " " << stream << " " << rans;
    }
}

std::string dataPath24(const std::string& name) { return std::string(PDEANIM_TEST_DATA_DIR) + "/v2.4/" + name; }

TEST(FormatRans, GoldenFileIsPinned) {
  // streamsEncoded() with a range-coded 'MOTN' and every segment as 'SEGQ', chunks raw.
  std::vector<uint8_t> golden;
  ASSERT_TRUE(readFile(dataPath24("segq-raw.pdeanim"), &golden).ok()) << dataPath24("segq-raw.pdeanim");
  EXPECT_EQ(writeSegq(fixtures::streamsEncoded(), 0), golden);
  ASSERT_GE(golden.size(), 16u);
  EXPECT_EQ(golden[10], 4);
  Encoded back;
  ASSERT_TRUE(readEncoded(golden.data(), golden.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, fixtures::streamsEncoded()));
}

TEST(FormatRans, DISABLED_RegenerateGoldenFile) {
  ASSERT_TRUE(fixtures::writeFileForTest(dataPath24("segq-raw.pdeanim"), writeSegq(fixtures::streamsEncoded(), 0)));
}

}  // namespace
}  // namespace pdeanim
