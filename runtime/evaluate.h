// pdeanim runtime — the Evaluator: positions (and normals) at any time t (spec §12).
//
// Built once from a decoded file's static part (curves, u, space bases): S_b(u_n) is
// precomputed per curve, axis, basis and point. At each t the evaluator finds the
// segment, computes per curve and axis the four factors k_b = sum_a c_ab T_a(tau)
// (double), then per point w = sum_basis sum_b k_b S_b(u_n) (float multiply-adds over
// contiguous arrays, which the compiler vectorises). The encoder verifies its bound
// with this same class: there is one evaluation path.
//
// Memory: a segment is held close to its quantized form. Each chain keeps its values on
// one exponent in the narrowest exact form (a byte over a per-column base, int16, int32,
// or doubles); Value chains keep only their knot values and compute the Catmull-Rom
// slopes at evaluation in the spec's double expressions; the chains of a curve share
// their knots (one piece search per knot group). Motion knots are packed per block of
// knots. Every value is the double (or integer) the spec defines, so the output is bit
// for bit that of resolving everything to doubles first.
//
// This header is what the encoder and the tools use: whole files or segments in time
// order. Holding less (windows of a segment, grid segments two frames at a time, motion
// knots for a window, triangles on demand) is the Decoder's business (runtime/decoder.h)
// through the EvaluatorCore of runtime/evaluate_internal.h.
//
// Thread-safety: a const Evaluator may be used by any number of threads at once
// (evaluate() only reads shared state; its scratch memory is per thread). addSegment() and
// setSegment() must not run concurrently with anything else on the same object.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "format/encoded.h"
#include "format/status.h"

namespace pdeanim {

enum class TimePolicy : uint8_t {
  Clamp = 0,  // t outside [t_start, t_end] evaluates at the nearest end (default)
  Loop = 1,   // t wraps around modulo (t_end - t_start)
};

struct EvaluatorOptions {
  TimePolicy policy = TimePolicy::Clamp;
  uint32_t threads = 1;  // > 1: curves are split over this many threads per evaluate()
  // false: initStatic keeps no triangles (evaluate() with normals is NotAvailable until
  // setTriangles); a runtime that is asked only for positions holds none.
  bool triangles = true;
  // false: initStatic builds no per-point curve data (S_b(u_n), chains, offsets); only
  // grid segments can then be added (for a file whose segments are all grid segments).
  bool curves = true;
  // true: a segment whose knots take at most 256 distinct values (every segment of the
  // reference encoder: its knots lie on source frames) holds them a byte each, into a
  // table of those values; false: as binary32 (3 bytes a knot more). The same positions.
  bool packed_knots = true;
};

class EvaluatorCore;  // runtime/evaluate_internal.h

class Evaluator {
 public:
  Evaluator();
  ~Evaluator();
  Evaluator(Evaluator&&) noexcept;
  Evaluator& operator=(Evaluator&&) noexcept;

  // Static part of a file (RandomAccessReader::staticPart(), StreamDecoder::encoded(), or a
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
  // `previous` must be segment index-1 when the segment has HermiteCont terms, or null
  // when that one is loaded whole.
  Status setSegment(uint32_t index, const Segment& segment, const Segment* previous);

  uint32_t vertexCount() const;
  uint32_t segmentCount() const;
  double timeStart() const;
  double timeEnd() const;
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
  // The area-weighted unit vertex normals of `positions` (as evaluate() computes them);
  // NotAvailable without triangles.
  Status normalsOf(const float* positions, float* normals) const;
  // Evaluates the curves of segment `segment` at local time tau in [0,1], without the
  // motion frames: the local positions (the encoder's check of its curves).
  Status evaluateSegment(uint32_t segment, double tau, float* positions) const;

  // The time policy can change at any time (not concurrently with evaluate()): it only
  // maps t, nothing resolved depends on it.
  void setTimePolicy(TimePolicy policy);
  // The triangles' vertex indices (3 per triangle, as in the file), as held for normals.
  size_t triangleIndexCount() const;
  void copyTriangles(uint32_t* out) const;

  // Bytes held: static per-point data + per-segment resolved terms.
  size_t memoryBytes() const;

  // memoryBytes() by what holds them (the vectors' sizes, not their capacities).
  struct MemoryBreakdown {
    // Static (initStatic): S_b(u_n) blocks, vertex index per point, per-curve table and
    // block starts, triangles (for normals), static offsets, motion frames.
    size_t space_blocks = 0, vertex_index = 0, curve_table = 0, triangles = 0, offsets = 0, motion = 0;
    // Resolved segments: per curve-axis ranges, chains, knot groups (knots shared by the
    // chains of a curve), piece values (quantized), other terms, grid frames (every frame,
    // or the two held of a setGridSegment), and a setGridSegment's decompressed residuals.
    size_t axes = 0, chains = 0, knots = 0, pieces = 0, extras = 0, grid = 0, grid_stream = 0;
    size_t total() const {
      return space_blocks + vertex_index + curve_table + triangles + offsets + motion + axes + chains + knots + pieces +
             extras + grid + grid_stream;
    }
  };
  MemoryBreakdown memoryBreakdown() const;

  // The state and the bookkeeping calls of a decoder with bounded memory
  // (runtime/evaluate_internal.h).
  EvaluatorCore& core() { return *core_; }
  const EvaluatorCore& core() const { return *core_; }

 private:
  std::unique_ptr<EvaluatorCore> core_;  // null only in a moved-from Evaluator
};

}  // namespace pdeanim
