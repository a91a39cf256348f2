// Hand-built files for the runtime's bounded-memory paths (motion knots per segment,
// grid segments held as two frames, triangles on demand): a 64-vertex grid mesh in
// several segments, with motion frames (any knot step) and some segments stored as
// grid segments ('SEGG', any predictor). Shared by test_decode_window.cpp and
// test_capi_memory.cpp.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "format/encoded.h"
#include "format/pdeanim_format.h"

namespace pdeanim::window_fixtures {

struct WindowFile {
  uint32_t segments = 4;
  uint32_t frames_per_segment = 12;
  bool motion = true;
  uint32_t knot_step = 1;
  std::vector<bool> grid;  // per segment: stored as a grid segment
  uint8_t predictor = 1;   // of the grid segments
};

inline Encoded windowEncoded(const WindowFile& w) {
  constexpr uint32_t kSide = 8, kV = kSide * kSide;
  Encoded e;
  Header& h = e.header;
  h.vertex_count = kV;
  h.segment_count = w.segments;
  h.frame_count = w.segments * w.frames_per_segment + 1;
  h.fps = 30.0;
  h.t_start = 0.25;
  h.t_end = h.t_start + (h.frame_count - 1) / h.fps;
  h.bbox_min = {0.0f, 0.0f, 0.0f};
  h.bbox_max = {1.0f, 1.0f, 0.0f};
  h.u_bits = 12;
  for (uint32_t y = 0; y + 1 < kSide; ++y)
    for (uint32_t x = 0; x + 1 < kSide; ++x) {
      const uint32_t a = y * kSide + x;
      e.triangles.insert(e.triangles.end(), {a, a + 1, a + kSide, a + 1, a + kSide + 1, a + kSide});
    }
  h.triangle_count = static_cast<uint32_t>(e.triangles.size() / 3);
  for (uint32_t row = 0; row < kSide; ++row) {  // one curve per row
    Curve c;
    for (uint32_t i = 0; i < kSide; ++i) {
      c.vertices.push_back(row * kSide + i);
      c.uq.push_back(i * 4095 / (kSide - 1));
    }
    for (auto& axis : c.bases) axis = {SpaceBasis{SpaceKind::Poly, 0.0f}};
    e.curves.push_back(c);
  }
  h.curve_count = static_cast<uint32_t>(e.curves.size());
  for (uint32_t s = 0; s < w.segments; ++s) {
    Segment seg;
    seg.frame_begin = s * w.frames_per_segment;
    seg.frame_end = (s + 1) * w.frames_per_segment;
    seg.t0 = s == 0 ? h.t_start : e.segments.back().t1;
    seg.t1 = s + 1 == w.segments ? h.t_end : h.t_start + seg.frame_end / h.fps;
    const bool grid = s < w.grid.size() && w.grid[s];
    if (grid) {
      seg.grid = true;
      seg.grid_step = 0x1p-10f;
      seg.grid_predictor = w.predictor;
      for (uint32_t f = seg.frame_begin; f <= seg.frame_end; ++f)
        for (uint32_t v = 0; v < kV; ++v)
          for (int a = 0; a < 3; ++a) {
            const double x = (v % kSide) / 7.0, y = (v / kSide) / 7.0;
            const double p = a == 0 ? x : a == 1 ? y : 0.2 * std::sin(3 * x + 0.11 * f + a) * std::cos(2 * y - 0.07 * f);
            seg.grid_q.push_back(static_cast<int32_t>(std::lround(p * 1024.0)) + static_cast<int32_t>((v * 7 + f * 3 + a) % 5));
          }
    } else {
      seg.term_offsets.resize(3 * e.curves.size() + 1);
      for (uint32_t ca = 0; ca < 3 * e.curves.size(); ++ca) {
        Term t;
        t.time = TimeKind::Poly01;
        t.step_exp = -6;
        const int32_t k = static_cast<int32_t>(ca * 3 + s * 5);
        t.q = {k % 11, ca % 3 == 0 ? 64 : 3, ca % 3 == 1 ? 64 : -2, 1, (k % 7) - 3, 2, -1, s == 1 ? 4 : 0};
        seg.terms.push_back(t);
        seg.term_offsets[ca + 1] = static_cast<uint32_t>(seg.terms.size());
      }
    }
    e.segments.push_back(seg);
  }
  if (w.motion) {
    h.flags = kHeaderFlagMotion;
    Motion& m = e.motion;
    m.part_count = 3;
    m.knot_step = w.knot_step;
    m.knot_count = motionKnotCount(h.frame_count, w.knot_step);
    for (uint32_t v = 0; v < kV; ++v) m.vertex_part.push_back((v / 5) % 3);
    m.pivot = {{{0.1f, 0.2f, 0.0f}}, {{0.5f, 0.5f, 0.1f}}, {{0.9f, 0.3f, -0.2f}}};
    m.rot_exp = {-12, -11, -13};
    m.trans_exp = -9;
    for (uint32_t p = 0; p < m.part_count; ++p)
      for (uint32_t k = 0; k < m.knot_count; ++k)
        for (int a = 0; a < 3; ++a) {
          m.rot.push_back(static_cast<int32_t>(std::lround(900 * std::sin(0.21 * k + p + a))));
          m.trans.push_back(static_cast<int32_t>(std::lround(300 * std::cos(0.17 * k * (a + 1) + p))));
        }
  }
  return e;
}

inline std::vector<uint8_t> windowBytes(const Encoded& e, int zstd_level) {
  WriteOptions o;
  o.zstd_level = zstd_level;
  std::vector<uint8_t> out;
  if (!writeEncoded(e, o, &out).ok()) out.clear();
  return out;
}

// Times that probe a segment: its ends, just inside them, every source frame and the
// midpoints between them.
inline std::vector<double> probeTimes(const Encoded& e, size_t s) {
  const Segment& seg = e.segments[s];
  std::vector<double> t = {seg.t0, std::nextafter(seg.t0, seg.t1), std::nextafter(seg.t1, seg.t0)};
  for (uint32_t f = seg.frame_begin; f <= seg.frame_end; ++f) {
    const double tf = e.header.t_start + f / e.header.fps;
    if (tf >= seg.t0 && tf < seg.t1) t.push_back(tf);
    const double tm = tf + 0.5 / e.header.fps;
    if (tm >= seg.t0 && tm < seg.t1) t.push_back(tm);
  }
  if (s + 1 == e.segments.size()) t.push_back(seg.t1);
  return t;
}

}  // namespace pdeanim::window_fixtures
