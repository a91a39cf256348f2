// pdeanim codec — the encoder: Animation -> Encoded, to a maximum vertex error.
// (The paper's method, with no bound, is codec/paper/paper.h.)
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "codec/curves.h"
#include "runtime/evaluate.h"
#include "codec/animation.h"

namespace pdeanim {

struct EncodeOptions {
  double max_error = 1e-3;      // relative to the first frame's bounding-box diagonal
  double max_error_abs = 0.0;   // > 0: the bound in scene units (overrides max_error)
  uint32_t threads = 1;         // the output does not depend on it
  uint32_t curve_length = 0;    // target points per curve; 0 = 24
  std::vector<Chain> curves;    // explicit curves (must cover every vertex once); empty = extract
  // Before splitting a curve, try a second space basis ExpTrig(K) (the PDE's
  // e^{±Ku}, cos Ku, sin Ku). Off by default: on the PBD scenes it did not pay for
  // its doubled coefficient count (see the encoder issue's notes).
  bool pde_space_basis = false;
  // Format 2.0 motion frames: -1 = automatic part count (partCandidates(anim)[1] in
  // encode(); encodeFile searches the candidates), 0 = none (a 1.0-style
  // model), N = at most N parts moving rigidly, the curves carrying the residual.
  int parts = -1;
  double motion_step = 0.5;     // knot quantization step, as a fraction of the bound (MotionFitOptions)
  uint32_t motion_knot_step = 0;   // source frames per motion knot; 0 = automatic (MotionFitOptions)
  double motion_knot_tolerance = 1.0;  // automatic knot step: allowed deviation, fraction of the bound
  // encodeFile (codec/encode_file.h): replace segments by quantized positions
  // ('SEGG') where that is smaller (never worse than the plain fallback).
  bool grid_fallback = true;
  // Detect clip cuts (codec/cuts.h) and give the Hermite chains a knot with a jump at
  // each (format 2.2 HermiteJump); off: every chain is C1 across the whole animation.
  // (Cuts apply to Hermite chains; with value_knots the value chains do not use them.)
  // The source's cuts are also the file's 'CUTS' (spec §8.14), which the interpolation
  // between frames does not cross (§12.13); off: none.
  bool clip_cuts = true;
  // encodeFile: keep the source order of the triangles (and of their corners) instead of
  // reordering them for a smaller 'TOPO' (codec/triangle_order.h).
  bool keep_triangle_order = false;
  uint32_t max_segment_frames = 120;  // time segment length in source frames (streaming/seek unit)
  // Auto mode time model: value-only (Catmull-Rom) knots (format 2.2 kinds 8-10, 4
  // values a knot) instead of value + slope Hermite knots (8 a knot).
  bool value_knots = true;
  // Value knots: solve each (re)fit's normal equations with a banded Cholesky instead
  // of a dense pivoted LDLT: the same least squares up to rounding, faster
  // (spec/rationale.md, "Encoder constants"). Off: the dense solve.
  bool value_fast_refit = true;
  // Called with the fraction done (0..1), from the calling thread. May be empty.
  std::function<void(double)> progress;
};

// What a relative bound (EncodeOptions::max_error) is relative to (spec "Reference
// length"): the first frame's bbox diagonal; if the first frame is a single point
// (diagonal 0), the diagonal of the bbox of all frames; if every frame is that one
// point, 1 scene unit. (Also set when max_error_abs is given: relative errors use it.)
enum class ReferenceLength : uint8_t { FirstFrame = 0, AllFrames = 1, Unit = 2 };

// The smallest bound an encode accepts, in units of the float32 spacing (ulp) at the
// largest coordinate magnitude of the animation: decoded positions are float32, so a
// bound below a few ulps cannot be met. A smaller request is InvalidArgument saying so.
constexpr double kMinBoundUlps = 8.0;

// Errors of a decoder against the source on every source frame (spec/rationale.md,
// "Error measures").
struct ErrorStats {
  double max = 0.0, mean = 0.0, rms = 0.0;  // Euclidean vertex distances, scene units
  double karni_gotsman = 0.0;               // 100 ||A - A'||_F / ||A - E(A)||_F (0 if static)
  std::vector<double> frame_max, frame_mean;
};

struct EncodeStats {
  double bound_abs = 0.0;        // the bound in scene units (0 in paper mode: none)
  double bbox_diagonal = 0.0;    // of the first frame
  ReferenceLength reference = ReferenceLength::FirstFrame;
  double reference_length = 0.0; // the length max_error and relative errors refer to (> 0)
  uint32_t curves = 0, segments = 0, terms = 0, split_curves = 0;
  uint32_t chord_curves = 0, per_axis_curves = 0, offset_curves = 0, pde_curves = 0;
  double fit_max_error = 0.0;    // the encoder's own double-precision estimate
  uint32_t parts = 0;            // motion-frame parts (0: none)
  uint32_t grid_segments = 0;    // segments stored as quantized positions (the fallback)
  uint32_t source_cuts = 0;      // clip cuts detected in the source (codec/cuts.h)
  std::vector<uint32_t> cuts;    // those the curves' input has (jumps between frames f and f + 1)
  uint32_t cut_curves = 0;       // curves whose chains jump at them (the others are C1 throughout)
  ErrorStats errors;             // of the result, measured with the runtime Evaluator on every source frame
  uint32_t attempts = 0;         // encodes needed to meet the bound in float (paper mode: 1)
};

// Encodes `anim` with options.parts as given (not the search over part counts), without
// the grid fallback and the triangle order: the fit that encodeFile (codec/encode_file.h)
// builds the file from. The result is validated data ready for format::writeEncoded. It is
// evaluated with the runtime Evaluator on every source frame (stats->errors,
// header.max_error). It guarantees the bound: if float evaluation misses it, the
// internal target is tightened and the fit repeated; header.error_bound is the bound
// requested, and a bound that cannot be met is an error, never a file over it.
Status encode(const Animation& anim, const EncodeOptions& options, Encoded* out, EncodeStats* stats);

// The measures of ErrorStats over frames added one at a time (decoded vs source).
class ErrorAccumulator {
 public:
  void addFrame(const float* source, const float* decoded, uint32_t vertex_count);
  ErrorStats finish() const;

 private:
  ErrorStats stats_;
  double sum_ = 0, sum2_ = 0, dev2_ = 0, count_ = 0;
};

// Evaluates `evaluator` at every source frame time f / fps (+ t_offset) and compares.
Status measureError(const Evaluator& evaluator, const Animation& anim, ErrorStats* stats, double t_offset = 0.0);

}  // namespace pdeanim
