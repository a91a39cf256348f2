// pdeanim codec — the runtime Evaluator: positions (and normals) at any time t.
//
// Built once from a decoded file's static part (curves, u, space bases): S_b(u_n) is
// precomputed per curve, axis, basis and point. At each t the evaluator finds the
// segment, finds every Hermite chain's piece (one pass, prefetching the pieces), computes
// per curve and axis the four factors k_b = sum_a c_ab T_a(tau) (double), then per point
// w = sum_basis sum_b k_b S_b(u_n) (float multiply-adds over contiguous arrays, which the
// compiler vectorises) and writes each vertex once, through its motion part's transform. The encoder verifies its bound
// with this same class: there is one evaluation path.
//
// Thread-safety: a const Evaluator may be used by any number of threads at once
// (evaluate() only reads shared state; its scratch memory is per thread, kept between
// calls: 4 bytes per Hermite chain of a segment plus 12 per point of the longest curve,
// sized by the largest evaluator the thread has used, not counted in memoryBytes()). addSegment() and
// setSegment() must not run concurrently with anything else on the same object.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "format/encoded.h"
#include "format/status.h"
#include "codec/model.h"

namespace pdeanim {

// 2^(i - 128) for i < 256, by exact doublings and halvings (all normal doubles).
struct Pow2Table {
  double v[256] = {};
  constexpr Pow2Table() {
    double up = 1.0, down = 1.0;
    v[128] = 1.0;
    for (int i = 1; i <= 127; ++i) v[128 + i] = (up *= 2.0);
    for (int i = 1; i <= 128; ++i) v[128 - i] = (down *= 0.5);
  }
};
inline constexpr Pow2Table kPow2Table{};

enum class TimePolicy : uint8_t {
  Clamp = 0,  // t outside [t_start, t_end] evaluates at the nearest end (default)
  Loop = 1,   // t wraps around modulo (t_end - t_start)
};

struct EvaluatorOptions {
  TimePolicy policy = TimePolicy::Clamp;
  uint32_t threads = 1;  // > 1: curves are split over this many threads per evaluate()
};

class Evaluator {
 public:
  // Static part of a file (FileIndex::staticPart(), StreamDecoder::encoded(), or a
  // whole Encoded, whose segments are ignored): header, curves (u, bases), triangles
  // (kept for normals) and motion frames. Validates what it needs (indices, enums) and
  // precomputes S_b(u_n).
  Status initStatic(const Encoded& static_part, const EvaluatorOptions& options = {});
  // Everything at once: initStatic + addSegment for every segment.
  Status init(const Encoded& encoded, const EvaluatorOptions& options = {});

  // Appends the next segment in time order (streaming). HermiteCont terms are resolved
  // against the previously added segment.
  Status addSegment(const Segment& segment);
  // Random access: installs segment `index` (of header.segment_count) out of order;
  // `previous` must be segment index-1 when the segment has HermiteCont terms.
  Status setSegment(uint32_t index, const Segment& segment, const Segment* previous);

  // Random access with bounded memory: frees segment `index` (it evaluates as not
  // available until set again). Not concurrently with evaluate().
  void dropSegment(uint32_t index);
  bool segmentLoaded(uint32_t index) const { return index < segment_count_ && segments_[index].loaded; }

  uint32_t vertexCount() const { return vertex_count_; }
  uint32_t segmentCount() const { return segment_count_; }
  double timeStart() const { return t_start_; }
  double timeEnd() const { return t_end_; }
  // t after the time policy: clamped to [timeStart(), timeEnd()], or wrapped first (Loop).
  double policyTime(double t) const;
  // Index of the segment holding t (after the time policy), or -1 if none is loaded.
  int segmentForTime(double t) const;
  bool available(double t) const { return segmentForTime(t) >= 0; }

  // positions: vertexCount()*3 floats, source vertex order. normals (optional, may be
  // null): vertexCount()*3 floats, area-weighted unit vertex normals of the triangles
  // (zero for vertices on no triangle). NotAvailable if t's segment is not loaded.
  // Never writes a non-finite position: a segment whose coefficients could give one (a
  // file outside the spec's value bounds) is refused as Corrupt when it is added.
  Status evaluate(double t, float* positions, float* normals = nullptr) const;
  // Evaluates the curves of segment `segment` at local time tau in [0,1], without the
  // motion frames: the local positions (the encoder's check of its curves).
  Status evaluateSegment(uint32_t segment, double tau, float* positions) const;

  // Bytes held: static per-point data + per-segment resolved terms.
  size_t memoryBytes() const;
  // memoryBytes() by what holds them (the vectors' sizes, not their capacities).
  struct MemoryBreakdown {
    // Static (initStatic): S_b(u_n) blocks, vertex index per point, per-curve table and
    // block starts, triangles (for normals), static offsets, motion frames.
    size_t space_blocks = 0, vertex_index = 0, curve_table = 0, triangles = 0, offsets = 0, motion = 0;
    // Resolved segments: per curve-axis ranges, Hermite chains (with their start),
    // pieces (knot, step exponent, coefficients), other terms, grid frames.
    size_t axes = 0, chains = 0, pieces = 0, extras = 0, grid = 0;
    size_t total() const {
      return space_blocks + vertex_index + curve_table + triangles + offsets + motion + axes + chains + pieces + extras + grid;
    }
  };
  MemoryBreakdown memoryBreakdown() const;

