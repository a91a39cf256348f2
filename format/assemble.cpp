#include "format/assemble.h"

#include <algorithm>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/payloads.h"
#include "format/term_coding.h"
#include "format/validate.h"

namespace pdeanim::detail {
namespace {

Status corruptAt(const std::string& where, const std::string& what) {
  return Status(ErrorCode::Corrupt, where + ": " + what);
}

bool isKnown(uint32_t type) {
  switch (type) {
    case kChunkHead: case kChunkTopo: case kChunkCrvs: case kChunkParm: case kChunkDetl:
    case kChunkMeta: case kChunkSegm: case kChunkSeek: case kChunkCorr: case kChunkPart: case kChunkMotn: case kChunkSegg:
    case kChunkSegr: case kChunkSegq: case kChunkCuts:
      return true;
  }
  return false;
}

}  // namespace

Status Assembler::outOfOrder(const std::string& where) const {
  // Indexed by stage_.
  static const char* const kExpected[] = {"'HEAD'", "'TOPO'", "'CRVS'", "'PARM'", "'DETL'",
                                          "'PART', 'CUTS', 'meta' or 'SEGM'", "'SEGM' or 'SEEK'", "the footer"};
  return corruptAt(where, "chunk out of order or repeated (expected " + std::string(kExpected[static_cast<int>(stage_)]) + ")");
}

std::string Assembler::staticMissing() const {
  if (motn_seen_ != ((encoded_.header.flags & kHeaderFlagMotion) != 0))
    return "the header announces motion frames, but 'PART' and 'MOTN' did not follow 'DETL'";
  return "the header sets frame interpolation (flag bit 3), but no 'CUTS' followed 'DETL' (and 'MOTN')";
}

Status Assembler::onChunk(const ChunkInfo& info, const uint8_t* payload) {
  const uint32_t type = info.type;
  const size_t size = info.raw_size;
  const std::string where =
      chunkContext(type, info.offset, chunkIsSegment(type) ? static_cast<long>(encoded_.segments.size()) : -1);
  Header& h = encoded_.header;

  if (stage_ == Stage::Done) return corruptAt(where, "chunk after 'SEEK'");
  if (!isKnown(type)) {
    if (chunkIsCritical(type)) return Status(ErrorCode::UnknownCriticalChunk, where + ": unknown critical chunk type");
    if (stage_ == Stage::ExpectHead) return corruptAt(where, "the first chunk must be 'HEAD'");
    return Status();  // unknown skippable chunk: ignored (its framing was verified)
  }

  // 'HEAD' and 'SEEK' are always stored raw, so that a header peek or a seek-table
  // lookup never needs a zstd decoder.
  if ((type == kChunkHead || type == kChunkSeek) && (info.flags & kChunkFlagZstd) != 0)
    return corruptAt(where, "must be stored uncompressed");
  switch (type) {
    case kChunkCorr:
      // Defined so that no v1.x extension reuses the name; its payload is not defined in
      // v1.0, and ignoring a correction layer would decode wrong positions.
      return Status(ErrorCode::UnsupportedVersion,
                    where + ": the correction layer is reserved for a later v1.x version; v1.0 files do not contain it");

    case kChunkHead:
      if (stage_ != Stage::ExpectHead) return outOfOrder(where);
      PDEANIM_RETURN_IF_ERROR(withContext(decodeHead(payload, size, &h), where));
      // Bit 3 is defined from 2.3 (before, a reserved bit).
      if (version_minor_ < 3 && (h.flags & kHeaderFlagFrameInterpolation) != 0)
        return Status(ErrorCode::ReservedBitSet, where + ": header flag bit 3 (frame interpolation) is defined from "
                                                          "version 2.3; this file is version 2." +
                                                          std::to_string(version_minor_) + " or 1.0");
      // A coding flag, not content: consumed here (a 2.1 reader sees a reserved bit).
      if (version_minor_ >= 2) {
        coding_flags_ = h.flags & kHeaderCodingFlags;
        h.flags &= ~kHeaderCodingFlags;
        any_v22_ = any_v22_ || coding_flags_ != 0;
        if (coding_flags_ & kHeaderFlagChainOrderParts && (h.flags & kHeaderFlagMotion) == 0)
          return corruptAt(where, "header flag bit 2 (chain-order parts) without motion frames (bit 0)");
      }
      PDEANIM_RETURN_IF_ERROR(withContext(validateHeader(h, limits_), where));
      stage_ = Stage::ExpectTopo;
      return Status();

    case kChunkTopo: {
      if (stage_ != Stage::ExpectTopo) return outOfOrder(where);
      uint8_t method = 0;
      PDEANIM_RETURN_IF_ERROR(
          withContext(decodeTopo(payload, size, h, version_minor_ >= 2, &encoded_.triangles, &method), where));
      if (method == kTopoMethodMeshopt) any_v22_ = true;
      PDEANIM_RETURN_IF_ERROR(withContext(validateTriangles(h, encoded_.triangles), where));
      stage_ = Stage::ExpectCrvs;
      return Status();
    }

    case kChunkCrvs:
      if (stage_ != Stage::ExpectCrvs) return outOfOrder(where);
      PDEANIM_RETURN_IF_ERROR(withContext(
          decodeCurves(payload, size, h, limits_,
                       (coding_flags_ & kHeaderFlagNeighbourChains) != 0 ? &encoded_.triangles : nullptr,
                       &encoded_.curves),
          where));
      PDEANIM_RETURN_IF_ERROR(withContext(validateChains(h, encoded_.curves, limits_), where));
      stage_ = Stage::ExpectParm;
      return Status();

    case kChunkParm:
      if (stage_ != Stage::ExpectParm) return outOfOrder(where);
      PDEANIM_RETURN_IF_ERROR(withContext(decodeParams(payload, size, &encoded_.curves), where));
      PDEANIM_RETURN_IF_ERROR(withContext(validateParams(h, encoded_.curves), where));
      stage_ = Stage::ExpectDetl;
      return Status();

    case kChunkDetl:
      if (stage_ != Stage::ExpectDetl) return outOfOrder(where);
      PDEANIM_RETURN_IF_ERROR(withContext(decodeDetail(payload, size, &encoded_.curves), where));
      PDEANIM_RETURN_IF_ERROR(withContext(validateDetail(encoded_.curves), where));
      stage_ = Stage::AfterStatic;
      return Status();

    case kChunkPart:
      if ((h.flags & kHeaderFlagMotion) == 0)
        return corruptAt(where, "'PART' in a file whose header does not announce motion frames");
      if (stage_ != Stage::AfterStatic || meta_seen_ || part_seen_) return outOfOrder(where);
      PDEANIM_RETURN_IF_ERROR(withContext(
          decodeParts(payload, size, h, (coding_flags_ & kHeaderFlagChainOrderParts) != 0 ? &encoded_.curves : nullptr,
                      &encoded_.motion),
          where));
      part_seen_ = true;
      return Status();

    case kChunkMotn:
      if (stage_ != Stage::AfterStatic || !part_seen_ || motn_seen_)
        return corruptAt(where, "'MOTN' must follow 'PART' (once), before 'meta' and the first 'SEGM'");
    {
      bool coded = false, rans = false;  // (2.2) a "Motion_Stream", (2.4) a "Motion_Rans"
      PDEANIM_RETURN_IF_ERROR(withContext(decodeMotion(payload, size, h, &encoded_.motion, version_minor_ >= 2, &coded,
                                                       limits_, &buffers_, version_minor_ >= 4, &rans),
                                          where));
      any_v22_ = any_v22_ || coded;
      any_v24_ = any_v24_ || rans;
    }
      PDEANIM_RETURN_IF_ERROR(withContext(validateMotion(h, encoded_.motion), where));
      motn_seen_ = true;
      return Status();

    case kChunkCuts:
      if (version_minor_ < 3)
        return corruptAt(where, "'CUTS' is defined from version 2.3; this file is version 2." +
                                    std::to_string(version_minor_) + " or 1.0");
      if ((h.flags & kHeaderFlagFrameInterpolation) == 0)
        return corruptAt(where, "'CUTS' in a file whose header does not set frame interpolation (flag bit 3)");
      if (stage_ == Stage::AfterStatic && motn_seen_ != ((h.flags & kHeaderFlagMotion) != 0))
        return corruptAt(where, "the header announces motion frames, but 'PART' and 'MOTN' did not follow 'DETL'");
      if (stage_ != Stage::AfterStatic || meta_seen_ || cuts_seen_)
        return corruptAt(where, "'CUTS' must come once, after 'DETL' (and 'MOTN'), before 'meta' and the first segment");
      PDEANIM_RETURN_IF_ERROR(withContext(decodeCuts(payload, size, h, &encoded_.cuts), where));
      PDEANIM_RETURN_IF_ERROR(withContext(validateCuts(h, encoded_.cuts), where));
      cuts_seen_ = true;
      return Status();

    case kChunkMeta: {
      if (stage_ == Stage::AfterStatic && !staticReady()) return corruptAt(where, staticMissing());
      if (stage_ != Stage::AfterStatic || meta_seen_) {
        if (stage_ == Stage::Segments) return corruptAt(where, "'meta' must come before the first 'SEGM'");
        return outOfOrder(where);
      }
      if (size > limits_.max_metadata_bytes)
        return Status(ErrorCode::LimitExceeded, where + ": metadata of " + std::to_string(size) +
                                                    " bytes exceeds the limit of " +
                                                    std::to_string(limits_.max_metadata_bytes));
      std::string json(reinterpret_cast<const char*>(payload), size);
      PDEANIM_RETURN_IF_ERROR(withContext(validateMetadata(json, limits_), where));
      encoded_.metadata_json = std::move(json);
      meta_seen_ = true;
      return Status();
    }

    case kChunkSegm:
    case kChunkSegg:
    case kChunkSegr:
    case kChunkSegq: {
      if (stage_ != Stage::AfterStatic && stage_ != Stage::Segments) return outOfOrder(where);
      if (!staticReady()) return corruptAt(where, staticMissing());
      const size_t index = encoded_.segments.size();
      if (index >= h.segment_count)
        return corruptAt(where, "more 'SEGM' chunks than segment_count " + std::to_string(h.segment_count));
      Segment s;
      bool coded = false;
      if (type == kChunkSegg) {
        PDEANIM_RETURN_IF_ERROR(withContext(decodeGridSegment(payload, size, h, &s), where));
      } else if (type == kChunkSegr || type == kChunkSegq) {
        PDEANIM_RETURN_IF_ERROR(withContext(
            decodeCodedSegmentChecked(type, payload, size, h.curve_count, limits_, version_minor_, &s, &buffers_), where));
        (type == kChunkSegr ? any_v22_ : any_v24_) = true;
      } else
        PDEANIM_RETURN_IF_ERROR(withContext(
            decodeSegment(payload, size, h.curve_count, limits_, version_minor_, &s, &coded, &buffers_), where));
      any_q_stream_ = any_q_stream_ || coded;
      // A 2.2 time kind (HermiteJump, the value kinds) makes this a 2.2 file's content.
      for (const Term& t : s.terms) any_v22_ = any_v22_ || timeKindMinVersionMinor(t.time) >= 2;
      const Segment* previous = index == 0 ? nullptr : &encoded_.segments[index - 1];
      PDEANIM_RETURN_IF_ERROR(withContext(validateSegment(encoded_, s, index, previous, limits_), where));
      PDEANIM_RETURN_IF_ERROR(withContext(validateSegmentTime(h, previous, s, index), where));
      SeekEntry e;
      e.t0 = s.t0;
      e.t1 = s.t1;
      e.offset = info.offset;
      e.size = static_cast<uint32_t>(info.totalSize());
      actual_.push_back(e);
      encoded_.segments.push_back(std::move(s));
      stage_ = Stage::Segments;
      return Status();
    }

    case kChunkSeek: {
      if (stage_ != Stage::Segments || encoded_.segments.size() != h.segment_count) {
        if (stage_ == Stage::Segments || stage_ == Stage::AfterStatic)
          return corruptAt(where, "'SEEK' after " + std::to_string(encoded_.segments.size()) + " of " +
                                      std::to_string(h.segment_count) + " segments");
        return outOfOrder(where);
      }
      // spec "Versions": a file carries the lowest minor version that defines what it holds.
      if (version_minor_ == 1 && !any_q_stream_)
        return corruptAt(where, "a version 2.1 file without a range-coded 'SEGM' (\"Q_Bytes\" 5) must be version 2.0");
      if (version_minor_ == 4 && !any_v24_)
        return corruptAt(where, "a version 2.4 file without a 'SEGQ' or a \"Motion_Coding\" 4 'MOTN' must be version "
                                "2.3 or earlier");
      if (version_minor_ == 3 && (h.flags & kHeaderFlagFrameInterpolation) == 0)
        return corruptAt(where, "a version 2.3 file without header flag bit 3 (frame interpolation) must be version "
                                "2.2 or earlier");
      if (version_minor_ == 2 && !any_v22_)
        return corruptAt(where, "a version 2.2 file without header coding flags, a range-coded 'MOTN', a 'SEGR' or a "
                                "HermiteJump term must be version 2.1 or 2.0");
      std::vector<SeekEntry> seek;
      PDEANIM_RETURN_IF_ERROR(withContext(decodeSeek(payload, size, h, &seek), where));
      for (size_t i = 0; i < seek.size(); ++i) {
        const SeekEntry& a = actual_[i];
        const SeekEntry& s = seek[i];
        if (doubleBits(a.t0) != doubleBits(s.t0) || doubleBits(a.t1) != doubleBits(s.t1))
          return corruptAt(where, "entry " + std::to_string(i) + ": t0, t1 differ from the segment's");
        if (a.offset != s.offset || a.size != s.size)
          return corruptAt(where, "entry " + std::to_string(i) + ": offset " + std::to_string(s.offset) + " size " +
                                      std::to_string(s.size) + ", the 'SEGM' chunk is at offset " +
                                      std::to_string(a.offset) + " size " + std::to_string(a.size));
      }
      stage_ = Stage::Done;
      return Status();
    }
  }
  return Status(ErrorCode::Internal, where + ": unhandled chunk type");
}

Status Assembler::onEnd() const {
  if (stage_ != Stage::Done) return Status(ErrorCode::Internal, "footer before 'SEEK'");
  return Status();
}

}  // namespace pdeanim::detail
