// The C API over format/ (reading, streaming) and codec/ (the Evaluator).
#include "runtime/pdeanim.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <new>
#include <shared_mutex>
#include <string>
#include <vector>

#include "runtime/evaluate.h"
#include "runtime/evaluate_internal.h"
#include "format/grid_frame_reader.h"
#include "format/pdeanim_format.h"

using pdeanim::ErrorCode;
using pdeanim::Status;

// Complete files are held as their bytes and decoded lazily: the static part once (into
// the Evaluator; the index then frees its copy), then each segment when an evaluation
// needs it, keeping at most kCachedSegments resolved (the least recently used is
// dropped). Memory is the file plus the static part's per-vertex data plus one segment,
// however long the animation. Three parts are held smaller still, decoded again from the
// file bytes when needed: the motion knots only for the loaded segments' times (from
// 'MOTN' when a segment loads), the triangles only once normals are asked for ('TOPO'),
// and a grid segment ('SEGG') as two decoded frames around t (decoded forward as t
// moves on, from the segment's first frame when it moves back) plus its residuals
// (decompressed when the chunk is compressed). pdeanim_set_window_frames narrows what a
// loaded segment holds to a window of time (Evaluator::windowSegment; a grid segment's
// residuals up to the window's end, freed as they are decoded): an evaluation outside it
// loads the segment again (research/README.md, "Segment windows", has the costs).
constexpr size_t kCachedSegments = 1;  // the segment being played (a Cont start needs only a stripped copy of its predecessor)
// true: the motion knots are held only for the loaded segment, decoded again from 'MOTN'
// whenever another segment loads; false: all of them stay packed from open, more memory
// for faster loads (spec/rationale.md, "Runtime constants").
constexpr bool kMotionKnotsPerSegment = true;

// A loaded segment and the times it holds: all of it, or (a curve segment narrowed by
// Evaluator::windowSegment) its window.
struct CachedSegment {
  uint32_t index = 0;
  double t0 = 0, t1 = 0;
};

struct pdeanim_decoder {
  bool streaming = false;
  std::vector<uint8_t> bytes;         // complete files: the file itself
  pdeanim::RandomAccessReader index;           // over `bytes`
  mutable std::shared_mutex cache_mutex;  // evaluate: shared; loading a segment: exclusive
  mutable std::vector<CachedSegment> cached;  // loaded segments, most recently used last
  uint32_t window_frames = PDEANIM_DEFAULT_WINDOW_FRAMES;  // pdeanim_set_window_frames
  pdeanim::Encoded encoded;           // streams: unused; complete files: unused (index holds the static part)
  pdeanim::StreamDecoder stream;      // streams
  pdeanim::Evaluator evaluator;
  pdeanim::EvaluatorOptions options;
  bool ready = false;                 // evaluator's static part built
  size_t segments_added = 0;
  std::string error;
  mutable size_t peak_bytes = 0;      // most held + transient at once in a lazy decode (cache_mutex)

  size_t heldBytes() const { return bytes.size() + evaluator.memoryBytes() + index.heldBytes(); }
  // Records held + `transient` (the buffers of a decode in progress) as a peak.
  void notePeak(size_t transient) const { peak_bytes = std::max(peak_bytes, heldBytes() + transient); }

  int fail(const Status& s) {
    error = s.toString();
    return static_cast<int>(s.code());
  }
  const pdeanim::Header* header() const {
    if (!ready) return nullptr;
    return streaming ? &stream.encoded().header : &index.staticPart().header;
  }
};

