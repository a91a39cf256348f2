#include "codec/encode_file.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <thread>

#include "codec/encode_util.h"
#include "runtime/evaluate.h"
#include "codec/grid.h"
#include "codec/parts.h"
#include "codec/triangle_order.h"

namespace pdeanim {

namespace {

// The part-count estimate (encodeFile): every kEstimateFrameStep-th frame, on an
// animation of at least kEstimateMinFrames frames; the candidates within kEstimateMargin
// of the smallest estimate are encoded from every frame (where the estimate's pick
// missed the smallest file on the benchmark scenes, its two best were within 10 %:
// spec/rationale.md, "Part counts").
constexpr uint32_t kEstimateFrameStep = 4;
constexpr uint32_t kEstimateMinFrames = 64;
constexpr double kEstimateMargin = 1.12;
// The grid fallback's result at most this fraction of the plain file at zstd level 3 is
// kept without comparing the two at the final level.
constexpr double kGridSure = 0.95;

// Whether `bytes` read back to exactly `encoded`, so the file evaluates to exactly what
// the encoder measured.
Status checkReadsBack(const std::vector<uint8_t>& bytes, const Encoded& encoded) {
  Encoded decoded;
  PDEANIM_RETURN_IF_ERROR(readEncoded(bytes.data(), bytes.size(), &decoded));
  if (!encodedEqual(decoded, encoded))
    return Status(ErrorCode::Internal, "the written file does not read back to what was encoded; no file written");
  return Status();
}

// The total size of each segment's chunk ('SEGM', 'SEGR', 'SEGQ' or 'SEGG'), in segment order, of
// `e` written at zstd `level`, and the file's size.
Status segmentChunkSizes(const Encoded& e, int level, std::vector<uint64_t>* sizes, uint64_t* file_size) {
  WriteOptions w;
  w.zstd_level = level;
  std::vector<uint8_t> bytes;
  PDEANIM_RETURN_IF_ERROR(writeEncoded(e, w, &bytes));
  std::vector<ChunkInfo> chunks;
  PDEANIM_RETURN_IF_ERROR(listChunks(bytes.data(), bytes.size(), &chunks));
  sizes->clear();
  for (const ChunkInfo& c : chunks)
    if (chunkIsSegment(c.type)) sizes->push_back(c.totalSize());
  if (sizes->size() != e.segments.size()) return Status(ErrorCode::Internal, "segmentChunkSizes: segment count");
  *file_size = bytes.size();
  return Status();
}

// One candidate of the part-count search, compared at zstd level 3 (as the grid fallback
// compares segments): `plain` as encode() made it and, if the grid fallback made it
// smaller, `grid` with some segments stored as quantized positions.
struct Candidate {
  Status status;
  EncodeStats stats;
  Encoded plain, grid;
  bool has_grid = false;
  ErrorStats grid_errors;  // of `grid`, every source frame
  uint64_t size3 = 0;        // bytes at level 3 of grid if has_grid, else of plain
  uint64_t plain_size3 = 0;  // bytes at level 3 of plain
};

// The plain fallback (spec "Grid segments"): from the last segment back, a segment
// becomes a grid segment where that makes the file smaller (compared at zstd level 3)
// and no later segment continues its chains; motion frames go if no segment uses them.
// Each segment is its own chunk, so a file's size changes by exactly the size change
// of the one chunk replaced: the sizes of every segment's chunk as it is and as a grid
// segment with each predictor come from one write each (the file as it is, and every
// segment a grid segment), not one write per trial. The result is verified like any
// encode and kept only if it holds the bound.
// c->size3 and c->plain_size3: of c->plain. `threads`: the writes run on up to this many.
Status applyGridFallback(const Animation& anim, uint32_t threads, Candidate* c) {
  const Encoded& e = c->plain;
  const size_t n = e.segments.size();
  const double bound = c->stats.bound_abs;
  const double step = bound > 0 ? gridStepForBound(bound, detectSourceGrid(anim)) : 0.0;
  bool try_grid = step >= kGridMinStep && step <= kGridMaxStep;
  std::vector<Segment> grid(try_grid ? n : 0);
  for (size_t i = 0; i < n && try_grid; ++i) {
    const Segment& s = e.segments[i];
    // Cannot fail above the float32 floor encode() enforces (coordinates are then at
    // most about 2^21 steps, kGridMaxQ is 2^30); if it does, no segment is replaced.
    try_grid = makeGridSegment(anim, s.frame_begin, s.frame_end, s.t0, s.t1, step, &grid[i]).ok();
  }
  // The writes: the file as it is (task 0) and, per predictor (tasks 1..4), every segment
  // a grid segment, without motion frames (no segment of the probe uses them: only the
  // segment chunks are wanted). Per segment the predictor whose chunk is smallest (what
  // zstd makes of the residuals decides; ties: the lower predictor).
  std::vector<std::vector<uint64_t>> sizes(5);
  std::vector<uint64_t> totals(5, 0);
  std::vector<Status> status(5);
  parallelFor(try_grid ? 5 : 1, threads, [&](uint32_t task) {
    if (task == 0) {
      status[0] = segmentChunkSizes(e, 3, &sizes[0], &totals[0]);
      return;
    }
    Encoded probe = e;
    probe.motion = Motion();
    probe.header.flags &= ~kHeaderFlagMotion;
    for (size_t i = 0; i < n; ++i) {
      probe.segments[i] = grid[i];
      probe.segments[i].grid_predictor = static_cast<uint8_t>(task);
    }
    status[task] = segmentChunkSizes(probe, 3, &sizes[task], &totals[task]);
  });
  PDEANIM_RETURN_IF_ERROR(status[0]);
  const std::vector<uint64_t>& current = sizes[0];
  c->size3 = c->plain_size3 = totals[0];
  if (!try_grid) return Status();
  std::vector<uint64_t> grid_size(n, UINT64_MAX);
  std::vector<uint8_t> grid_predictor(n, 1);
  for (uint8_t predictor = 1; predictor <= 4; ++predictor) {
    if (!status[predictor].ok()) continue;  // e.g. a residual over int32
    for (size_t i = 0; i < n; ++i)
      if (sizes[predictor][i] < grid_size[i]) grid_size[i] = sizes[predictor][i], grid_predictor[i] = predictor;
  }
  Encoded best = e;
  bool changed = false;
  uint64_t size3 = c->size3;
  for (size_t i = n; i-- > 0;) {
    if (i + 1 < n && !best.segments[i + 1].grid && segmentContinues(best.segments[i + 1])) continue;
    if (grid_size[i] >= current[i]) continue;
    best.segments[i] = std::move(grid[i]);
    best.segments[i].grid_predictor = grid_predictor[i];
    size3 = size3 - current[i] + grid_size[i];
    changed = true;
  }
  if (!changed) return Status();
  bool any_curves = false;
  for (const Segment& s : best.segments) any_curves |= !s.grid;
  if (!any_curves && !best.motion.empty()) {
    best.motion = Motion();
    best.header.flags &= ~kHeaderFlagMotion;
    std::vector<uint64_t> sizes;
    if (!segmentChunkSizes(best, 3, &sizes, &size3).ok()) return Status();
  }
  // Verify through the runtime path, then keep it only if it holds the bound.
  Evaluator ev;
  PDEANIM_RETURN_IF_ERROR(ev.init(best));
  ErrorStats err;
  PDEANIM_RETURN_IF_ERROR(measureError(ev, anim, &err));
  if (err.max > bound) return Status();
  best.header.max_error = static_cast<float>(err.max);
  c->grid = std::move(best);
  c->grid_errors = std::move(err);
  c->has_grid = true;
  c->size3 = size3;
  return Status();
}

// A candidate: encode() with `options` as given (its parts), the triangles in `triangles`
// (if not empty), then the grid fallback.
void encodeCandidate(const Animation& anim, const EncodeOptions& options, const std::vector<uint32_t>& triangles,
                     const std::string& metadata_json, Candidate* c) {
  c->status = encode(anim, options, &c->plain, &c->stats);
  if (!c->status.ok()) return;
  if (!triangles.empty()) c->plain.triangles = triangles;
  c->plain.metadata_json = metadata_json;
  if (options.grid_fallback) {
    c->status = applyGridFallback(anim, options.threads, c);
  } else {
    std::vector<uint64_t> sizes;
    c->status = segmentChunkSizes(c->plain, 3, &sizes, &c->size3);
    c->plain_size3 = c->size3;
  }
}

// Every `step`-th frame of `anim` (from frame 0, at fps / step): the input of the
// part-count estimate.
Animation everyNthFrame(const Animation& anim, uint32_t step) {
  Animation out;
  out.vertex_count = anim.vertex_count;
  out.frame_count = (anim.frame_count - 1) / step + 1;
  out.fps = anim.fps / step;
  out.triangles = anim.triangles;
  const size_t per = 3 * static_cast<size_t>(anim.vertex_count);
  out.positions.resize(per * out.frame_count);
  for (uint32_t f = 0; f < out.frame_count; ++f) std::copy_n(anim.frame(f * step), per, out.frame(f));
  return out;
}

// Encodes each of `parts` (candidate part counts) with `options` and returns the index
// of the smallest at level 3 (ties: the first), or parts.size() if none encoded. With
// threads, the candidates run at the same time (each with the threads given: they
// finish at different times); the first, on the calling thread, reports the progress.
size_t smallestCandidate(const Animation& anim, const EncodeOptions& options, const std::vector<int>& parts,
                         const std::vector<uint32_t>& triangles, const std::string& metadata_json,
                         std::vector<Candidate>* candidates) {
  const size_t n = parts.size();
  candidates->assign(n, Candidate());
  std::vector<EncodeOptions> o(n, options);
  for (size_t i = 0; i < n; ++i) {
    o[i].parts = parts[i];
    if (i > 0) o[i].progress = nullptr;
  }
  std::vector<std::thread> others;
  const bool concurrent = options.threads > 1 && n > 1;
  for (size_t i = 1; concurrent && i < n; ++i)
    others.emplace_back([&, i] { encodeCandidate(anim, o[i], triangles, metadata_json, &(*candidates)[i]); });
  for (size_t i = 0; i < n; ++i)
    if (i == 0 || !concurrent) encodeCandidate(anim, o[i], triangles, metadata_json, &(*candidates)[i]);
  for (std::thread& t : others) t.join();
  size_t best = n;
  for (size_t i = 0; i < n; ++i)
    if ((*candidates)[i].status.ok() && (best == n || (*candidates)[i].size3 < (*candidates)[best].size3)) best = i;
  return best;
}

// Whether the candidate's file has only grid segments.
bool everySegmentGrid(const Candidate& c) {
  if (!c.status.ok() || !c.has_grid) return false;
  for (const Segment& s : c.grid.segments)
    if (!s.grid) return false;
  return true;
}

Status writeCandidate(Candidate& c, std::chrono::steady_clock::time_point start, EncodeResult* result);

}  // namespace

Status encodeFile(const Animation& anim, const EncodeOptions& options, const std::string& metadata_json,
                  EncodeResult* result) {
  // Automatic motion frames: the candidate part counts are compared on every
  // kEstimateFrameStep-th frame (each with its own grid fallback, at zstd level 3 like
  // the grid fallback: the candidate smallest without the fallback is not always smallest
  // with it), and only the smallest and those close to it are encoded from every frame
  // and compared again; on an animation too short for that, every candidate is. The
  // triangle order depends on the triangles alone: it is chosen once.
  const auto start = std::chrono::steady_clock::now();
  std::vector<int> parts = options.parts >= 0 ? std::vector<int>{options.parts} : partCandidates(anim);
  std::vector<uint32_t> triangles;
  if (!options.keep_triangle_order) triangles = smallestTriangleOrder(anim.triangles, anim.vertex_count);
  std::vector<Candidate> candidates;
  if (parts.size() > 1 && anim.frame_count >= kEstimateMinFrames) {
    EncodeOptions o = options;
    o.max_segment_frames = std::max<uint32_t>(1, options.max_segment_frames / kEstimateFrameStep);
    o.progress = nullptr;
    const Animation sample = everyNthFrame(anim, kEstimateFrameStep);
    const size_t pick = smallestCandidate(sample, o, parts, triangles, metadata_json, &candidates);
    if (pick < parts.size()) {
      // The estimate's smallest first, then every candidate within kEstimateMargin of it
      // (those of exactly its size, typically every segment a grid segment, add nothing),
      // or within kEstimateMargin of the smallest without the grid fallback: on the
      // sample's faster motion the fallback can pick grid segments that the whole
      // animation's frames do not (spec/rationale.md "Part counts").
      const uint64_t smallest = candidates[pick].size3;
      uint64_t smallest_plain = UINT64_MAX;
      for (const Candidate& c : candidates)
        if (c.status.ok()) smallest_plain = std::min(smallest_plain, c.plain_size3);
      const auto within = [](uint64_t size, uint64_t best) {
        return static_cast<double>(size) <= kEstimateMargin * static_cast<double>(best);
      };
      std::vector<int> close = {parts[pick]};
      for (size_t i = 0; i < parts.size(); ++i)
        if (i != pick && candidates[i].status.ok() &&
            ((candidates[i].size3 > smallest && within(candidates[i].size3, smallest)) ||
             within(candidates[i].plain_size3, smallest_plain)))
          close.push_back(parts[i]);
      // The estimate's smallest from every frame; if every segment of it is then a grid
      // segment, another part count could only change its static part and the
      // segments where curves win, which the estimate did not find: it is kept.
      size_t best = smallestCandidate(anim, options, {close[0]}, triangles, metadata_json, &candidates);
      if (close.size() > 1 && !(best == 0 && everySegmentGrid(candidates[0]))) {
        std::vector<Candidate> more;
        const std::vector<int> rest(close.begin() + 1, close.end());
        const size_t b = smallestCandidate(anim, options, rest, triangles, metadata_json, &more);
        if (b < rest.size() && (best != 0 || more[b].size3 < candidates[0].size3)) {
          candidates = std::move(more);
          best = b;
        }
      }
      if (best >= candidates.size()) return candidates.back().status;
      return writeCandidate(candidates[best], start, result);
    }
  }
  const size_t best = smallestCandidate(anim, options, parts, triangles, metadata_json, &candidates);
  if (best == parts.size()) return candidates.back().status;
  return writeCandidate(candidates[best], start, result);
}

namespace {

// The file of the candidate kept (EncodeResult), written at the final level and read back.
Status writeCandidate(Candidate& c, std::chrono::steady_clock::time_point start, EncodeResult* result) {
  *result = EncodeResult();
  result->stats = c.stats;
  // The grid fallback's result if it is smaller at the final level too; where it is at
  // most kGridSure of the plain file at level 3, without writing that at the final level.
  const Encoded* kept = &c.plain;
  std::vector<uint8_t> grid_bytes;
  bool use_grid = false;
  if (c.has_grid && writeEncoded(c.grid, WriteOptions(), &grid_bytes).ok()) {
    use_grid = static_cast<double>(c.size3) <= kGridSure * static_cast<double>(c.plain_size3);
    if (!use_grid) {
      PDEANIM_RETURN_IF_ERROR(writeEncoded(c.plain, WriteOptions(), &result->bytes));
      use_grid = grid_bytes.size() < result->bytes.size();
    }
  }
  if (use_grid) {
    result->bytes = std::move(grid_bytes);
    result->stats.errors = c.grid_errors;
    result->stats.grid_segments = 0;
    for (const Segment& s : c.grid.segments) result->stats.grid_segments += s.grid ? 1 : 0;
    if (c.grid.motion.empty()) result->stats.parts = 0;
    kept = &c.grid;
  } else if (result->bytes.empty()) {
    PDEANIM_RETURN_IF_ERROR(writeEncoded(c.plain, WriteOptions(), &result->bytes));
  }
  const Status back = checkReadsBack(result->bytes, *kept);
  if (!back.ok()) {
    result->bytes.clear();
    return back;
  }
  result->encode_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return Status();
}

}  // namespace

Status serializeVerified(Encoded* encoded, const std::string& metadata_json, EncodeResult* result) {
  encoded->metadata_json = metadata_json;
  PDEANIM_RETURN_IF_ERROR(writeEncoded(*encoded, WriteOptions(), &result->bytes));
  const Status back = checkReadsBack(result->bytes, *encoded);
  if (!back.ok()) result->bytes.clear();
  return back;
}

}  // namespace pdeanim
