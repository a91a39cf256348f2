// Hand-built Encoded values shared by the format tests, the golden files and the fuzz
// seed corpus. Changing one changes golden bytes: regenerate tests/data and the byte
// arrays in test_format_golden.cpp only together with a format version change.
#pragma once

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include <xxhash.h>
#include <zstd.h>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/encoded.h"
#include "format/payloads.h"
#include "format/pdeanim_format.h"
#include "format/range_coder.h"

namespace pdeanim::fixtures {

// Writes bytes to path, for the tests that regenerate golden files and fuzz seeds (the
// product's atomic writer is tools/io/output_files.h, which these format tests do not link).
inline bool writeFileForTest(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return static_cast<bool>(f.flush());
}

// Codes `values` with the range coder's binarization, context i % 3 for value i.
inline std::vector<uint8_t> encodeValues(const std::vector<int32_t>& values) {
  std::vector<IntContext> ctx(3);
  RangeEncoder rc;
  for (size_t i = 0; i < values.size(); ++i) encodeInt(&rc, &ctx[i % 3], values[i]);
  std::vector<uint8_t> out;
  rc.finish(&out);
  return out;
}

inline Term makeTerm(uint8_t basis, TimeKind time, float m, int8_t step_exp, std::array<int32_t, 8> q) {
  Term t;
  t.basis = basis;
  t.time = time;
  t.m = m;
  t.step_exp = step_exp;
  t.q = q;
  return t;
}

// The spec's worked example: one triangle, one 3-point chord curve, one segment with
// one polynomial term per axis.
inline Encoded minimalEncoded() {
  Encoded e;
  Header& h = e.header;
  h.vertex_count = 3;
  h.triangle_count = 1;
  h.curve_count = 1;
  h.segment_count = 1;
  h.frame_count = 2;
  h.fps = 1.0;
  h.t_start = 0.0;
  h.t_end = 1.0;
  h.bbox_min = {0.0f, 0.0f, 0.0f};
  h.bbox_max = {1.0f, 1.0f, 0.0f};
  h.max_error = 0.0f;
  h.error_bound = 0.0f;
  h.u_bits = 8;
  h.param = 0;
  e.triangles = {0, 1, 2};
  Curve c;
  c.vertices = {0, 1, 2};
  c.param = ParamKind::Chord;
  c.uq = {0, 128, 255};
  for (auto& axis : c.bases) axis = {SpaceBasis{SpaceKind::Poly, 0.0f}};
  e.curves = {c};
  Segment s;
  s.t0 = 0.0;
  s.t1 = 1.0;
  s.frame_begin = 0;
  s.frame_end = 1;
  s.term_offsets = {0, 1, 2, 3};
  // x = u + tau/2, y = u^2, z = 0 (steps 2^-1 and 2^0).
  s.terms = {makeTerm(0, TimeKind::Poly01, 0.0f, -1, {0, 2, 0, 0, 1, 0, 0, 0}),
             makeTerm(0, TimeKind::Poly01, 0.0f, 0, {0, 0, 1, 0, 0, 0, 0, 0}),
             makeTerm(0, TimeKind::Poly01, 0.0f, 0, {0, 0, 0, 0, 0, 0, 0, 0})};
  e.segments = {s};
  return e;
}

// minimalEncoded() with motion frames (2.0): two parts (vertices 0, 1 in part 0; vertex 2
// in part 1), pivots (0,0,0) and (1,1,0); part 0 turns about z from 0 at t = 0 to
// 1608 * 2^-10 rad (about 90 degrees) at t = 1 and moves by (1, 0, 0); part 1 stays put
// but for a translation of (0, 0, -3 * 2^-2) at t = 1.
inline Encoded motionEncoded() {
  Encoded e = minimalEncoded();
  e.header.flags = kHeaderFlagMotion;
  Motion& m = e.motion;
  m.part_count = 2;
  m.knot_count = 2;
  m.vertex_part = {0, 0, 1};
  m.pivot = {{{0.0f, 0.0f, 0.0f}}, {{1.0f, 1.0f, 0.0f}}};
  m.rot_exp = {-10, -10};
  m.trans_exp = -2;
  // [part][knot][axis]
  m.rot = {0, 0, 0, 0, 0, 1608, /* part 1 */ 0, 0, 0, 0, 0, 0};
  m.trans = {0, 0, 0, 4, 0, 0, /* part 1 */ 0, 0, 0, 0, 0, -3};
  return e;
}

// minimalEncoded() with its one segment stored as a grid segment (2.0 'SEGG'): the
// three vertices at frames 0 and 1 on a grid of step 2^-3.
inline Encoded gridEncoded() {
  Encoded e = minimalEncoded();
  Segment& s = e.segments[0];
  s.grid = true;
  s.grid_step = 0.125f;
  s.terms.clear();
  s.term_offsets.clear();
  // frame 0: (0,0,0) (4,2,0)/8 (8,8,0)/8; frame 1: x + 0.5
  s.grid_q = {0, 0, 0, 4, 2, 0, 8, 8, 0, /* frame 1 */ 4, 0, 0, 8, 2, 0, 12, 8, -1};
  return e;
}

// Several curves (both param kinds, 1-point curve, an axis without terms, static
// offsets), all time and space kinds (a Hermite chain continued across segments), three
// segments, negative and extreme q's, UTF-8 metadata.
inline Encoded tinyEncoded() {
  Encoded e;
  Header& h = e.header;
  h.vertex_count = 7;
  h.triangle_count = 5;
  h.curve_count = 3;
  h.segment_count = 3;
  h.frame_count = 38;
  h.fps = 30.0;
  h.t_start = 0.0;
  h.t_end = 1.25;
  h.bbox_min = {-1.5f, 0.0f, -0.25f};
  h.bbox_max = {2.0f, 3.5f, 0.75f};
  h.max_error = 0.00123f;
  h.error_bound = 0.002f;
  h.u_bits = 16;
  h.param = 2;
  e.triangles = {0, 1, 5, 1, 2, 3, 5, 1, 3, 3, 4, 5, 6, 4, 3};

  Curve c0;
  c0.vertices = {0, 1, 2};
  c0.param = ParamKind::Chord;
  c0.uq = {0, 30000, 65535};
  c0.bases[0] = {SpaceBasis{SpaceKind::Poly, 0.0f}, SpaceBasis{SpaceKind::ExpTrig, 2.5f}};
  c0.bases[1] = {SpaceBasis{SpaceKind::Damped, 3.0f}};
  c0.bases[2] = {SpaceBasis{SpaceKind::Poly, 0.0f}};  // no terms use it
  Curve c1;
  c1.vertices = {5, 3, 4};
  c1.param = ParamKind::PerAxis;
  c1.uq = {0, 20000, 65535, 65535, 1000, 0, 7, 40000, 12345};
  c1.bases[0] = {SpaceBasis{SpaceKind::Poly, 0.0f}};
  c1.bases[1] = {SpaceBasis{SpaceKind::Poly, 0.0f}, SpaceBasis{SpaceKind::ExpTrig, 1.25f}};
  c1.bases[2] = {SpaceBasis{SpaceKind::Damped, 0.5f}};
  c1.offset_exp = -14;
  c1.offsets = {0, -1, 2, -300, 40000, 5, 0, 0, -7};
  Curve c2;
  c2.vertices = {6};
  c2.param = ParamKind::Chord;
  c2.uq = {0};
  for (auto& axis : c2.bases) axis = {SpaceBasis{SpaceKind::Poly, 0.0f}};
  c2.offset_exp = 5;
  c2.offsets = {1, 2, 3};
  e.curves = {c0, c1, c2};

  const int32_t kMin = std::numeric_limits<int32_t>::min(), kMax = std::numeric_limits<int32_t>::max();
  const double t[4] = {0.0, 0.5, 1.0, 1.25};
  const uint32_t f[4] = {0, 15, 30, 37};
  for (int i = 0; i < 3; ++i) {
    Segment s;
    s.t0 = t[i];
    s.t1 = t[i + 1];
    s.frame_begin = f[i];
    s.frame_end = f[i + 1];
    // Slots: c0 x, y, z, c1 x, y, z, c2 x, y, z.
    std::vector<std::vector<Term>> slots(9);
    slots[0] = {makeTerm(0, TimeKind::Poly01, 0.0f, -12, {100 + i, -3, 7, 0, -1, 2, 0, 5}),
                makeTerm(1, TimeKind::Exp, 1.5f, -10, {-40, 12, 0, 3, 9, -9, 1, -1}),
                makeTerm(0, TimeKind::Poly23, 0.0f, -14, {1, 2, 3, 4, -5, -6, -7, -8})};
    slots[1] = {makeTerm(0, TimeKind::Trig, 6.25f, -11, {kMin, kMax, 0, -1, 1, 65536, -65537, 300 * (i + 1)})};
    slots[3] = {makeTerm(0, TimeKind::Poly01, 0.0f, 3, {2, 0, 0, 0, 0, 0, 0, -2})};
    slots[4] = {makeTerm(1, TimeKind::Trig, 0.75f, -9, {5, -5, 5, -5, 5, -5, 5, -5}),
                makeTerm(0, TimeKind::Poly01, 0.0f, -9, {i, 0, 0, 0, 0, 0, 0, 0})};
    slots[5] = {makeTerm(0, TimeKind::Exp, 0.0f, -20, {123456, -654321, 0, 0, 0, 0, 0, 1})};
    if (i != 1) slots[6] = {makeTerm(0, TimeKind::Poly01, 0.0f, -8, {-128, 0, 0, 0, 64, 0, 0, 0})};
    // A Hermite chain on c2 y, continued across the segments.
    if (i == 0)
      slots[7] = {makeTerm(0, TimeKind::HermiteStart, 0.0f, -10, {3, 1, 0, 0, -2, 0, 0, 0}),
                  makeTerm(0, TimeKind::HermiteEnd, 0.5f, -10, {4, 0, 0, 0, 1, 0, 0, 0}),
                  makeTerm(0, TimeKind::HermiteEnd, 1.0f, -10, {5, 0, 0, 0, 0, 0, 0, 0})};
    else if (i == 1)
      slots[7] = {makeTerm(0, TimeKind::HermiteCont, 0.0f, 0, {}),
                  makeTerm(0, TimeKind::HermiteEnd, 1.0f, -11, {9, 0, 0, 0, -3, 0, 0, 0})};
    else
      slots[7] = {makeTerm(0, TimeKind::HermiteCont, 0.0f, 0, {}),
                  makeTerm(0, TimeKind::HermiteEnd, 0.25f, -9, {1, 0, 0, 0, 1, 0, 0, 0}),
                  makeTerm(0, TimeKind::HermiteEnd, 1.0f, -9, {2, 0, 0, 0, 2, 0, 0, 0})};
    slots[8] = {makeTerm(0, TimeKind::Poly23, 0.0f, 127, {0, 0, 0, 0, 0, 0, 0, 0}),
                makeTerm(0, TimeKind::Poly01, 0.0f, -128, {1, 1, 1, 1, 1, 1, 1, 1})};
    s.term_offsets.push_back(0);
    for (const auto& slot : slots) {
      s.terms.insert(s.terms.end(), slot.begin(), slot.end());
      s.term_offsets.push_back(static_cast<uint32_t>(s.terms.size()));
    }
    e.segments.push_back(s);
  }
  e.metadata_json = "{\"encoder\":\"pdeanim tests\",\"units\":\"m\",\"note\":\"gr\xc3\xbc\xc3\x9f e\xe2\x82\xac\"}";
  return e;
}

// Format 2.2: tinyEncoded() whose Hermite chain on c2 y has a knot with a jump (a clip
// cut) in segment 0 (at knot 0.5) and in segment 2 (at knot 0.25, where the chain, after
// its jump, ends the segment and is continued no further).
inline Encoded cutsEncoded() {
  Encoded e = tinyEncoded();
  auto insertAfter = [](Segment* s, uint32_t slot, uint32_t k, const Term& t) {
    s->terms.insert(s->terms.begin() + s->term_offsets[slot] + k + 1, t);
    for (size_t i = slot + 1; i < s->term_offsets.size(); ++i) ++s->term_offsets[i];
  };
  insertAfter(&e.segments[0], 7, 1, makeTerm(0, TimeKind::HermiteJump, 0.0f, -10, {-7, 2, 0, 0, 3, 0, 0, 0}));
  insertAfter(&e.segments[2], 7, 1, makeTerm(0, TimeKind::HermiteJump, 0.0f, -12, {40, 0, 0, 0, -8, 0, 0, 0}));
  return e;
}

// Format 2.3: tinyEncoded() that interpolates between source frames (Header_Flags bit 3,
// spec §12.13) with clip cuts after frames 5, 6 and 20 ('CUTS', §8.14): two adjacent
// cuts, one alone, none near the ends.
inline Encoded interpolationEncoded() {
  Encoded e = tinyEncoded();
  e.header.flags |= kHeaderFlagFrameInterpolation;
  e.cuts = {5, 6, 20};
  return e;
}

// (2.2) tinyEncoded with its Hermite chain moved to c2 z (after that slot's terms) and a
// value-only (Catmull-Rom) chain on c2 y: ValueStart + 2 knots, then ValueCont + 2
// knots, then ValueCont + 1 knot; so the q streams mix terms of 8 and of 4 values.
inline Encoded valueEncoded() {
  Encoded e = tinyEncoded();
  for (size_t i = 0; i < e.segments.size(); ++i) {
    Segment& s = e.segments[i];
    std::vector<std::vector<Term>> slots;
    for (size_t slot = 0; slot + 1 < s.term_offsets.size(); ++slot)
      slots.emplace_back(s.terms.begin() + s.term_offsets[slot], s.terms.begin() + s.term_offsets[slot + 1]);
    slots[8].insert(slots[8].end(), slots[7].begin(), slots[7].end());
    if (i == 0)
      slots[7] = {makeTerm(0, TimeKind::ValueStart, 0.0f, -10, {3, -1, 7, 0, 0, 0, 0, 0}),
                  makeTerm(0, TimeKind::ValueKnot, 0.375f, -10, {40, 2, -7, 1, 0, 0, 0, 0}),
                  makeTerm(0, TimeKind::ValueKnot, 1.0f, -10, {-5, 3, 0, 0, 0, 0, 0, 0})};
    else if (i == 1)
      slots[7] = {makeTerm(0, TimeKind::ValueCont, 0.0f, 0, {}),
                  makeTerm(0, TimeKind::ValueKnot, 0.5f, -11, {90, 0, 1, -1, 0, 0, 0, 0}),
                  makeTerm(0, TimeKind::ValueKnot, 1.0f, -11, {-30, 5, 0, 2, 0, 0, 0, 0})};
    else
      slots[7] = {makeTerm(0, TimeKind::ValueCont, 0.0f, 0, {}),
                  makeTerm(0, TimeKind::ValueKnot, 1.0f, -9, {12, -4, 0, 0, 0, 0, 0, 0})};
    s.terms.clear();
    s.term_offsets.assign(1, 0);
    for (const auto& slot : slots) {
      s.terms.insert(s.terms.end(), slot.begin(), slot.end());
      s.term_offsets.push_back(static_cast<uint32_t>(s.terms.size()));
    }
  }
  return e;
}

// tinyEncoded with 40 more polynomial terms in every curve and axis that has a basis:
// payloads large and repetitive enough for zstd to pay off.
inline Encoded largerEncoded() {
  Encoded e = tinyEncoded();
  for (Segment& s : e.segments) {
    Segment out = s;
    out.terms.clear();
    out.term_offsets.assign(1, 0);
    for (size_t slot = 0; slot + 1 < s.term_offsets.size(); ++slot) {
      out.terms.insert(out.terms.end(), s.terms.begin() + s.term_offsets[slot], s.terms.begin() + s.term_offsets[slot + 1]);
      for (int k = 0; k < 40; ++k)
          out.terms.push_back(makeTerm(0, TimeKind::Poly01, 0.0f, -12, {k, -k, 2 * k, 0, 1, 0, -1, static_cast<int32_t>(slot)}));
      out.term_offsets.push_back(static_cast<uint32_t>(out.terms.size()));
    }
    s = out;
  }
  return e;
}

// The writer's bytes; with v21 (the default for the tests written before 2.2) the 2.2
// codings are off, so the writer writes what a 2.1 writer wrote.
// tinyEncoded() with motion frames (2.2 golden file streams-raw): 3 parts, a knot every
// 2nd frame (20 knots); channels that are constant, linear, a long run of zeros, and
// extremes (+-2^24), so that every "Motion_Predictor" has a use.
inline Encoded streamsEncoded() {
  Encoded e = tinyEncoded();
  e.header.flags = kHeaderFlagMotion;
  Motion& m = e.motion;
  m.part_count = 3;
  m.knot_step = 2;
  m.knot_count = motionKnotCount(e.header.frame_count, m.knot_step);
  m.vertex_part = {0, 0, 1, 1, 2, 0, 1};
  m.pivot = {{{0.0f, 0.0f, 0.0f}}, {{1.0f, 1.0f, 0.0f}}, {{-0.5f, 2.0f, 0.25f}}};
  m.rot_exp = {-12, -10, -16};
  m.trans_exp = -9;
  m.rot.assign(3 * m.part_count * m.knot_count, 0);
  m.trans.assign(3 * m.part_count * m.knot_count, 0);
  for (uint32_t p = 0; p < m.part_count; ++p)
    for (uint32_t k = 0; k < m.knot_count; ++k) {
      const int32_t ki = static_cast<int32_t>(k);
      int32_t* r = &m.rot[m.at(p, k)];
      int32_t* t = &m.trans[m.at(p, k)];
      if (p == 0) {
        r[0] = 0;                    // a run of zeros
        r[1] = 7;                    // constant
        r[2] = 40 * ki - 3;          // linear
        t[0] = ki * ki;              // quadratic
        t[1] = -5 * ki;
        t[2] = (ki % 3) - 1;
      } else if (p == 1) {
        r[0] = (k % 2) ? (1 << 24) : -(1 << 24);  // extremes
        r[1] = ki < 10 ? 0 : 1000 - ki;
        r[2] = 3 * ki;
        t[0] = ki * ki + 1;
        t[1] = -5 * ki + 2;
        t[2] = 0;
      } else {
        r[0] = 11 * ki;
        r[1] = -(1 << 24) + ki;
        r[2] = (1 << 24) - 2 * ki;
        t[0] = ki * (ki + 1) / 2;
        t[1] = 0;
        t[2] = 100000 - 37 * ki;
      }
    }
  return e;
}

// A valid Encoded around any triangles of `vertex_count` vertices: chord curves of up to
// 16 consecutive vertices without terms, one segment. For the 'TOPO' tests (2.2).
inline Encoded meshEncoded(uint32_t vertex_count, const std::vector<uint32_t>& triangles) {
  Encoded e;
  Header& h = e.header;
  h.vertex_count = vertex_count;
  h.triangle_count = static_cast<uint32_t>(triangles.size() / 3);
  h.segment_count = 1;
  h.frame_count = 2;
  h.fps = 1.0;
  h.t_start = 0.0;
  h.t_end = 1.0;
  h.bbox_min = {0.0f, 0.0f, 0.0f};
  h.bbox_max = {1.0f, 1.0f, 0.0f};
  h.u_bits = 8;
  e.triangles = triangles;
  for (uint32_t first = 0; first < vertex_count; first += 16) {
    Curve c;
    const uint32_t n = std::min<uint32_t>(16, vertex_count - first);
    for (uint32_t i = 0; i < n; ++i) {
      c.vertices.push_back(first + i);
      c.uq.push_back(n == 1 ? 0 : i * 255 / (n - 1));
    }
    for (auto& axis : c.bases) axis = {SpaceBasis{SpaceKind::Poly, 0.0f}};
    e.curves.push_back(c);
  }
  h.curve_count = static_cast<uint32_t>(e.curves.size());
  Segment s;
  s.t0 = 0.0;
  s.t1 = 1.0;
  s.frame_begin = 0;
  s.frame_end = 1;
  s.term_offsets.assign(3 * e.curves.size() + 1, 0);
  e.segments = {s};
  return e;
}

// A 6 x 6 vertex grid (vertex y * 6 + x), 50 triangles in rows, each rotated the way
// meshoptimizer's index codec gives it back (rotateTrianglesForTopo, meshoptimizer 0.18),
// so that the writer stores them with "Topology_Method" 1: tests/data/v2.2/topo-raw.
inline Encoded topoEncoded() {
  static const uint32_t kTriangles[] = {
      0, 1, 7, 0, 7, 6, 2, 8, 1, 1, 8, 7, 3, 9, 2, 2, 9, 8,
      4, 10, 3, 3, 10, 9, 5, 11, 4, 4, 11, 10, 6, 7, 13, 6, 13, 12,
      7, 8, 14, 7, 14, 13, 8, 9, 15, 8, 15, 14, 9, 10, 16, 9, 16, 15,
      10, 11, 17, 10, 17, 16, 12, 13, 19, 12, 19, 18, 13, 14, 20, 13, 20, 19,
      14, 15, 21, 14, 21, 20, 15, 16, 22, 15, 22, 21, 16, 17, 23, 16, 23, 22,
      18, 19, 25, 18, 25, 24, 19, 20, 26, 19, 26, 25, 20, 21, 27, 20, 27, 26,
      21, 22, 28, 21, 28, 27, 22, 23, 29, 22, 29, 28, 24, 25, 31, 24, 31, 30,
      25, 26, 32, 25, 32, 31, 26, 27, 33, 26, 33, 32, 27, 28, 34, 27, 34, 33,
      28, 29, 35, 28, 35, 34,
  };
  return meshEncoded(36, std::vector<uint32_t>(std::begin(kTriangles), std::end(kTriangles)));
}

// The triangles of a w x h grid of vertices in rows, as a mesh would list them (two per
// quad); gridTriangles(n) is the n x n grid.
inline std::vector<uint32_t> gridTriangles(uint32_t w, uint32_t h) {
  std::vector<uint32_t> t;
  for (uint32_t y = 0; y + 1 < h; ++y)
    for (uint32_t x = 0; x + 1 < w; ++x) {
      const uint32_t a = y * w + x, b = a + 1, c = a + w, d = c + 1;
      t.insert(t.end(), {a, b, d, a, d, c});
    }
  return t;
}
inline std::vector<uint32_t> gridTriangles(uint32_t n) { return gridTriangles(n, n); }

inline std::vector<uint8_t> writeBytes(const Encoded& e, int zstd_level,
                                       QCodingChoice coding = QCodingChoice::Auto,
                                       ChainCoding chains = ChainCoding::Auto, bool v21 = true) {
  std::vector<uint8_t> out;
  WriteOptions o;
  o.zstd_level = zstd_level;
  o.segm_q_coding = coding;
  o.chain_coding = chains;
  if (v21) {  // the 2.1 writer's 'MOTN' and 'SEGM' (the 2.1 golden files' bytes)
    o.motn_coding = MotionCodingChoice::Varints;
    o.segr_coding = SegrCoding::Never;
  }
  o.topo_coding = TopoCoding::Auto;
  Status s = writeEncoded(e, o, &out);
  if (!s.ok()) out.clear();
  return out;
}

// --- Building modified files --------------------------------------------------------

struct RawChunk {
  uint32_t type = 0;
  std::vector<uint8_t> payload;  // raw (uncompressed)
};

// The chunks of a valid file, with raw payloads, in file order.
inline std::vector<RawChunk> splitFile(const std::vector<uint8_t>& file) {
  std::vector<RawChunk> out;
  StreamReader reader;
  if (!reader.feed(file.data(), file.size()).ok()) return out;
  StreamChunk c;
  while (reader.nextChunk(&c)) out.push_back(RawChunk{c.info.type, c.payload});
  return out;
}

// A well-framed file from chunks (stored uncompressed, or every chunk zstd-compressed
// where that helps if zstd_level > 0 — 'HEAD' and 'SEEK' included, unlike the writer).
// If fix_seek, every 'SEEK' payload is regenerated from the 'SEGM' chunks before it.
// The footer points at the last 'SEEK' chunk (or at offset 16 if there is none).
inline std::vector<uint8_t> joinFile(const std::vector<RawChunk>& chunks, bool fix_seek = true, int zstd_level = 0) {
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  std::vector<uint8_t> file;
  appendFileHeader(&file);
  std::vector<SeekEntry> seek;
  uint64_t seek_offset = kFileHeaderSize;
  uint32_t seek_size = 0;
  for (const RawChunk& c : chunks) {
    const uint64_t offset = file.size();
    std::vector<uint8_t> payload = c.payload;
    if (c.type == kChunkSeek && fix_seek) {
      payload.clear();
      encodeSeek(seek, &payload);
    }
    appendChunk(&file, c.type, payload, zstd_level, cctx);
    if (chunkIsSegment(c.type) && c.payload.size() >= 16) {  // every segment chunk starts with t0, t1
      SeekEntry e;
      e.t0 = bitsDouble(loadLE64(c.payload.data()));
      e.t1 = bitsDouble(loadLE64(c.payload.data() + 8));
      e.offset = offset;
      e.size = static_cast<uint32_t>(file.size() - offset);
      seek.push_back(e);
    }
    if (c.type == kChunkSeek) {
      seek_offset = offset;
      seek_size = static_cast<uint32_t>(file.size() - offset);
    }
  }
  appendFooter(&file, seek_offset, seek_size);
  ZSTD_freeCCtx(cctx);
  // The lowest minor version for the content, as the writer does: 2.4 if there is a
  // 'SEGQ' or a "Motion_Coding" 4 'MOTN', 2.3 if the header sets
  // frame interpolation (flag bit 3), 2.2 if the header
  // sets a coding flag, 'TOPO' uses "Topology_Method" 1, there is a 'SEGR', a range-coded
  // 'MOTN' ("Motion_Coding" 3 after "Rot_Exps") or a HermiteJump, else 2.1 only if a
  // 'SEGM' holds a range-coded "Q_Stream".
  uint32_t curve_count = 0, part_count = 0;
  bool any_q_stream = false, any_v22 = false, any_jump = false, v23 = false, v24 = false;
  for (const RawChunk& c : chunks) {
    if (c.type == kChunkHead && c.payload.size() >= 16) {
      curve_count = loadLE32(c.payload.data() + 12);
      v23 = (loadLE32(c.payload.data()) & kHeaderFlagFrameInterpolation) != 0;
      any_v22 = any_v22 || (loadLE32(c.payload.data()) & kHeaderCodingFlags) != 0;
    }
    if (c.type == kChunkTopo && !c.payload.empty() && c.payload[0] == kTopoMethodMeshopt) any_v22 = true;
    if (c.type == kChunkPart && c.payload.size() >= 4) part_count = loadLE32(c.payload.data());
    if (c.type == kChunkSegr) any_v22 = true;
    if (c.type == kChunkSegq) v24 = true;
    if (c.type == kChunkMotn && c.payload.size() > 9 + size_t(part_count)) {
      any_v22 = any_v22 || c.payload[9 + part_count] == 3;
      v24 = v24 || c.payload[9 + part_count] == 4;
    }
    if (c.type != kChunkSegm) continue;
    Segment s;
    bool coded = false;
    if (decodeSegment(c.payload.data(), c.payload.size(), curve_count, Limits(), kFormatVersionMinor, &s, &coded).ok()) {
      any_q_stream = any_q_stream || coded;
      for (const Term& t : s.terms) any_jump = any_jump || t.time == TimeKind::HermiteJump;
    }
  }
  storeLE16(file.data() + 10, v24 ? 4 : v23 ? 3 : any_v22 || any_jump ? 2 : (any_q_stream ? 1 : 0));
  return file;
}

// Recomputes the checksum of the chunk at `offset` (after a test edited its bytes).
inline void fixChecksum(std::vector<uint8_t>* file, size_t offset) {
  const uint32_t stored = loadLE32(file->data() + offset + 8);
  const size_t covered = kChunkHeaderSize + stored;
  storeLE32(file->data() + offset + covered, XXH32(file->data() + offset, covered, 0));
}

// Offset of the first chunk of the given type in a valid file (0 if none).
inline size_t chunkOffset(const std::vector<uint8_t>& file, uint32_t type, size_t nth = 0) {
  std::vector<ChunkInfo> chunks;
  listChunks(file.data(), file.size(), &chunks);
  for (const ChunkInfo& c : chunks)
    if (c.type == type && nth-- == 0) return static_cast<size_t>(c.offset);
  return 0;
}

}  // namespace pdeanim::fixtures
