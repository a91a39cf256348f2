// Format 2.2 stream codings: the range-coded 'MOTN' ("Motion_Coding" 3, "Motion_Stream")
// and 'SEGR' (term fields and q values in one "Segment_Stream"): round trips on random
// and extreme values, every truncation and garbage is a clean error, the writer's choice,
// the version rules (a 2.1 file with either is Corrupt; a 2.2 file needs one), the
// allocation bounds, and the 2.2 golden file.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "format/motion_coding.h"
#include "format/payloads.h"
#include "format/range_coder.h"
#include "format/pdeanim_format.h"
#include "format/term_coding.h"
#include "format/validate.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using fixtures::joinFile;
using fixtures::splitFile;
using fixtures::streamsEncoded;
using fixtures::writeBytes;

std::vector<uint8_t> write22(const Encoded& e, int zstd_level, MotionCodingChoice motn = MotionCodingChoice::Auto,
                             SegrCoding segr = SegrCoding::Auto) {
  WriteOptions o;
  o.zstd_level = zstd_level;
  o.motn_coding = motn;
  o.segr_coding = segr;
  o.rans_coding = RansCoding::Never;  // the 2.2 'SEGR'
  std::vector<uint8_t> out;
  if (!writeEncoded(e, o, &out).ok()) out.clear();
  return out;
}

Header headerFor(uint32_t vertices, uint32_t frames) {
  Header h;
  h.vertex_count = vertices;
  h.frame_count = frames;
  return h;
}

// A motion of `parts` parts and `frames` frames, values from `gen`.
template <class Gen>
Motion makeMotion(uint32_t parts, uint32_t frames, uint32_t step, Gen gen) {
  Motion m;
  m.part_count = parts;
  m.knot_step = step;
  m.knot_count = motionKnotCount(frames, step);
  m.rot_exp.assign(parts, -12);
  m.trans_exp = -8;
  m.rot.resize(3ull * parts * m.knot_count);
  m.trans.resize(3ull * parts * m.knot_count);
  for (size_t i = 0; i < m.rot.size(); ++i) {
    m.rot[i] = gen(i, 0);
    m.trans[i] = gen(i, 1);
  }
  return m;
}

// A decoder of 2.4, which reads both coded layouts ("Motion_Coding" 3 and 4).
Status decodeCoded(const uint8_t* p, size_t n, const Header& h, Motion* m, bool* used_stream = nullptr,
                   bool* used_rans = nullptr) {
  return decodeMotion(p, n, h, m, true, used_stream, Limits(), nullptr, true, used_rans);
}

void expectMotionRoundTrip(const Motion& m, uint32_t frames, const char* what) {
  for (const MotionCoding coding : {MotionCoding::Stream, MotionCoding::Rans}) {
  std::vector<uint8_t> payload;
  encodeMotion(m, coding, &payload);
  Motion back;
  back.part_count = m.part_count;
  bool used = false, used_rans = false;
  const Status s = decodeCoded(payload.data(), payload.size(), headerFor(m.part_count, frames), &back, &used, &used_rans);
  ASSERT_TRUE(s.ok()) << what << ": " << s.toString();
  EXPECT_EQ(used, coding == MotionCoding::Stream) << what;
  EXPECT_EQ(used_rans, coding == MotionCoding::Rans) << what;
  EXPECT_EQ(back.rot, m.rot) << what;
  EXPECT_EQ(back.trans, m.trans) << what;
  EXPECT_EQ(back.rot_exp, m.rot_exp) << what;
  EXPECT_EQ(back.trans_exp, m.trans_exp) << what;
  // A 2.1 decoder's view: "Motion_Coding" 3 is not a predictor; a 2.3 one's: 4 is Corrupt.
  Motion old;
  old.part_count = m.part_count;
  const Status s21 = decodeMotion(payload.data(), payload.size(), headerFor(m.part_count, frames), &old, false);
  EXPECT_EQ(s21.code(), ErrorCode::Corrupt) << what;
  const Status s23 = decodeMotion(payload.data(), payload.size(), headerFor(m.part_count, frames), &old, true);
  EXPECT_EQ(s23.code(), coding == MotionCoding::Rans ? ErrorCode::Corrupt : ErrorCode::Ok) << what;
  }
}

