// pdeanim format — a grid segment ('SEGG', spec "Grid segments") read one source frame at
// a time, for a runtime that holds two frames instead of the whole segment
// (RandomAccessReader::loadGridSegment makes one).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "format/encoded.h"
#include "format/status.h"

namespace pdeanim {

// A GridFrameReader keeps the segment's fields and its "Grid_Residuals": read in the file
// when the chunk is stored uncompressed (the file's bytes must then outlive the reader),
// else decompressed once and held as zigzag values bit-packed in blocks of kPackBlock (a width byte, then the
// values in that many bits each: about 0.5-0.75 bytes a value where the varints take 1;
// heldBytes()). Frames come out in order from frame_begin; rewind() goes back to it (the
// predictors need the previous one or two frames). Every read is bounds checked; a corrupt
// residual stream is Corrupt/Truncated (at load for a compressed chunk, else when the
// frame is decoded), never a crash.
class GridFrameReader {
 public:
  // The segment's fields (grid true, grid_step, grid_predictor, frames, t0, t1); grid_q empty.
  const Segment& segment() const { return seg_; }
  uint32_t frameCount() const { return seg_.frame_end - seg_.frame_begin + 1; }
  uint32_t valuesPerFrame() const { return 3 * vertex_count_; }
  // Frames decoded since the start (the next one decodeNext() gives, relative to frame_begin).
  uint32_t nextFrame() const { return next_; }
  // Goes back to the first frame; false (and nothing changes) after dropDecoded() freed it.
  bool rewind() {
    if (dropped_) return false;
    next_ = 0, cursor_ = 0, in_block_ = 0;
    return true;
  }
  bool canRewind() const { return !dropped_; }
  // The frames decodeNext() can give: [0, framesHeld()) (all of them unless loadGridSegment
  // was given an `until`).
  uint32_t framesHeld() const { return frames_held_; }
  // Frees the packed residuals of the frames decoded so far (a player going forward); the
  // reader can then not rewind. A no-op for residuals read in the file.
  void dropDecoded();
  // Decodes frame nextFrame() into out (valuesPerFrame() values): prev1 and prev2 hold
  // the frames before it (nextFrame()-1, -2), read from frame 1 and 2 on (else may be
  // null). out may be prev2 (decoded in place), never prev1. The same integers as
  // decodeGridSegment's grid_q rows.
  Status decodeNext(const int32_t* prev1, const int32_t* prev2, int32_t* out);
  size_t heldBytes() const { return packed_.size(); }
  // Bytes loadGridSegment held while it made this reader (the decompressed payload of a
  // compressed chunk, next to the packed residuals): the transient peak of a load.
  size_t loadBytes() const { return load_bytes_; }
  static constexpr uint32_t kPackBlock = 32;

 private:
  friend class RandomAccessReader;
  static constexpr size_t kResidualsAt = 29;  // T0, T1, Frame_Begin, Frame_End, Grid_Step, Grid_Predictor
  // Packs the varint residuals into packed_: all `values` of them, nothing after, or with
  // `held` < values only the first `held` (the rest unread).
  Status pack(const uint8_t* residuals, size_t size, uint64_t values, uint64_t held);
  Segment seg_;
  uint32_t vertex_count_ = 0;
  const uint8_t* file_residuals_ = nullptr;  // uncompressed chunk: the varints in the file
  size_t residual_bytes_ = 0;
  std::vector<uint8_t> packed_;              // compressed chunk: the packed blocks (+ 8 bytes of padding)
  size_t cursor_ = 0;                        // varints: the next frame's first byte; packed: its block's
  uint32_t in_block_ = 0;                    // packed: values of that block before the next frame
  size_t load_bytes_ = 0;
  uint32_t next_ = 0;
  uint32_t frames_held_ = 0;
  bool dropped_ = false;
};

}  // namespace pdeanim
