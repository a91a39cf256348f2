// 'CRVS' chain steps as neighbour ranks (format 2.2, spec §8.3 "Neighbour chains"):
// round trips, the writer's choice and version label, and hostile payloads.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <vector>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/payloads.h"
#include "format/pdeanim_format.h"
#include "tests/test_format_fixtures.h"

namespace pdeanim {
namespace {

using fixtures::gridTriangles;
using fixtures::tinyEncoded;
using fixtures::writeBytes;

Curve polyCurve(std::vector<uint32_t> vertices) {
  Curve c;
  c.vertices = std::move(vertices);
  for (auto& axis : c.bases) axis = {SpaceBasis{SpaceKind::Poly, 0.0f}};
  return c;
}

// Rows of the grid as serpentine chains cut into pieces of 1..7 points, plus (if
// `jumps`) some points moved to the end of another chain, so that steps that are not
// mesh edges (escapes) occur too.
std::vector<Curve> gridCurves(uint32_t w, uint32_t h, uint32_t seed, bool jumps) {
  std::vector<uint32_t> order;
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t i = 0; i < w; ++i) order.push_back(y * w + (y % 2 ? w - 1 - i : i));
  std::mt19937 rng(seed);
  if (jumps)
    for (int k = 0; k < 20; ++k) std::swap(order[rng() % order.size()], order[rng() % order.size()]);
  std::vector<Curve> curves;
  size_t pos = 0;
  while (pos < order.size()) {
    const size_t n = std::min<size_t>(1 + rng() % 7, order.size() - pos);
    curves.push_back(polyCurve(std::vector<uint32_t>(order.begin() + pos, order.begin() + pos + n)));
    pos += n;
  }
  return curves;
}

Header headerFor(uint32_t vertices, const std::vector<Curve>& curves) {
  Header h;
  h.vertex_count = vertices;
  h.curve_count = static_cast<uint32_t>(curves.size());
  return h;
}

Status decodeRanks(const std::vector<uint8_t>& payload, const Header& h, const std::vector<uint32_t>& triangles,
                   std::vector<Curve>* out) {
  return decodeCurves(payload.data(), payload.size(), h, Limits(), &triangles, out);
}

TEST(FormatChains, NeighboursAreSortedDistinctAndSymmetric) {
  // Two triangles sharing an edge, one degenerate triangle, one isolated vertex (5).
  const std::vector<uint32_t> tri = {0, 1, 2, 2, 1, 3, 4, 4, 0};
  const MeshNeighbours nb = meshNeighbours(tri, 6);
  auto of = [&](uint32_t v) { return std::vector<uint32_t>(nb.list.begin() + nb.begin[v], nb.list.begin() + nb.begin[v + 1]); };
  EXPECT_EQ(of(0), (std::vector<uint32_t>{1, 2, 4}));
  EXPECT_EQ(of(1), (std::vector<uint32_t>{0, 2, 3}));
  EXPECT_EQ(of(2), (std::vector<uint32_t>{0, 1, 3}));
  EXPECT_EQ(of(3), (std::vector<uint32_t>{1, 2}));
  EXPECT_EQ(of(4), (std::vector<uint32_t>{0}));  // not itself
  EXPECT_TRUE(of(5).empty());
}

TEST(FormatChains, RanksRoundTripAndBeatDeltas) {
  for (bool jumps : {false, true})
    for (uint32_t seed : {1u, 2u, 3u}) {
      const uint32_t w = 23, h = 17;
      const std::vector<uint32_t> tri = gridTriangles(w, h);
      const std::vector<Curve> curves = gridCurves(w, h, seed, jumps);
      std::vector<uint8_t> ranks, deltas;
      encodeCurves(curves, &tri, w * h, &ranks);
      encodeCurves(curves, &deltas);
      std::vector<Curve> back;
      ASSERT_TRUE(decodeRanks(ranks, headerFor(w * h, curves), tri, &back).ok());
      ASSERT_EQ(back.size(), curves.size());
      for (size_t c = 0; c < curves.size(); ++c) EXPECT_EQ(back[c].vertices, curves[c].vertices) << c;
      // Serpentine rows step to an unvisited neighbour of rank 0..3: one byte each,
      // while a row change is a delta of about 2 w.
      if (!jumps) {
        EXPECT_LE(ranks.size(), deltas.size());
      }
    }
}

TEST(FormatChains, WithoutTrianglesEveryStepIsAnEscape) {
  const std::vector<uint32_t> none;
  const std::vector<Curve> curves = {polyCurve({3, 0, 2}), polyCurve({1})};
  std::vector<uint8_t> p;
  encodeCurves(curves, &none, 4, &p);
  std::vector<Curve> back;
  ASSERT_TRUE(decodeRanks(p, headerFor(4, curves), none, &back).ok());
  EXPECT_EQ(back[0].vertices, curves[0].vertices);
  EXPECT_EQ(back[1].vertices, curves[1].vertices);
}

// Payload of a 4-vertex strip (triangles 0 1 2, 1 3 2) with one curve 0 1 3 2 and
// hand-written steps: lengths, starts, steps, then one Poly basis per axis.
std::vector<uint8_t> stripPayload(const std::vector<uint8_t>& steps) {
  std::vector<uint8_t> p;
  p.reserve(8 + steps.size());
  p.push_back(4);  // "Chain_Lengths" 4
  p.push_back(0);  // "Chain_Starts" 0
  for (uint8_t b : steps) p.push_back(b);
  for (uint8_t b : {1, 1, 1, 0, 0, 0}) p.push_back(b);  // "Basis_Counts", "Basis_Kinds" (Poly)
  return p;
}

TEST(FormatChains, HostileStepsAreCorrupt) {
  const std::vector<uint32_t> tri = {0, 1, 2, 1, 3, 2};
  Header h;
  h.vertex_count = 4;
  h.curve_count = 1;
  std::vector<Curve> out;
  // 0 -> 1 (rank 0 of {1, 2}), 1 -> 3 (unvisited {2, 3}: rank 1), 3 -> 2 (rank 0).
  ASSERT_TRUE(decodeRanks(stripPayload({1, 2, 1}), h, tri, &out).ok());
  EXPECT_EQ(out[0].vertices, (std::vector<uint32_t>{0, 1, 3, 2}));
  // The encoder writes exactly these bytes.
  std::vector<uint8_t> enc;
  encodeCurves({polyCurve({0, 1, 3, 2})}, &tri, 4, &enc);
  EXPECT_EQ(enc, stripPayload({1, 2, 1}));

  struct Case {
    std::vector<uint8_t> steps;
    const char* what;
  };
  const Case cases[] = {
      {{3, 1, 1}, "rank beyond the unvisited neighbours"},
      {{0, 2, 2, 1}, "an unvisited neighbour stored as a delta (0 -> 1)"},
      {{0, 8, 1, 1}, "an escape to vertex 4 >= vertex_count"},
      {{1, 1, 0, 1}, "an escape from 2 back to visited vertex 1"},
      {{1, 2, 0, 3}, "escape from 3 to 1, already visited"},
  };
  for (const Case& c : cases) {
    const Status s = decodeRanks(stripPayload(c.steps), h, tri, &out);
    EXPECT_FALSE(s.ok()) << c.what;
    EXPECT_TRUE(s.code() == ErrorCode::Corrupt || s.code() == ErrorCode::Truncated) << c.what << ": " << s.toString();
  }
  // Two curves that start at the same vertex.
  Header h2 = h;
  h2.curve_count = 2;
  const std::vector<uint8_t> twice = {2, 2, 0, 0, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(decodeRanks(twice, h2, tri, &out).code(), ErrorCode::Corrupt);
  // Every prefix of a valid payload is an error, never a crash.
  const std::vector<uint8_t> good = stripPayload({1, 2, 1});
  for (size_t n = 0; n < good.size(); ++n) {
    std::vector<uint8_t> prefix(good.begin(), good.begin() + n);
    EXPECT_FALSE(decodeRanks(prefix, h, tri, &out).ok()) << n;
  }
}

TEST(FormatChains, RandomPayloadsNeverCrash) {
  const uint32_t w = 6, hgt = 5;
  const std::vector<uint32_t> tri = gridTriangles(w, hgt);
  const std::vector<Curve> curves = gridCurves(w, hgt, 7, true);
  std::vector<uint8_t> good;
  encodeCurves(curves, &tri, w * hgt, &good);
  std::mt19937 rng(11);
  int accepted = 0;
  for (int iter = 0; iter < 3000; ++iter) {
    std::vector<uint8_t> p = good;
    const int flips = 1 + static_cast<int>(rng() % 3);
    for (int k = 0; k < flips; ++k) p[rng() % p.size()] = static_cast<uint8_t>(rng());
    std::vector<Curve> out;
    if (decodeRanks(p, headerFor(w * hgt, curves), tri, &out).ok()) {
      ++accepted;  // what decodes must be a permutation of the vertices
      std::vector<uint32_t> all;
      for (const Curve& c : out) all.insert(all.end(), c.vertices.begin(), c.vertices.end());
      std::sort(all.begin(), all.end());
      std::vector<uint32_t> expect(w * hgt);
      std::iota(expect.begin(), expect.end(), 0u);
      EXPECT_EQ(all, expect);
    }
  }
  EXPECT_LT(accepted, 3000);
}

TEST(FormatChains, FileLevelVersionsAndFlag) {
  const Encoded tiny = tinyEncoded();
  const std::vector<uint8_t> ranks = writeBytes(tiny, 0, QCodingChoice::Auto, ChainCoding::Neighbours);
  const std::vector<uint8_t> deltas = writeBytes(tiny, 0, QCodingChoice::Auto, ChainCoding::Deltas);
  const std::vector<uint8_t> autos = writeBytes(tiny, 0);
  ASSERT_FALSE(ranks.empty());
  ASSERT_FALSE(deltas.empty());
  EXPECT_EQ(ranks[10], 2);   // neighbour ranks: 2.2
  EXPECT_LT(deltas[10], 2);  // 2.1 or 2.0
  EXPECT_LE(autos.size(), std::min(ranks.size(), deltas.size()));
  for (const auto* bytes : {&ranks, &deltas, &autos}) {
    Encoded back;
    ASSERT_TRUE(readEncoded(bytes->data(), bytes->size(), &back).ok());
    EXPECT_EQ(back.header.flags, tiny.header.flags);  // the coding flag is consumed
    EXPECT_TRUE(encodedEqual(back, tiny));
    StreamDecoder d;
    ASSERT_TRUE(d.feed(bytes->data(), bytes->size()).ok());
    ASSERT_TRUE(d.finish().ok());
    RandomAccessReader index;
    ASSERT_TRUE(index.open(bytes->data(), bytes->size()).ok());
  }
  // The flag in a file labelled 2.1 is a reserved bit; a 2.2 label without it is Corrupt.
  std::vector<uint8_t> bytes = ranks;
  bytes[10] = 1;
  Encoded e;
  EXPECT_EQ(readEncoded(bytes.data(), bytes.size(), &e).code(), ErrorCode::ReservedBitSet);
  bytes = deltas;
  bytes[10] = 2;
  const Status s = readEncoded(bytes.data(), bytes.size(), &e);
  EXPECT_EQ(s.code(), ErrorCode::Corrupt) << s.toString();
  // The writer refuses an Encoded that carries the coding flag itself.
  Encoded flagged = tiny;
  flagged.header.flags |= kHeaderFlagNeighbourChains;
  std::vector<uint8_t> out;
  EXPECT_EQ(writeEncoded(flagged, WriteOptions(), &out).code(), ErrorCode::InvalidArgument);
}

TEST(FormatChains, ChainOrderPartsRoundTripAndRejectHostileRuns) {
  // Parts along the grid's serpentine chains: runs of equal parts.
  const uint32_t w = 12, h = 9;
  const std::vector<Curve> curves = gridCurves(w, h, 5, false);
  Motion m;
  m.part_count = 4;
  m.pivot.assign(4, {{0.0f, 0.0f, 0.0f}});
  m.vertex_part.resize(w * h);
  for (uint32_t v = 0; v < w * h; ++v) m.vertex_part[v] = (v % w) / 3 % 2 + 2 * ((v / w) / 5);
  Header hd;
  hd.vertex_count = w * h;
  std::vector<uint8_t> by_chain, by_vertex;
  encodeParts(m, &curves, &by_chain);
  encodeParts(m, &by_vertex);
  Motion back;
  ASSERT_TRUE(decodeParts(by_chain.data(), by_chain.size(), hd, &curves, &back).ok());
  EXPECT_EQ(back.vertex_part, m.vertex_part);
  EXPECT_EQ(back.part_count, m.part_count);
  // Runs: far more zeros than in vertex order, where every vertex stores its part.
  const size_t zeros = static_cast<size_t>(std::count(by_chain.begin() + 4 + 12 * 4, by_chain.end(), 0));
  EXPECT_GT(zeros, w * h / 2);
  // A part stored explicitly although it equals the previous point's is Corrupt; so is
  // a truncated run.
  std::vector<uint8_t> bad = by_chain;
  bad[4 + 12 * 4] = static_cast<uint8_t>(1);  // first point: explicit part 0 == the initial previous part
  EXPECT_EQ(decodeParts(bad.data(), bad.size(), hd, &curves, &back).code(),
            m.vertex_part[curves[0].vertices[0]] == 0 ? ErrorCode::Corrupt : ErrorCode::Ok);
  bad.assign(by_chain.begin(), by_chain.end() - 1);
  EXPECT_FALSE(decodeParts(bad.data(), bad.size(), hd, &curves, &back).ok());
}

TEST(FormatChains, ChainOrderPartsInFiles) {
  const Encoded motion = fixtures::motionEncoded();
  WriteOptions o;
  o.zstd_level = 0;
  o.part_order = PartOrder::Chains;
  o.rans_coding = RansCoding::Never;  // the 2.2 codings only
  std::vector<uint8_t> bytes;
  ASSERT_TRUE(writeEncoded(motion, o, &bytes).ok());
  EXPECT_EQ(bytes[10], 2);
  Encoded back;
  ASSERT_TRUE(readEncoded(bytes.data(), bytes.size(), &back).ok());
  EXPECT_TRUE(encodedEqual(back, motion));
  EXPECT_EQ(back.header.flags, kHeaderFlagMotion);
  // Labelled 2.1, bit 2 is a reserved bit.
  std::vector<uint8_t> old = bytes;
  old[10] = 1;
  EXPECT_EQ(readEncoded(old.data(), old.size(), &back).code(), ErrorCode::ReservedBitSet);
  // Bit 2 without motion frames (bit 0) is Corrupt: set it in a motionless 2.2 file.
  std::vector<uint8_t> still = writeBytes(tinyEncoded(), 0, QCodingChoice::Auto, ChainCoding::Neighbours);
  const size_t flags_at = 16 + kChunkHeaderSize;
  storeLE32(still.data() + flags_at, loadLE32(still.data() + flags_at) | kHeaderFlagChainOrderParts);
  fixtures::fixChecksum(&still, 16);
  EXPECT_EQ(readEncoded(still.data(), still.size(), &back).code(), ErrorCode::Corrupt);
  // Auto never writes a bigger file than either order.
  o.part_order = PartOrder::Auto;
  std::vector<uint8_t> autos, vertices;
  ASSERT_TRUE(writeEncoded(motion, o, &autos).ok());
  o.part_order = PartOrder::Vertices;
  ASSERT_TRUE(writeEncoded(motion, o, &vertices).ok());
  EXPECT_LE(autos.size(), std::min(bytes.size(), vertices.size()));
}

}  // namespace
}  // namespace pdeanim