 private:
  struct Resolved {            // one non-Hermite term with coefficients as doubles
    uint16_t basis;
    TimeKind time;
    double m;
    double c[8];
  };
  struct ChainData {           // one Hermite chain (one basis) of one curve and axis
    uint8_t basis = 0;
    bool wide = false;         // coefficients in SegmentData::q (int32), else in q16 (all fit int16)
    int8_t start_exp = 0;      // the first piece's start: see start()
    uint32_t piece_begin = 0, piece_end = 0;  // into SegmentData::knots / step_exp
    uint32_t q_begin = 0;      // first piece's coefficients: 8 values from 8 * q_begin
    int32_t start_q[8] = {};   // the stored start term's q, or the previous segment's last end's
    double start_ratio = 1.0;  // 1, or the continued slopes' rescaling (spec "Hermite chains")
    // The first piece's start A_j (stored, or continued): q 2^e, slopes q 2^(e+2) times
    // the ratio; exactly the values Term::coef and endCoef give (times 1 is exact).
    double start(int j) const {
      const double scale = pow2(start_exp);
      return j < 4 ? start_q[j] * scale : (start_q[j] * (scale * (1 << kHermiteSlopeStepShift))) * start_ratio;
    }
  };
  struct AxisData {
    uint32_t chain_begin = 0, chain_end = 0;  // into SegmentData::chains
    uint32_t extra_begin = 0, extra_end = 0;  // into SegmentData::extras
  };
  // Per piece only the quantized end coefficients, its knot (the term's float M) and its
  // step exponent are kept (the start of piece k > 0 is piece k-1's end, its slope
  // rescaled): 37 bytes a piece, 21 in a chain whose coefficients all fit in int16.
  struct SegmentData {
    bool loaded = false;
    double t0 = 0, t1 = 0;
    std::vector<AxisData> axes;   // 3*curve_count
    std::vector<ChainData> chains;
    std::vector<float> knots;     // per piece its upper knot (Term::m), contiguous per chain
    std::vector<int32_t> q;       // per piece of a wide chain the end term's 8 quantized coefficients
    std::vector<int16_t> q16;     // the same for the other chains (most: q is mostly small)
    std::vector<int8_t> step_exp; // per piece the end term's step exponent
    std::vector<Resolved> extras;
    // == Term::coef(j) of the end term of piece k of chain c, exactly.
    double endCoef(const ChainData& c, uint32_t k, int j) const {
      const double scale = pow2(step_exp[k]);
      const size_t i = 8 * (static_cast<size_t>(c.q_begin) + (k - c.piece_begin)) + j;
      return (c.wide ? q[i] : q16[i]) * (j >= 4 ? scale * (1 << kHermiteSlopeStepShift) : scale);
    }
    double knotLo(const ChainData& c, uint32_t k) const { return k == c.piece_begin ? 0.0 : knots[k - 1]; }
    // Grid segments (spec "Grid segments"): quantized world positions per source frame.
    bool grid = false;
    uint32_t frame_begin = 0, frames = 0;
    double grid_step = 0;
    std::vector<int32_t> grid_q;
  };
  struct CurveData {
    uint32_t first_point = 0;  // into chain_ (points of all curves, concatenated)
    uint32_t count = 0;
    uint32_t basis_offset[4] = {0, 0, 0, 0};  // first basis block per axis; [3] = end
    uint32_t offset_start = 0;  // into offsets_ (3*count floats), or kNoOffsets
  };
  static constexpr uint32_t kNoOffsets = 0xFFFFFFFFu;
  // 2^e for a step exponent e, exactly (std::ldexp(1.0, e)), from a table.
  static double pow2(int8_t e) { return kPow2Table.v[static_cast<int>(e) + 128]; }

  Status initCurves(const Header& header, const std::vector<Curve>& curves, const std::vector<uint32_t>& triangles,
                    const EvaluatorOptions& options);
  Status setMotion(const Motion& motion);
  Status resolveSegment(const Segment& segment, const SegmentData* previous, SegmentData* out) const;
  // True if every factor kappa of the axis stays within the bound that keeps every
  // position finite, for any tau (checked once per segment, in resolveSegment).
  static bool factorsBounded(const SegmentData& seg, const AxisData& ad);
  int segmentForPolicyTime(double t) const;  // t already through policyTime()
  // Positions of curves [curve_begin, curve_end): the local positions, or with
  // `transforms` (one per motion part) x = M l + o of each vertex's part, fused into the
  // one write per vertex (the same binary32 operations as applyMotion).
  void evaluateCurves(const SegmentData& seg, double tau, uint32_t curve_begin, uint32_t curve_end,
                      const PartTransform* transforms, float* positions) const;
  // evaluateCurves over every curve, split over options_.threads.
  void evaluateAllCurves(const SegmentData& seg, double tau, const PartTransform* transforms,
                         float* positions) const;
  void computeNormals(const float* positions, float* normals) const;
  void evaluateGrid(const SegmentData& seg, double t, float* positions) const;

  EvaluatorOptions options_;
  uint32_t vertex_count_ = 0, curve_count_ = 0, segment_count_ = 0;
  double t_start_ = 0, t_end_ = 0;
  double fps_ = 0;                    // knot rate of the motion frames
  std::vector<uint32_t> chain_;       // vertex index per point, curves concatenated
  std::vector<CurveData> curves_;
  std::vector<uint32_t> block_start_; // per basis block: offset into s_ (4*count floats)
  std::vector<float> s_;              // S_b(u_n): per block, 4 arrays of `count` floats
  std::vector<float> offsets_;        // dequantized static offsets of the curves that have them
  std::vector<uint32_t> triangles_;
  std::vector<SegmentData> segments_;
  Motion motion_;                     // empty: positions are the curves'
  uint32_t added_ = 0;                // segments appended by addSegment
  uint32_t max_curve_points_ = 0;
};

}  // namespace pdeanim
