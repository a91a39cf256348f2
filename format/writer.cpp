// writeEncoded and writeFileAtomic.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <cerrno>
#include <cstring>
#include <memory>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/payloads.h"
#include "format/pdeanim_format.h"
#include "format/validate.h"

namespace pdeanim {
namespace {

struct CctxDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};

// Writes one chunk, refusing payloads a default-limits reader would refuse.
Status emit(std::vector<uint8_t>* file, uint32_t type, const std::vector<uint8_t>& payload, const WriteOptions& o,
            ZSTD_CCtx* cctx, uint64_t* total_raw) {
  const Limits limits;
  *total_raw += payload.size();
  if (payload.size() > limits.max_chunk_size || *total_raw > limits.max_total_decoded_bytes)
    return Status(ErrorCode::LimitExceeded, "writeEncoded: chunk '" + chunkTypeName(type) + "' of " +
                                                std::to_string(payload.size()) +
                                                " bytes exceeds the default reader limits");
  // 'HEAD' and 'SEEK' stay raw (spec "Chunk"): readable without a zstd decoder.
  const bool may_compress = type != kChunkHead && type != kChunkSeek;
  return appendChunk(file, type, payload, may_compress ? o.zstd_level : 0, cctx);
}

}  // namespace

Status writeEncoded(const Encoded& e, const WriteOptions& options, std::vector<uint8_t>* out) {
  if (options.zstd_level < 0 || options.zstd_level > ZSTD_maxCLevel())
    return Status(ErrorCode::InvalidArgument, "writeEncoded: zstd_level " + std::to_string(options.zstd_level) +
                                                  " is not in 0.." + std::to_string(ZSTD_maxCLevel()));
  const Status valid = validateEncoded(e, Limits());
  if (!valid.ok())
    return Status(valid.code() == ErrorCode::LimitExceeded ? ErrorCode::LimitExceeded : ErrorCode::InvalidArgument,
                  "writeEncoded: invalid Encoded: " + valid.message());
  std::unique_ptr<ZSTD_CCtx, CctxDeleter> cctx(ZSTD_createCCtx());
  if (!cctx) return Status(ErrorCode::Internal, "writeEncoded: cannot create a zstd context");

  std::vector<uint8_t> file, payload;
  uint64_t total_raw = 0;
  appendFileHeader(&file);
  // Static part first (spec "File structure"), so a stream can start playing after it
  // and the first segment.
  encodeHead(e.header, &payload);
  PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkHead, payload, options, cctx.get(), &total_raw));
  payload.clear();
  encodeTopo(e.triangles, &payload);
  PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkTopo, payload, options, cctx.get(), &total_raw));
  payload.clear();
  encodeCurves(e.curves, &payload);
  PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkCrvs, payload, options, cctx.get(), &total_raw));
  payload.clear();
  encodeParams(e.curves, &payload);
  PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkParm, payload, options, cctx.get(), &total_raw));
  payload.clear();
  encodeDetail(e.curves, &payload);
  PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkDetl, payload, options, cctx.get(), &total_raw));
  if (!e.motion.empty()) {  // 2.0 motion frames: 'PART' then 'MOTN'
    payload.clear();
    encodeParts(e.motion, &payload);
    PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkPart, payload, options, cctx.get(), &total_raw));
    payload.clear();
    encodeMotion(e.motion, &payload);
    PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkMotn, payload, options, cctx.get(), &total_raw));
  }
  if (!e.metadata_json.empty()) {
    payload.assign(e.metadata_json.begin(), e.metadata_json.end());
    PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkMeta, payload, options, cctx.get(), &total_raw));
  }
  std::vector<SeekEntry> seek;
  seek.reserve(e.segments.size());
  bool any_q_stream = false;
  bool any_value = false;  // time kinds 8-10: version 2.2
  for (const Segment& s : e.segments) {
    SeekEntry entry;
    entry.t0 = s.t0;
    entry.t1 = s.t1;
    entry.offset = file.size();
    payload.clear();
    if (s.grid) {
      encodeGridSegment(s, &payload);
      PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkSegg, payload, options, cctx.get(), &total_raw));
    } else {
      // Byte planes (+ zstd) or the range-coded stream (2.1), whichever chunk is smaller
      // (ties: byte planes), so a file is never bigger than with byte planes alone.
      encodeSegment(s, QCoding::Planes, &payload);
      std::vector<uint8_t> planes_chunk, coded, coded_chunk;
      uint64_t planes_raw = total_raw, coded_raw = total_raw;
      PDEANIM_RETURN_IF_ERROR(emit(&planes_chunk, kChunkSegm, payload, options, cctx.get(), &planes_raw));
      bool use_coded = options.segm_q_coding == SegmQCoding::Coded;
      if (options.segm_q_coding != SegmQCoding::Planes) {
        encodeSegment(s, QCoding::Coded, &coded);
        PDEANIM_RETURN_IF_ERROR(emit(&coded_chunk, kChunkSegm, coded, options, cctx.get(), &coded_raw));
        use_coded = use_coded || coded_chunk.size() < planes_chunk.size();
      }
      const std::vector<uint8_t>& chunk = use_coded ? coded_chunk : planes_chunk;
      any_q_stream = any_q_stream || use_coded;
      any_value = any_value || segmentHasValueKinds(s);
      total_raw = use_coded ? coded_raw : planes_raw;
      file.insert(file.end(), chunk.begin(), chunk.end());
    }
    entry.size = static_cast<uint32_t>(file.size() - entry.offset);
    seek.push_back(entry);
  }
  const uint64_t seek_offset = file.size();
  payload.clear();
  encodeSeek(seek, &payload);
  PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkSeek, payload, options, cctx.get(), &total_raw));
  appendFooter(&file, seek_offset, static_cast<uint32_t>(file.size() - seek_offset));
  // A file has the lowest minor version that defines what it holds (spec "Versions"):
  // 2.2 if a segment holds value-only knots, else 2.1 if a 'SEGM' is range coded, else
  // 2.0. ("Version_Minor" is outside every checksum.)
  storeLE16(file.data() + 10, any_value ? 2 : (any_q_stream ? 1 : 0));
  *out = std::move(file);
  return Status();
}

