// The C API: argument checks, exceptions turned into results, error strings; the work is
// pdeanim::Decoder's (runtime/decoder.h).
#include "runtime/pdeanim.h"

#include <cmath>
#include <new>
#include <string>

#include "format/pdeanim_format.h"
#include "runtime/decoder.h"

using pdeanim::ErrorCode;
using pdeanim::Status;

struct pdeanim_decoder {
  pdeanim::Decoder decoder;
  std::string error;  // the last failure on this handle (pdeanim_last_error)

  pdeanim_result fail(const Status& s) {
    error = s.toString();
    return static_cast<pdeanim_result>(s.code());
  }
};

namespace {

// pdeanim_evaluate is read-only on its handle (callable from several threads at once),
// so its message goes to a per-thread string rather than the handle.
thread_local std::string t_evaluate_error;
pdeanim_result evaluateFailed(const Status& s) {
  t_evaluate_error = s.toString();
  return static_cast<pdeanim_result>(s.code());
}

pdeanim_result resultOf(const Status& s) { return static_cast<pdeanim_result>(s.code()); }

pdeanim_result openBytes(const uint8_t* data, size_t size, pdeanim_decoder** out) {
  pdeanim_decoder* d = new (std::nothrow) pdeanim_decoder();
  if (!d) return PDEANIM_LIMIT_EXCEEDED;
  const Status s = d->decoder.open(data, size);
  if (!s.ok()) {
    delete d;
    return resultOf(s);
  }
  *out = d;
  return PDEANIM_OK;
}

const pdeanim::Header* headerOf(const pdeanim_decoder* d) { return d ? d->decoder.header() : nullptr; }

}  // namespace