TEST(FormatStreams, MotionStreamRoundTrips) {
  std::mt19937 rng(7);
  const int32_t kMax = kMotionMaxQ;
  expectMotionRoundTrip(makeMotion(3, 50, 1, [](size_t, int) { return 0; }), 50, "all zero");
  expectMotionRoundTrip(makeMotion(2, 40, 3, [&](size_t i, int) { return (i % 2) ? kMax : -kMax; }), 40, "+-2^24");
  expectMotionRoundTrip(makeMotion(2, 40, 1, [&](size_t, int c) { return c ? kMax : -kMax; }), 40, "constant extremes");
  expectMotionRoundTrip(makeMotion(5, 90, 2, [&](size_t, int) {
                          return static_cast<int32_t>(rng() % (2u * kMax + 1)) - kMax;
                        }), 90, "uniform random");
  expectMotionRoundTrip(makeMotion(4, 200, 1, [&](size_t i, int c) {
                          return static_cast<int32_t>((i / 3) * (c ? 3 : -2)) + static_cast<int32_t>(rng() % 5);
                        }), 200, "smooth + noise");
  expectMotionRoundTrip(makeMotion(1, 1, 1, [](size_t, int) { return 5; }), 1, "one knot");
}

TEST(FormatStreams, MotionStreamRejectsOutOfRangeValues) {
  // A stream may code a knot value beyond 2^24 (the coder codes any int32): Corrupt.
  for (const MotionCoding coding : {MotionCoding::Stream, MotionCoding::Rans})
    for (int32_t bad : {kMotionMaxQ + 1, -kMotionMaxQ - 1, INT32_MAX, INT32_MIN}) {
      Motion m = makeMotion(2, 6, 1, [](size_t, int) { return 0; });
      m.trans[7] = bad;
      std::vector<uint8_t> payload;
      encodeMotion(m, coding, &payload);
      Motion back;
      back.part_count = 2;
      EXPECT_EQ(decodeCoded(payload.data(), payload.size(), headerFor(2, 6), &back).code(), ErrorCode::Corrupt) << bad;
    }
}

TEST(FormatStreams, MotionStreamTruncationAndGarbageAreCleanErrors) {
  const Encoded e = streamsEncoded();
  for (const MotionCoding coding : {MotionCoding::Stream, MotionCoding::Rans}) {
  std::vector<uint8_t> payload;
  encodeMotion(e.motion, coding, &payload);
  const Header& h = e.header;
  for (size_t n = 0; n < payload.size(); ++n) {
    Motion back;
    back.part_count = e.motion.part_count;
    EXPECT_FALSE(decodeCoded(payload.data(), n, h, &back).ok()) << "prefix " << n;
  }
  std::vector<uint8_t> longer = payload;
  longer.push_back(0);
  Motion back;
  back.part_count = e.motion.part_count;
  EXPECT_EQ(decodeCoded(longer.data(), longer.size(), h, &back).code(), ErrorCode::Corrupt);
  std::mt19937 rng(11);
  const size_t stream_begin = 9 + e.motion.part_count + 1;
  for (int trial = 0; trial < 300; ++trial) {  // any stream bytes: ok or a clean error
    std::vector<uint8_t> g = payload;
    for (size_t i = stream_begin; i < g.size(); ++i)
      if (rng() % 4 == 0) g[i] = static_cast<uint8_t>(rng());
    Motion m;
    m.part_count = e.motion.part_count;
    const Status s = decodeCoded(g.data(), g.size(), h, &m);
    if (s.ok()) {
      for (int32_t v : m.rot) EXPECT_LE(std::abs(v), kMotionMaxQ);
      for (int32_t v : m.trans) EXPECT_LE(std::abs(v), kMotionMaxQ);
    } else {
      EXPECT_EQ(s.code(), ErrorCode::Corrupt) << s.toString();
    }
  }
  }
}

