// Round trips, determinism, and validateEncoded / the writer refusing invalid input.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "format/pdeanim_format.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using fixtures::minimalEncoded;
using fixtures::tinyEncoded;
using fixtures::writeBytes;

TEST(FormatRoundTrip, TinyAtEveryLevelReadsBackIdentical) {
  const Encoded e = tinyEncoded();
  ASSERT_TRUE(validateEncoded(e).ok()) << validateEncoded(e).toString();
  for (int level : {0, 1, 3, 19, 22}) {
    const std::vector<uint8_t> bytes = writeBytes(e, level);
    ASSERT_FALSE(bytes.empty()) << "level " << level;
    Encoded back;
    const Status s = readEncoded(bytes.data(), bytes.size(), &back);
    ASSERT_TRUE(s.ok()) << "level " << level << ": " << s.toString();
    EXPECT_TRUE(encodedEqual(e, back)) << "level " << level;
  }
}

TEST(FormatRoundTrip, MinimalReadsBackIdentical) {
  const Encoded e = minimalEncoded();
  const std::vector<uint8_t> bytes = writeBytes(e, 19);
  Encoded back;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(e, back));
}

TEST(FormatRoundTrip, WritingIsDeterministic) {
  EXPECT_EQ(writeBytes(tinyEncoded(), 19), writeBytes(tinyEncoded(), 19));
  EXPECT_EQ(writeBytes(tinyEncoded(), 0), writeBytes(tinyEncoded(), 0));
}

TEST(FormatRoundTrip, CompressionOnlyWhereItHelps) {
  // A larger Encoded whose segment payloads are repetitive: zstd must be used for them,
  // while 'HEAD' and 'SEEK' always stay raw.
  Encoded e = fixtures::largerEncoded();
  ASSERT_TRUE(validateEncoded(e).ok()) << validateEncoded(e).toString();
  const std::vector<uint8_t> bytes = writeBytes(e, 19);
  std::vector<ChunkInfo> chunks;
  ASSERT_TRUE(listChunks(bytes.data(), bytes.size(), &chunks).ok());
  for (const ChunkInfo& c : chunks) {
    if (c.type == kChunkHead || c.type == kChunkSeek) {
      EXPECT_EQ(c.flags, 0u);  // always raw
    }
    if (c.type == kChunkSegm) {
      EXPECT_EQ(c.flags, kChunkFlagZstd);
      EXPECT_LT(c.stored_size, c.raw_size);
    }
    if (c.flags == 0) {
      EXPECT_EQ(c.stored_size, c.raw_size);
    }
  }
  Encoded back;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(e, back));
}

TEST(FormatRoundTrip, IgnoredFieldsAreNotStoredAndReadAsZero) {
  Encoded e = minimalEncoded();
  e.segments[0].terms[0].m = 3.0f;         // ignored for Poly01
  e.curves[0].bases[0][0].k = 7.0f;        // ignored for Poly
  e.curves[0].offset_exp = 9;              // ignored without offsets
  const std::vector<uint8_t> bytes = writeBytes(e, 0);
  Encoded back;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok());
  EXPECT_EQ(back.segments[0].terms[0].m, 0.0f);
  EXPECT_EQ(back.curves[0].bases[0][0].k, 0.0f);
  EXPECT_EQ(back.curves[0].offset_exp, 0);
  EXPECT_EQ(writeBytes(minimalEncoded(), 0), bytes);  // the same bytes as with zeros
}

TEST(FormatRoundTrip, EmptyMetadataHasNoMetaChunk) {
  Encoded e = tinyEncoded();
  e.metadata_json.clear();
  const std::vector<uint8_t> bytes = writeBytes(e, 19);
  std::vector<ChunkInfo> chunks;
  ASSERT_TRUE(listChunks(bytes.data(), bytes.size(), &chunks).ok());
  for (const ChunkInfo& c : chunks) EXPECT_NE(c.type, kChunkMeta);
  Encoded back;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(e, back));
}