Status writeFileAtomic(const std::string& path, const uint8_t* data, size_t size) {
  if (path.empty() || (data == nullptr && size != 0))
    return Status(ErrorCode::InvalidArgument, "writeFileAtomic: empty path or null data");
  const size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  // The temporary file lives next to the target, so rename() is atomic (same filesystem).
  std::string tmp = path + ".tmp.XXXXXX";
  std::vector<char> name(tmp.begin(), tmp.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
  if (fd < 0) return Status(ErrorCode::Io, "cannot create a temporary file for '" + path + "': " + std::strerror(errno));
  tmp.assign(name.data());
  auto failWith = [&](const std::string& what, int err, bool fd_open) {
    if (fd_open) ::close(fd);
    ::unlink(tmp.c_str());
    return Status(ErrorCode::Io, what + " '" + path + "': " + std::strerror(err));
  };
  // mkstemp creates 0600; keep the mode of a file we replace, else the usual 0644.
  struct stat st;
  const mode_t mode = ::stat(path.c_str(), &st) == 0 ? (st.st_mode & 07777) : 0644;
  if (::fchmod(fd, mode) != 0) return failWith("cannot set the mode of the temporary file for", errno, true);
  size_t written = 0;
  while (written < size) {
    const ssize_t n = ::write(fd, data + written, size - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return failWith("cannot write", n < 0 ? errno : EIO, true);
    written += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) return failWith("cannot fsync", errno, true);
  if (::close(fd) != 0) return failWith("cannot close", errno, false);
  if (::rename(tmp.c_str(), path.c_str()) != 0) return failWith("cannot rename the temporary file onto", errno, false);
  // Make the rename itself durable. Best effort: the new file is already in place, so a
  // failure here cannot be undone and is not reported.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return Status();
}

}  // namespace pdeanim
