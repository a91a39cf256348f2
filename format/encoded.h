// pdeanim — what a .pdeanim file holds, as plain data (spec/pdeanim-format.md).
//
// format/ owns these definitions and their bytes; it knows nothing of how they were
// fitted. codec/ fills an Encoded (encoder) and evaluates one (decoder). Everything
// stored quantized is held here quantized (integers + the recorded step), so that the
// writer, the reader and every evaluator see exactly the same numbers.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

namespace pdeanim {

// Format version (spec/pdeanim-format.md, "Versions"). Writers write 2.4 when a segment
// is a 'SEGQ' or 'MOTN' is rANS coded ("Motion_Coding" 4), else 2.3 when the header sets
// kHeaderFlagFrameInterpolation (the reference encoder always does), 2.2 when it sets a
// coding flag, 'TOPO' uses "Topology_Method" 1 (meshoptimizer), 'MOTN' is range coded, a
// segment is a 'SEGR' or holds a HermiteJump term or value-only knots (time kinds 8-10),
// else 2.1 when a 'SEGM' is range coded, else 2.0 (the lowest minor version that defines
// the content). A reader accepts 2.x files whose minor version is <= its own, and 1.0
// files (a 1.0 file is a 2.0 file without motion frames: the same chunks, 'PART' and
// 'MOTN' absent; a 2.0 file is a 2.1 file whose 'SEGM' chunks all store byte planes; a
// 2.1 file is a 2.2 file without any of the 2.2 features; a 2.2 file is a 2.3 file
// without header flag bit 3; a 2.3 file is a 2.4 file without the 2.4 codings).
constexpr uint16_t kFormatVersionMajor = 2;
constexpr uint16_t kFormatVersionMinor = 4;
constexpr uint16_t kFormatVersionOldestMajor = 1;  // 1.0 files still decode

// Time functions T_0(tau), T_1(tau) of one term; tau in [0,1] is the segment-local time.
// Normalized so that |T_a| <= 1 on [0,1] (spec "Evaluation").
enum class TimeKind : uint8_t {
  Poly01 = 0,  // 1, tau                         (c0 = 0 solution)
  Exp = 1,     // e^{M(tau-1)}, e^{-M tau}        (paper e^{Mt}, e^{-Mt}, rescaled)
  Trig = 2,    // cos(M tau), sin(M tau)
  Poly23 = 3,  // tau^2, tau^3                    (extra polynomial time terms)
  // Cubic Hermite time functions: the c0 = 0 block {1,t} x {1,u,u^2,u^3} plus the
  // Poly23 block, in a basis whose coefficients are the value and tau-slope at the
  // segment ends, so that consecutive segments can share them (C1 in time).
  // A curve and axis may hold a Hermite chain: one HermiteStart or HermiteCont term,
  // then K >= 1 HermiteEnd terms whose M fields are knots 0 < k_1 < ... < k_K = 1 in
  // tau. Piece i covers [k_{i-1}, k_i] (k_0 = 0) with local s = (tau-k_{i-1})/(k_i-k_{i-1});
  // its start (value, s-slope) is the chain's start term for i = 1, else piece i-1's end
  // with the slope scaled by (k_i-k_{i-1})/(k_{i-1}-k_{i-2}); so only 8 coefficients a
  // piece are stored and the motion is C1 in time. A chain lives on one basis: the
  // Hermite terms of a curve and axis with basis index b form chain b (a start first).
  HermiteStart = 4,  // h00 = (1+2s)(1-s)^2, h10 = s(1-s)^2    (value, slope at s=0)
  HermiteEnd = 5,    // h01 = s^2(3-2s),     h11 = s^2(s-1)    (value, slope at s=1); M = knot
  // A chain start whose coefficients are not stored (q all 0, step_exp 0) but continue
  // the previous segment's chain of the same curve, axis and basis: its last HermiteEnd's
  // value, and its slope scaled by (k_1 d) / ((1 - k'_{K'-1}) d'), d and d' the two
  // segments' durations t1 - t0. Never in segment 0.
  HermiteCont = 6,
  // 2.2: a knot with a jump (a clip cut). Stands between two HermiteEnd terms of one
  // chain and holds the (value, s-slope) coefficients the next piece starts from
  // instead of the previous piece's end, so the chain is discontinuous at that knot
  // (the previous HermiteEnd's M) and C1 elsewhere. No M; never first or last in a chain,
  // never next to another HermiteJump.
  HermiteJump = 7,
  // Value-only (Catmull-Rom) chains, format 2.2 (spec 12.6): like a Hermite chain, but a
  // knot stores only the 4 values (q[0..3], q[4..7] = 0); the tau-slope at a knot is
  // (V_{i+1} - V_{i-1}) / (k_{i+1} - k_{i-1}), one-sided at the chain's ends.
  ValueStart = 8,   // values at tau = 0
  ValueKnot = 9,    // values at knot M (rules as HermiteEnd)
  ValueCont = 10,   // continues the previous segment's Value chain (no q, step_exp 0)
};
constexpr uint8_t kTimeKindCount = 11;  // kinds are 0..10
inline bool timeKindDefined(uint8_t k) { return k < kTimeKindCount; }
inline bool timeKindIsValue(TimeKind k) { return k >= TimeKind::ValueStart; }
// A chain start that continues the previous segment's chain.
inline bool timeKindIsCont(TimeKind k) { return k == TimeKind::HermiteCont || k == TimeKind::ValueCont; }
// Coefficients a term of kind k stores: 4 for ValueStart/ValueKnot, 0 for the Cont kinds, else 8.
inline int timeKindCoefficientCount(TimeKind k) {
  return timeKindIsCont(k) ? 0 : (k >= TimeKind::ValueStart ? 4 : 8);
}
// The first minor version of format 2 that defines a time kind (HermiteJump and the
// value kinds: 2.2).
inline uint16_t timeKindMinVersionMinor(TimeKind k) { return k >= TimeKind::HermiteJump ? 2 : 0; }

// Space functions S_0..S_3(u) of one space basis; u in [0,1].
// Normalized so that |S_b| <= 1 on [0,1].
enum class SpaceKind : uint8_t {
  Poly = 0,     // 1, u, u^2, u^3                 (c0 = 0 solution)
  ExpTrig = 1,  // e^{K(u-1)}, e^{-K u}, cos Ku, sin Ku
  Damped = 2,   // e^{L(u-1)} cos Lu, e^{L(u-1)} sin Lu, e^{-L u} cos Lu, e^{-L u} sin Lu; L = K/sqrt(2)
};
constexpr uint8_t kSpaceKindCount = 3;

// The paper's forms 1..4 are (time, space) pairs:
//   1 = (Exp, ExpTrig)  2 = (Exp, Damped)  3 = (Trig, ExpTrig)  4 = (Trig, Damped).
// Returns 0 for pairs that are not one of the paper's forms (polynomial terms).
inline int paperForm(TimeKind t, SpaceKind s) {
  if (t == TimeKind::Exp && s == SpaceKind::ExpTrig) return 1;
  if (t == TimeKind::Exp && s == SpaceKind::Damped) return 2;
  if (t == TimeKind::Trig && s == SpaceKind::ExpTrig) return 3;
  if (t == TimeKind::Trig && s == SpaceKind::Damped) return 4;
  return 0;
}

// How a curve's u values were made.
enum class ParamKind : uint8_t {
  Chord = 0,    // one chord-length u per point, shared by the three axes
  PerAxis = 1,  // the paper's Eqs. 9-10: one u per point and axis
};

// One space basis of one curve and axis; static for the whole animation, so a decoder
// precomputes S_b(u_n) once.
struct SpaceBasis {
  SpaceKind kind = SpaceKind::Poly;
  float k = 0.0f;  // K (ignored for Poly; must be finite and >= 0)
};

constexpr int kHermiteSlopeStepShift = 2;

// One separated term of one curve, axis and segment:
//   w(u, tau) += sum_{a=0,1} sum_{b=0..3} c[4a+b] * T_a(tau) * S_b(u),
// with S from curves[i].bases[axis][basis] and c[j] = q[j] * 2^stepExp(j) (exact).
struct Term {
  uint8_t basis = 0;              // index into Curve::bases[axis]
  TimeKind time = TimeKind::Poly01;
  float m = 0.0f;                 // M (ignored for Poly01/Poly23; finite, >= 0)
  int8_t step_exp = 0;            // quantization step of the coefficients is 2^step_exp
  std::array<int32_t, 8> q{};     // quantized coefficients, paper order (T_0 S_0..S_3, T_1 S_0..S_3)