TEST(FormatRoundTrip, OneInstantAnimation) {
  Encoded e = minimalEncoded();
  e.header.t_end = 0.0;
  e.header.frame_count = 1;
  e.segments[0].t1 = 0.0;
  e.segments[0].frame_end = 0;
  ASSERT_TRUE(validateEncoded(e).ok()) << validateEncoded(e).toString();
  const std::vector<uint8_t> bytes = writeBytes(e, 19);
  Encoded back;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, e));
  RandomAccessReader index;
  ASSERT_TRUE(index.open(bytes.data(), bytes.size()).ok());
  EXPECT_EQ(index.findSegment(5.0), 0u);
}

TEST(FormatRoundTrip, ChunkOrderAndByteAccounting) {
  const std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), 19);
  std::vector<ChunkInfo> chunks;
  ASSERT_TRUE(listChunks(bytes.data(), bytes.size(), &chunks).ok());
  const std::vector<uint32_t> expected = {kChunkHead, kChunkTopo, kChunkCrvs, kChunkParm, kChunkDetl, kChunkMeta,
                                          kChunkSegm, kChunkSegm, kChunkSegm, kChunkSeek};
  ASSERT_EQ(chunks.size(), expected.size());
  uint64_t offset = kFileHeaderSize;
  for (size_t i = 0; i < chunks.size(); ++i) {
    EXPECT_EQ(chunks[i].type, expected[i]) << i;
    EXPECT_EQ(chunks[i].offset, offset);
    offset += chunks[i].totalSize();
  }
  EXPECT_EQ(offset + kFooterSize, bytes.size());
  FileBytes fb;
  ASSERT_TRUE(measureFile(bytes.data(), bytes.size(), &fb).ok());
  EXPECT_EQ(fb.total(), bytes.size());
  EXPECT_EQ(fb.header, kFileHeaderSize + kFooterSize + chunks[0].totalSize());
  EXPECT_GT(fb.coefficients, 0u);
  EXPECT_EQ(fb.other, 0u);
  EXPECT_EQ(chunkTypeName(kChunkSegm), "SEGM");
  EXPECT_TRUE(chunkIsCritical(kChunkSegm));
  EXPECT_FALSE(chunkIsCritical(kChunkMeta));
}

TEST(FormatRoundTrip, SegmentForTime) {
  const Encoded e = tinyEncoded();  // [0, .5) [.5, 1) [1, 1.25]
  EXPECT_EQ(segmentForTime(e.segments, 0.0), 0u);
  EXPECT_EQ(segmentForTime(e.segments, 0.4999), 0u);
  EXPECT_EQ(segmentForTime(e.segments, 0.5), 1u);
  EXPECT_EQ(segmentForTime(e.segments, 1.0), 2u);
  EXPECT_EQ(segmentForTime(e.segments, 1.25), 2u);   // the last segment includes its t1
  EXPECT_EQ(segmentForTime(e.segments, -5.0), 0u);   // clamped
  EXPECT_EQ(segmentForTime(e.segments, 99.0), 2u);   // clamped
  EXPECT_EQ(segmentForTime(e.segments, std::nan("")), 0u);
  // A single zero-length segment (a one-instant animation) holds every t.
  std::vector<Segment> z(1);
  z[0].t0 = 2; z[0].t1 = 2;
  EXPECT_EQ(segmentForTime(z, 1.0), 0u);
  EXPECT_EQ(segmentForTime(z, 2.0), 0u);
  EXPECT_EQ(segmentForTime(z, 3.0), 0u);
}

// --- validateEncoded: one mutation per invariant ---------------------------------------

// Term k of the Hermite chain on curve 2 axis y in segment s (see tinyEncoded).
Term* hermite(Encoded* e, size_t s, size_t k) {
  Segment& seg = e->segments[s];
  return &seg.terms[seg.term_offsets[3 * 2 + 1] + k];
}

