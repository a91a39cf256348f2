// StreamReader (incremental chunk framing) and StreamDecoder (incremental Encoded).
#include <algorithm>
#include <cmath>

#include "format/assemble.h"
#include "format/bytes.h"
#include "format/chunks.h"
#include "format/pdeanim_format.h"

namespace pdeanim {

// --- StreamReader ------------------------------------------------------------------

StreamReader::StreamReader(const Limits& limits) : limits_(limits) {}

Status StreamReader::fail(Status s) {
  error_ = s;
  pending_.clear();
  pending_.shrink_to_fit();
  return s;
}

// pending_ holds one whole chunk (header, stored payload, checksum) at structure_offset_.
Status StreamReader::completeChunk() {
  ChunkHeader h;
  PDEANIM_RETURN_IF_ERROR(parseChunkHeader(pending_.data(), structure_offset_, limits_, &h));
  PDEANIM_RETURN_IF_ERROR(verifyChunkChecksum(pending_.data(), h, structure_offset_));
  StreamChunk chunk;
  chunk.info.type = h.type;
  chunk.info.flags = h.flags;
  chunk.info.offset = structure_offset_;
  chunk.info.stored_size = h.stored_size;
  chunk.info.raw_size = h.raw_size;
  const uint8_t* payload = nullptr;
  PDEANIM_RETURN_IF_ERROR(chunkPayload(pending_.data(), h, structure_offset_, &chunk.payload, &payload));
  if ((h.flags & kChunkFlagZstd) == 0) chunk.payload.assign(payload, payload + h.raw_size);
  ready_.push_back(std::move(chunk));
  if (h.type == kChunkSeek) {
    seek_offset_ = structure_offset_;
    seek_size_ = h.totalSize();
    stage_ = Stage::Footer;
    need_ = kFooterSize;
  } else {
    stage_ = Stage::ChunkHeader;
    need_ = kChunkHeaderSize;
  }
  structure_offset_ += h.totalSize();
  pending_.clear();
  return Status();
}

Status StreamReader::feed(const uint8_t* data, size_t size) {
  if (!error_.ok()) return error_;
  if (data == nullptr && size != 0) return fail(Status(ErrorCode::InvalidArgument, "StreamReader::feed: null data"));
  while (size > 0) {
    if (stage_ == Stage::Done)
      return fail(Status(ErrorCode::Corrupt, "trailing bytes after the footer at offset " + std::to_string(consumed_)));
    const size_t take = std::min(size, need_ - pending_.size());
    pending_.insert(pending_.end(), data, data + take);
    data += take;
    size -= take;
    consumed_ += take;
    if (stage_ == Stage::FileHeader) {
      // Fail on a wrong magic as soon as its first byte arrives (as readEncoded would).
      const Status s = parseFileHeader(pending_.data(), pending_.size());
      if (!s.ok() && (s.code() != ErrorCode::Truncated || pending_.size() == kFileHeaderSize)) return fail(s);
    }
    if (pending_.size() < need_) break;  // size is 0 here
    switch (stage_) {
      case Stage::FileHeader:
        q_stream_allowed_ = versionHasQStream(pending_.data());
        value_allowed_ = versionHasValueKnots(pending_.data());
        stage_ = Stage::ChunkHeader;
        need_ = kChunkHeaderSize;
        structure_offset_ = kFileHeaderSize;
        pending_.clear();
        break;
      case Stage::ChunkHeader: {
        ChunkHeader h;
        Status s = parseChunkHeader(pending_.data(), structure_offset_, limits_, &h);
        if (!s.ok()) return fail(s);
        total_raw_ += h.raw_size;
        if (total_raw_ > limits_.max_total_decoded_bytes)
          return fail(Status(ErrorCode::LimitExceeded, chunkContext(h.type, structure_offset_) +
                                                           ": decoded size exceeds the limit of " +
                                                           std::to_string(limits_.max_total_decoded_bytes) + " bytes"));
        // The whole chunk is buffered: bounded by max_chunk_size (parseChunkHeader).
        stage_ = Stage::ChunkBody;
        need_ = static_cast<size_t>(h.totalSize());
        break;
      }
      case Stage::ChunkBody: {
        Status s = completeChunk();
        if (!s.ok()) return fail(s);
        break;
      }
      case Stage::Footer: {
        Footer f;
        Status s = parseFooter(pending_.data(), structure_offset_, &f);
        if (!s.ok()) return fail(s);
        if (f.seek_offset != seek_offset_ || f.seek_size != seek_size_)
          return fail(Status(ErrorCode::Corrupt, "footer at offset " + std::to_string(structure_offset_) +
                                                     ": does not point at the 'SEEK' chunk at offset " +
                                                     std::to_string(seek_offset_)));
        stage_ = Stage::Done;
        pending_.clear();
        pending_.shrink_to_fit();
        break;
      }
      case Stage::Done:
        break;
    }
  }
  return Status();
}

bool StreamReader::nextChunk(StreamChunk* out) {
  if (ready_.empty()) return false;
  *out = std::move(ready_.front());
  ready_.pop_front();
  return true;
}

Status StreamReader::finish() const {
  if (!error_.ok()) return error_;
  if (stage_ == Stage::Done) return Status();
  switch (stage_) {
    case Stage::FileHeader: return parseFileHeader(pending_.data(), pending_.size());  // BadMagic or Truncated
    case Stage::ChunkHeader:
      return Status(ErrorCode::Truncated, "chunk at offset " + std::to_string(structure_offset_) +
                                              ": file ends inside the chunk header (no 'SEEK' chunk and footer)");
    case Stage::ChunkBody:
      return Status(ErrorCode::Truncated, chunkContext(loadLE32(pending_.data()), structure_offset_) +
                                              ": file ends inside the chunk (" + std::to_string(need_) + " bytes, " +
                                              std::to_string(pending_.size()) + " left)");
    case Stage::Footer:
      return Status(ErrorCode::Truncated, "footer at offset " + std::to_string(structure_offset_) +
                                              ": file ends inside the footer");
    case Stage::Done: break;
  }
  return Status();
}

// --- StreamDecoder ------------------------------------------------------------------

StreamDecoder::StreamDecoder(const Limits& limits)
    : reader_(limits), assembler_(std::make_unique<detail::Assembler>(limits)) {}
StreamDecoder::~StreamDecoder() = default;
StreamDecoder::StreamDecoder(StreamDecoder&&) noexcept = default;
StreamDecoder& StreamDecoder::operator=(StreamDecoder&&) noexcept = default;

Status StreamDecoder::feed(const uint8_t* data, size_t size) {
  if (!error_.ok()) return error_;
  const Status framing = reader_.feed(data, size);
  // Chunks completed before a framing error come first, as in readEncoded's file order.
  StreamChunk chunk;
  assembler_->setQStreamAllowed(reader_.qStreamAllowed());
  assembler_->setValueKnotsAllowed(reader_.valueKnotsAllowed());
  while (reader_.nextChunk(&chunk)) {
    const Status s = assembler_->onChunk(chunk.info, chunk.payload.data());
    if (!s.ok()) return error_ = s;
  }
  if (!framing.ok()) return error_ = framing;
  if (reader_.done()) {
    const Status s = assembler_->onEnd();
    if (!s.ok()) return error_ = s;
  }
  return Status();
}

bool StreamDecoder::staticReady() const { return assembler_->staticReady(); }
size_t StreamDecoder::segmentsAvailable() const { return assembler_->segmentsReady(); }
bool StreamDecoder::done() const { return error_.ok() && reader_.done() && assembler_->seekSeen(); }
const Encoded& StreamDecoder::encoded() const { return assembler_->encoded(); }

Status StreamDecoder::finish() const {
  if (!error_.ok()) return error_;
  return reader_.finish();
}

Status StreamDecoder::segmentForTime(double t, size_t* index) const {
  *index = 0;
  if (!staticReady()) return Status(ErrorCode::NotAvailable, "the static part has not arrived yet");
  const Encoded& e = encoded();
  const size_t n = e.segments.size();
  if (n == 0) return Status(ErrorCode::NotAvailable, "no segment has arrived yet");
  if (n < e.header.segment_count) {
    // Arrived segments cover [t_start, t1 of the last arrived one); its t1 itself belongs
    // to a later segment.
    const double clamped = std::isnan(t) ? e.header.t_start : t;
    if (!(clamped < e.segments[n - 1].t1))
      return Status(ErrorCode::NotAvailable, "the segment for t = " + std::to_string(t) + " has not arrived yet (" +
                                                 std::to_string(n) + " of " +
                                                 std::to_string(e.header.segment_count) + " segments)");
  }
  *index = pdeanim::segmentForTime(e.segments, t);
  return Status();
}

}  // namespace pdeanim
