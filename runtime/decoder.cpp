#include "runtime/decoder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <string>

#include "format/grid_frame_reader.h"
#include "runtime/evaluate_internal.h"

namespace pdeanim {

namespace {

// The segment being played (a Cont start needs only a stripped copy of its predecessor).
constexpr size_t kCachedSegments = 1;
// true: the motion knots are held only for the loaded segment, decoded again from 'MOTN'
// whenever another segment loads; false: all of them stay packed from open, more memory
// for faster loads (spec/rationale.md, "Runtime constants").
constexpr bool kMotionKnotsPerSegment = true;

// Bytes of a decoded Segment's arrays (a transient of loading it).
size_t segmentBytes(const Segment& s) {
  return s.terms.size() * sizeof(Term) + s.term_offsets.size() * sizeof(uint32_t) + s.grid_q.size() * sizeof(int32_t);
}

}  // namespace

Status Decoder::open(const uint8_t* data, size_t size) {
  // The whole file is checked once (checksums, structure, every segment), then only the
  // static part is kept decoded. The copy is what is checked, so the segments decoded
  // from it later need no second validation.
  bytes_.assign(data, data + size);
  {
    Encoded whole;
    const Status s = readEncoded(bytes_.data(), bytes_.size(), &whole);
    if (!s.ok()) {
      std::vector<uint8_t>().swap(bytes_);
      return s;
    }
  }
  PDEANIM_RETURN_IF_ERROR(index_.open(bytes_.data(), bytes_.size()));
  index_.setVerified();
  EvaluatorOptions lazy = options_;
  lazy.triangles = false;  // decoded from the file once normals are asked for
  // A file of grid segments only needs no curve data.
  bool all_grid = index_.segmentCount() > 0;
  for (size_t i = 0; i < index_.segmentCount() && all_grid; ++i) all_grid = index_.segmentIsGrid(i);
  lazy.curves = !all_grid;
  PDEANIM_RETURN_IF_ERROR(evaluator_.initStatic(index_.staticPart(), lazy));
  initSampler(index_.staticPart().header, index_.staticPart().cuts);
  if (kMotionKnotsPerSegment) evaluator_.core().releaseMotionKnots();  // each segment's knots are decoded when it loads
  index_.releaseStaticBulk();  // the evaluator holds the static part now
  peak_bytes_ = heldBytes();
  ready_ = true;
  return Status();
}

Status Decoder::feed(const uint8_t* data, size_t size) {
  PDEANIM_RETURN_IF_ERROR(stream_.feed(data, size));
  return syncStream();
}

// Brings the evaluator up to date with what the stream has delivered.
Status Decoder::syncStream() {
  if (!ready_ && stream_.staticReady()) {
    PDEANIM_RETURN_IF_ERROR(evaluator_.initStatic(stream_.encoded(), options_));
    initSampler(stream_.encoded().header, stream_.encoded().cuts);
    ready_ = true;
  }
  if (ready_) {
    const Encoded& e = stream_.encoded();
    while (segments_added_ < stream_.segmentsAvailable()) {
      PDEANIM_RETURN_IF_ERROR(evaluator_.addSegment(e.segments[segments_added_]));
      ++segments_added_;
    }
  }
  return Status();
}

void Decoder::initSampler(const Header& header, const std::vector<uint32_t>& cuts) {
  sampler_.init(&evaluator_, header, cuts);  // header was validated: frames >= 1, fps > 0
  sampler_.setFrameSource([this](double t, float* positions) { return evaluateClosed(t, positions, nullptr); });
  // Memory first: an evaluation between frames evaluates its frames again rather than
  // holding four poses (48 bytes per vertex); prepare() holds them for evaluateRange.
  sampler_.setHoldFrames(false);
  sampler_bytes_ = 0;
}

const Header* Decoder::header() const {
  if (!ready_) return nullptr;
  return streaming_ ? &stream_.encoded().header : &index_.staticPart().header;
}

Status Decoder::triangles(uint32_t* indices) const {
  if (!ready_) return Status(ErrorCode::NotAvailable, "the static part has not arrived");
  if (!streaming_) {
    std::shared_lock<std::shared_mutex> lock(cache_mutex_);
    if (evaluator_.core().hasTriangles()) {
      evaluator_.copyTriangles(indices);  // the index has released its copy
      return Status();
    }
    std::vector<uint32_t> t;  // not kept: positions-only use holds no triangles
    PDEANIM_RETURN_IF_ERROR(index_.loadTriangles(&t));
    std::copy(t.begin(), t.end(), indices);
    return Status();
  }
  const std::vector<uint32_t>& t = stream_.encoded().triangles;
  std::copy(t.begin(), t.end(), indices);
  return Status();
}

Status Decoder::setTimePolicy(TimePolicy policy) {
  options_.policy = policy;
  if (!ready_) return Status();
  if (!streaming_) {
    std::unique_lock<std::shared_mutex> lock(cache_mutex_);
    evaluator_.setTimePolicy(policy);  // nothing resolved depends on it
    return Status();
  }
  // Rebuilt with the new policy (cheap next to decoding).
  ready_ = false;
  segments_added_ = 0;
  return syncStream();
}

void Decoder::setWindowFrames(uint32_t frames) {
  std::unique_lock<std::shared_mutex> lock(cache_mutex_);
  window_frames_ = frames;
}

bool Decoder::available(double t) const {
  if (!ready_) return false;
  if (!streaming_) return std::isfinite(t);  // complete files: every t (lazily)
  double times[4];
  const int n = sampler_.timesFor(t, times);  // between frames: every frame around t arrived
  for (int i = 0; i < n; ++i)
    if (!evaluator_.available(times[i])) return false;
  return true;
}

// Holds the motion knots of the loaded model segments (grid segments need none), decoded
// again from 'MOTN' when that range changes.
Status Decoder::syncMotionLocked(Prefetched* pre) {
  if (!kMotionKnotsPerSegment) return Status();
  EvaluatorCore& core = evaluator_.core();
  uint32_t first = UINT32_MAX, last = 0;
  for (const CachedSegment& c : cached_) {
    if (index_.segmentIsGrid(c.index)) continue;
    uint32_t a = 0, b = 0;
    core.motionKnotsFor(c.t0, c.t1, &a, &b);
    if (a > b) continue;
    first = std::min(first, a);
    last = std::max(last, b);
  }
  uint32_t held_first = 0, held_last = 0;
  const bool held = core.motionKnotsHeld(&held_first, &held_last);
  if (first > last) {  // no model segment loaded (or no motion frames)
    if (held) core.releaseMotionKnots();
    return Status();
  }
  if (held && held_first <= first && held_last >= last) return Status();  // a prefetch packs a superset
  if (pre && pre->has_knots && pre->knots_first <= first && pre->knots_last >= last) {
    core.installMotionKnots(&pre->rot, &pre->trans);  // packed by prefetch(), a superset
    pre->has_knots = false;
    return Status();
  }
  Motion knots;
  PDEANIM_RETURN_IF_ERROR(index_.loadMotionKnots(&knots));
  notePeak((knots.rot.size() + knots.trans.size()) * sizeof(int32_t));
  return core.setMotionKnots(knots, first, last);
}

// Installs segment i (and decodes i-1 for a continued Hermite chain) if it is not loaded,
// or its window does not hold t (after the time policy), dropping the least recently used
// one beyond kCachedSegments; a grid segment as a frame reader, a curve segment narrowed
// to the window around t.
Status Decoder::ensureSegmentLocked(uint32_t i, double t) {
  EvaluatorCore& core = evaluator_.core();
  for (size_t k = 0; k < cached_.size(); ++k)
    if (cached_[k].index == i) {
      const CachedSegment c = cached_[k];
      cached_.erase(cached_.begin() + static_cast<long>(k));
      if (!core.segmentHolds(i, t)) {  // outside its window: load it again
        core.dropSegment(i);
        break;
      }
      cached_.push_back(c);
      return syncMotionLocked();  // a no-op unless an earlier load failed half way
    }
  const SeekEntry& e = index_.seekTable()[i];
  CachedSegment entry{i, e.t0, e.t1};
  const double w = windowSeconds();
  const bool grid = index_.segmentIsGrid(i);
  // Made ready by prefetch() for this window, holding t.
  const bool taken = prefetched_.seg.index == i && prefetched_.window_frames == window_frames_ && t <= prefetched_.until;
  Prefetched pre;
  if (taken) pre = std::move(prefetched_);
  else {
    size_t transient = 0;
    PDEANIM_RETURN_IF_ERROR(prepareSegment(i, t, true, &pre, &transient));
    notePeak(transient + pre.bytes());
  }
  core.installSegment(&pre.seg);
  if (!grid && w > 0) {
    entry.t0 = std::max(e.t0, t - 0.25 * w);
    entry.t1 = std::min(e.t1, t + 0.75 * w);
    PDEANIM_RETURN_IF_ERROR(core.windowSegment(i, entry.t0, entry.t1));
  }
  cached_.push_back(entry);
  while (cached_.size() > kCachedSegments) {
    // With a worker prefetching, it frees the evicted segment (a large free can take
    // milliseconds) off the evaluating thread.
    if (prefetching_) retired_.push_back(core.takeSegment(cached_.front().index));
    else core.dropSegment(cached_.front().index);
    cached_.erase(cached_.begin());
  }
  return syncMotionLocked(&pre);
}

Status Decoder::prepareSegment(uint32_t i, double t, bool use_loaded, Prefetched* pre, size_t* transient) const {
  const EvaluatorCore& core = evaluator_.core();
  const double w = windowSeconds();
  EvaluatorCore::PreparedSegment* out = &pre->seg;
  pre->window_frames = window_frames_;
  pre->until = std::numeric_limits<double>::infinity();
  if (index_.segmentIsGrid(i)) {
    // With a window: the residuals of the frames up to 3/4 of it ahead of t, and those of
    // the frames decoded freed as playback moves on (a t before them loads it again).
    GridFrameReader reader;
    if (w > 0) pre->until = t + 0.75 * w;
    PDEANIM_RETURN_IF_ERROR(index_.loadGridSegment(i, &reader, pre->until));
    ++chunk_decodes_;
    *transient = reader.loadBytes();  // the decompressed payload next to its packed residuals
    return core.prepareGridSegment(i, std::move(reader), w > 0, out);
  }
  Segment seg, prev;
  PDEANIM_RETURN_IF_ERROR(index_.loadSegment(i, &seg));
  ++chunk_decodes_;
  // Forward playback: a continued segment resolves against i-1, the segment loaded.
  const bool needs_prev = segmentContinues(seg) && !(use_loaded && core.canContinueLoaded(i));
  if (needs_prev) {
    PDEANIM_RETURN_IF_ERROR(index_.loadSegment(i - 1, &prev));
    ++chunk_decodes_;
  }
  PDEANIM_RETURN_IF_ERROR(core.prepareSegment(i, seg, needs_prev ? &prev : nullptr, out));
  *transient = segmentBytes(seg) + segmentBytes(prev);
  return Status();
}

Status Decoder::prefetch(double t) {
  if (!std::isfinite(t)) return Status(ErrorCode::BadInput, "t must be a finite number of seconds");
  if (streaming_) return Status();  // a stream holds every segment as it arrives
  if (!ready_) return Status(ErrorCode::NotAvailable, "the static part has not arrived");
  double times[4];
  const int n = sampler_.timesFor(evaluator_.policyTime(t), times);
  const double tp = evaluator_.policyTime(times[n - 1]);
  const uint32_t i = static_cast<uint32_t>(index_.findSegment(tp));
  std::lock_guard<std::mutex> one(prefetch_mutex_);
  bool done = false, retire = false;
  {
    std::shared_lock<std::shared_mutex> lock(cache_mutex_);
    done = (evaluator_.core().segmentLoaded(i) && evaluator_.core().segmentHolds(i, tp)) || prefetched_.seg.index == i;
    retire = !prefetching_ || !retired_.empty();
  }
  if (retire) {
    std::vector<EvaluatorCore::PreparedSegment> retired;
    {
      std::unique_lock<std::shared_mutex> lock(cache_mutex_);
      prefetching_ = true;
      retired.swap(retired_);
    }
    retired.clear();  // freed here, without the lock
  }
  if (done) return Status();
  // No lock while decoding: the file's bytes and the evaluator's static part do not change,
  // and a continued segment decodes its predecessor rather than read the loaded one, so an
  // evaluation that needs the lock exclusively (a load, a grid frame) never waits for this.
  Prefetched pre;
  size_t transient = 0;
  PDEANIM_RETURN_IF_ERROR(prepareSegment(i, tp, false, &pre, &transient));
  const SeekEntry& e = index_.seekTable()[i];
  uint32_t first = 0, last = 0;
  evaluator_.core().motionKnotsFor(e.t0, e.t1, &first, &last);
  if (kMotionKnotsPerSegment && !index_.segmentIsGrid(i) && first <= last) {
    Motion knots;
    PDEANIM_RETURN_IF_ERROR(index_.loadMotionKnots(&knots));
    transient += (knots.rot.size() + knots.trans.size()) * sizeof(int32_t);
    PDEANIM_RETURN_IF_ERROR(evaluator_.core().packMotionKnots(knots, first, last, &pre.rot, &pre.trans));
    pre.knots_first = first;
    pre.knots_last = last;
    pre.has_knots = true;
  }
  std::unique_lock<std::shared_mutex> lock(cache_mutex_);
  notePeak(transient + pre.bytes());
  prefetched_ = std::move(pre);
  return Status();
}

// The triangles for normals, decoded from 'TOPO' the first time they are needed.
Status Decoder::ensureTrianglesLocked() {
  if (evaluator_.core().hasTriangles()) return Status();
  std::vector<uint32_t> triangles;
  PDEANIM_RETURN_IF_ERROR(index_.loadTriangles(&triangles));
  notePeak(triangles.size() * sizeof(uint32_t));
  return evaluator_.core().setTriangles(triangles);
}

Status Decoder::evaluate(double t, float* positions, float* normals) const {
  if (!positions) return Status(ErrorCode::InvalidArgument, "null positions");
  // A time that is not a number is the caller's mistake, never "not yet streamed in": an
  // engine that waits for NotAvailable to clear would wait forever.
  if (!std::isfinite(t))
    return Status(ErrorCode::BadInput, std::string("t is ") + (std::isnan(t) ? "NaN" : (t > 0 ? "+Inf" : "-Inf")) +
                                           "; it must be a finite number of seconds");
  if (!ready_) return Status(ErrorCode::NotAvailable, "the static part has not arrived");
  if (!sampler_.between(t)) return evaluateClosed(sampler_.closedTime(t), positions, normals);
  if (normals && !streaming_) {
    Decoder* m = const_cast<Decoder*>(this);
    std::unique_lock<std::shared_mutex> lock(m->cache_mutex_);
    PDEANIM_RETURN_IF_ERROR(m->ensureTrianglesLocked());
  }
  std::unique_lock<std::shared_mutex> lock(sampler_mutex_);
  const Status s = sampler_.evaluate(t, positions, normals);
  sampler_bytes_ = sampler_.memoryBytes();
  return s;
}

Status Decoder::evaluateClosed(double t, float* positions, float* normals) const {
  if (streaming_) return evaluator_.evaluate(t, positions, normals);
  const uint32_t i = static_cast<uint32_t>(index_.findSegment(evaluator_.policyTime(t)));
  {
    std::shared_lock<std::shared_mutex> lock(cache_mutex_);
    if (evaluator_.core().segmentLoaded(i) && (!normals || evaluator_.core().hasTriangles())) {
      // NotAvailable here: the grid frames or motion knots around t are not held yet.
      const Status s = evaluator_.evaluate(t, positions, normals);
      if (s.code() != ErrorCode::NotAvailable) return s;
    }
  }
  // Load what t needs and evaluate before any other thread can evict it. The cache is
  // logically const: it changes what is resident, never a result.
  Decoder* m = const_cast<Decoder*>(this);
  std::unique_lock<std::shared_mutex> lock(m->cache_mutex_);
  Status s = m->ensureSegmentLocked(i, evaluator_.policyTime(t));
  if (s.ok() && normals) s = m->ensureTrianglesLocked();
  if (s.ok()) s = m->evaluator_.core().prepareGrid(t);
  if (s.ok()) s = evaluator_.evaluate(t, positions, normals);
  return s;
}

Status Decoder::prepare(double t) {
  if (!std::isfinite(t)) return Status(ErrorCode::BadInput, "t must be a finite number of seconds");
  if (!ready_) return Status(ErrorCode::NotAvailable, "the static part has not arrived");
  if (sampler_.between(t)) {  // the frames around t, each through evaluateClosed
    std::unique_lock<std::shared_mutex> lock(sampler_mutex_);
    const Status s = sampler_.prepare(t);
    sampler_bytes_ = sampler_.memoryBytes();
    return s;
  }
  std::unique_lock<std::shared_mutex> lock(cache_mutex_);
  if (!evaluator_.core().hasCurveSpans()) {
    evaluator_.core().buildCurveSpans();
    notePeak(0);
  }
  const double tc = sampler_.closedTime(t);
  if (streaming_)
    return evaluator_.available(tc) ? Status() : Status(ErrorCode::NotAvailable, "t's segment has not arrived");
  const double tp = evaluator_.policyTime(tc);
  PDEANIM_RETURN_IF_ERROR(ensureSegmentLocked(static_cast<uint32_t>(index_.findSegment(tp)), tp));
  return evaluator_.core().prepareGrid(tc);
}

Status Decoder::evaluateRange(double t, uint32_t first, uint32_t count, float* positions) const {
  if (!positions) return Status(ErrorCode::InvalidArgument, "null positions");
  if (!std::isfinite(t)) return Status(ErrorCode::BadInput, "t must be a finite number of seconds");
  if (!ready_) return Status(ErrorCode::NotAvailable, "the static part has not arrived");
  if (sampler_.between(t)) {
    std::shared_lock<std::shared_mutex> lock(sampler_mutex_);
    return sampler_.evaluateRange(t, first, count, positions);
  }
  std::shared_lock<std::shared_mutex> lock(cache_mutex_);
  return evaluator_.core().evaluateRange(sampler_.closedTime(t), first, count, positions);
}

size_t Decoder::memoryBytes() const {
  std::shared_lock<std::shared_mutex> lock(cache_mutex_);
  return heldBytes();
}

size_t Decoder::peakMemoryBytes() const {
  std::shared_lock<std::shared_mutex> lock(cache_mutex_);
  return std::max(peak_bytes_.load(std::memory_order_relaxed), heldBytes());
}

}  // namespace pdeanim