struct Mutation {
  const char* name;
  std::function<void(Encoded*)> apply;
  ErrorCode code;
};

TEST(FormatValidate, EveryInvariantIsChecked) {
  const float kNan = std::numeric_limits<float>::quiet_NaN();
  const float kInf = std::numeric_limits<float>::infinity();
  const std::vector<Mutation> mutations = {
      {"header flags", [](Encoded* e) { e->header.flags = 2; }, ErrorCode::ReservedBitSet},
      {"motion flag without motion frames", [](Encoded* e) { e->header.flags = kHeaderFlagMotion; }, ErrorCode::Corrupt},
      {"vertex_count 0", [](Encoded* e) { e->header.vertex_count = 0; }, ErrorCode::Corrupt},
      {"vertex_count mismatch", [](Encoded* e) { e->header.vertex_count = 8; }, ErrorCode::Corrupt},
      {"vertex_count limit", [](Encoded* e) { e->header.vertex_count = 0xFFFFFFFFu; }, ErrorCode::LimitExceeded},
      {"triangle_count mismatch", [](Encoded* e) { e->header.triangle_count = 4; }, ErrorCode::Corrupt},
      {"triangle index", [](Encoded* e) { e->triangles[4] = 7; }, ErrorCode::Corrupt},
      {"curve_count mismatch", [](Encoded* e) { e->header.curve_count = 2; }, ErrorCode::Corrupt},
      {"segment_count mismatch", [](Encoded* e) { e->header.segment_count = 2; }, ErrorCode::Corrupt},
      {"segment_count 0", [](Encoded* e) { e->header.segment_count = 0; e->segments.clear(); }, ErrorCode::Corrupt},
      {"frame_count 0", [](Encoded* e) { e->header.frame_count = 0; }, ErrorCode::Corrupt},
      {"fps 0", [](Encoded* e) { e->header.fps = 0.0; }, ErrorCode::Corrupt},
      {"fps nan", [](Encoded* e) { e->header.fps = std::nan(""); }, ErrorCode::Corrupt},
      {"t_end < t_start", [](Encoded* e) { e->header.t_start = 2.0; }, ErrorCode::Corrupt},
      {"bbox inf", [=](Encoded* e) { e->header.bbox_max[1] = kInf; }, ErrorCode::Corrupt},
      {"bbox min > max", [](Encoded* e) { e->header.bbox_min[2] = 1.0f; }, ErrorCode::Corrupt},
      {"max_error negative", [](Encoded* e) { e->header.max_error = -1.0f; }, ErrorCode::Corrupt},
      {"error_bound nan", [=](Encoded* e) { e->header.error_bound = kNan; }, ErrorCode::Corrupt},
      {"u_bits 0", [](Encoded* e) { e->header.u_bits = 0; }, ErrorCode::Corrupt},
      {"u_bits 25", [](Encoded* e) { e->header.u_bits = 25; }, ErrorCode::Corrupt},
      {"param 3", [](Encoded* e) { e->header.param = 3; }, ErrorCode::Corrupt},
      {"param inconsistent", [](Encoded* e) { e->header.param = 0; }, ErrorCode::Corrupt},
      {"empty curve", [](Encoded* e) { e->curves[2].vertices.clear(); e->curves[2].uq.clear(); }, ErrorCode::Corrupt},
      {"vertex twice", [](Encoded* e) { e->curves[2].vertices[0] = 0; }, ErrorCode::Corrupt},
      {"vertex out of range", [](Encoded* e) { e->curves[2].vertices[0] = 7; }, ErrorCode::Corrupt},
      {"uq size", [](Encoded* e) { e->curves[1].uq.pop_back(); }, ErrorCode::Corrupt},
      {"uq range", [](Encoded* e) { e->curves[0].uq[1] = 65536; }, ErrorCode::Corrupt},
      {"param kind", [](Encoded* e) { e->curves[0].param = static_cast<ParamKind>(2); }, ErrorCode::Corrupt},
      {"space kind", [](Encoded* e) { e->curves[0].bases[0][1].kind = static_cast<SpaceKind>(3); }, ErrorCode::Corrupt},
      {"K negative", [](Encoded* e) { e->curves[0].bases[0][1].k = -1.0f; }, ErrorCode::Corrupt},
      {"K nan", [=](Encoded* e) { e->curves[1].bases[2][0].k = kNan; }, ErrorCode::Corrupt},
      {"too many bases", [](Encoded* e) { e->curves[0].bases[2].assign(9, SpaceBasis{}); }, ErrorCode::LimitExceeded},
      {"axis without bases", [](Encoded* e) { e->curves[2].bases[1].clear(); }, ErrorCode::Corrupt},
      {"term basis index", [](Encoded* e) { e->segments[1].terms[0].basis = 2; }, ErrorCode::Corrupt},
      {"time kind", [](Encoded* e) { e->segments[0].terms[1].time = static_cast<TimeKind>(8); }, ErrorCode::Corrupt},
      {"offsets size", [](Encoded* e) { e->curves[1].offsets.pop_back(); }, ErrorCode::Corrupt},
      {"HermiteCont in segment 0", [](Encoded* e) { hermite(e, 0, 0)->time = TimeKind::HermiteCont; }, ErrorCode::Corrupt},
      {"HermiteCont with q", [](Encoded* e) { hermite(e, 1, 0)->q[3] = 1; }, ErrorCode::Corrupt},
      {"HermiteCont with step", [](Encoded* e) { hermite(e, 1, 0)->step_exp = -1; }, ErrorCode::Corrupt},
      {"HermiteEnd first", [](Encoded* e) { hermite(e, 0, 0)->time = TimeKind::HermiteEnd; }, ErrorCode::Corrupt},
      {"second chain start", [](Encoded* e) { hermite(e, 0, 1)->time = TimeKind::HermiteStart; }, ErrorCode::Corrupt},
      {"knots not increasing", [](Encoded* e) { hermite(e, 0, 1)->m = 1.0f; }, ErrorCode::Corrupt},
      {"knot 0", [](Encoded* e) { hermite(e, 2, 1)->m = 0.0f; }, ErrorCode::Corrupt},
      {"chain ends before 1", [](Encoded* e) { hermite(e, 0, 2)->m = 0.875f; }, ErrorCode::Corrupt},
      {"chain without end", [](Encoded* e) { hermite(e, 1, 1)->time = TimeKind::Poly01; }, ErrorCode::Corrupt},
      {"HermiteCont without a previous chain",
       [](Encoded* e) { for (int k = 0; k < 3; ++k) hermite(e, 0, k)->time = TimeKind::Poly23; }, ErrorCode::Corrupt},
      {"zero-length segment", [](Encoded* e) { e->segments[0].t1 = 0.0; e->segments[1].t0 = 0.0; }, ErrorCode::Corrupt},
      {"M inf", [=](Encoded* e) { e->segments[0].terms[1].m = kInf; }, ErrorCode::Corrupt},
      {"M negative", [](Encoded* e) { e->segments[2].terms[3].m = -0.5f; }, ErrorCode::Corrupt},
      {"term_offsets size", [](Encoded* e) { e->segments[0].term_offsets.pop_back(); }, ErrorCode::Corrupt},
      {"term_offsets start", [](Encoded* e) { e->segments[0].term_offsets[0] = 1; }, ErrorCode::Corrupt},
      {"term_offsets decreasing", [](Encoded* e) { e->segments[0].term_offsets[1] = 100; }, ErrorCode::Corrupt},
      {"term_offsets end", [](Encoded* e) { e->segments[0].terms.pop_back(); }, ErrorCode::Corrupt},
      {"segment gap", [](Encoded* e) { e->segments[1].t0 = 0.6; }, ErrorCode::Corrupt},
      {"first segment start", [](Encoded* e) { e->segments[0].t0 = 0.1; }, ErrorCode::Corrupt},
      {"last segment end", [](Encoded* e) { e->segments[2].t1 = 1.5; }, ErrorCode::Corrupt},
      {"segment t1 < t0", [](Encoded* e) { e->segments[2].t1 = 0.9; e->header.t_end = 0.9; }, ErrorCode::Corrupt},
      {"frame range", [](Encoded* e) { e->segments[2].frame_end = 38; }, ErrorCode::Corrupt},
      {"frame order", [](Encoded* e) { e->segments[1].frame_begin = 31; }, ErrorCode::Corrupt},
      {"metadata utf8", [](Encoded* e) { e->metadata_json = "{\"a\":\"\xc3\x28\"}"; }, ErrorCode::Corrupt},
      {"metadata overlong", [](Encoded* e) { e->metadata_json = "\xc0\xaf"; }, ErrorCode::Corrupt},
      {"metadata surrogate", [](Encoded* e) { e->metadata_json = "\xed\xa0\x80"; }, ErrorCode::Corrupt},
      {"metadata limit", [](Encoded* e) { e->metadata_json.assign((1u << 20) + 1, ' '); }, ErrorCode::LimitExceeded},
  };
  for (const Mutation& m : mutations) {
    Encoded e = tinyEncoded();
    m.apply(&e);
    const Status s = validateEncoded(e);
    EXPECT_EQ(s.code(), m.code) << m.name << ": " << s.toString();
    EXPECT_FALSE(s.message().empty()) << m.name;
    // The writer refuses the same input, with InvalidArgument (LimitExceeded kept).
    std::vector<uint8_t> out = {1, 2, 3};
    const Status w = writeEncoded(e, WriteOptions(), &out);
    EXPECT_FALSE(w.ok()) << m.name;
    EXPECT_EQ(w.code(), m.code == ErrorCode::LimitExceeded ? ErrorCode::LimitExceeded : ErrorCode::InvalidArgument)
        << m.name;
    EXPECT_EQ(out, (std::vector<uint8_t>{1, 2, 3})) << m.name << ": output touched on failure";
  }
}