  // The slopes (j >= 4) of Hermite terms use a 4x coarser step: their functions h10,
  // h11 stay within 4/27, so the same position error allows a larger step.
  int stepExp(int j) const {
    // The Hermite kinds (HermiteStart..HermiteCont, and HermiteJump) quantize slopes 4x coarser.
    const bool hermite = (time >= TimeKind::HermiteStart && time <= TimeKind::HermiteCont) || time == TimeKind::HermiteJump;
    return (j >= 4 && hermite) ? step_exp + kHermiteSlopeStepShift : step_exp;
  }
  double coef(int j) const { return std::ldexp(static_cast<double>(q[j]), stepExp(j)); }
};

// One curve: an ordered chain of mesh vertices with its parameter values and bases.
struct Curve {
  std::vector<uint32_t> vertices;  // the chain, N >= 1 vertex indices
  ParamKind param = ParamKind::Chord;
  // Quantized u: Chord -> N values; PerAxis -> 3N values, axis-major (x then y then z).
  // u = uq / (2^Header::u_bits - 1).
  std::vector<uint32_t> uq;
  std::array<std::vector<SpaceBasis>, 3> bases;  // per axis x, y, z
  // Static per-point offsets (the detail layer): w += offsets[axis * N + n] *
  // 2^offset_exp at every t. Empty = none; else 3N values, axis-major.
  int8_t offset_exp = 0;
  std::vector<int32_t> offsets;