TEST(FormatStreams, MotionStreamBoundsAllocationByItsSize) {
  // 3 parts and a million frames claimed by a 3-byte stream: refused before allocating.
  std::vector<uint8_t> payload;
  const uint32_t frames = 1000000;
  putLE32(&payload, motionKnotCount(frames, 1));
  putLE32(&payload, 1);
  putU8(&payload, 0);
  for (int p = 0; p < 3; ++p) putU8(&payload, 0);
  putU8(&payload, kMotionCodingStream);
  for (int i = 0; i < 3; ++i) putU8(&payload, 0);
  Motion m;
  m.part_count = 3;
  const Status s = decodeMotion(payload.data(), payload.size(), headerFor(3, frames), &m, true);
  EXPECT_EQ(s.code(), ErrorCode::Corrupt) << s.toString();
  EXPECT_TRUE(m.rot.empty());
  // Beyond the chunk size limit: LimitExceeded.
  Limits small;
  small.max_chunk_size = 1000;
  std::vector<uint8_t> ok_payload;
  Motion big = makeMotion(3, 100, 1, [](size_t, int) { return 1; });
  encodeMotion(big, MotionCoding::Stream, &ok_payload);
  Motion back;
  back.part_count = 3;
  EXPECT_EQ(decodeMotion(ok_payload.data(), ok_payload.size(), headerFor(3, 100), &back, true, nullptr, small).code(),
            ErrorCode::LimitExceeded);
}

// --- 'SEGR' -----------------------------------------------------------------------------

bool termsEqual(const Segment& a, const Segment& b) {
  if (a.term_offsets != b.term_offsets || a.terms.size() != b.terms.size()) return false;
  for (size_t i = 0; i < a.terms.size(); ++i) {
    const Term &x = a.terms[i], &y = b.terms[i];
    uint32_t mx, my;
    std::memcpy(&mx, &x.m, 4);
    std::memcpy(&my, &y.m, 4);
    if (x.basis != y.basis || x.time != y.time || mx != my || x.step_exp != y.step_exp || x.q != y.q) return false;
  }
  return a.frame_begin == b.frame_begin && a.frame_end == b.frame_end;
}

Segment decodeSegr(const std::vector<uint8_t>& payload, uint32_t curves, Status* status) {
  Segment s;
  *status = decodeSegmentStream(payload.data(), payload.size(), curves, Limits(), &s);
  return s;
}

TEST(FormatStreams, SegmentStreamRoundTripsFixtures) {
  for (const Encoded& e : {fixtures::tinyEncoded(), fixtures::largerEncoded(), fixtures::minimalEncoded()}) {
    for (const Segment& seg : e.segments) {
      std::vector<uint8_t> payload;
      encodeSegmentStream(seg, &payload);
      Status st;
      const Segment back = decodeSegr(payload, e.header.curve_count, &st);
      ASSERT_TRUE(st.ok()) << st.toString();
      EXPECT_TRUE(termsEqual(back, seg));
    }
    const std::vector<uint8_t> file = write22(e, 0, MotionCodingChoice::Auto, SegrCoding::Always);
    ASSERT_FALSE(file.empty());
    EXPECT_EQ(file[10], 2);
    Encoded back;
    const Status s = readEncoded(file.data(), file.size(), &back);
    ASSERT_TRUE(s.ok()) << s.toString();
    EXPECT_TRUE(encodedEqual(back, e));
  }
}