TEST(FormatValidate, MessagesNameTheLocation) {
  Encoded e = tinyEncoded();
  e.segments[1].terms[0].basis = 5;
  const Status s = validateEncoded(e);
  EXPECT_EQ(s.toString(), "Corrupt: segment 1: curve 0 axis x term 0: term basis index 5 >= 2");
}

TEST(FormatValidate, LimitsAreHonoured) {
  Limits l;
  l.max_segments = 2;
  EXPECT_EQ(validateEncoded(tinyEncoded(), l).code(), ErrorCode::LimitExceeded);
  l = Limits();
  l.max_terms_per_curve_axis = 2;
  EXPECT_EQ(validateEncoded(tinyEncoded(), l).code(), ErrorCode::LimitExceeded);
  // And a reader with those limits rejects the file.
  const std::vector<uint8_t> bytes = writeBytes(tinyEncoded(), 19);
  Encoded back;
  EXPECT_EQ(readEncoded(bytes.data(), bytes.size(), &back, l).code(), ErrorCode::LimitExceeded);
}

TEST(FormatValidate, BadWriteOptions) {
  std::vector<uint8_t> out;
  WriteOptions o;
  o.zstd_level = 23;
  EXPECT_EQ(writeEncoded(tinyEncoded(), o, &out).code(), ErrorCode::InvalidArgument);
  o.zstd_level = -1;
  EXPECT_EQ(writeEncoded(tinyEncoded(), o, &out).code(), ErrorCode::InvalidArgument);
}

}  // namespace
}  // namespace pdeanim
