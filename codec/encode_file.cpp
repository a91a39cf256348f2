#include "codec/encode_file.h"

#include <chrono>
#include <cstdint>

#include "runtime/evaluate.h"
#include "codec/grid.h"
#include "codec/parts.h"
#include "codec/triangle_order.h"

namespace pdeanim {

namespace {
Status encodeOnce(const Animation& anim, const EncodeOptions& options, const std::string& metadata_json,
                  EncodeResult* result, Encoded* encoded);

size_t sizeAt(const Encoded& e, int level) {
  WriteOptions w;
  w.zstd_level = level;
  std::vector<uint8_t> bytes;
  return writeEncoded(e, w, &bytes).ok() ? bytes.size() : SIZE_MAX;
}

// The plain fallback (spec "Grid segments"): from the last segment back, a segment
// becomes a grid segment where that makes the file smaller (compared at zstd level 3)
// and no later segment continues its chains; motion frames go if no segment uses them.
// The result is verified like any encode. `e` is what result->bytes hold.
Status applyGridFallback(const Animation& anim, const Encoded& e, EncodeResult* result) {
  const double bound = result->stats.bound_abs;
  if (!(bound > 0)) return Status();
  const double step = gridStepForBound(bound, detectSourceGrid(anim));
  if (!(step >= kGridMinStep && step <= kGridMaxStep)) return Status();
  Encoded best = e;
  size_t best_size = sizeAt(best, 3);
  bool changed = false;
  for (size_t i = e.segments.size(); i-- > 0;) {
    if (i + 1 < best.segments.size() && !best.segments[i + 1].grid && segmentContinues(best.segments[i + 1])) continue;
    const Segment& s = best.segments[i];
    Segment grid;
    if (!makeGridSegment(anim, s.frame_begin, s.frame_end, s.t0, s.t1, step, &grid).ok()) continue;
    // The predictor whose file is smallest (what zstd makes of the residuals decides).
    Encoded trial = best;
    size_t trial_size = SIZE_MAX;
    for (uint8_t predictor = 1; predictor <= 4; ++predictor) {
      Encoded t = best;
      grid.grid_predictor = predictor;
      t.segments[i] = grid;
      const size_t n = sizeAt(t, 3);
      if (n < trial_size) trial_size = n, trial = std::move(t);
    }
    if (trial_size < best_size) best = std::move(trial), best_size = trial_size, changed = true;
  }
  if (!changed) return Status();
  bool any_curves = false;
  for (const Segment& s : best.segments) any_curves |= !s.grid;
  if (!any_curves && !best.motion.empty()) {
    best.motion = Motion();
    best.header.flags &= ~kHeaderFlagMotion;
  }
  // Verify through the runtime path, then keep it only if it holds the bound.
  Evaluator ev;
  PDEANIM_RETURN_IF_ERROR(ev.init(best));
  ErrorStats err;
  PDEANIM_RETURN_IF_ERROR(measureError(ev, anim, &err));
  if (err.max > bound) return Status();
  best.header.max_error = static_cast<float>(err.max);
  std::vector<uint8_t> bytes;
  PDEANIM_RETURN_IF_ERROR(writeEncoded(best, WriteOptions(), &bytes));
  if (bytes.size() >= result->bytes.size()) return Status();
  result->bytes = std::move(bytes);
  result->stats.errors = err;
  result->stats.grid_segments = 0;
  for (const Segment& s : best.segments) result->stats.grid_segments += s.grid ? 1 : 0;
  if (best.motion.empty()) result->stats.parts = 0;
  return Status();
}

}  // namespace

Status encodeFile(const Animation& anim, const EncodeOptions& options, const std::string& metadata_json,
                  EncodeResult* result) {
  if (options.parts >= 0) {
    Encoded encoded;
    PDEANIM_RETURN_IF_ERROR(encodeOnce(anim, options, metadata_json, result, &encoded));
    return options.grid_fallback ? applyGridFallback(anim, encoded, result) : Status();
  }
  // Automatic motion frames: encode with each candidate part count, each with its own grid
  // fallback (the candidate smallest without the fallback is not always smallest with it),
  // and keep the smallest file.
  const auto start = std::chrono::steady_clock::now();
  const std::vector<int> candidates = partCandidates(anim);
  EncodeResult best;
  bool have = false;
  Status last;
  for (size_t i = 0; i < candidates.size(); ++i) {
    EncodeOptions o = options;
    o.parts = candidates[i];
    if (options.progress)
      o.progress = [&, i](double x) { options.progress((i + x) / static_cast<double>(candidates.size())); };
    EncodeResult r;
    Encoded encoded;
    last = encodeOnce(anim, o, metadata_json, &r, &encoded);
    if (!last.ok()) continue;
    if (options.grid_fallback) PDEANIM_RETURN_IF_ERROR(applyGridFallback(anim, encoded, &r));
    if (!have || r.bytes.size() < best.bytes.size()) best = std::move(r), have = true;
  }
  if (!have) return last;
  *result = std::move(best);
  result->encode_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return Status();
}

Status serializeVerified(Encoded* encoded, const std::string& metadata_json, EncodeResult* result) {
  encoded->metadata_json = metadata_json;
  PDEANIM_RETURN_IF_ERROR(writeEncoded(*encoded, WriteOptions(), &result->bytes));
  Encoded decoded;
  PDEANIM_RETURN_IF_ERROR(readEncoded(result->bytes.data(), result->bytes.size(), &decoded));
  if (!encodedEqual(decoded, *encoded)) {
    result->bytes.clear();
    return Status(ErrorCode::Internal, "the written file does not read back to what was encoded; no file written");
  }
  return Status();
}

namespace {
// One encode (which measured its result with the runtime Evaluator on every source
// frame and guaranteed the bound), serialized and read back; *encoded is what the bytes hold.
Status encodeOnce(const Animation& anim, const EncodeOptions& options, const std::string& metadata_json,
                  EncodeResult* result, Encoded* encoded) {
  *result = EncodeResult();
  const auto start = std::chrono::steady_clock::now();
  PDEANIM_RETURN_IF_ERROR(encode(anim, options, encoded, &result->stats));
  if (!options.keep_triangle_order)
    encoded->triangles = smallestTriangleOrder(encoded->triangles, encoded->header.vertex_count);
  PDEANIM_RETURN_IF_ERROR(serializeVerified(encoded, metadata_json, result));
  result->encode_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return Status();
}
}  // namespace

}  // namespace pdeanim
