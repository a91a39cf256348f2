// The C API over format/ (reading, streaming) and codec/ (the Evaluator).
#include "tools/capi/pdeanim.h"

#include <cmath>
#include <mutex>
#include <new>
#include <shared_mutex>
#include <string>
#include <vector>

#include "codec/evaluate.h"
#include "format/pdeanim_format.h"

using pdeanim::ErrorCode;
using pdeanim::Status;

// Complete files are held as their bytes and decoded lazily: the static part once (into
// the Evaluator; the index then frees its copy), then each segment when an evaluation
// needs it, keeping at most kCachedSegments resolved (the least recently used is
// dropped). Memory is the file plus the static part's per-vertex data plus one segment,
// however long the animation.
constexpr size_t kCachedSegments = 1;  // the segment being played (a Cont start needs only a stripped copy of its predecessor)

struct pdeanim_decoder {
  bool streaming = false;
  std::vector<uint8_t> bytes;         // complete files: the file itself
  pdeanim::FileIndex index;           // over `bytes`
  mutable std::shared_mutex cache_mutex;  // evaluate: shared; loading a segment: exclusive
  mutable std::vector<uint32_t> cached;   // loaded segments, most recently used last
  pdeanim::Encoded encoded;           // streams: unused; complete files: unused (index holds the static part)
  pdeanim::StreamDecoder stream;      // streams
  pdeanim::Evaluator evaluator;
  pdeanim::EvaluatorOptions options;
  bool ready = false;                 // evaluator's static part built
  size_t segments_added = 0;
  std::string error;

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

// Installs segment i (and decodes i-1 for a continued Hermite chain) if it is not
// loaded, dropping the least recently used one beyond kCachedSegments. The caller holds
// cache_mutex exclusively.
Status ensureSegmentLocked(pdeanim_decoder* d, uint32_t i) {
  for (size_t k = 0; k < d->cached.size(); ++k)
    if (d->cached[k] == i) {
      d->cached.erase(d->cached.begin() + static_cast<long>(k));
      d->cached.push_back(i);
      return Status();
    }
  pdeanim::Segment seg, prev;
  PDEANIM_RETURN_IF_ERROR(d->index.loadSegment(i, &seg));
  bool needs_prev = false;
  for (const pdeanim::Term& t : seg.terms) needs_prev |= t.time == pdeanim::TimeKind::HermiteCont || t.time == pdeanim::TimeKind::ValueCont;
  if (needs_prev) PDEANIM_RETURN_IF_ERROR(d->index.loadSegment(i - 1, &prev));
  PDEANIM_RETURN_IF_ERROR(d->evaluator.setSegment(i, seg, needs_prev ? &prev : nullptr));
  d->cached.push_back(i);
  while (d->cached.size() > kCachedSegments) {
    d->evaluator.dropSegment(d->cached.front());
    d->cached.erase(d->cached.begin());
  }
  return Status();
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
  if (s.ok()) s = d->evaluator.initStatic(d->index.staticPart(), d->options);
  if (s.ok()) d->index.releaseStaticBulk();  // the evaluator holds the static part now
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
    d->evaluator.copyTriangles(indices);  // the index has released its copy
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
    if (d->evaluator.segmentLoaded(i)) {
      const Status s = d->evaluator.evaluate(t, positions, normals);
      return s.ok() ? PDEANIM_OK : evaluateFailed(s);
    }
  }
  // Load it and evaluate before any other thread can evict it. The cache is logically
  // const: it changes what is resident, never a result.
  pdeanim_decoder* m = const_cast<pdeanim_decoder*>(d);
  std::unique_lock<std::shared_mutex> lock(m->cache_mutex);
  Status s = ensureSegmentLocked(m, i);
  if (s.ok()) s = d->evaluator.evaluate(t, positions, normals);
  return s.ok() ? PDEANIM_OK : evaluateFailed(s);
}

size_t pdeanim_memory_bytes(const pdeanim_decoder* d) {
  if (!d) return 0;
  std::shared_lock<std::shared_mutex> lock(d->cache_mutex);
  return d->bytes.size() + d->evaluator.memoryBytes() + d->index.heldBytes();
}

const char* pdeanim_evaluate_error(void) { return t_evaluate_error.c_str(); }

const char* pdeanim_last_error(const pdeanim_decoder* d) { return d ? d->error.c_str() : ""; }

void pdeanim_close(pdeanim_decoder* d) { delete d; }

}  // extern "C"
