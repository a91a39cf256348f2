// pdeanim runtime — the Decoder: a .pdeanim file played with bounded memory (spec §6, §12).
//
// Two modes. A complete file (open) is held as its bytes and decoded lazily: the whole file
// is verified once, then only its static part stays decoded (in the Evaluator), and each
// segment is decoded when an evaluation needs it, keeping at most one resolved (the least
// recently used is dropped). Three parts are held smaller still, decoded again from the
// file bytes when needed: the motion knots only for the loaded segment's times ('MOTN'),
// the triangles only once normals are asked for ('TOPO'), and a grid segment ('SEGG') as
// two decoded frames around t (decoded forward as t moves on, from the segment's first
// frame when it moves back) plus its residuals. setWindowFrames narrows what a loaded
// segment holds to a window of time; an evaluation outside it loads the segment again.
// A stream (startStream, feed) holds every segment as it arrives.
//
// Thread-safety: evaluate, evaluateRange, prepare and the queries may run on several
// threads at once (loading takes an exclusive lock; the rest a shared one); open, feed,
// setTimePolicy (streams) and destruction must not run concurrently with anything else.
// Never starts a thread. All input is untrusted: a bad file is a Status, never a crash.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <shared_mutex>
#include <vector>

#include "format/pdeanim_format.h"
#include "format/status.h"
#include "runtime/evaluate.h"
#include "runtime/evaluate_internal.h"
#include "runtime/frame_sampler.h"

namespace pdeanim {

class Decoder {
 public:
  // Source frames a loaded segment holds around the time that loaded it; 0 holds whole
  // segments (the C API's PDEANIM_DEFAULT_WINDOW_FRAMES).
  static constexpr uint32_t kDefaultWindowFrames = 0;

  Decoder() = default;
  Decoder(const Decoder&) = delete;
  Decoder& operator=(const Decoder&) = delete;

  // A complete file (copied): verified once (checksums, structure, every segment), then
  // decoded lazily. Once only, on a fresh Decoder.
  Status open(const uint8_t* data, size_t size);
  // Makes this a streaming decoder (on a fresh Decoder); then feed bytes as they arrive.
  void startStream() { streaming_ = true; }
  // The next `size` bytes of the file (any piece size); the first error is sticky.
  Status feed(const uint8_t* data, size_t size);
  bool streaming() const { return streaming_; }
  // The whole stream arrived and checked out (false for a complete file).
  bool streamDone() const { return streaming_ && stream_.done(); }
  // The static part is decoded (always after a successful open; streams once it arrived).
  bool ready() const { return ready_; }
  // The header (null until ready()).
  const Header* header() const;

  // 3 * triangle_count vertex indices (a complete file decodes them from its bytes unless
  // normals were asked for, which keeps them). NotAvailable before ready().
  Status triangles(uint32_t* indices) const;
  // t outside [t_start, t_end]: Clamp (default) or Loop. Not concurrently with evaluation.
  Status setTimePolicy(TimePolicy policy);
  // Complete files: a window of `frames` source frames (0: whole segments); the loaded
  // windows stay until an evaluation leaves them. Streams ignore it.
  void setWindowFrames(uint32_t frames);
  // evaluate(t) can succeed now: a complete file for every finite t (lazily), a stream
  // once t's segment arrived.
  bool available(double t) const;

  // Positions (and, if normals is not null, area-weighted unit normals) at t into
  // 3 * vertex_count floats each, source vertex order; loads what t needs. BadInput for a
  // non-finite t, NotAvailable for a segment not streamed in yet. Between source frames
  // of a 2.3 file (spec §12.13) that is the (up to four) frames around t, each evaluated
  // for the call (none is held); such evaluations run one at a time on a handle.
  Status evaluate(double t, float* positions, float* normals) const;
  // Loads what evaluateRange(t, ...) needs (t's segment, its window, the motion knots and
  // grid frames around t; between source frames of a 2.3 file, the frames around t, held
  // as whole poses until a prepare at other frames), so that concurrent evaluateRange
  // calls at t only read.
  Status prepare(double t);
  // Loads what evaluate(t) will need of a complete file (the segment of the last source
  // time t reads, and its motion knots) into a spare slot while other threads evaluate:
  // for an engine's worker, ahead of playback. The evaluation that first needs it takes
  // it over without decoding. Holds one prefetched segment (a later prefetch replaces
  // it); a no-op for a stream and when t's segment is loaded or prefetched. May run
  // concurrently with evaluate, evaluateRange, prepare and the queries.
  Status prefetch(double t);
  // Positions of vertices [first, first + count) at t, written at their places in a
  // 3 * vertex_count buffer (nothing else is written): bit for bit those of evaluate(t).
  // Only reads: NotAvailable unless prepare(t) (or an evaluation at t) loaded what t
  // needs and nothing was loaded since; InvalidArgument for a range beyond vertex_count.
  Status evaluateRange(double t, uint32_t first, uint32_t count, float* positions) const;