// Random term fields of any syntax the decoder accepts (the stream coding does not
// depend on semantic validity): bases 0..255, every time kind, any M bits (NaN too),
// any step, extreme q values.
Segment randomSegment(std::mt19937& rng, uint32_t curves, bool encoder_like) {
  Segment s;
  s.frame_begin = rng() % 100;
  s.frame_end = s.frame_begin + (rng() % 3 == 0 ? 0 : rng() % 200);
  s.term_offsets.push_back(0);
  for (uint32_t slot = 0; slot < 3 * curves; ++slot) {
    const uint32_t n = rng() % 7;
    for (uint32_t i = 0; i < n; ++i) {
      Term t;
      t.basis = static_cast<uint8_t>(encoder_like ? rng() % 2 : rng() % 256);
      t.time = static_cast<TimeKind>(rng() % kTimeKindCount);
      if (timeKindHasM(t.time)) {
        if (encoder_like && s.frame_end > s.frame_begin) {
          const uint32_t d = s.frame_end - s.frame_begin;
          t.m = static_cast<float>(static_cast<double>(rng() % (d + 1)) / d);
        } else {
          const uint32_t bits = static_cast<uint32_t>(rng());
          std::memcpy(&t.m, &bits, 4);
        }
      }
      if (timeKindHasCoefficients(t.time)) {
        t.step_exp = static_cast<int8_t>(static_cast<int>(rng() % 256) - 128);
        for (int j = 0; j < timeKindCoefficientCount(t.time); ++j) {  // the others are 0 by definition
          const uint32_t kind = rng() % 5;
          t.q[j] = kind == 0 ? 0 : kind == 1 ? INT32_MIN : kind == 2 ? INT32_MAX : static_cast<int32_t>(rng()) >> (rng() % 31);
        }
      }
      s.terms.push_back(t);
    }
    s.term_offsets.push_back(static_cast<uint32_t>(s.terms.size()));
  }
  return s;
}

TEST(FormatStreams, SegmentStreamRoundTripsRandomFields) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    const uint32_t curves = 1 + rng() % 6;
    const Segment seg = randomSegment(rng, curves, trial % 2 == 0);
    std::vector<uint8_t> payload;
    encodeSegmentStream(seg, &payload);
    Status st;
    const Segment back = decodeSegr(payload, curves, &st);
    ASSERT_TRUE(st.ok()) << "trial " << trial << ": " << st.toString();
    EXPECT_TRUE(termsEqual(back, seg)) << "trial " << trial;
  }
}

TEST(FormatStreams, SegmentStreamTruncationAndGarbageAreCleanErrors) {
  const Encoded e = fixtures::tinyEncoded();
  std::vector<uint8_t> payload;
  encodeSegmentStream(e.segments[0], &payload);
  for (size_t n = 0; n < payload.size(); ++n) {
    Status st;
    decodeSegr(std::vector<uint8_t>(payload.begin(), payload.begin() + static_cast<std::ptrdiff_t>(n)), 3, &st);
    EXPECT_FALSE(st.ok()) << "prefix " << n;
  }
  std::vector<uint8_t> longer = payload;
  longer.push_back(0x5a);
  Status st;
  decodeSegr(longer, 3, &st);
  EXPECT_EQ(st.code(), ErrorCode::Corrupt);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<uint8_t> g = payload;
    for (size_t i = 24 + 9; i < g.size(); ++i)
      if (rng() % 3 == 0) g[i] = static_cast<uint8_t>(rng());
    decodeSegr(g, 3, &st);
    if (!st.ok()) {
      EXPECT_EQ(st.code(), ErrorCode::Corrupt) << st.toString();
    }
  }
  // The whole file: a flipped stream byte is caught (checksum fixed up) as a clean error.
  const std::vector<uint8_t> file = write22(e, 0, MotionCodingChoice::Auto, SegrCoding::Always);
  const size_t off = fixtures::chunkOffset(file, kChunkSegr);
  ASSERT_GT(off, 0u);
  for (size_t i = off + kChunkHeaderSize + 24 + 9; i < off + kChunkHeaderSize + loadLE32(file.data() + off + 8); ++i) {
    std::vector<uint8_t> f = file;
    f[i] ^= 0x10;
    fixtures::fixChecksum(&f, off);
    Encoded back;
    const Status s = readEncoded(f.data(), f.size(), &back);
    if (s.ok()) {
      EXPECT_TRUE(validateEncoded(back).ok());
    }
  }
}

