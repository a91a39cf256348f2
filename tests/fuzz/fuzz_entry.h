// The body of the reader fuzz target, shared by tests/fuzz/fuzz_reader.cpp (libFuzzer)
// and tests/format/test_format_fuzz_replay.cpp (the corpus replay in the normal test suite,
// like zstd's regression_driver.c).
//
// Beyond "no crash, no UB, no leak" (the sanitizers' job) it checks that an accepted
// file reaches the runtime Evaluator and never decodes to a non-finite position (at
// several t: frame times, between frames, outside the range, with clamp and loop; both
// the whole-file Evaluator and the random-access path of `pdeanim eval`), and that the
// readers agree: readEncoded, listChunks, RandomAccessReader and StreamDecoder (fed in pieces whose sizes
// come from the input) must accept the same files and produce the same Encoded; and an
// accepted file must write back and read back to the same Encoded.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#define XXH_INLINE_ALL  // header-only use: no link dependency for the fuzz target or the tests
#include <xxhash.h>

#include "runtime/evaluate.h"
#include "runtime/evaluate_internal.h"
#include "runtime/decoder.h"
#include "runtime/frame_sampler.h"
#include "format/grid_frame_reader.h"
#include "format/pdeanim_format.h"

namespace pdeanim::fuzz {

// Small limits, so that no input can make the target allocate more than a few tens of
// MiB (snappy's fuzzer caps its output the same way).
inline Limits fuzzLimits() {
  Limits l;
  l.max_vertices = 1u << 16;
  l.max_triangles = 1u << 17;
  l.max_curves = 1u << 16;
  l.max_segments = 1u << 12;
  l.max_terms_per_curve_axis = 256;
  l.max_chunk_size = 1u << 22;
  l.max_total_decoded_bytes = 1u << 24;
  l.max_metadata_bytes = 1u << 16;
  return l;
}

inline bool allFinite(const std::vector<float>& v) {
  for (float x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

// The times probed: both ends, the middle, between the first source frames, a quarter
// into each segment, and outside the range on both sides.
inline std::vector<double> probeTimes(const Encoded& e) {
  const Header& h = e.header;
  const double dur = h.t_end - h.t_start;
  std::vector<double> t = {h.t_start, h.t_end, h.t_start + 0.5 * dur, h.t_start - 1.0 - dur, h.t_end + 0.37 + dur};
  if (h.fps > 0) t.push_back(h.t_start + 0.5 / h.fps);
  for (size_t i = 0; i < e.segments.size() && i < 8; ++i)
    t.push_back(e.segments[i].t0 + 0.25 * (e.segments[i].t1 - e.segments[i].t0));
  return t;
}

// An accepted file through the Evaluator: every successful evaluation is finite; a
// failure may only be Corrupt (values the Evaluator refuses), never NotAvailable for a
// complete file. Returns nullptr or what failed.
inline const char* fuzzEvaluate(const Encoded& e) {
  const std::vector<double> times = probeTimes(e);
  for (TimePolicy policy : {TimePolicy::Clamp, TimePolicy::Loop}) {
    EvaluatorOptions eo;
    eo.policy = policy;
    Evaluator ev;
    const Status init = ev.init(e, eo);
    if (!init.ok()) {
      if (init.code() != ErrorCode::Corrupt) return "the Evaluator refused an accepted file with a non-Corrupt error";
      return nullptr;
    }
    std::vector<float> pos(3 * static_cast<size_t>(ev.vertexCount())), nrm(pos.size());
    for (double t : times) {
      const Status st = ev.evaluate(t, pos.data(), nrm.data());
      if (st.ok()) {
        if (!allFinite(pos)) return "the Evaluator returned a non-finite position";
        if (!allFinite(nrm)) return "the Evaluator returned a non-finite normal";
      } else if (st.code() != ErrorCode::Corrupt) {
        return "evaluating a complete file failed with a non-Corrupt error";
      }
    }
  }
  return nullptr;
}

// Segment i from the index into ev (with segment i-1 when it continues a chain), as
// `pdeanim eval` and the C API install it. False if the index or the Evaluator refuses it.
inline bool setModelSegment(const RandomAccessReader& index, size_t i, Evaluator* ev) {
  Segment seg, prev;
  if (!index.loadSegment(i, &seg).ok()) return false;
  const bool needs_prev = segmentContinues(seg);
  if (needs_prev && (i == 0 || !index.loadSegment(i - 1, &prev).ok())) return false;
  return ev->setSegment(static_cast<uint32_t>(i), seg, needs_prev ? &prev : nullptr).ok();
}

// The random-access path (RandomAccessReader + Evaluator::setSegment), as `pdeanim eval` uses it.
inline const char* fuzzEvaluateIndexed(const RandomAccessReader& index, const std::vector<double>& times) {
  const Encoded& s = index.staticPart();
  Evaluator ev;
  if (!ev.initStatic(s).ok()) return nullptr;
  std::vector<float> pos(3 * static_cast<size_t>(ev.vertexCount()));
  for (double t : times) {
    const size_t i = index.findSegment(ev.policyTime(t));
    if (!setModelSegment(index, i, &ev)) continue;
    const Status st = ev.evaluate(t, pos.data());
    if (st.ok() && !allFinite(pos)) return "random-access evaluation returned a non-finite position";
  }
  return nullptr;
}

// The C API's lazy path (RandomAccessReader + an Evaluator holding one segment, its motion knots,
// grid segments as two decoded frames, triangles decoded when normals are asked for), as
// runtime/pdeanim_capi.cpp drives it, every third time with a window around t (1 to 16
// frames: windowSegment, or a grid segment held forward only up to the window's end):
// every successful evaluation is finite and, where the whole-file Evaluator `full` (if
// given) evaluates t too, bit for bit the same.
inline const char* fuzzEvaluateLazy(const RandomAccessReader& index, const std::vector<double>& times, const Evaluator* full) {
  EvaluatorOptions lazy;
  lazy.triangles = false;
  bool all_grid = index.segmentCount() > 0;
  for (size_t i = 0; i < index.segmentCount() && all_grid; ++i) all_grid = index.segmentIsGrid(i);
  lazy.curves = !all_grid;
  Evaluator ev;
  if (!ev.initStatic(index.staticPart(), lazy).ok()) return nullptr;
  ev.core().releaseMotionKnots();
  std::vector<float> pos(3 * static_cast<size_t>(ev.vertexCount())), nrm(pos.size()), ref(pos.size()), ref_n(pos.size());
  for (size_t k = 0; k < times.size(); ++k) {
    const double t = times[k];
    const size_t i = index.findSegment(ev.policyTime(t));
    if (i >= index.segmentCount()) continue;
    const double fps = index.staticPart().header.fps;
    const bool window = k % 3 == 2 && fps > 0;
    const double w = window ? (1 + k % 16) / fps : 0.0, tp = ev.policyTime(t);
    if (index.segmentIsGrid(i)) {
      GridFrameReader reader;
      if (!index.loadGridSegment(i, &reader, window ? tp + 0.75 * w : std::numeric_limits<double>::infinity()).ok() ||
          !ev.core().setGridSegment(static_cast<uint32_t>(i), std::move(reader), window).ok())
        continue;
    } else {
      if (!setModelSegment(index, i, &ev)) continue;
      double t0 = index.seekTable()[i].t0, t1 = index.seekTable()[i].t1;
      if (window) {
        t0 = std::max(t0, tp - 0.25 * w);
        t1 = std::min(t1, tp + 0.75 * w);
        if (!ev.core().windowSegment(static_cast<uint32_t>(i), t0, t1).ok()) continue;
      }
      uint32_t first = 0, last = 0;
      ev.core().motionKnotsFor(t0, t1, &first, &last);
      Motion knots;
      if (first <= last && (!index.loadMotionKnots(&knots).ok() || !ev.core().setMotionKnots(knots, first, last).ok())) continue;
    }
    const bool normals = k % 2 == 1;
    if (normals && !ev.core().hasTriangles()) {
      std::vector<uint32_t> triangles;
      if (!index.loadTriangles(&triangles).ok() || !ev.core().setTriangles(triangles).ok()) continue;
    }
    if (!ev.core().prepareGrid(t).ok()) continue;
    const Status st = ev.evaluate(t, pos.data(), normals ? nrm.data() : nullptr);
    if (st.ok()) {
      if (!allFinite(pos)) return "the lazy path returned a non-finite position";
      if (normals && !allFinite(nrm)) return "the lazy path returned a non-finite normal";
      if (full && full->evaluate(t, ref.data(), normals ? ref_n.data() : nullptr).ok() &&
          (std::memcmp(pos.data(), ref.data(), pos.size() * sizeof(float)) != 0 ||
           (normals && std::memcmp(nrm.data(), ref_n.data(), nrm.size() * sizeof(float)) != 0)))
        return "the lazy path and the whole-file Evaluator differ";
    }
    ev.core().dropSegment(static_cast<uint32_t>(i));
  }
  return nullptr;
}

// The Decoder under the C API, as an engine with its own workers drives it: after
// prepare(t), vertex ranges (three) are evaluate(t)'s positions bit for bit, and the two
// succeed or fail together; every other time with a window of 1 to 8 frames, every third
// time with the next time prefetched (which the next prepare takes over). Where the
// whole file `whole` evaluates t too (the whole-file Evaluator, with spec §12.13 between
// frames), evaluate(t) is its positions bit for bit.
inline const char* fuzzDecoderRanges(const uint8_t* data, size_t size, const Encoded& whole,
                                     const std::vector<double>& times) {
  Decoder d;
  if (!d.open(data, size).ok()) return nullptr;
  const uint32_t n = d.header()->vertex_count;
  std::vector<float> a(3 * static_cast<size_t>(n)), b(a.size()), ref(a.size());
  Evaluator full;
  FrameSampler reference;
  const bool reference_ok = full.init(whole).ok() && reference.init(&full, whole.header, whole.cuts).ok();
  for (size_t k = 0; k < times.size(); ++k) {
    const double t = times[k];
    d.setWindowFrames(k % 2 ? static_cast<uint32_t>(1 + k % 8) : 0u);
    if (k % 3 == 2) (void)d.prefetch(times[(k + 1) % times.size()]);
    if (!d.prepare(t).ok()) continue;
    Status ranged;
    for (uint32_t r = 0; r < 3 && ranged.ok(); ++r) {
      const uint32_t first = static_cast<uint32_t>(uint64_t{n} * r / 3), end = static_cast<uint32_t>(uint64_t{n} * (r + 1) / 3);
      ranged = d.evaluateRange(t, first, end - first, a.data());
    }
    const Status evaluated = d.evaluate(t, b.data(), nullptr);
    if (ranged.ok() != evaluated.ok()) return "Decoder::evaluateRange and evaluate disagree after prepare";
    if (evaluated.ok() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) != 0)
      return "Decoder::evaluateRange differs from evaluate";
    if (evaluated.ok() && reference_ok && reference.evaluate(t, ref.data()).ok() &&
        std::memcmp(b.data(), ref.data(), b.size() * sizeof(float)) != 0)
      return "the Decoder and the whole-file Evaluator differ";
  }
  return nullptr;
}

// Returns nullptr if every property held, else what failed.
inline const char* fuzzReaderOne(const uint8_t* data, size_t size) {
  const Limits limits = fuzzLimits();

  Encoded whole;
  const Status read = readEncoded(data, size, &whole, limits);

  std::vector<ChunkInfo> chunks;
  const Status listed = listChunks(data, size, &chunks, limits);
  if (read.ok() && !listed.ok()) return "readEncoded accepted a file listChunks rejects";
  // The inflate limit (spec §6): no accepted chunk inflates beyond kMaxInflateRatio.
  if (listed.ok())
    for (const ChunkInfo& c : chunks)
      if ((c.flags & kChunkFlagZstd) != 0 && c.raw_size > uint64_t{kMaxInflateRatio} * c.stored_size)
        return "listChunks accepted a chunk beyond the inflate ratio";
  FileBytes bytes;
  if (measureFile(data, size, &bytes, limits).ok() && bytes.total() != size) return "measureFile does not add up";

  // Stream in pieces of 1..64 bytes chosen by a generator seeded from the input.
  StreamDecoder stream(limits);
  uint32_t rng = static_cast<uint32_t>(size) * 2654435761u + (size > 0 ? data[size / 2] : 0);
  size_t pos = 0;
  size_t last_available = 0;
  while (pos < size) {
    rng = rng * 1103515245u + 12345u;
    size_t piece = 1 + ((rng >> 16) % 64);
    if (piece > size - pos) piece = size - pos;
    if (!stream.feed(data + pos, piece).ok()) break;
    pos += piece;
    if (stream.segmentsAvailable() < last_available) return "stream lost segments";
    last_available = stream.segmentsAvailable();
    size_t index = 0;
    if (stream.segmentForTime(0.5 * (stream.encoded().header.t_start + stream.encoded().header.t_end), &index).ok() &&
        index >= stream.segmentsAvailable())
      return "stream reported a segment that has not arrived";
  }
  const Status streamed = stream.finish();
  if (read.ok() != streamed.ok()) return "stream and whole-buffer reader disagree";
  if (!read.ok() && read.code() != streamed.code()) return "stream and whole-buffer reader give different errors";
  if (read.ok() && !encodedEqual(whole, stream.encoded())) return "stream result differs from readEncoded";

  RandomAccessReader index;
  const Status opened = index.open(data, size, limits);
  if (read.ok() && !opened.ok()) return "readEncoded accepted a file RandomAccessReader rejects";
  if (opened.ok()) {
    Encoded assembled = index.staticPart();
    bool all = true;
    for (size_t i = 0; i < index.segmentCount(); ++i) {
      Segment s;
      if (!index.loadSegment(i, &s).ok()) {
        all = false;
        continue;
      }
      assembled.segments.push_back(std::move(s));
    }
    if (read.ok() && (!all || !encodedEqual(assembled, whole))) return "RandomAccessReader segments differ from readEncoded";
    const Header& h = index.staticPart().header;
    const double probes[] = {h.t_start, h.t_end, 0.5 * (h.t_start + h.t_end), h.t_start - 1.0, h.t_end + 1.0, NAN};
    for (double t : probes)
      if (index.findSegment(t) >= index.segmentCount()) return "RandomAccessReader::findSegment out of range";
    Encoded probe_source = index.staticPart();
    if (read.ok()) probe_source.segments = whole.segments;
    if (const char* failure = fuzzEvaluateIndexed(index, probeTimes(probe_source))) return failure;
    Evaluator full;
    const bool full_ok = read.ok() && full.init(whole).ok();
    if (const char* failure = fuzzEvaluateLazy(index, probeTimes(probe_source), full_ok ? &full : nullptr)) return failure;
  }

  if (read.ok()) {
    if (!validateEncoded(whole, limits).ok()) return "readEncoded returned an invalid Encoded";
    if (const char* failure = fuzzEvaluate(whole)) return failure;
    if (const char* failure = fuzzDecoderRanges(data, size, whole, probeTimes(whole))) return failure;
    std::vector<uint8_t> again;
    WriteOptions o;
    o.zstd_level = 0;  // fast; compression is exercised by the seed corpus
    if (!writeEncoded(whole, o, &again).ok()) return "an accepted file does not write back";
    Encoded reread;
    if (!readEncoded(again.data(), again.size(), &reread, limits).ok() || !encodedEqual(reread, whole))
      return "write-back does not read back equal";
  }
  return nullptr;
}

// A copy of data with every chunk checksum and the footer checksum recomputed, as far as
// the chunk framing can be followed. The fuzzer runs with checksums disabled, so its
// findings usually carry wrong checksums; the replay test runs both the original and
// this repaired copy, so that those findings reach the same code in a normal build.
inline std::vector<uint8_t> withRepairedChecksums(const uint8_t* data, size_t size) {
  std::vector<uint8_t> out(data, data + size);
  auto le32 = [&](size_t at) {
    return static_cast<uint32_t>(out[at]) | (static_cast<uint32_t>(out[at + 1]) << 8) |
           (static_cast<uint32_t>(out[at + 2]) << 16) | (static_cast<uint32_t>(out[at + 3]) << 24);
  };
  auto put32 = [&](size_t at, uint32_t v) {
    for (int i = 0; i < 4; ++i) out[at + i] = static_cast<uint8_t>(v >> (8 * i));
  };
  size_t offset = kFileHeaderSize;
  while (offset + kChunkHeaderSize <= size) {
    const uint32_t type = le32(offset);
    const uint64_t covered = kChunkHeaderSize + uint64_t(le32(offset + 8));
    if (covered + kChunkTrailerSize > size - offset) break;
    put32(offset + covered, XXH32(out.data() + offset, covered, 0));
    offset += covered + kChunkTrailerSize;
    if (type == kChunkSeek) {
      if (offset + kFooterSize <= size) put32(offset + 12, XXH32(out.data() + offset, 12, 0));
      break;
    }
  }
  return out;
}

}  // namespace pdeanim::fuzz
