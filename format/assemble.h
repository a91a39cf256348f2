// pdeanim format (internal) — turns the chunks of a file, in file order, into an
// Encoded, enforcing the chunk order of spec "File structure" and validating each
// part as it completes. Shared by readEncoded, RandomAccessReader (static part only) and
// StreamDecoder, so that all three accept exactly the same files.
#pragma once

#include <vector>

#include "format/pdeanim_format.h"
#include "format/range_coder.h"

namespace pdeanim::detail {

class Assembler {
 public:
  explicit Assembler(const Limits& limits) : limits_(limits) {}

  // One verified chunk (info.raw_size bytes of raw payload).
  Status onChunk(const ChunkInfo& info, const uint8_t* payload);
  // The footer arrived after 'SEEK'.
  Status onEnd() const;

  // The static part is complete: after 'DETL', after 'MOTN' when the header's motion
  // flag announces motion frames, and after 'CUTS' when it sets frame interpolation (2.3).
  bool staticReady() const {
    return stage_ >= Stage::AfterStatic && motn_seen_ == ((encoded_.header.flags & kHeaderFlagMotion) != 0) &&
           cuts_seen_ == ((encoded_.header.flags & kHeaderFlagFrameInterpolation) != 0);
  }
  bool seekSeen() const { return stage_ == Stage::Done; }
  // Set from the (parsed) file header (versionMinor()): "Q_Bytes" 5 is Corrupt in a file
  // before 2.1; coding flags, "Motion_Coding" 3, 'SEGR' and HermiteJump before 2.2.
  void setVersionMinor(uint16_t minor) { version_minor_ = minor; }
  size_t segmentsReady() const { return encoded_.segments.size(); }
  const Encoded& encoded() const { return encoded_; }
  Encoded& mutableEncoded() { return encoded_; }

 private:
  enum class Stage { ExpectHead, ExpectTopo, ExpectCrvs, ExpectParm, ExpectDetl, AfterStatic, Segments, Done };
  Status outOfOrder(const std::string& where) const;
  std::string staticMissing() const;  // why staticReady() is false after 'DETL'

  Limits limits_;
  Stage stage_ = Stage::ExpectHead;
  bool meta_seen_ = false;
  uint16_t version_minor_ = 0;
  bool any_q_stream_ = false;  // a 2.1 file must hold one (it would be 2.0 otherwise)
  bool any_v22_ = false;  // a 2.2 file must hold something 2.2 defines (a "Motion_Stream", ...)
  bool any_v24_ = false;  // a 2.4 file must hold a 'SEGQ' or a "Motion_Rans"
  uint32_t coding_flags_ = 0;  // (2.2) the header's coding flags (consumed)
  bool part_seen_ = false, motn_seen_ = false;  // 2.0 motion frames
  bool cuts_seen_ = false;                      // 2.3 'CUTS'
  Encoded encoded_;
  DecodeBuffers buffers_;  // the range decoders', reused from chunk to chunk
  std::vector<SeekEntry> actual_;  // where each 'SEGM' chunk really was
};

}  // namespace pdeanim::detail