TEST(FormatStreams, SegmentStreamBoundsTermsByItsSize) {
  // A stream whose first term count is 1000 (then 0s): a few bytes cannot hold 1000
  // terms (kMaxCodedTermsPerByte), Corrupt before the terms are allocated.
  std::vector<uint8_t> payload(24, 0);
  payload[16 + 4] = 9;  // Frame_End 9
  RangeEncoder rc;
  IntContext ctx[2];
  encodeInt(&rc, &ctx[0], 1000);
  for (int i = 1; i < 9; ++i) encodeInt(&rc, &ctx[i % 3 == 0 ? 0 : 1], i % 3 == 0 ? -1000 : 0);
  rc.finish(&payload);
  ASSERT_LT(payload.size() - 24, 1000 / kMaxCodedTermsPerByte);
  Segment s;
  EXPECT_EQ(decodeSegmentStream(payload.data(), payload.size(), 3, Limits(), &s).code(), ErrorCode::Corrupt);
  EXPECT_TRUE(s.terms.empty());
  // A count above the limit: LimitExceeded.
  Limits small;
  small.max_terms_per_curve_axis = 10;
  std::vector<uint8_t> seg;
  encodeSegmentStream(fixtures::largerEncoded().segments[0], &seg);
  EXPECT_EQ(decodeSegmentStream(seg.data(), seg.size(), 3, small, &s).code(), ErrorCode::LimitExceeded);
}

// --- Files, versions, the writer's choice ----------------------------------------------

TEST(FormatStreams, WriterKeepsTheSmallerCodings) {
  const Encoded e = streamsEncoded();
  for (int level : {0, 19}) {
    const std::vector<uint8_t> chosen = write22(e, level);
    const std::vector<uint8_t> v21 = write22(e, level, MotionCodingChoice::Varints, SegrCoding::Never);
    const std::vector<uint8_t> all = write22(e, level, MotionCodingChoice::Stream, SegrCoding::Always);
    ASSERT_FALSE(chosen.empty());
    EXPECT_LE(chosen.size(), v21.size());
    EXPECT_LE(chosen.size(), all.size());
    for (const auto* f : {&chosen, &v21, &all}) {
      Encoded back;
      const Status s = readEncoded(f->data(), f->size(), &back);
      ASSERT_TRUE(s.ok()) << s.toString();
      EXPECT_TRUE(encodedEqual(back, e));
    }
    EXPECT_EQ(all[10], 2);
    EXPECT_LE(v21[10], 1);  // the 2.2 codings off: a 2.1 (or 2.0) file
    // The chunk sizes the writer compared: its MOTN is the smaller of the two.
    const size_t motn_v = fixtures::chunkOffset(v21, kChunkMotn), motn_s = fixtures::chunkOffset(all, kChunkMotn);
    const size_t motn_c = fixtures::chunkOffset(chosen, kChunkMotn);
    const auto size_at = [](const std::vector<uint8_t>& f, size_t off) { return loadLE32(f.data() + off + 8); };
    EXPECT_EQ(size_at(chosen, motn_c), std::min(size_at(v21, motn_v), size_at(all, motn_s)));
  }
}

TEST(FormatStreams, VersionRules) {
  const Encoded e = streamsEncoded();
  // A 2.2 file relabelled 2.1 (the version is outside every checksum): Corrupt, for a
  // coded 'MOTN' and for a 'SEGR' alike.
  for (int which = 0; which < 2; ++which) {
    std::vector<uint8_t> f = which == 0 ? write22(e, 0, MotionCodingChoice::Stream, SegrCoding::Never)
                                        : write22(e, 0, MotionCodingChoice::Varints, SegrCoding::Always);
    ASSERT_EQ(f[10], 2);
    Encoded back;
    ASSERT_TRUE(readEncoded(f.data(), f.size(), &back).ok());
    for (uint8_t minor : {0, 1}) {
      f[10] = minor;
      const Status s = readEncoded(f.data(), f.size(), &back);
      EXPECT_EQ(s.code(), ErrorCode::Corrupt) << which << " " << int(minor) << " " << s.toString();
      StreamDecoder dec;
      Status sd = dec.feed(f.data(), f.size());
      if (sd.ok()) sd = dec.finish();
      EXPECT_EQ(sd.code(), ErrorCode::Corrupt) << which << " " << int(minor) << " " << sd.toString();
    }
  }
  // A file relabelled 2.2 without anything 2.2 defines: Corrupt (it must be 2.1 or 2.0).
  std::vector<uint8_t> plain = writeBytes(e, 0);
  ASSERT_LE(plain[10], 1);
  plain[10] = 2;
  Encoded back;
  EXPECT_EQ(readEncoded(plain.data(), plain.size(), &back).code(), ErrorCode::Corrupt);
  // Random access of a 'SEGR' segment through RandomAccessReader.
  const std::vector<uint8_t> f = write22(e, 19, MotionCodingChoice::Stream, SegrCoding::Always);
  RandomAccessReader index;
  ASSERT_TRUE(index.open(f.data(), f.size()).ok());
  EXPECT_EQ(index.staticPart().motion.rot, e.motion.rot);
  for (size_t i = 0; i < e.segments.size(); ++i) {
    Segment s;
    ASSERT_TRUE(index.loadSegment(i, &s).ok());
    EXPECT_TRUE(termsEqual(s, e.segments[i]));
  }
}