namespace {

// pdeanim_evaluate is read-only on its handle (callable from several threads at once),
// so its message goes to a per-thread string rather than the handle.
thread_local std::string t_evaluate_error;
int evaluateFailed(const Status& s) {
  t_evaluate_error = s.toString();
  return static_cast<int>(s.code());
}

// Bytes of a decoded Segment's arrays (a transient of loading it).
size_t segmentBytes(const pdeanim::Segment& s) {
  return s.terms.size() * sizeof(pdeanim::Term) + s.term_offsets.size() * sizeof(uint32_t) +
         s.grid_q.size() * sizeof(int32_t);
}

// Holds the motion knots of the loaded model segments (grid segments need none), decoded
// again from 'MOTN' when that range changes. The caller holds cache_mutex exclusively.
Status syncMotionLocked(pdeanim_decoder* d) {
  if (!kMotionKnotsPerSegment) return Status();
  uint32_t first = UINT32_MAX, last = 0;
  for (const CachedSegment& c : d->cached) {
    if (d->index.segmentIsGrid(c.index)) continue;
    uint32_t a = 0, b = 0;
    d->evaluator.core().motionKnotsFor(c.t0, c.t1, &a, &b);
    if (a > b) continue;
    first = std::min(first, a);
    last = std::max(last, b);
  }
  uint32_t held_first = 0, held_last = 0;
  const bool held = d->evaluator.core().motionKnotsHeld(&held_first, &held_last);
  if (first > last) {  // no model segment loaded (or no motion frames)
    if (held) d->evaluator.core().releaseMotionKnots();
    return Status();
  }
  if (held && held_first == first && held_last == last) return Status();
  pdeanim::Motion knots;
  PDEANIM_RETURN_IF_ERROR(d->index.loadMotionKnots(&knots));
  d->notePeak((knots.rot.size() + knots.trans.size()) * sizeof(int32_t));
  return d->evaluator.core().setMotionKnots(knots, first, last);
}

// Installs segment i (and decodes i-1 for a continued Hermite chain) if it is not
// loaded, or its window does not hold t (after the time policy), dropping the least
// recently used one beyond kCachedSegments; a grid segment as a frame reader, a curve
// segment narrowed to the window around t. The caller holds cache_mutex exclusively.
Status ensureSegmentLocked(pdeanim_decoder* d, uint32_t i, double t) {
  for (size_t k = 0; k < d->cached.size(); ++k)
    if (d->cached[k].index == i) {
      const CachedSegment c = d->cached[k];
      d->cached.erase(d->cached.begin() + static_cast<long>(k));
      if (!d->evaluator.core().segmentHolds(i, t)) {  // outside its window: load it again
        d->evaluator.core().dropSegment(i);
        break;
      }
      d->cached.push_back(c);
      return syncMotionLocked(d);  // a no-op unless an earlier load failed half way
    }
  const pdeanim::SeekEntry& e = d->index.seekTable()[i];
  CachedSegment entry{i, e.t0, e.t1};
  const double fps = d->index.staticPart().header.fps;
  const bool window = d->window_frames > 0 && fps > 0;
  const double w = window ? d->window_frames / fps : 0.0;
  if (d->index.segmentIsGrid(i)) {
    // With a window: the residuals of the frames up to 3/4 of it ahead of t, and those of
    // the frames decoded freed as playback moves on (a t before them loads it again).
    pdeanim::GridFrameReader reader;
    PDEANIM_RETURN_IF_ERROR(
        d->index.loadGridSegment(i, &reader, window ? t + 0.75 * w : std::numeric_limits<double>::infinity()));
    d->notePeak(reader.loadBytes());  // the decompressed payload next to its packed residuals
    PDEANIM_RETURN_IF_ERROR(d->evaluator.core().setGridSegment(i, std::move(reader), window));
  } else {
    pdeanim::Segment seg, prev;
    PDEANIM_RETURN_IF_ERROR(d->index.loadSegment(i, &seg));
    const bool needs_prev = pdeanim::segmentContinues(seg);
    if (needs_prev) PDEANIM_RETURN_IF_ERROR(d->index.loadSegment(i - 1, &prev));
    PDEANIM_RETURN_IF_ERROR(d->evaluator.setSegment(i, seg, needs_prev ? &prev : nullptr));
    d->notePeak(segmentBytes(seg) + segmentBytes(prev));
    if (window) {
      entry.t0 = std::max(e.t0, t - 0.25 * w);
      entry.t1 = std::min(e.t1, t + 0.75 * w);
      PDEANIM_RETURN_IF_ERROR(d->evaluator.core().windowSegment(i, entry.t0, entry.t1));
    }
  }
  d->cached.push_back(entry);
  while (d->cached.size() > kCachedSegments) {
    d->evaluator.core().dropSegment(d->cached.front().index);
    d->cached.erase(d->cached.begin());
  }
  return syncMotionLocked(d);
}

// The triangles for normals, decoded from 'TOPO' the first time they are needed.
Status ensureTrianglesLocked(pdeanim_decoder* d) {
  if (d->evaluator.core().hasTriangles()) return Status();
  std::vector<uint32_t> triangles;
  PDEANIM_RETURN_IF_ERROR(d->index.loadTriangles(&triangles));
  d->notePeak(triangles.size() * sizeof(uint32_t));
  return d->evaluator.core().setTriangles(triangles);
}

int openBytes(const uint8_t* data, size_t size, pdeanim_decoder** out) {
  pdeanim_decoder* d = new (std::nothrow) pdeanim_decoder();
  if (!d) return PDEANIM_LIMIT_EXCEEDED;
  // The whole file is checked once (checksums, structure, every segment), then only
  // the static part is kept decoded.
  Status s;
  {
    pdeanim::Encoded whole;
    s = pdeanim::readEncoded(data, size, &whole);
  }
  if (s.ok()) {
    d->bytes.assign(data, data + size);
    s = d->index.open(d->bytes.data(), d->bytes.size());
  }
  pdeanim::EvaluatorOptions lazy = d->options;
  lazy.triangles = false;  // decoded from the file once normals are asked for
  if (s.ok()) {  // a file of grid segments only needs no curve data
    bool all_grid = d->index.segmentCount() > 0;
    for (size_t i = 0; i < d->index.segmentCount() && all_grid; ++i) all_grid = d->index.segmentIsGrid(i);
    lazy.curves = !all_grid;
  }
  if (s.ok()) s = d->evaluator.initStatic(d->index.staticPart(), lazy);
  if (s.ok()) {
    if (kMotionKnotsPerSegment) d->evaluator.core().releaseMotionKnots();  // each segment's knots are decoded when it loads
    d->index.releaseStaticBulk();       // the evaluator holds the static part now
    d->peak_bytes = d->heldBytes();
  }
  if (!s.ok()) {
    const int code = static_cast<int>(s.code());
    delete d;
    return code;
  }
  d->ready = true;
  *out = d;
  return PDEANIM_OK;
}

// Brings the evaluator up to date with what the stream has delivered.
Status syncStream(pdeanim_decoder* d) {
  if (!d->ready && d->stream.staticReady()) {
    const pdeanim::Encoded& e = d->stream.encoded();
    PDEANIM_RETURN_IF_ERROR(d->evaluator.initStatic(e, d->options));
    d->ready = true;
  }
  if (d->ready) {
    const pdeanim::Encoded& e = d->stream.encoded();
    while (d->segments_added < d->stream.segmentsAvailable()) {
      PDEANIM_RETURN_IF_ERROR(d->evaluator.addSegment(e.segments[d->segments_added]));
      ++d->segments_added;
    }
  }
  return Status();
}

}  // namespace