  uint32_t uIndex(uint32_t axis, uint32_t n) const {
    return param == ParamKind::Chord ? n : axis * static_cast<uint32_t>(vertices.size()) + n;
  }
};

// One time segment [t0, t1] (seconds). tau = (t - t0) / (t1 - t0), or 0 if t1 == t0.
struct Segment {
  double t0 = 0.0, t1 = 0.0;
  uint32_t frame_begin = 0, frame_end = 0;  // source frames covered, [begin, end] inclusive
  // 2.0 grid segment ('SEGG', spec "Grid segments"): instead of terms, the world position
  // of every vertex at every source frame frame_begin..frame_end, on a grid of step
  // grid_step (x = q * grid_step), linearly interpolated between frames; motion frames
  // do not apply. The encoder's plain fallback, kept where it is smaller than the model.
  bool grid = false;
  float grid_step = 0.0f;
  uint8_t grid_predictor = 1;   // 1..4 (spec "Grid segments"); the encoder picks it
  std::vector<int32_t> grid_q;  // frame-major [frame][vertex][axis]; term_offsets, terms empty
  // Terms of curve c, axis a are terms[term_offsets[3c+a] .. term_offsets[3c+a+1]).
  std::vector<uint32_t> term_offsets;  // 3*curve_count + 1 entries, non-decreasing, [0] = 0
  std::vector<Term> terms;
};
// The segment has a Cont term: evaluating it needs segment index-1 (its chains' ends).
inline bool segmentContinues(const Segment& s) {
  for (const Term& t : s.terms)
    if (timeKindIsCont(t.time)) return true;
  return false;
}

// Header_Flags bit 0 (2.0): the file has motion frames ('PART' + 'MOTN' follow 'DETL').
constexpr uint32_t kHeaderFlagMotion = 1u;
// Header_Flags bit 1 (2.2): 'CRVS' codes its chain steps as ranks among mesh neighbours
// (spec 'CRVS', "Neighbour chains"). A coding choice of the writer, not content: the
// reader consumes it and clears it, so a decoded Header never has it and an Encoded
// given to the writer must not either.
constexpr uint32_t kHeaderFlagNeighbourChains = 2u;
// Header_Flags bit 2 (2.2): 'PART' stores "Vertex_Parts" in chain order, as run flags
// (spec 'PART'). A coding flag like bit 1: consumed by the reader.
constexpr uint32_t kHeaderFlagChainOrderParts = 4u;
// Header_Flags bit 3 (2.3): between source frames, positions are the interpolation of
// the positions at the frames around t (spec §12.13), not the closed form at t; 'CUTS'
// may list the frame intervals it does not cross. Content, kept in the decoded Header.
constexpr uint32_t kHeaderFlagFrameInterpolation = 8u;
// The coding flags (2.2): the writer sets them, the reader consumes them.
constexpr uint32_t kHeaderCodingFlags = kHeaderFlagNeighbourChains | kHeaderFlagChainOrderParts;

struct Header {
  uint32_t flags = 0;               // kHeaderFlagMotion, kHeaderFlagFrameInterpolation; other bits reserved (0)
  uint32_t vertex_count = 0;
  uint32_t triangle_count = 0;
  uint32_t curve_count = 0;
  uint32_t segment_count = 0;
  uint32_t frame_count = 0;         // source frames the encoder saw
  double fps = 0.0;                 // source frame rate (frames per second), > 0
  double t_start = 0.0, t_end = 0.0;  // seconds; source frame f is at t_start + f / fps
  std::array<float, 3> bbox_min{}, bbox_max{};  // of the source's first frame
  float max_error = 0.0f;           // largest vertex distance on any source frame, scene units
  float error_bound = 0.0f;         // bound the encoder was asked for (0 = none), scene units
  uint8_t u_bits = 16;              // bits of each quantized u, 1..24
  uint8_t param = 0;                // 0 all curves Chord, 1 all PerAxis, 2 mixed
};

// Motion frames (format 2.0, spec "Motion frames"). The vertices fall into parts; part
// p moves rigidly about its pivot c_p:
//   x(t) = R_p(t) (l(t) - c_p) + c_p + T_p(t),
// l(t) the position the curves give (the vertex in its part's local frame). R_p(t) =
// exp([r_p(t)]x) of a rotation vector r_p(t); r_p and T_p are cubic Hermite (Catmull-Rom)
// interpolants of values stored at knots t_k = t_start + k * knot_step / fps,
// k = 0..knot_count-1 (every knot_step-th source frame, the last knot at or after the
// last frame). part_count == 0: no motion frames, x(t) = l(t).
struct Motion {
  uint32_t part_count = 0;
  uint32_t knot_step = 1;                    // source frames per knot, 1..kMotionMaxKnotStep
  uint32_t knot_count = 0;                   // == motionKnotCount(frame_count, knot_step)
  std::vector<uint32_t> vertex_part;         // vertex_count entries, each < part_count
  std::vector<std::array<float, 3>> pivot;   // c_p, part_count entries
  std::vector<int8_t> rot_exp;               // per part: rotation step 2^rot_exp radians
  int8_t trans_exp = 0;                      // translation step 2^trans_exp scene units
  // Quantized knot values, [part][knot][axis]: r = rot * 2^rot_exp[p], T = trans * 2^trans_exp.
  std::vector<int32_t> rot, trans;