extern "C" {

uint32_t pdeanim_version(void) { return PDEANIM_VERSION; }
const char* pdeanim_version_string(void) {
#define PDEANIM_STR2(x) #x
#define PDEANIM_STR(x) PDEANIM_STR2(x)
  return PDEANIM_STR(PDEANIM_VERSION_MAJOR) "." PDEANIM_STR(PDEANIM_VERSION_MINOR) "." PDEANIM_STR(PDEANIM_VERSION_PATCH);
#undef PDEANIM_STR
#undef PDEANIM_STR2
}

const char* pdeanim_result_string(int result) {
  if (result < 0 || result > static_cast<int>(ErrorCode::Internal)) return "Unknown";
  return pdeanim::errorCodeName(static_cast<ErrorCode>(result));
}

pdeanim_result pdeanim_open_memory(const void* data, size_t size, pdeanim_decoder** out) {
  if (!out || (!data && size)) return PDEANIM_INVALID_ARGUMENT;
  *out = nullptr;
  try {
    return openBytes(static_cast<const uint8_t*>(data), size, out);
  } catch (const std::bad_alloc&) {
    return PDEANIM_LIMIT_EXCEEDED;
  }
}

pdeanim_result pdeanim_open_file(const char* path, pdeanim_decoder** out) {
  if (!out || !path) return PDEANIM_INVALID_ARGUMENT;
  *out = nullptr;
  try {
    std::vector<uint8_t> bytes;
    const Status s = pdeanim::readFile(path, &bytes);
    if (!s.ok()) return resultOf(s);
    return openBytes(bytes.data(), bytes.size(), out);
  } catch (const std::bad_alloc&) {
    return PDEANIM_LIMIT_EXCEEDED;
  }
}

pdeanim_result pdeanim_stream_create(pdeanim_decoder** out) {
  if (!out) return PDEANIM_INVALID_ARGUMENT;
  *out = new (std::nothrow) pdeanim_decoder();
  if (!*out) return PDEANIM_LIMIT_EXCEEDED;
  (*out)->decoder.startStream();
  return PDEANIM_OK;
}

pdeanim_result pdeanim_stream_feed(pdeanim_decoder* d, const void* data, size_t size) {
  if (!d || !d->decoder.streaming() || (!data && size)) return PDEANIM_INVALID_ARGUMENT;
  try {
    const Status s = d->decoder.feed(static_cast<const uint8_t*>(data), size);
    return s.ok() ? PDEANIM_OK : d->fail(s);
  } catch (const std::bad_alloc&) {
    return PDEANIM_LIMIT_EXCEEDED;
  }
}

int pdeanim_stream_done(const pdeanim_decoder* d) { return d && d->decoder.streamDone() ? 1 : 0; }

uint32_t pdeanim_vertex_count(const pdeanim_decoder* d) { return headerOf(d) ? headerOf(d)->vertex_count : 0; }
uint32_t pdeanim_triangle_count(const pdeanim_decoder* d) { return headerOf(d) ? headerOf(d)->triangle_count : 0; }
uint32_t pdeanim_segment_count(const pdeanim_decoder* d) { return headerOf(d) ? headerOf(d)->segment_count : 0; }
double pdeanim_time_start(const pdeanim_decoder* d) { return headerOf(d) ? headerOf(d)->t_start : 0.0; }
double pdeanim_time_end(const pdeanim_decoder* d) { return headerOf(d) ? headerOf(d)->t_end : 0.0; }
double pdeanim_source_fps(const pdeanim_decoder* d) { return headerOf(d) ? headerOf(d)->fps : 0.0; }
uint32_t pdeanim_source_frames(const pdeanim_decoder* d) { return headerOf(d) ? headerOf(d)->frame_count : 0; }

pdeanim_result pdeanim_triangles(const pdeanim_decoder* d, uint32_t* indices) {
  if (!d || !indices) return PDEANIM_INVALID_ARGUMENT;
  try {
    return resultOf(d->decoder.triangles(indices));
  } catch (const std::bad_alloc&) {
    return PDEANIM_LIMIT_EXCEEDED;
  }
}

pdeanim_result pdeanim_set_time_policy(pdeanim_decoder* d, int policy) {
  if (!d || (policy != 0 && policy != 1)) return PDEANIM_INVALID_ARGUMENT;
  try {
    const Status s = d->decoder.setTimePolicy(policy ? pdeanim::TimePolicy::Loop : pdeanim::TimePolicy::Clamp);
    return s.ok() ? PDEANIM_OK : d->fail(s);
  } catch (const std::bad_alloc&) {
    return PDEANIM_LIMIT_EXCEEDED;
  }
}

pdeanim_result pdeanim_set_window_frames(pdeanim_decoder* d, uint32_t frames) {
  if (!d) return PDEANIM_INVALID_ARGUMENT;
  d->decoder.setWindowFrames(frames);
  return PDEANIM_OK;  // loaded windows stay until an evaluation leaves them
}

int pdeanim_available(const pdeanim_decoder* d, double t) { return d && d->decoder.available(t) ? 1 : 0; }

pdeanim_result pdeanim_evaluate(const pdeanim_decoder* d, double t, float* positions, float* normals) {
  if (!d || !positions) return evaluateFailed(Status(ErrorCode::InvalidArgument, "pdeanim_evaluate: null decoder or positions"));
  if (!std::isfinite(t))
    return evaluateFailed(Status(ErrorCode::BadInput, std::string("pdeanim_evaluate: t is ") +
                                                         (std::isnan(t) ? "NaN" : (t > 0 ? "+Inf" : "-Inf")) +
                                                         "; it must be a finite number of seconds"));
  if (!d->decoder.ready())
    return evaluateFailed(Status(ErrorCode::NotAvailable, "pdeanim_evaluate: the static part has not arrived"));
  try {
    const Status s = d->decoder.evaluate(t, positions, normals);
    return s.ok() ? PDEANIM_OK : evaluateFailed(s);
  } catch (const std::bad_alloc&) {
    return evaluateFailed(Status(ErrorCode::LimitExceeded, "pdeanim_evaluate: out of memory decoding a segment"));
  }
}

pdeanim_result pdeanim_prepare(pdeanim_decoder* d, double t) {
  if (!d) return evaluateFailed(Status(ErrorCode::InvalidArgument, "pdeanim_prepare: null decoder"));
  try {
    const Status s = d->decoder.prepare(t);
    return s.ok() ? PDEANIM_OK : evaluateFailed(s);
  } catch (const std::bad_alloc&) {
    return evaluateFailed(Status(ErrorCode::LimitExceeded, "pdeanim_prepare: out of memory decoding a segment"));
  }
}

pdeanim_result pdeanim_prefetch(pdeanim_decoder* d, double t) {
  if (!d) return evaluateFailed(Status(ErrorCode::InvalidArgument, "pdeanim_prefetch: null decoder"));
  try {
    const Status s = d->decoder.prefetch(t);
    return s.ok() ? PDEANIM_OK : evaluateFailed(s);
  } catch (const std::bad_alloc&) {
    return evaluateFailed(Status(ErrorCode::LimitExceeded, "pdeanim_prefetch: out of memory decoding a segment"));
  }
}

pdeanim_result pdeanim_evaluate_range(const pdeanim_decoder* d, double t, uint32_t first_vertex, uint32_t vertex_count,
                                      float* positions, float* normals) {
  if (!d || !positions)
    return evaluateFailed(Status(ErrorCode::InvalidArgument, "pdeanim_evaluate_range: null decoder or positions"));
  if (normals)
    return evaluateFailed(Status(ErrorCode::InvalidArgument,
                                 "pdeanim_evaluate_range: normals are not offered over a range (pass NULL)"));
  try {
    const Status s = d->decoder.evaluateRange(t, first_vertex, vertex_count, positions);
    return s.ok() ? PDEANIM_OK : evaluateFailed(s);
  } catch (const std::bad_alloc&) {
    return evaluateFailed(Status(ErrorCode::LimitExceeded, "pdeanim_evaluate_range: out of memory"));
  }
}

size_t pdeanim_memory_bytes(const pdeanim_decoder* d) { return d ? d->decoder.memoryBytes() : 0; }

size_t pdeanim_memory_peak_bytes(const pdeanim_decoder* d) { return d ? d->decoder.peakMemoryBytes() : 0; }

const char* pdeanim_evaluate_error(void) { return t_evaluate_error.c_str(); }

const char* pdeanim_last_error(const pdeanim_decoder* d) { return d ? d->error.c_str() : ""; }

void pdeanim_close(pdeanim_decoder* d) { delete d; }

}  // extern "C"
