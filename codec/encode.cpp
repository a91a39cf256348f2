// The encoder's driver (its stages: codec/encode_internal.h): curves, parameterization, time
// knots, fitting and error-budgeted quantization.
//
// Auto mode, per curve and axis, piece [k_{i-1}, k_i] of its Hermite chain (s local):
//   w(u, s) = offset_n + sum_b S_b(u) (A_b h00 + B_b h10 + C_b h01 + D_b h11)
// with S = {1, u, u^2, u^3} (the c0 = 0 space block) and the cubic Hermite time
// functions, i.e. the c0 = 0 solution {1,t} x {1,u,u^2,u^3} extended by {t^2, t^3}.
// (A, B) of a piece are the previous piece's (C, D) (across segments: HermiteCont), so
// each knot stores 8 coefficients per axis and the motion is C1. Each curve places its
// own knots (the longest piece that meets the bound); segments of max_segment_frames
// cut the chains for streaming and seeking. Only the very first piece stores its start,
// and (format 2.2) the first piece after a clip cut (codec/cuts.h), where a curve whose
// chain is shorter that way gets a knot with a jump (HermiteJump).
#include "codec/encode.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <thread>

#include "codec/encode_internal.h"
#include "codec/parts.h"

namespace pdeanim {
namespace {
using namespace encoder;

double allFramesDiagonal(const Animation& anim) {
  Bounds b = frameBounds(anim, 0);
  for (uint32_t f = 1; f < anim.frame_count; ++f) {
    const Bounds g = frameBounds(anim, f);
    for (int a = 0; a < 3; ++a) {
      b.min[a] = std::min(b.min[a], g.min[a]);
      b.max[a] = std::max(b.max[a], g.max[a]);
    }
  }
  return b.diagonal();
}

// ---------------------------------------------------------------------------------
// cut: per frame of anim, a clip cut after it (or empty: none).
Status encodeAuto(const Animation& anim, const EncodeOptions& options, double bound_abs, const Bounds& bounds,
                  const std::vector<uint8_t>& cut, Encoded* out, EncodeStats* stats) {
  const double target = bound_abs * kTargetFraction;
  std::vector<Chain> chains;
  PDEANIM_RETURN_IF_ERROR(prepareCurves(anim, options.curves, options.curve_length, 24, &chains));
  const double extent = std::max(allFramesDiagonal(anim), 1e-30);
  const uint32_t u_bits = chooseUBits(bound_abs, extent);
  const uint32_t threads = std::max<uint32_t>(1, options.threads);
  auto report = [&](double x) {
    if (options.progress) options.progress(x);
  };

  // 1. Curves: per curve the cheapest description whose shape a cubic in u follows on
  //    every frame within a share of the bound: chord u, chord u + static offsets,
  //    per-axis u, per-axis u + offsets. A curve none of them fits is split in two.
  std::vector<uint32_t> all_frames(anim.frame_count);
  for (uint32_t f = 0; f < anim.frame_count; ++f) all_frames[f] = f;
  const double spatial_target = kSpatialFraction * target;
  // The cheapest description of one chain that meets the shape target, if any.
  auto describe = [&](const Chain& chain, CurveWork* result) {
    static const float kGridK[] = {2.0f, 3.0f, 4.5f, 6.5f, 9.0f, 12.0f};
    for (int variant = 0; variant < 6; ++variant) {
      const bool offsets = (variant % 2 == 1);
      const bool pde = (variant == 2 || variant == 3);
      if (pde && !options.pde_space_basis) continue;
      CurveWork cw;
      cw.chain = chain;
      cw.param = variant < 4 ? ParamKind::Chord : ParamKind::PerAxis;
      quantizeU(cw.param == ParamKind::Chord ? chordParam(cw.chain, anim.frame(0)) : paperParam(cw.chain, anim, all_frames),
                u_bits, &cw.uq);
      if (pde) {
        double best_err = std::numeric_limits<double>::infinity();
        for (float k : kGridK) {
          CurveWork trial = cw;
          trial.nb = 2;
          trial.k = k;
          buildBasisValues(&trial, u_bits);
          if (offsets) makeOffsets(anim, &trial, target);
          const double e = spatialError(anim, trial);
          if (e < best_err) {
            best_err = e;
            cw.nb = 2;
            cw.k = k;
          }
        }
      }
      buildBasisValues(&cw, u_bits);
      if (offsets) makeOffsets(anim, &cw, target);
      if (cw.chain.size() <= 4 || spatialError(anim, cw) <= spatial_target) {
        *result = std::move(cw);
        return true;  // <= 4 points: a cubic in u fits every frame exactly
      }
    }
    return false;
  };
  // Each extracted chain whole if it can be described, else split in halves,
  // recursively: halving, not the greedy longest-prefix split, because pieces that
  // barely pass the shape test leave little of the bound for time, so their time
  // pieces get short.
  auto describeOrSplit = [&](const Chain& whole, std::vector<CurveWork>* out_parts) {
    std::vector<Chain> todo = {whole};
    while (!todo.empty()) {
      Chain chain = std::move(todo.back());
      todo.pop_back();
      CurveWork cw;
      if (describe(chain, &cw)) {
        out_parts->push_back(std::move(cw));
        continue;
      }
      std::vector<Chain> halves = splitChain(chain, 2);
      todo.push_back(std::move(halves[1]));
      todo.push_back(std::move(halves[0]));
    }
  };
  std::vector<std::vector<CurveWork>> parts(chains.size());
  parallelFor(static_cast<uint32_t>(chains.size()), threads, [&](uint32_t i) { describeOrSplit(chains[i], &parts[i]); });
  std::vector<CurveWork> work;
  for (auto& p : parts)
    for (CurveWork& cw : p) work.push_back(std::move(cw));
  // Deterministic curve order whatever the split history: by first vertex of the chain.
  std::sort(work.begin(), work.end(), [](const CurveWork& a, const CurveWork& b) { return a.chain[0] < b.chain[0]; });
  report(0.1);

  // 2. Time: fixed segments of max_segment_frames (the unit of streaming and seeking);
  //    inside them every curve places its own knots (longest pieces that meet the target).
  const uint32_t last_frame = anim.frame_count - 1;
  const std::vector<std::pair<uint32_t, uint32_t>> spans = segmentSpans(anim.frame_count, options.max_segment_frames);
  std::vector<double> curve_error(work.size(), 0.0);
  auto encodeChain = [&](CurveWork* cw) {
    // Value chains have no jump knots: clip cuts apply to Hermite chains only.
    return options.value_knots ? encodeCurveValueChain(anim, spans, target, options.value_fast_refit, cw)
                               : encodeCurveChainChoosingCuts(anim, spans, cut, target, cw);
  };
  parallelFor(static_cast<uint32_t>(work.size()), threads,
              [&](uint32_t c) { curve_error[c] = encodeChain(&work[c]); });
  // Every valid mesh encodes: a curve whose time fit cannot meet the target
  // -- typically 2..4 points whose u values nearly coincide (a degenerate or sliver
  // triangle, an edge spanning the mesh), so the cubic in u is ill-conditioned -- is
  // split again and refit, down to single points if need be. A one-point curve has one
  // active space function (S_0 = 1): its fit is the point's own trajectory, which
  // meets any bound above the float32 precision that encode() checks up front.
  refitFailedCurves(&work, &curve_error, [&](const CurveWork& failed, std::vector<CurveWork>* pieces) {
    for (Chain& half : splitChain(failed.chain, 2)) describeOrSplit(half, pieces);
    std::vector<double> errors(pieces->size());
    parallelFor(static_cast<uint32_t>(pieces->size()), threads,
                [&](uint32_t k) { errors[k] = encodeChain(&(*pieces)[k]); });
    return errors;
  });
  std::sort(work.begin(), work.end(), [](const CurveWork& a, const CurveWork& b) { return a.chain[0] < b.chain[0]; });
  const uint32_t curve_count = static_cast<uint32_t>(work.size());
  report(0.95);
  double fit_error = 0.0;
  for (uint32_t c = 0; c < work.size(); ++c) fit_error = std::max(fit_error, work[c].fit_error);
  for (uint32_t c = 0; c < work.size(); ++c)
    if (work[c].fit_error < 0)
      return Status(ErrorCode::Internal, "curve " + std::to_string(c) + " (first vertex " +
                                             std::to_string(work[c].chain[0]) + ", " +
                                             std::to_string(work[c].chain.size()) + " points) cannot meet the bound");

  // 3. The Encoded. (A retry of encodeVerifiedAuto reuses *out: start the segments afresh.)
  out->segments.clear();
  for (size_t g = 0; g < spans.size(); ++g) {
    Segment seg;
    seg.frame_begin = spans[g].first;
    seg.frame_end = spans[g].second;
    seg.t0 = spans[g].first / anim.fps;
    seg.t1 = spans[g].second / anim.fps;
    seg.term_offsets.push_back(0);
    for (uint32_t c = 0; c < curve_count; ++c)
      for (int a = 0; a < 3; ++a) {
        const std::vector<Term>& t = work[c].terms[g][a];
        seg.terms.insert(seg.terms.end(), t.begin(), t.end());
        seg.term_offsets.push_back(static_cast<uint32_t>(seg.terms.size()));
      }
    out->segments.push_back(std::move(seg));
  }
  out->header.u_bits = static_cast<uint8_t>(u_bits);
  out->curves.resize(curve_count);
  for (uint32_t c = 0; c < curve_count; ++c) {
    if (work[c].nb > 1) ++stats->pde_curves;
    Curve& curve = out->curves[c];
    curve = curveOf(std::move(work[c]));
    if (!curve.offsets.empty()) ++stats->offset_curves;
    (curve.param == ParamKind::Chord ? stats->chord_curves : stats->per_axis_curves)++;
  }
  out->header.t_start = 0.0;
  out->header.t_end = last_frame / anim.fps;
  stats->split_curves = static_cast<uint32_t>(work.size() - chains.size());  // including refit splits
  stats->cut_curves = 0;
  for (const CurveWork& cw : work) {
    bool jumps = false;
    for (const auto& seg : cw.terms)
      for (const std::vector<Term>& axis : seg)
        for (const Term& t : axis) jumps = jumps || t.time == TimeKind::HermiteJump;
    stats->cut_curves += jumps;
  }
  stats->fit_max_error = fit_error;
  return finishHeader(anim, bounds, bound_abs, fit_error, out);
}


// Auto mode with the bound verified by the runtime path: motion frames (if any), curves
// on the local residual, then every source frame evaluated exactly as a decoder will.
Status encodeVerifiedAuto(const Animation& anim, const EncodeOptions& options, double bound, const Bounds& bounds,
                          Encoded* out, EncodeStats* stats) {
  Motion motion;
  Animation local_storage;
  const Animation* curves_input = &anim;
  if (options.parts != 0) {
    MotionFitOptions mo;
    mo.parts = options.parts < 0 ? static_cast<uint32_t>(partCandidates(anim)[1]) : static_cast<uint32_t>(options.parts);
    mo.bound = bound;
    mo.step_fraction = options.motion_step;
    mo.knot_step = options.motion_knot_step;
    mo.knot_tolerance = options.motion_knot_tolerance;
    const std::vector<uint32_t> part = partitionVertices(anim, mo);
    PDEANIM_RETURN_IF_ERROR(fitMotion(anim, part, mo, &motion, &local_storage));
    curves_input = &local_storage;
  }
  // Clip cuts. The curves' chains get a jump where their input jumps: the source's cuts
  // (stats->source_cuts) less those the motion frames follow (rigid jumps with knots on
  // both sides of the cut leave a residual without a jump), so they are detected on the
  // curves' input, with the source's reference length (detected on the source, cuts
  // made files larger than none: spec/rationale.md, "Clip cuts").
  std::vector<uint8_t> cut;
  std::vector<uint32_t> source_cuts;  // the file's 'CUTS' (spec §8.14): interpolation between frames stops at them
  stats->cuts.clear();
  stats->source_cuts = 0;
  if (options.clip_cuts) {
    std::vector<CutInfo> found = detectCuts(anim, stats->reference_length);
    stats->source_cuts = static_cast<uint32_t>(found.size());
    for (const CutInfo& c : found) source_cuts.push_back(c.frame);
    if (curves_input != &anim) found = detectCuts(*curves_input, stats->reference_length);
    if (!found.empty()) cut.assign(anim.frame_count, 0);
    for (const CutInfo& c : found) {
      cut[c.frame] = 1;
      stats->cuts.push_back(c.frame);
    }
  }
  double inner = bound;
  for (uint32_t attempt = 1; attempt <= 4; ++attempt) {
    stats->attempts = attempt;
    // Value-only knots: after two misses fall back to Hermite knots, whose fit has a ridge
    // (near-coincident u of sliver curves give large space coefficients that cancel in
    // float32; tightening the target does not cure that).
    EncodeOptions o = options;
    if (attempt > 2) o.value_knots = false;
    PDEANIM_RETURN_IF_ERROR(encodeAuto(*curves_input, o, inner, bounds, cut, out, stats));
    out->motion = motion;
    if (!motion.empty()) out->header.flags |= kHeaderFlagMotion;
    // Between source frames the file is the cubic through its verified frames (spec §12.13).
    out->header.flags |= kHeaderFlagFrameInterpolation;
    out->cuts = source_cuts;
    Evaluator ev;
    PDEANIM_RETURN_IF_ERROR(ev.init(*out));
    PDEANIM_RETURN_IF_ERROR(measureError(ev, anim, &stats->errors));
    if (stats->errors.max <= bound) {
      out->header.max_error = static_cast<float>(stats->errors.max);
      out->header.error_bound = static_cast<float>(bound);
      stats->parts = motion.part_count;
      return Status();
    }
    inner *= 0.8;  // float evaluation missed what the double-precision fit met: tighten
  }
  return Status(ErrorCode::BadInput, "the bound " + std::to_string(bound) +
                                         " cannot be met in float32 evaluation after 4 attempts (is it below the "
                                         "float32 precision of the coordinates?); no file written");
}

// The reference length of a relative bound (spec "Reference length"): a degenerate
// first frame must not change the bound silently, so the choice is recorded in the
// stats and printed by the CLI.
void chooseReferenceLength(const Animation& anim, const Bounds& first, EncodeStats* stats) {
  const double d0 = first.diagonal();
  if (d0 > 0) {
    stats->reference = ReferenceLength::FirstFrame;
    stats->reference_length = d0;
  } else {
    const double all = allFramesDiagonal(anim);
    stats->reference = all > 0 ? ReferenceLength::AllFrames : ReferenceLength::Unit;
    stats->reference_length = all > 0 ? all : 1.0;
  }
}

// A bound below kMinBoundUlps float32 spacings at the largest coordinate cannot be met
// by any float32 decoder: InvalidArgument that says so and what the smallest bound is.
Status checkBoundAboveFloatPrecision(const Animation& anim, double bound, double reference_length) {
  float largest = 0.0f;
  for (float v : anim.positions) largest = std::max(largest, std::fabs(v));
  const double ulp = static_cast<double>(std::nextafter(largest, INFINITY)) - largest;
  const double smallest = kMinBoundUlps * ulp;
  if (bound >= smallest) return Status();
  char text[320];
  std::snprintf(text, sizeof text,
                "the bound %.3g (%.3g of the reference length) cannot be met: positions are float32, and at the "
                "largest coordinate magnitude %.6g their spacing is %.3g; the smallest bound this animation can "
                "be encoded to is %.3g (%.3g relative)",
                bound, bound / reference_length, static_cast<double>(largest), ulp, smallest, smallest / reference_length);
  return Status(ErrorCode::InvalidArgument, text);
}

}  // namespace

Status encode(const Animation& anim, const EncodeOptions& options, Encoded* out, EncodeStats* stats) {
  EncodeStats local;
  if (!stats) stats = &local;
  Bounds bounds;
  PDEANIM_RETURN_IF_ERROR(startEncode(anim, out, stats, &bounds));
  chooseReferenceLength(anim, bounds, stats);
  const double bound = options.max_error_abs > 0 ? options.max_error_abs : options.max_error * stats->reference_length;
  if (!(bound > 0) || !std::isfinite(bound))
    return Status(ErrorCode::InvalidArgument, "the error bound must be a positive finite number");
  PDEANIM_RETURN_IF_ERROR(checkBoundAboveFloatPrecision(anim, bound, stats->reference_length));
  stats->bound_abs = bound;
  PDEANIM_RETURN_IF_ERROR(encodeVerifiedAuto(anim, options, bound, bounds, out, stats));
  countResult(*out, stats);
  return Status();
}

}  // namespace pdeanim