TEST(FormatStreams, OlderFixturesWithThe22Writer) {
  // What the writer now produces for the fixtures of the 2.1 golden files: never bigger
  // than the 2.1 bytes (pinned in test_format_golden.cpp with the 2.2 codings off), 2.2
  // only if a 2.2 coding is used, and decoded to the same content.
  const struct {
    const char* name;
    Encoded e;
  } cases[] = {{"minimal", fixtures::minimalEncoded()}, {"tiny", fixtures::tinyEncoded()},
               {"motion", fixtures::motionEncoded()}, {"grid", fixtures::gridEncoded()},
               {"larger", fixtures::largerEncoded()}};
  for (const auto& c : cases) {
    for (int level : {0, 19}) {
      const std::vector<uint8_t> v21 = writeBytes(c.e, level), v22 = write22(c.e, level);
      ASSERT_FALSE(v22.empty()) << c.name;
      EXPECT_LE(v22.size(), v21.size()) << c.name << " " << level;
      std::vector<ChunkInfo> chunks;
      ASSERT_TRUE(listChunks(v22.data(), v22.size(), &chunks).ok());
      bool uses22 = false;
      for (const ChunkInfo& ch : chunks) uses22 |= ch.type == kChunkSegr;
      if (v22[10] != 2) {
        EXPECT_EQ(v22, v21) << c.name << " " << level;
      }
      if (uses22) {
        EXPECT_EQ(v22[10], 2) << c.name;
      }
      Encoded back;
      ASSERT_TRUE(readEncoded(v22.data(), v22.size(), &back).ok()) << c.name;
      EXPECT_TRUE(encodedEqual(back, c.e)) << c.name;
    }
  }
}

std::string dataPath22(const std::string& name) { return std::string(PDEANIM_TEST_DATA_DIR) + "/v2.2/" + name; }

TEST(FormatStreams, GoldenFileIsPinned) {
  // streamsEncoded() with a range-coded 'MOTN' and every segment as 'SEGR', chunks raw.
  std::vector<uint8_t> golden;
  ASSERT_TRUE(readFile(dataPath22("streams-raw.pdeanim"), &golden).ok()) << dataPath22("streams-raw.pdeanim");
  EXPECT_EQ(write22(streamsEncoded(), 0, MotionCodingChoice::Stream, SegrCoding::Always), golden);
  ASSERT_EQ(golden[10], 2);
  Encoded back;
  ASSERT_TRUE(readEncoded(golden.data(), golden.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, streamsEncoded()));
  std::vector<ChunkInfo> chunks;
  ASSERT_TRUE(listChunks(golden.data(), golden.size(), &chunks).ok());
  size_t segr = 0;
  for (const ChunkInfo& c : chunks) segr += c.type == kChunkSegr;
  EXPECT_EQ(segr, streamsEncoded().segments.size());
}

TEST(FormatStreams, DISABLED_RegenerateGoldenFile) {
  // The 2.2 golden file and the same bytes as fuzz seed (FormatFuzzReplay's regenerate
  // test writes that seed too).
  const std::vector<uint8_t> f = write22(streamsEncoded(), 0, MotionCodingChoice::Stream, SegrCoding::Always);
  ASSERT_TRUE(fixtures::writeFileForTest(dataPath22("streams-raw.pdeanim"), f));
  const std::string seed = std::string(PDEANIM_FUZZ_CORPUS_DIR) + "/valid-streams-raw";
  ASSERT_TRUE(fixtures::writeFileForTest(seed, f));
}

}  // namespace
}  // namespace pdeanim