extern "C" {

const char* pdeanim_result_string(int result) {
  if (result < 0 || result > static_cast<int>(ErrorCode::Internal)) return "Unknown";
  return pdeanim::errorCodeName(static_cast<ErrorCode>(result));
}

int pdeanim_open_memory(const void* data, size_t size, pdeanim_decoder** out) {
  if (!out || (!data && size)) return PDEANIM_INVALID_ARGUMENT;
  *out = nullptr;
  try {
    return openBytes(static_cast<const uint8_t*>(data), size, out);
  } catch (const std::bad_alloc&) {
    return PDEANIM_LIMIT_EXCEEDED;
  }
}

int pdeanim_open_file(const char* path, pdeanim_decoder** out) {
  if (!out || !path) return PDEANIM_INVALID_ARGUMENT;
  *out = nullptr;
  try {
    std::vector<uint8_t> bytes;
    const Status s = pdeanim::readFile(path, &bytes);
    if (!s.ok()) return static_cast<int>(s.code());
    return openBytes(bytes.data(), bytes.size(), out);
  } catch (const std::bad_alloc&) {
    return PDEANIM_LIMIT_EXCEEDED;
  }
}

int pdeanim_stream_create(pdeanim_decoder** out) {
  if (!out) return PDEANIM_INVALID_ARGUMENT;
  *out = new (std::nothrow) pdeanim_decoder();
  if (!*out) return PDEANIM_LIMIT_EXCEEDED;
  (*out)->streaming = true;
  return PDEANIM_OK;
}

int pdeanim_stream_feed(pdeanim_decoder* d, const void* data, size_t size) {
  if (!d || !d->streaming || (!data && size)) return PDEANIM_INVALID_ARGUMENT;
  try {
    Status s = d->stream.feed(static_cast<const uint8_t*>(data), size);
    if (s.ok()) s = syncStream(d);
    return s.ok() ? PDEANIM_OK : d->fail(s);
  } catch (const std::bad_alloc&) {
    return PDEANIM_LIMIT_EXCEEDED;
  }
}

int pdeanim_stream_done(const pdeanim_decoder* d) { return d && d->streaming && d->stream.done() ? 1 : 0; }

uint32_t pdeanim_vertex_count(const pdeanim_decoder* d) { return d && d->header() ? d->header()->vertex_count : 0; }
uint32_t pdeanim_triangle_count(const pdeanim_decoder* d) { return d && d->header() ? d->header()->triangle_count : 0; }
uint32_t pdeanim_segment_count(const pdeanim_decoder* d) { return d && d->header() ? d->header()->segment_count : 0; }
double pdeanim_time_start(const pdeanim_decoder* d) { return d && d->header() ? d->header()->t_start : 0.0; }
double pdeanim_time_end(const pdeanim_decoder* d) { return d && d->header() ? d->header()->t_end : 0.0; }
double pdeanim_source_fps(const pdeanim_decoder* d) { return d && d->header() ? d->header()->fps : 0.0; }
uint32_t pdeanim_source_frames(const pdeanim_decoder* d) { return d && d->header() ? d->header()->frame_count : 0; }

int pdeanim_triangles(const pdeanim_decoder* d, uint32_t* indices) {
  if (!d || !indices) return PDEANIM_INVALID_ARGUMENT;
  if (!d->ready) return PDEANIM_NOT_AVAILABLE;
  if (!d->streaming) {
    std::shared_lock<std::shared_mutex> lock(d->cache_mutex);
    if (d->evaluator.core().hasTriangles()) {
      d->evaluator.copyTriangles(indices);  // the index has released its copy
      return PDEANIM_OK;
    }
    try {
      std::vector<uint32_t> t;  // not kept: positions-only use holds no triangles
      const Status s = d->index.loadTriangles(&t);
      if (!s.ok()) return static_cast<int>(s.code());
      std::copy(t.begin(), t.end(), indices);
    } catch (const std::bad_alloc&) {
      return PDEANIM_LIMIT_EXCEEDED;
    }
    return PDEANIM_OK;
  }
  const std::vector<uint32_t>& t = d->stream.encoded().triangles;
  for (size_t i = 0; i < t.size(); ++i) indices[i] = t[i];
  return PDEANIM_OK;
}

int pdeanim_set_time_policy(pdeanim_decoder* d, int policy) {
  if (!d || (policy != 0 && policy != 1)) return PDEANIM_INVALID_ARGUMENT;
  d->options.policy = policy ? pdeanim::TimePolicy::Loop : pdeanim::TimePolicy::Clamp;
  if (!d->ready) return PDEANIM_OK;
  // Rebuild with the new policy (cheap next to decoding; not concurrent with evaluate).
  Status s;
  if (!d->streaming) {
    std::unique_lock<std::shared_mutex> lock(d->cache_mutex);
    d->evaluator.setTimePolicy(d->options.policy);  // nothing resolved depends on it
  } else {
    d->ready = false;
    d->segments_added = 0;
    s = syncStream(d);
  }
  return s.ok() ? PDEANIM_OK : d->fail(s);
}

int pdeanim_set_window_frames(pdeanim_decoder* d, uint32_t frames) {
  if (!d) return PDEANIM_INVALID_ARGUMENT;
  std::unique_lock<std::shared_mutex> lock(d->cache_mutex);
  d->window_frames = frames;
  return PDEANIM_OK;  // loaded windows stay until an evaluation leaves them
}

int pdeanim_available(const pdeanim_decoder* d, double t) {
  if (!d || !d->ready) return 0;
  if (!d->streaming) return std::isfinite(t) ? 1 : 0;  // complete files: every t (lazily)
  return d->evaluator.available(t) ? 1 : 0;
}

int pdeanim_evaluate(const pdeanim_decoder* d, double t, float* positions, float* normals) {
  if (!d || !positions) return evaluateFailed(Status(ErrorCode::InvalidArgument, "pdeanim_evaluate: null decoder or positions"));
  // A time that is not a number is the caller's mistake, never "not yet streamed in":
  // an engine that waits for NOT_AVAILABLE to clear would wait forever.
  if (!std::isfinite(t))
    return evaluateFailed(Status(ErrorCode::BadInput, std::string("pdeanim_evaluate: t is ") +
                                                         (std::isnan(t) ? "NaN" : (t > 0 ? "+Inf" : "-Inf")) +
                                                         "; it must be a finite number of seconds"));
  if (!d->ready) return evaluateFailed(Status(ErrorCode::NotAvailable, "pdeanim_evaluate: the static part has not arrived"));
  if (d->streaming) {
    const Status s = d->evaluator.evaluate(t, positions, normals);
    return s.ok() ? PDEANIM_OK : evaluateFailed(s);
  }
  const uint32_t i = static_cast<uint32_t>(d->index.findSegment(d->evaluator.policyTime(t)));
  {
    std::shared_lock<std::shared_mutex> lock(d->cache_mutex);
    if (d->evaluator.core().segmentLoaded(i) && (!normals || d->evaluator.core().hasTriangles())) {
      // NotAvailable here: the grid frames or motion knots around t are not held yet.
      const Status s = d->evaluator.evaluate(t, positions, normals);
      if (s.code() != ErrorCode::NotAvailable) return s.ok() ? PDEANIM_OK : evaluateFailed(s);
    }
  }
  // Load what t needs and evaluate before any other thread can evict it. The cache is
  // logically const: it changes what is resident, never a result.
  pdeanim_decoder* m = const_cast<pdeanim_decoder*>(d);
  std::unique_lock<std::shared_mutex> lock(m->cache_mutex);
  try {
    Status s = ensureSegmentLocked(m, i, d->evaluator.policyTime(t));
    if (s.ok() && normals) s = ensureTrianglesLocked(m);
    if (s.ok()) s = m->evaluator.core().prepareGrid(t);
    if (s.ok()) s = d->evaluator.evaluate(t, positions, normals);
    return s.ok() ? PDEANIM_OK : evaluateFailed(s);
  } catch (const std::bad_alloc&) {
    return evaluateFailed(Status(ErrorCode::LimitExceeded, "pdeanim_evaluate: out of memory decoding a segment"));
  }
}

size_t pdeanim_memory_bytes(const pdeanim_decoder* d) {
  if (!d) return 0;
  std::shared_lock<std::shared_mutex> lock(d->cache_mutex);
  return d->heldBytes();
}

size_t pdeanim_memory_peak_bytes(const pdeanim_decoder* d) {
  if (!d) return 0;
  std::shared_lock<std::shared_mutex> lock(d->cache_mutex);
  return std::max(d->peak_bytes, d->heldBytes());
}

const char* pdeanim_evaluate_error(void) { return t_evaluate_error.c_str(); }

const char* pdeanim_last_error(const pdeanim_decoder* d) { return d ? d->error.c_str() : ""; }

void pdeanim_close(pdeanim_decoder* d) { delete d; }

}  // extern "C"
