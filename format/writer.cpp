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
#include "format/term_coding.h"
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

// The 'TOPO' chunk: "Topology_Method" 0 or (2.2) 1, whichever chunk is smaller (ties:
// method 0; options.topo_coding may force one). Method 1 only if meshoptimizer's codec
// gives back exactly these triangles (it may rotate corners).
Status topoChunk(const std::vector<uint32_t>& triangles, const WriteOptions& options, ZSTD_CCtx* cctx,
                 uint64_t* total_raw, std::vector<uint8_t>* chunk, bool* meshopt_used) {
  std::vector<uint8_t> delta, delta_chunk, meshopt, meshopt_chunk;
  encodeTopo(triangles, &delta);
  uint64_t delta_raw = *total_raw, meshopt_raw = *total_raw;
  PDEANIM_RETURN_IF_ERROR(emit(&delta_chunk, kChunkTopo, delta, options, cctx, &delta_raw));
  bool use_meshopt = false;
  if (options.topo_coding != TopoCoding::Delta && encodeTopoMeshopt(triangles, &meshopt)) {
    PDEANIM_RETURN_IF_ERROR(emit(&meshopt_chunk, kChunkTopo, meshopt, options, cctx, &meshopt_raw));
    use_meshopt = options.topo_coding == TopoCoding::Meshopt || meshopt_chunk.size() < delta_chunk.size();
  }
  *total_raw = use_meshopt ? meshopt_raw : delta_raw;
  *chunk = use_meshopt ? std::move(meshopt_chunk) : std::move(delta_chunk);
  *meshopt_used = use_meshopt;
  return Status();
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
  bool any_v22 = false;  // something only 2.2 defines: a "Motion_Stream", ...
  appendFileHeader(&file);
  // 'CRVS' first, as the header announces its coding: vertex deltas or (2.2) neighbour
  // ranks, whichever chunk is smaller (ties: deltas).
  std::vector<uint8_t> crvs_chunk;
  uint64_t crvs_raw = 0;
  bool neighbour_chains = options.chain_coding == ChainCoding::Neighbours;
  {
    std::vector<uint8_t> deltas, ranks, deltas_chunk, ranks_chunk;
    uint64_t deltas_raw = 0, ranks_raw = 0;
    if (options.chain_coding != ChainCoding::Neighbours) {
      encodeCurves(e.curves, &deltas);
      PDEANIM_RETURN_IF_ERROR(emit(&deltas_chunk, kChunkCrvs, deltas, options, cctx.get(), &deltas_raw));
    }
    if (options.chain_coding != ChainCoding::Deltas) {
      encodeCurves(e.curves, &e.triangles, e.header.vertex_count, &ranks);
      PDEANIM_RETURN_IF_ERROR(emit(&ranks_chunk, kChunkCrvs, ranks, options, cctx.get(), &ranks_raw));
      neighbour_chains = neighbour_chains || ranks_chunk.size() < deltas_chunk.size();
    }
    crvs_chunk = neighbour_chains ? std::move(ranks_chunk) : std::move(deltas_chunk);
    crvs_raw = neighbour_chains ? ranks_raw : deltas_raw;
  }
  // 'PART' likewise: "Vertex_Parts" in vertex order or (2.2) chain order.
  std::vector<uint8_t> part_chunk;
  uint64_t part_raw = 0;
  bool chain_order_parts = false;
  if (!e.motion.empty()) {
    std::vector<uint8_t> by_vertex, by_chain, by_vertex_chunk, by_chain_chunk;
    uint64_t by_vertex_raw = 0, by_chain_raw = 0;
    encodeParts(e.motion, &by_vertex);
    PDEANIM_RETURN_IF_ERROR(emit(&by_vertex_chunk, kChunkPart, by_vertex, options, cctx.get(), &by_vertex_raw));
    if (options.part_order != PartOrder::Vertices) {
      encodeParts(e.motion, &e.curves, &by_chain);
      PDEANIM_RETURN_IF_ERROR(emit(&by_chain_chunk, kChunkPart, by_chain, options, cctx.get(), &by_chain_raw));
      chain_order_parts =
          options.part_order == PartOrder::Chains || by_chain_chunk.size() < by_vertex_chunk.size();
    }
    part_chunk = chain_order_parts ? std::move(by_chain_chunk) : std::move(by_vertex_chunk);
    part_raw = chain_order_parts ? by_chain_raw : by_vertex_raw;
  }
  // Static part first (spec "File structure"), so a stream can start playing after it
  // and the first segment.
  Header head = e.header;
  if (neighbour_chains) head.flags |= kHeaderFlagNeighbourChains;
  if (chain_order_parts) head.flags |= kHeaderFlagChainOrderParts;
  encodeHead(head, &payload);
  PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkHead, payload, options, cctx.get(), &total_raw));
  bool topo_meshopt = false;
  {
    std::vector<uint8_t> chunk;
    PDEANIM_RETURN_IF_ERROR(topoChunk(e.triangles, options, cctx.get(), &total_raw, &chunk, &topo_meshopt));
    file.insert(file.end(), chunk.begin(), chunk.end());
  }
  total_raw += crvs_raw;
  if (total_raw > Limits().max_total_decoded_bytes)
    return Status(ErrorCode::LimitExceeded, "writeEncoded: the chunks exceed the default reader limits");
  file.insert(file.end(), crvs_chunk.begin(), crvs_chunk.end());
  payload.clear();
  encodeParams(e.curves, &payload);
  PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkParm, payload, options, cctx.get(), &total_raw));
  payload.clear();
  encodeDetail(e.curves, &payload);
  PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkDetl, payload, options, cctx.get(), &total_raw));
  if (!e.motion.empty()) {  // 2.0 motion frames: 'PART' then 'MOTN'
    total_raw += part_raw;
    file.insert(file.end(), part_chunk.begin(), part_chunk.end());
    // Varint residuals (+ zstd) or the range-coded stream (2.2), whichever chunk is
    // smaller (ties: varints).
    payload.clear();
    std::vector<uint8_t> varint_chunk, coded, coded_chunk;
    uint64_t varint_raw = total_raw, coded_raw = total_raw;
    if (options.motn_coding != MotnCoding::Stream) {
      encodeMotion(e.motion, MotionCoding::Varints, &payload);
      PDEANIM_RETURN_IF_ERROR(emit(&varint_chunk, kChunkMotn, payload, options, cctx.get(), &varint_raw));
    }
    if (options.motn_coding != MotnCoding::Varints) {
      encodeMotion(e.motion, MotionCoding::Stream, &coded);
      PDEANIM_RETURN_IF_ERROR(emit(&coded_chunk, kChunkMotn, coded, options, cctx.get(), &coded_raw));
    }
    const bool use_coded = options.motn_coding == MotnCoding::Stream ||
                           (options.motn_coding == MotnCoding::Auto && coded_chunk.size() < varint_chunk.size());
    any_v22 = any_v22 || use_coded;
    total_raw = use_coded ? coded_raw : varint_raw;
    const std::vector<uint8_t>& chunk = use_coded ? coded_chunk : varint_chunk;
    file.insert(file.end(), chunk.begin(), chunk.end());
  }
  if (!e.metadata_json.empty()) {
    payload.assign(e.metadata_json.begin(), e.metadata_json.end());
    PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkMeta, payload, options, cctx.get(), &total_raw));
  }
  std::vector<SeekEntry> seek;
  seek.reserve(e.segments.size());
  bool any_q_stream = false;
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
      // (2.2) 'SEGR', where it is smaller still (ties: 'SEGM') and a decoder accepts it.
      std::vector<uint8_t> segr, segr_chunk;
      uint64_t segr_raw = total_raw;
      bool use_segr = false;
      if (options.segr_coding != SegrCoding::Never) {
        encodeSegmentStream(s, &segr);
        if (segmentStreamFits(s, segr)) {
          PDEANIM_RETURN_IF_ERROR(emit(&segr_chunk, kChunkSegr, segr, options, cctx.get(), &segr_raw));
          const size_t segm_size = use_coded ? coded_chunk.size() : planes_chunk.size();
          use_segr = options.segr_coding == SegrCoding::Always || segr_chunk.size() < segm_size;
        }
      }
      const std::vector<uint8_t>& chunk = use_segr ? segr_chunk : (use_coded ? coded_chunk : planes_chunk);
      any_q_stream = any_q_stream || (use_coded && !use_segr);
      any_v22 = any_v22 || use_segr;
      total_raw = use_segr ? segr_raw : (use_coded ? coded_raw : planes_raw);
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
  // 2.2 with a header coding flag (neighbour-rank chains, chain-order parts), a method-1
  // 'TOPO', a range-coded 'MOTN', a 'SEGR' or a 2.2 time kind (HermiteJump, value-only
  // knots), else 2.1 if a 'SEGM' is range coded, else 2.0. ("Version_Minor" is outside
  // every checksum.)
  any_v22 = any_v22 || topo_meshopt || (head.flags & kHeaderCodingFlags) != 0;
  for (const Segment& s : e.segments)
    for (const Term& t : s.terms) any_v22 = any_v22 || timeKindMinVersionMinor(t.time) >= 2;
  storeLE16(file.data() + 10, any_v22 ? 2 : (any_q_stream ? 1 : 0));
  *out = std::move(file);
  return Status();
}

Status topologyChunkBytes(const std::vector<uint32_t>& triangles, const WriteOptions& options, uint64_t* bytes) {
  if (options.zstd_level < 0 || options.zstd_level > ZSTD_maxCLevel())
    return Status(ErrorCode::InvalidArgument, "topologyChunkBytes: zstd_level " + std::to_string(options.zstd_level) +
                                                  " is not in 0.." + std::to_string(ZSTD_maxCLevel()));
  std::unique_ptr<ZSTD_CCtx, CctxDeleter> cctx(ZSTD_createCCtx());
  if (!cctx) return Status(ErrorCode::Internal, "topologyChunkBytes: cannot create a zstd context");
  uint64_t total_raw = 0;
  std::vector<uint8_t> chunk;
  bool meshopt = false;
  PDEANIM_RETURN_IF_ERROR(topoChunk(triangles, options, cctx.get(), &total_raw, &chunk, &meshopt));
  *bytes = chunk.size();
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