  // Bytes held now (file bytes, decoded static part, loaded segments), and the most held
  // at once by a complete file since open, counting the buffers of each lazy decode
  // while it runs (a segment, the motion knots, the triangles); open's one check of the
  // whole file is not counted. For streams, both are the bytes held.
  size_t memoryBytes() const;
  size_t peakMemoryBytes() const;
  // Segment chunks decoded since open (complete files): a load of a continued segment
  // decodes its predecessor too unless that one is the segment loaded.
  uint64_t segmentChunkDecodes() const { return chunk_decodes_.load(std::memory_order_relaxed); }

  const Evaluator& evaluator() const { return evaluator_; }

 private:
  // A loaded segment and the times it holds: all of it, or (a curve segment narrowed by
  // windowSegment) its window.
  struct CachedSegment {
    uint32_t index = 0;
    double t0 = 0, t1 = 0;
  };
  // A segment prefetch() made ready, with the motion knots its evaluation reads.
  struct Prefetched {
    EvaluatorCore::PreparedSegment seg;
    uint32_t window_frames = 0;  // the window it was made for
    double until = 0;            // a windowed grid segment holds the frames up to this time
    bool has_knots = false;             // the motion knots [knots_first, knots_last], packed
    uint32_t knots_first = 1, knots_last = 0;
    PackedKnots rot, trans;
    size_t bytes() const { return seg.bytes() + rot.bytes() + trans.bytes(); }
  };
  size_t heldBytes() const {
    size_t retired = 0;
    for (const EvaluatorCore::PreparedSegment& r : retired_) retired += r.bytes();
    return bytes_.size() + evaluator_.memoryBytes() + index_.heldBytes() + sampler_bytes_.load(std::memory_order_relaxed) +
           prefetched_.bytes() + retired;
  }
  // Records held + `transient` (the buffers of a decode in progress) as a peak.
  void notePeak(size_t transient) const {
    const size_t now = heldBytes() + transient;
    size_t was = peak_bytes_.load(std::memory_order_relaxed);
    while (was < now && !peak_bytes_.compare_exchange_weak(was, now, std::memory_order_relaxed)) {
    }
  }
  // The window's length in seconds (setWindowFrames), 0 for whole segments.
  double windowSeconds() const {
    const double fps = index_.staticPart().header.fps;
    return window_frames_ > 0 && fps > 0 ? window_frames_ / fps : 0.0;
  }
  Status syncStream();
  // The closed form (or grid frame) at t, loading what t needs: the position of spec
  // §12.2-12.12, which between frames of a 2.3 file is only the frames' source.
  Status evaluateClosed(double t, float* positions, float* normals) const;
  void initSampler(const Header& header, const std::vector<uint32_t>& cuts);
  // Segment i made ready for t (a grid segment's reader, or its resolved terms) without
  // touching what is loaded; *transient: the bytes its decode held meanwhile. use_loaded:
  // a continued segment resolves against segment i-1 when that one is loaded (the caller
  // holds cache_mutex_), else it decodes it (no lock needed).
  Status prepareSegment(uint32_t i, double t, bool use_loaded, Prefetched* out, size_t* transient) const;
  // The caller holds cache_mutex_ exclusively. `pre`: a prefetched segment whose packed
  // knots are taken when they cover what the loaded segments need (else they are decoded
  // from 'MOTN' if needed).
  Status syncMotionLocked(Prefetched* pre = nullptr);
  Status ensureSegmentLocked(uint32_t i, double t);
  Status ensureTrianglesLocked();

  bool streaming_ = false;
  std::vector<uint8_t> bytes_;               // complete files: the file itself
  RandomAccessReader index_;                 // over bytes_
  mutable std::shared_mutex cache_mutex_;    // evaluate: shared; loading a segment: exclusive
  mutable std::vector<CachedSegment> cached_;  // loaded segments, most recently used last
  uint32_t window_frames_ = kDefaultWindowFrames;
  StreamDecoder stream_;                     // streams
  Evaluator evaluator_;
  EvaluatorOptions options_;
  bool ready_ = false;                       // the evaluator's static part is built
  size_t segments_added_ = 0;
  mutable std::atomic<uint64_t> chunk_decodes_{0};
  std::mutex prefetch_mutex_;                // one prefetch at a time
  mutable Prefetched prefetched_;            // written with cache_mutex_ exclusive
  bool prefetching_ = false;                 // prefetch() has run: it frees evicted segments
  std::vector<EvaluatorCore::PreparedSegment> retired_;  // evicted, for the next prefetch to free
  mutable std::atomic<size_t> peak_bytes_{0};  // most held + transient at once in a lazy decode
  // Between source frames (spec §12.13): the frames around the last t, evaluated through
  // evaluateClosed. sampler_mutex_: evaluate and prepare exclusive, evaluateRange shared;
  // always taken before cache_mutex_, never while holding it.
  mutable FrameSampler sampler_;
  mutable std::shared_mutex sampler_mutex_;
  mutable std::atomic<size_t> sampler_bytes_{0};
};

}  // namespace pdeanim