  bool empty() const { return part_count == 0; }
  size_t at(uint32_t part, uint32_t knot) const { return (static_cast<size_t>(part) * knot_count + knot) * 3; }
};
// Largest |quantized value| of a 'MOTN' knot and the range of its step exponents: with
// them every decoded rotation vector and translation is finite (spec "Motion frames").
constexpr int32_t kMotionMaxQ = 1 << 24;
constexpr int kMotionMinExp = -40, kMotionMaxExp = 16;
constexpr uint32_t kMotionMaxKnotStep = 1u << 16;
// Every knot value of m (rot and trans) within +-kMotionMaxQ.
inline bool motionKnotsInRange(const Motion& m) {
  for (const std::vector<int32_t>* a : {&m.rot, &m.trans})
    for (int32_t q : *a)
      if (q > kMotionMaxQ || q < -kMotionMaxQ) return false;
  return true;
}
// Grid segments: |q| <= 2^30 and step in [2^-40, 2^30], so every position is finite.
constexpr int32_t kGridMaxQ = 1 << 30;
constexpr float kGridMinStep = 0x1p-40f, kGridMaxStep = 0x1p30f;
// Knots needed to cover frames 0..frame_count-1 every `step` frames.
inline uint32_t motionKnotCount(uint32_t frame_count, uint32_t step) {
  return frame_count <= 1 ? frame_count : (frame_count - 2) / step + 2;
}

struct Encoded {
  Header header;
  std::vector<uint32_t> triangles;  // 3 * triangle_count vertex indices
  std::vector<Curve> curves;        // their vertices form a permutation of [0, vertex_count)
  std::vector<Segment> segments;    // in time order, contiguous: segments[i].t1 == segments[i+1].t0
  Motion motion;                    // format 2.0; empty in 1.0 files
  // (2.3, with kHeaderFlagFrameInterpolation) clip cuts: frames f < frame_count - 1,
  // strictly increasing, each a jump between source frames f and f + 1 (spec §8.14).
  std::vector<uint32_t> cuts;
  std::string metadata_json;        // UTF-8 JSON object (encoder, settings, sources, units)
};

}  // namespace pdeanim
