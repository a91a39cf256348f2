// The plan, the range encoder and the join (codec/plan.h).
#include "codec/plan.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "codec/encode_internal.h"
#include "codec/grid.h"
#include "codec/parameterization.h"
#include "codec/parts.h"
#include "runtime/evaluate.h"
#include "runtime/evaluate_internal.h"

namespace pdeanim {

using namespace encoder;

namespace {

// Retries of a segment whose float evaluation misses the bound, each with the internal
// target 0.8 times the last (encode() tightens its whole fit the same way); after them the
// segment is a grid segment.
constexpr int kSegmentAttempts = 2;
// The grid fallback's probe: a grid of this many frames, scaled to the segment, within
// kGridProbeMargin of the curves' chunk before the segment's whole grid is built.
constexpr uint32_t kGridProbeFrames = 16;
constexpr double kGridProbeMargin = 1.25;

// The segments of max_segment_frames source frames each, where encode() places them,
// every one a placeholder.
void placeholderSegments(uint32_t frame_count, double fps, uint32_t segment_frames, uint32_t curve_count,
                         std::vector<Segment>* out) {
  out->clear();
  for (const auto& sp : segmentSpans(frame_count, segment_frames)) {
    Segment s;
    s.frame_begin = sp.first;
    s.frame_end = sp.second;
    s.t0 = sp.first / fps;
    s.t1 = sp.second / fps;
    s.term_offsets.assign(3ull * curve_count + 1, 0);
    out->push_back(std::move(s));
  }
}

// Everything of `e` but its segments and max_error (what a plan fixes), copied.
Encoded staticCopy(const Encoded& e) {
  Encoded s;
  s.header = e.header;
  s.header.max_error = 0.0f;
  s.triangles = e.triangles;
  s.curves = e.curves;
  s.motion = e.motion;
  s.cuts = e.cuts;
  s.metadata_json = e.metadata_json;
  return s;
}

// Whether two Encodeds are of one plan: the same static part and segment times.
bool samePlan(const Encoded& a, const Encoded& b) {
  if (a.segments.size() != b.segments.size()) return false;
  for (size_t g = 0; g < a.segments.size(); ++g) {
    const Segment &x = a.segments[g], &y = b.segments[g];
    if (x.t0 != y.t0 || x.t1 != y.t1 || x.frame_begin != y.frame_begin || x.frame_end != y.frame_end) return false;
  }
  return encodedEqual(staticCopy(a), staticCopy(b));
}

std::string frames(const Segment& s) {
  return "frames " + std::to_string(s.frame_begin) + ".." + std::to_string(s.frame_end);
}

// Curves described on a sample may not follow the shape of frames outside it, and a
// segment where a curve misses the bound becomes a grid segment. So every curve's shape
// error (the best cubic in u, spec §12.4) is measured on every frame, kCheckFrames at a
// time in the parts' local frames; a curve over the shape share of the bound is split in
// halves (chord u, offsets from the first frame), which are measured again, down to 4
// points (a cubic through them is exact).
constexpr uint32_t kCheckFrames = 32;
constexpr int kCheckRounds = 8;

Status checkCurvesOnEveryFrame(FrameSource* source, const Motion& motion, double bound, uint32_t u_bits,
                               uint32_t threads, uint32_t segment_frames, std::vector<Curve>* curves,
                               uint32_t* splits) {
  const uint32_t chunk = std::max<uint32_t>(1, std::min(kCheckFrames, segment_frames + 1));  // never more than a segment
  const uint32_t nv = source->vertexCount(), nf = source->frameCount();
  const double spatial_target = kSpatialFraction * kTargetFraction * bound;
  Animation first;  // the first frame, local: where offsets and chord u are taken
  PDEANIM_RETURN_IF_ERROR(readWindow(source, 0, 1, &first));
  if (!motion.empty()) localFrame(motion, source->fps(), 0, nv, first.frame(0), first.frame(0));
  std::vector<CurveWork> work(curves->size());
  parallelFor(static_cast<uint32_t>(work.size()), threads, [&](uint32_t c) { work[c] = curveWork((*curves)[c], u_bits); });
  std::vector<uint8_t> check(work.size(), 1);  // curves measured this round
  *splits = 0;
  Animation win;
  for (int round = 0; round < kCheckRounds; ++round) {
    std::vector<double> error(work.size(), 0.0);
    for (uint32_t f0 = 0; f0 < nf; f0 += chunk) {
      const uint32_t n = std::min(chunk, nf - f0);
      PDEANIM_RETURN_IF_ERROR(readWindow(source, f0, n, &win));
      if (!motion.empty())
        for (uint32_t j = 0; j < n; ++j) localFrame(motion, source->fps(), f0 + j, nv, win.frame(j), win.frame(j));
      parallelFor(static_cast<uint32_t>(work.size()), threads, [&](uint32_t c) {
        if (check[c] && work[c].chain.size() > 4 && error[c] <= spatial_target)
          error[c] = std::max(error[c], spatialError(win, work[c]));
      });
    }
    std::vector<CurveWork> next;
    std::vector<uint8_t> next_check;
    bool any = false;
    for (size_t c = 0; c < work.size(); ++c) {
      if (!(check[c] && error[c] > spatial_target)) {
        next.push_back(std::move(work[c]));
        next_check.push_back(0);
        continue;
      }
      any = true;
      ++*splits;
      for (Chain& half : splitChain(work[c].chain, 2)) {
        CurveWork cw;
        cw.chain = std::move(half);
        cw.param = ParamKind::Chord;
        quantizeU(chordParam(cw.chain, first.frame(0)), u_bits, &cw.uq);
        buildBasisValues(&cw, u_bits);
        makeOffsets(first, &cw, kTargetFraction * bound);
        next.push_back(std::move(cw));
        next_check.push_back(1);
      }
    }
    work = std::move(next);
    check = std::move(next_check);
    if (!any) break;
  }
  if (*splits == 0) return Status();
  std::sort(work.begin(), work.end(), [](const CurveWork& a, const CurveWork& b) { return a.chain[0] < b.chain[0]; });
  curves->clear();
  for (CurveWork& w : work) curves->push_back(curveOf(std::move(w)));
  return Status();
}

// The plan's sample step (PlanOptions::sample_step; 0: automatic).
uint32_t sampleStep(FrameSource* source, const PlanOptions& o) {
  uint32_t step = o.sample_step;
  if (step == 0) {
    const uint64_t nv = source->vertexCount(), nf = source->frameCount();
    const uint64_t cap = std::max<uint64_t>(o.sample_vertex_frames, std::max<uint64_t>(nv, 1));
    step = static_cast<uint32_t>(std::min<uint64_t>(std::max<uint64_t>(nf, 1), (nv * nf + cap - 1) / cap));
  }
  return std::max<uint32_t>(1, step);
}

}  // namespace

bool segmentIsPlaceholder(const Segment& s) { return !s.grid && s.terms.empty(); }

Status makePlan(FrameSource* source, const EncodeOptions& options, const PlanOptions& plan_options,
                const std::string& metadata_json, Encoded* plan, PlanStats* stats) {
  PlanStats local_stats;
  if (!stats) stats = &local_stats;
  const uint32_t nv = source->vertexCount(), nf = source->frameCount();
  if (nv == 0 || nf == 0) return Status(ErrorCode::BadInput, "the animation has no vertices or no frames");
  if (!options.value_knots)
    return Status(ErrorCode::InvalidArgument, "a plan's ranges use value-only knots: Hermite knots are not supported");
  const uint32_t step = sampleStep(source, plan_options);
  Animation sample;
  PDEANIM_RETURN_IF_ERROR(readSample(source, step, &sample));
  stats->sample_step = step;
  stats->sample_frames = sample.frame_count;
  // The static part: encodeFile's choices on the sample (part count, curves, triangle
  // order), its segments scaled to the sample's frame rate.
  EncodeOptions o = options;
  o.max_segment_frames = std::max<uint32_t>(1, options.max_segment_frames / step);
  o.progress = nullptr;
  EncodeResult sampled;
  PDEANIM_RETURN_IF_ERROR(encodeFile(sample, o, std::string(), &sampled));
  stats->sample = sampled.stats;
  Encoded s;
  PDEANIM_RETURN_IF_ERROR(readEncoded(sampled.bytes.data(), sampled.bytes.size(), &s));
  sampled.bytes.clear();
  sample = Animation();
  const double bound = sampled.stats.bound_abs;
  if (options.progress) options.progress(0.4);

  Encoded p;
  p.header = s.header;
  p.triangles = std::move(s.triangles);
  p.curves = std::move(s.curves);
  p.metadata_json = metadata_json;
  p.header.frame_count = nf;
  p.header.fps = source->fps();
  p.header.t_start = 0.0;
  p.header.t_end = (nf - 1) / source->fps();
  p.header.max_error = 0.0f;
  p.header.flags = kHeaderFlagFrameInterpolation;
  // The motion knots and the clip cuts (spec §8.14, with encode()'s reference length),
  // from one read of every frame.
  CutDetector cuts(nv, sampled.stats.reference_length);
  auto cutFrame = [&](const float* frame) {
    if (options.clip_cuts) cuts.addFrame(frame);
  };
  if (!s.motion.empty()) {
    MotionFitOptions mo;
    mo.parts = s.motion.part_count;
    mo.bound = bound;
    mo.step_fraction = options.motion_step;
    mo.knot_step = options.motion_knot_step;
    mo.knot_tolerance = options.motion_knot_tolerance;
    PDEANIM_RETURN_IF_ERROR(fitMotionFrames(source, s.motion.vertex_part, mo, &p.motion, cutFrame));
    p.header.flags |= kHeaderFlagMotion;
  } else if (options.clip_cuts) {
    std::vector<float> frame(3ull * nv);
    for (uint32_t f = 0; f < nf; ++f) {
      PDEANIM_RETURN_IF_ERROR(source->readFrames(f, 1, frame.data()));
      cutFrame(frame.data());
    }
  }
  if (options.clip_cuts)
    for (const CutInfo& c : cuts.finish()) p.cuts.push_back(c.frame);
  if (step > 1) {
    PDEANIM_RETURN_IF_ERROR(checkCurvesOnEveryFrame(source, p.motion, bound, p.header.u_bits,
                                                    std::max<uint32_t>(1, options.threads), options.max_segment_frames,
                                                    &p.curves,
                                                    &stats->curve_splits));
    p.header.curve_count = static_cast<uint32_t>(p.curves.size());
    p.header.param = headerParam(p.curves);
  }
  if (options.progress) options.progress(0.8);
  placeholderSegments(nf, source->fps(), options.max_segment_frames, static_cast<uint32_t>(p.curves.size()),
                      &p.segments);
  p.header.segment_count = static_cast<uint32_t>(p.segments.size());
  PDEANIM_RETURN_IF_ERROR(validateEncoded(p));
  *plan = std::move(p);
  if (options.progress) options.progress(1.0);
  return Status();
}

namespace {

// Where encodeRange puts each finished segment: in the partial, or (the streaming
// encoder) handed to `sink` so that no segment is held after the next one is verified.
using SegmentSink = std::function<Status(const Segment&)>;

Status encodeRangeTo(FrameSource* source, const Encoded& plan, uint32_t frame_a, uint32_t frame_b,
                     const EncodeOptions& options, const SegmentSink& sink, Encoded* partial, EncodeStats* stats) {
  EncodeStats local_stats;
  if (!stats) stats = &local_stats;
  *stats = EncodeStats();
  const Header& h = plan.header;
  const uint32_t nv = h.vertex_count;
  if (source->vertexCount() != nv || source->frameCount() != h.frame_count || source->fps() != h.fps)
    return Status(ErrorCode::InvalidArgument,
                  "the source (" + std::to_string(source->vertexCount()) + " vertices, " +
                      std::to_string(source->frameCount()) + " frames) is not the plan's (" + std::to_string(nv) +
                      " vertices, " + std::to_string(h.frame_count) + " frames at the same fps)");
  size_t first = plan.segments.size(), last = plan.segments.size();
  for (size_t g = 0; g < plan.segments.size(); ++g) {
    if (plan.segments[g].frame_begin == frame_a && first == plan.segments.size()) first = g;
    if (plan.segments[g].frame_end == frame_b) last = g;
  }
  if (first == plan.segments.size() || last == plan.segments.size() || last < first) {
    std::string starts;
    for (const Segment& s : plan.segments) starts += (starts.empty() ? "" : ", ") + std::to_string(s.frame_begin);
    return Status(ErrorCode::InvalidArgument, "frames " + std::to_string(frame_a) + ":" + std::to_string(frame_b) +
                                                  " are not whole segments of the plan (segments start at frames " +
                                                  starts + "; the last ends at " +
                                                  std::to_string(plan.segments.back().frame_end) + ")");
  }
  for (size_t g = first; g <= last; ++g)
    if (!segmentIsPlaceholder(plan.segments[g]))
      return Status(ErrorCode::InvalidArgument, "segment " + std::to_string(g) + " (" + frames(plan.segments[g]) +
                                                    ") is already encoded: a range needs a plan");
  const double bound = h.error_bound;
  if (!(bound > 0)) return Status(ErrorCode::InvalidArgument, "the plan has no error bound");
  stats->bound_abs = bound;
  stats->parts = plan.motion.part_count;
  // The reference length of relative errors: the first frame's bbox diagonal (the
  // header's bbox), as encode() chooses it when that is not 0.
  double d2 = 0;
  for (int a = 0; a < 3; ++a) d2 += std::pow(static_cast<double>(h.bbox_max[a]) - h.bbox_min[a], 2.0);
  stats->bbox_diagonal = std::sqrt(d2);
  stats->reference_length = stats->bbox_diagonal > 0 ? stats->bbox_diagonal : 1.0;  // display only
  for (const Curve& c : plan.curves) {
    (c.param == ParamKind::Chord ? stats->chord_curves : stats->per_axis_curves)++;
    stats->offset_curves += !c.offsets.empty();
  }
  const uint32_t threads = std::max<uint32_t>(1, options.threads);
  std::vector<CurveWork> work(plan.curves.size());
  parallelFor(static_cast<uint32_t>(work.size()), threads,
              [&](uint32_t c) { work[c] = curveWork(plan.curves[c], h.u_bits); });
  Evaluator ev;
  EvaluatorOptions eo;
  eo.triangles = false;
  PDEANIM_RETURN_IF_ERROR(ev.initStatic(plan, eo));
  Encoded out = plan;
  std::vector<ValueChainState> state(work.size());
  Segment last_segment;  // the segment before g (its chains are what g continues)
  std::vector<float> decoded(3ull * nv), frame(3ull * nv);
  ErrorAccumulator all;
  const size_t curve_count = work.size();
  for (size_t g = first; g <= last; ++g) {
    const uint32_t f0 = plan.segments[g].frame_begin, f1 = plan.segments[g].frame_end, n = f1 - f0 + 1;
    const double t0 = plan.segments[g].t0, t1 = plan.segments[g].t1;
    // The frames this segment decides: the next segment's first frame is its own.
    const uint32_t decided_end = g + 1 == plan.segments.size() ? f1 : f1 - 1;
    // The segment's frames in the parts' local frames: what the curves carry.
    Animation win;
    win.vertex_count = nv;
    win.frame_count = n;
    win.fps = h.fps;
    win.positions.resize(3ull * nv * n);
    PDEANIM_RETURN_IF_ERROR(source->readFrames(f0, n, win.positions.data()));
    if (!plan.motion.empty())
      for (uint32_t j = 0; j < n; ++j) localFrame(plan.motion, h.fps, f0 + j, nv, win.frame(j), win.frame(j));
    // Verifies `seg` (installed as segment g) on the frames it decides, read again: *acc
    // gets the range's errors with this segment's. Every earlier segment is within the
    // bound, so the range's maximum is within it exactly when this segment's is.
    auto verify = [&](const Segment& seg, const Segment* previous, ErrorAccumulator* acc) -> Status {
      PDEANIM_RETURN_IF_ERROR(ev.setSegment(static_cast<uint32_t>(g), seg, previous));
      *acc = all;
      for (uint32_t f = f0; f <= decided_end; ++f) {
        PDEANIM_RETURN_IF_ERROR(source->readFrames(f, 1, frame.data()));
        PDEANIM_RETURN_IF_ERROR(ev.evaluate(f / h.fps, decoded.data()));
        acc->addFrame(frame.data(), decoded.data(), nv);
      }
      return Status();
    };
    const std::vector<ValueChainState> saved = state;
    const Segment* previous = g > first ? &last_segment : nullptr;
    Segment seg;
    ErrorAccumulator seg_errors;
    bool fitted = false;
    double target = bound * kTargetFraction;
    for (int attempt = 0; attempt < kSegmentAttempts && !fitted; ++attempt, target *= 0.8) {
      state = saved;
      std::vector<std::array<std::vector<Term>, 3>> terms(curve_count);
      std::vector<double> errors(curve_count);
      parallelFor(static_cast<uint32_t>(curve_count), threads, [&](uint32_t c) {
        std::vector<double> coef[3];
        frameCoefficients(win, work[c], coef);
        errors[c] = encodeCurveValueSegment(win, f0, coef, f0, f1, target, options.value_fast_refit, &state[c],
                                            &work[c], &terms[c]);
      });
      if (std::any_of(errors.begin(), errors.end(), [](double e) { return e < 0; })) break;
      seg = Segment();
      seg.frame_begin = f0;
      seg.frame_end = f1;
      seg.t0 = t0;
      seg.t1 = t1;
      seg.term_offsets.push_back(0);
      for (size_t c = 0; c < curve_count; ++c)
        for (int a = 0; a < 3; ++a) {
          seg.terms.insert(seg.terms.end(), terms[c][a].begin(), terms[c][a].end());
          seg.term_offsets.push_back(static_cast<uint32_t>(seg.terms.size()));
        }
      PDEANIM_RETURN_IF_ERROR(verify(seg, previous, &seg_errors));
      fitted = seg_errors.finish().max <= bound;
    }
    // The grid segment (spec "Grid segments") where the curves miss the bound or it is
    // smaller at zstd level 3 (as encodeFile's fallback compares), from the source frames.
    bool use_grid = !fitted;
    Segment grid;
    if (options.grid_fallback || !fitted) {
      PDEANIM_RETURN_IF_ERROR(source->readFrames(f0, n, win.positions.data()));
      const double step = gridStepForBound(bound, detectSourceGrid(win));
      const bool steps = step >= kGridMinStep && step <= kGridMaxStep;
      WriteOptions w;
      w.zstd_level = 3;
      // The smallest chunk of the grid segment of frames [0, last] of the window over the
      // four predictors (the predictor kept in *out).
      auto bestGrid = [&](uint32_t last, Segment* out, uint64_t* best) -> Status {
        PDEANIM_RETURN_IF_ERROR(makeGridSegment(win, 0, last, t0, t1, step, out));
        *best = UINT64_MAX;
        uint8_t best_predictor = 1;
        for (uint8_t predictor = 1; predictor <= 4; ++predictor) {
          out->grid_predictor = predictor;
          uint64_t bytes = 0;
          if (segmentChunkBytes(*out, w, &bytes).ok() && bytes < *best) *best = bytes, best_predictor = predictor;
        }
        out->grid_predictor = best_predictor;
        return Status();
      };
      uint64_t plain = UINT64_MAX;
      if (fitted) PDEANIM_RETURN_IF_ERROR(segmentChunkBytes(seg, w, &plain));
      // A grid of the segment's first kGridProbeFrames frames first: the whole grid (as
      // large as the frames) is built only where that, scaled to the segment, comes near
      // the curves' chunk.
      bool worth = steps && (!fitted || n <= kGridProbeFrames);
      if (steps && !worth) {
        Segment probe;
        uint64_t probe_bytes = 0;
        worth = bestGrid(kGridProbeFrames - 1, &probe, &probe_bytes).ok() &&
                static_cast<double>(probe_bytes) * n / kGridProbeFrames < kGridProbeMargin * static_cast<double>(plain);
      }
      Status made = worth ? Status() : Status(ErrorCode::InvalidArgument, "no grid step for the bound");
      uint64_t best = UINT64_MAX;
      if (worth) made = bestGrid(n - 1, &grid, &best);
      if (!made.ok() && !fitted)
        return Status(ErrorCode::BadInput, "segment " + std::to_string(g) + " (" + frames(plan.segments[g]) +
                                               ") cannot meet the bound: " + made.message());
      if (made.ok()) {
        grid.frame_begin = f0;
        grid.frame_end = f1;
        use_grid = best < plain;
      }
    }
    if (use_grid) {
      seg = std::move(grid);
      PDEANIM_RETURN_IF_ERROR(verify(seg, nullptr, &seg_errors));
      if (seg_errors.finish().max > bound)
        return Status(ErrorCode::Internal, "segment " + std::to_string(g) + " (" + frames(plan.segments[g]) +
                                               "): the grid segment misses the bound");
      for (ValueChainState& s : state) s.can_continue = false;  // the next segment starts its chains
      ++stats->grid_segments;
    }
    all = std::move(seg_errors);  // the range's errors with the accepted segment's
    // The segment before this one is no longer needed: nothing continues it.
    if (g > first) ev.core().dropSegment(static_cast<uint32_t>(g - 1));
    if (sink) {
      PDEANIM_RETURN_IF_ERROR(sink(seg));
      last_segment = std::move(seg);
    } else {
      last_segment = seg;
      out.segments[g] = std::move(seg);
    }
    if (options.progress) options.progress(static_cast<double>(g - first + 1) / static_cast<double>(last - first + 1));
  }
  stats->errors = all.finish();
  out.header.max_error = static_cast<float>(stats->errors.max);
  stats->curves = static_cast<uint32_t>(curve_count);
  stats->segments = static_cast<uint32_t>(last - first + 1);
  stats->source_cuts = static_cast<uint32_t>(plan.cuts.size());
  if (!sink) {
    for (size_t g = first; g <= last; ++g) stats->terms += static_cast<uint32_t>(out.segments[g].terms.size());
    PDEANIM_RETURN_IF_ERROR(validateEncoded(out));
  }
  *partial = std::move(out);
  return Status();
}

}  // namespace

Status encodeRange(FrameSource* source, const Encoded& plan, uint32_t frame_a, uint32_t frame_b,
                   const EncodeOptions& options, Encoded* partial, EncodeStats* stats) {
  return encodeRangeTo(source, plan, frame_a, frame_b, options, SegmentSink(), partial, stats);
}

Status joinPartials(const std::vector<Encoded>& partials, Encoded* out) {
  if (partials.empty()) return Status(ErrorCode::InvalidArgument, "join: no partial files");
  const Encoded& base = partials[0];
  for (size_t i = 1; i < partials.size(); ++i)
    if (!samePlan(base, partials[i]))
      return Status(ErrorCode::InvalidArgument, "join: partial " + std::to_string(i + 1) +
                                                    " is not of the same plan as partial 1");
  Encoded joined = base;
  std::vector<size_t> owner(base.segments.size(), partials.size());
  float max_error = 0.0f;
  for (size_t i = 0; i < partials.size(); ++i) {
    bool any = false;
    for (size_t g = 0; g < base.segments.size(); ++g) {
      const Segment& s = partials[i].segments[g];
      if (segmentIsPlaceholder(s)) continue;
      any = true;
      if (owner[g] != partials.size())
        return Status(ErrorCode::InvalidArgument, "join: segment " + std::to_string(g) + " (" + frames(s) +
                                                      ") is in partials " + std::to_string(owner[g] + 1) + " and " +
                                                      std::to_string(i + 1));
      owner[g] = i;
      joined.segments[g] = s;
    }
    if (!any) return Status(ErrorCode::InvalidArgument, "join: partial " + std::to_string(i + 1) + " encodes no segment");
    max_error = std::max(max_error, partials[i].header.max_error);
  }
  for (size_t g = 0; g < base.segments.size(); ++g) {
    if (owner[g] == partials.size())
      return Status(ErrorCode::InvalidArgument, "join: segment " + std::to_string(g) + " (" +
                                                    frames(base.segments[g]) + ") is in no partial");
    // A segment that continues its chains needs the one before from the same range.
    if (segmentContinues(joined.segments[g]) && (g == 0 || owner[g - 1] != owner[g]))
      return Status(ErrorCode::InvalidArgument, "join: segment " + std::to_string(g) +
                                                    " continues a segment of another partial");
  }
  joined.header.max_error = max_error;
  PDEANIM_RETURN_IF_ERROR(validateEncoded(joined));
  *out = std::move(joined);
  return Status();
}

Status encodeStreaming(FrameSource* source, const EncodeOptions& options, const PlanOptions& plan_options,
                       const std::string& metadata_json, EncodeResult* result) {
  const auto start = std::chrono::steady_clock::now();
  EncodeOptions o = options;
  auto progress = options.progress;
  o.progress = progress ? [&](double x) { progress(0.3 * x); } : std::function<void(double)>();
  PlanOptions po = plan_options;
  if (po.stream_sample_segments > 0) {
    const double segment = static_cast<double>(source->vertexCount()) * (std::max<uint32_t>(1, options.max_segment_frames) + 1);
    po.sample_vertex_frames = std::min<uint64_t>(po.sample_vertex_frames,
                                                 static_cast<uint64_t>(po.stream_sample_segments * segment));
  }
  // A sample of every frame is the animation itself: then encodeFile's file is the
  // answer (a plan and one range of it give the same bytes: research/results/plan_ranges_*.tsv).
  if (sampleStep(source, po) == 1) {
    Animation whole;
    PDEANIM_RETURN_IF_ERROR(readSample(source, 1, &whole));
    return encodeFile(whole, options, metadata_json, result);
  }
  Encoded plan;
  PlanStats plan_stats;
  PDEANIM_RETURN_IF_ERROR(makePlan(source, o, po, metadata_json, &plan, &plan_stats));
  o.progress = progress ? [&](double x) { progress(0.3 + 0.7 * x); } : std::function<void(double)>();
  // Each segment is written as soon as it is verified (SegmentedWriter), so the coded
  // segments are held as the file's bytes only.
  SegmentedWriter writer;
  PDEANIM_RETURN_IF_ERROR(writer.begin(plan, WriteOptions()));
  uint32_t terms = 0;
  auto sink = [&](const Segment& s) {
    terms += static_cast<uint32_t>(s.terms.size());
    return writer.addSegment(s);
  };
  Encoded rest;
  EncodeStats stats;
  PDEANIM_RETURN_IF_ERROR(encodeRangeTo(source, plan, 0, plan.header.frame_count - 1, o, sink, &rest, &stats));
  rest = Encoded();
  *result = EncodeResult();
  PDEANIM_RETURN_IF_ERROR(writer.finish(static_cast<float>(stats.errors.max), &result->bytes));
  // The read-back check, a segment at a time: the file's static part is the plan's, and
  // every segment chunk decodes to a segment that encodes to that same chunk.
  RandomAccessReader reader;
  Status back = reader.open(result->bytes.data(), result->bytes.size());
  if (back.ok() && !encodedEqual(staticCopy(reader.staticPart()), staticCopy(plan)))
    back = Status(ErrorCode::Internal, "the written file's static part is not the plan's; no file written");
  for (size_t g = 0; back.ok() && g < reader.segmentCount(); ++g) {
    Segment s;
    back = reader.loadSegment(g, &s);
    uint64_t bytes = 0;
    std::vector<uint8_t> chunk;
    if (back.ok()) back = segmentChunkBytes(s, WriteOptions(), &bytes, &chunk);
    const SeekEntry& at = reader.seekTable()[g];
    if (back.ok() && (bytes != at.size || !std::equal(chunk.begin(), chunk.end(), result->bytes.begin() +
                                                                                       static_cast<std::ptrdiff_t>(at.offset))))
      back = Status(ErrorCode::Internal, "segment " + std::to_string(g) + " does not read back; no file written");
  }
  if (!back.ok()) {
    result->bytes.clear();
    return back;
  }
  stats.reference = plan_stats.sample.reference;
  stats.reference_length = plan_stats.sample.reference_length;
  stats.parts = plan.motion.part_count;
  stats.terms = terms;
  result->stats = stats;
  result->encode_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return Status();
}

}  // namespace pdeanim
