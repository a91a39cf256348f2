// writeEncoded and topologyChunkBytes.
#include <zstd.h>

#include <algorithm>
#include <cmath>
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

// One chunk that the format lets the writer code in several ways: each way is offered in
// turn and the smallest chunk kept (ties: the one offered first), unless an offer is
// forced (WriteOptions), which is then kept over everything offered before it.
struct ChunkChoice {
  std::vector<uint8_t> chunk;  // the chunk kept (header, payload, checksum)
  uint64_t raw = 0;            // the decoded bytes counted up to and with it
  int kept = -1;               // which offer it is (-1: none yet)

  // Emits `payload` as a chunk of `type`, counting from base_raw decoded bytes before it,
  // and keeps it if it is the first offer, forced, or smaller than the chunk kept.
  Status offer(int which, uint32_t type, const std::vector<uint8_t>& payload, bool forced, const WriteOptions& o,
               ZSTD_CCtx* cctx, uint64_t base_raw) {
    std::vector<uint8_t> c;
    uint64_t r = base_raw;
    PDEANIM_RETURN_IF_ERROR(emit(&c, type, payload, o, cctx, &r));
    if (kept < 0 || forced || c.size() < chunk.size()) chunk = std::move(c), raw = r, kept = which;
    return Status();
  }
};

// The 'TOPO' chunk: "Topology_Method" 0 or (2.2) 1, whichever chunk is smaller (ties:
// method 0; options.topo_coding may force one). Method 1 only if meshoptimizer's codec
// gives back exactly these triangles (it may rotate corners).
Status topoChunk(const std::vector<uint32_t>& triangles, const WriteOptions& options, ZSTD_CCtx* cctx,
                 uint64_t* total_raw, std::vector<uint8_t>* chunk, bool* meshopt_used) {
  std::vector<uint8_t> delta, meshopt;
  encodeTopo(triangles, &delta);
  ChunkChoice topo;
  PDEANIM_RETURN_IF_ERROR(topo.offer(0, kChunkTopo, delta, false, options, cctx, *total_raw));
  if (options.topo_coding != TopoCoding::Delta && encodeTopoMeshopt(triangles, &meshopt))
    PDEANIM_RETURN_IF_ERROR(
        topo.offer(1, kChunkTopo, meshopt, options.topo_coding == TopoCoding::Meshopt, options, cctx, *total_raw));
  *total_raw = topo.raw;
  *chunk = std::move(topo.chunk);
  *meshopt_used = topo.kept == 1;
  return Status();
}


// One segment's chunk appended to *file: a 'SEGG', or for a term segment byte planes
// (+ zstd) or the range-coded stream (2.1), whichever chunk is smaller (ties: byte
// planes), so a file is never bigger than with byte planes alone; then (2.2) 'SEGR', where
// it is smaller still (ties: 'SEGM') and a decoder accepts it; (2.4) a 'SEGQ' in its place
// unless options.rans_coding is Never. *kept: 0 planes or grid, 1 coded 'SEGM', 2 'SEGR',
// 3 'SEGQ'.
Status segmentChunk(const Segment& s, const WriteOptions& options, ZSTD_CCtx* cctx, uint64_t* total_raw,
                    std::vector<uint8_t>* file, int* kept) {
  std::vector<uint8_t> payload;
  *kept = 0;
  if (s.grid) {
    encodeGridSegment(s, &payload);
    return emit(file, kChunkSegg, payload, options, cctx, total_raw);
  }
  ChunkChoice seg;
  encodeSegment(s, QCoding::Planes, &payload);
  PDEANIM_RETURN_IF_ERROR(seg.offer(0, kChunkSegm, payload, false, options, cctx, *total_raw));
  std::vector<uint8_t> coded, segr;
  if (options.segm_q_coding != QCodingChoice::Planes) {
    encodeSegment(s, QCoding::Coded, &coded);
    PDEANIM_RETURN_IF_ERROR(
        seg.offer(1, kChunkSegm, coded, options.segm_q_coding == QCodingChoice::Coded, options, cctx, *total_raw));
  }
  if (options.segr_coding != SegrCoding::Never) {
    const bool rans = options.rans_coding != RansCoding::Never;
    if (rans)
      encodeSegmentRans(s, &segr);
    else
      encodeSegmentStream(s, &segr);
    if (segmentStreamFits(s, segr))
      PDEANIM_RETURN_IF_ERROR(seg.offer(rans ? 3 : 2, rans ? kChunkSegq : kChunkSegr, segr,
                                        options.segr_coding == SegrCoding::Always, options, cctx, *total_raw));
  }
  *kept = seg.kept;
  *total_raw = seg.raw;
  file->insert(file->end(), seg.chunk.begin(), seg.chunk.end());
  return Status();
}

}  // namespace

struct SegmentedWriter::State {
  WriteOptions options;
  std::unique_ptr<ZSTD_CCtx, CctxDeleter> cctx;
  std::vector<uint8_t> file;
  uint64_t total_raw = 0;
  bool any_v22 = false, any_q_stream = false, any_v24 = false;
  Header head;                 // as written in 'HEAD' (with the coding flags)
  uint64_t head_offset = 0;    // of the 'HEAD' chunk
  std::vector<SeekEntry> seek;
  std::vector<std::pair<double, double>> spans;  // the static part's segment times
};

SegmentedWriter::SegmentedWriter() = default;
SegmentedWriter::~SegmentedWriter() = default;

Status SegmentedWriter::begin(const Encoded& e, const WriteOptions& options) {
  st_.reset();
  if (options.zstd_level < 0 || options.zstd_level > ZSTD_maxCLevel())
    return Status(ErrorCode::InvalidArgument, "writeEncoded: zstd_level " + std::to_string(options.zstd_level) +
                                                  " is not in 0.." + std::to_string(ZSTD_maxCLevel()));
  const Status valid = validateEncoded(e, Limits());
  if (!valid.ok())
    return Status(valid.code() == ErrorCode::LimitExceeded ? ErrorCode::LimitExceeded : ErrorCode::InvalidArgument,
                  "writeEncoded: invalid Encoded: " + valid.message());
  auto state = std::make_unique<State>();
  state->options = options;
  state->cctx.reset(ZSTD_createCCtx());
  if (!state->cctx) return Status(ErrorCode::Internal, "writeEncoded: cannot create a zstd context");
  ZSTD_CCtx* ctx = state->cctx.get();
  std::vector<uint8_t>& file = state->file;
  std::vector<uint8_t> payload;
  uint64_t& total_raw = state->total_raw;
  bool& any_v22 = state->any_v22;  // something only 2.2 defines: a "Motion_Stream", ...
  appendFileHeader(&file);

  // 'CRVS' first, as the header announces its coding: vertex deltas or (2.2) neighbour
  // ranks, whichever chunk is smaller (ties: deltas).
  ChunkChoice crvs;
  {
    std::vector<uint8_t> deltas, ranks;
    if (options.chain_coding != ChainCoding::Neighbours) {
      encodeCurves(e.curves, &deltas);
      PDEANIM_RETURN_IF_ERROR(crvs.offer(0, kChunkCrvs, deltas, false, options, ctx, 0));
    }
    if (options.chain_coding != ChainCoding::Deltas) {
      encodeCurves(e.curves, &e.triangles, e.header.vertex_count, &ranks);
      PDEANIM_RETURN_IF_ERROR(crvs.offer(1, kChunkCrvs, ranks, options.chain_coding == ChainCoding::Neighbours,
                                         options, ctx, 0));
    }
  }
  const bool neighbour_chains = crvs.kept == 1;
  // 'PART' likewise: "Vertex_Parts" in vertex order or (2.2) chain order.
  ChunkChoice part;
  if (!e.motion.empty()) {
    std::vector<uint8_t> by_vertex, by_chain;
    encodeParts(e.motion, &by_vertex);
    PDEANIM_RETURN_IF_ERROR(part.offer(0, kChunkPart, by_vertex, false, options, ctx, 0));
    if (options.part_order != PartOrder::Vertices) {
      encodeParts(e.motion, &e.curves, &by_chain);
      PDEANIM_RETURN_IF_ERROR(
          part.offer(1, kChunkPart, by_chain, options.part_order == PartOrder::Chains, options, ctx, 0));
    }
  }
  const bool chain_order_parts = part.kept == 1;
  // Static part first (spec "File structure"), so a stream can start playing after it
  // and the first segment.
  Header head = e.header;
  if (neighbour_chains) head.flags |= kHeaderFlagNeighbourChains;
  if (chain_order_parts) head.flags |= kHeaderFlagChainOrderParts;
  encodeHead(head, &payload);
  state->head = head;
  state->head_offset = file.size();
  PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkHead, payload, options, ctx, &total_raw));
  bool topo_meshopt = false;
  {
    std::vector<uint8_t> chunk;
    PDEANIM_RETURN_IF_ERROR(topoChunk(e.triangles, options, ctx, &total_raw, &chunk, &topo_meshopt));
    any_v22 = any_v22 || topo_meshopt;
    file.insert(file.end(), chunk.begin(), chunk.end());
  }
  total_raw += crvs.raw;
  if (total_raw > Limits().max_total_decoded_bytes)
    return Status(ErrorCode::LimitExceeded, "writeEncoded: the chunks exceed the default reader limits");
  file.insert(file.end(), crvs.chunk.begin(), crvs.chunk.end());
  payload.clear();
  encodeParams(e.curves, &payload);
  PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkParm, payload, options, ctx, &total_raw));
  payload.clear();
  encodeDetail(e.curves, &payload);
  PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkDetl, payload, options, ctx, &total_raw));
  if (!e.motion.empty()) {  // 2.0 motion frames: 'PART' then 'MOTN'
    total_raw += part.raw;
    file.insert(file.end(), part.chunk.begin(), part.chunk.end());
    // Varint residuals (+ zstd), the range-coded stream (2.2) or rANS (2.4), whichever chunk is
    // smaller (ties: varints).
    ChunkChoice motn;
    std::vector<uint8_t> varints, coded;
    if (options.motn_coding != MotionCodingChoice::Stream) {
      encodeMotion(e.motion, MotionCoding::Varints, &varints);
      PDEANIM_RETURN_IF_ERROR(motn.offer(0, kChunkMotn, varints, false, options, ctx, total_raw));
    }
    // (2.4) "Motion_Rans" too unless options.rans_coding is Never; forced (Stream), it is
    // the one written. On PBD scenes the range-coded stream is often the smaller.
    const bool rans = options.rans_coding != RansCoding::Never;
    if (options.motn_coding == MotionCodingChoice::Auto || (options.motn_coding == MotionCodingChoice::Stream && !rans)) {
      encodeMotion(e.motion, MotionCoding::Stream, &coded);
      PDEANIM_RETURN_IF_ERROR(motn.offer(1, kChunkMotn, coded, options.motn_coding == MotionCodingChoice::Stream,
                                         options, ctx, total_raw));
    }
    if (options.motn_coding != MotionCodingChoice::Varints && rans) {
      std::vector<uint8_t> rans_coded;
      encodeMotion(e.motion, MotionCoding::Rans, &rans_coded);
      PDEANIM_RETURN_IF_ERROR(motn.offer(2, kChunkMotn, rans_coded, options.motn_coding == MotionCodingChoice::Stream,
                                         options, ctx, total_raw));
    }
    any_v22 = any_v22 || motn.kept == 1;
    state->any_v24 = state->any_v24 || motn.kept == 2;
    total_raw = motn.raw;
    file.insert(file.end(), motn.chunk.begin(), motn.chunk.end());
  }
  if ((e.header.flags & kHeaderFlagFrameInterpolation) != 0) {  // spec §8.14: present iff the flag is set
    payload.clear();
    encodeCuts(e.cuts, &payload);
    PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkCuts, payload, options, ctx, &total_raw));
  }
  if (!e.metadata_json.empty()) {
    payload.assign(e.metadata_json.begin(), e.metadata_json.end());
    PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkMeta, payload, options, ctx, &total_raw));
  }
  for (const Segment& s : e.segments) state->spans.push_back({s.t0, s.t1});
  st_ = std::move(state);
  return Status();
}

Status SegmentedWriter::addSegment(const Segment& s) {
  if (!st_) return Status(ErrorCode::InvalidArgument, "SegmentedWriter: addSegment before begin");
  State& st = *st_;
  const size_t i = st.seek.size();
  if (i >= st.spans.size() || st.spans[i].first != s.t0 || st.spans[i].second != s.t1)
    return Status(ErrorCode::InvalidArgument, "SegmentedWriter: segment " + std::to_string(i) +
                                                  " is not the static part's next segment");
  SeekEntry entry;
  entry.t0 = s.t0;
  entry.t1 = s.t1;
  entry.offset = st.file.size();
  int kept = 0;
  PDEANIM_RETURN_IF_ERROR(segmentChunk(s, st.options, st.cctx.get(), &st.total_raw, &st.file, &kept));
  st.any_q_stream = st.any_q_stream || kept == 1;
  st.any_v22 = st.any_v22 || kept == 2;
  st.any_v24 = st.any_v24 || kept == 3;
  for (const Term& t : s.terms) st.any_v22 = st.any_v22 || timeKindMinVersionMinor(t.time) >= 2;
  entry.size = static_cast<uint32_t>(st.file.size() - entry.offset);
  st.seek.push_back(entry);
  return Status();
}

Status SegmentedWriter::finish(float max_error, std::vector<uint8_t>* out) {
  if (!st_) return Status(ErrorCode::InvalidArgument, "SegmentedWriter: finish before begin");
  State& st = *st_;
  if (st.seek.size() != st.spans.size())
    return Status(ErrorCode::InvalidArgument, "SegmentedWriter: " + std::to_string(st.seek.size()) + " of " +
                                                  std::to_string(st.spans.size()) + " segments added");
  if (!(std::isfinite(max_error) && max_error >= 0))
    return Status(ErrorCode::InvalidArgument, "SegmentedWriter: max_error must be finite and >= 0");
  std::vector<uint8_t>& file = st.file;
  if (max_error != st.head.max_error) {  // 'HEAD' is raw and of fixed size: rewritten in place
    st.head.max_error = max_error;
    std::vector<uint8_t> payload, chunk;
    encodeHead(st.head, &payload);
    PDEANIM_RETURN_IF_ERROR(appendChunk(&chunk, kChunkHead, payload, 0, st.cctx.get()));
    std::copy(chunk.begin(), chunk.end(), file.begin() + static_cast<std::ptrdiff_t>(st.head_offset));
  }
  const uint64_t seek_offset = file.size();
  std::vector<uint8_t> payload;
  encodeSeek(st.seek, &payload);
  PDEANIM_RETURN_IF_ERROR(emit(&file, kChunkSeek, payload, st.options, st.cctx.get(), &st.total_raw));
  appendFooter(&file, seek_offset, static_cast<uint32_t>(file.size() - seek_offset));
  // A file has the lowest minor version that defines what it holds (spec "Versions"):
  // 2.4 with a 'SEGQ' or a "Motion_Coding" 4 'MOTN', else 2.3 with header flag bit 3 (frame interpolation; 'CUTS' needs it), else 2.2 with a header coding flag (neighbour-rank chains, chain-order parts), a method-1
  // 'TOPO', a range-coded 'MOTN', a 'SEGR' or a 2.2 time kind (HermiteJump, value-only
  // knots), else 2.1 if a 'SEGM' is range coded, else 2.0. ("Version_Minor" is outside
  // every checksum.)
  const bool any_v22 = st.any_v22 || (st.head.flags & kHeaderCodingFlags) != 0;
  const bool v23 = (st.head.flags & kHeaderFlagFrameInterpolation) != 0;
  storeLE16(file.data() + 10, st.any_v24 ? 4 : v23 ? 3 : any_v22 ? 2 : (st.any_q_stream ? 1 : 0));
  *out = std::move(file);
  st_.reset();
  return Status();
}

Status writeEncoded(const Encoded& e, const WriteOptions& options, std::vector<uint8_t>* out) {
  SegmentedWriter w;
  PDEANIM_RETURN_IF_ERROR(w.begin(e, options));
  for (const Segment& s : e.segments) PDEANIM_RETURN_IF_ERROR(w.addSegment(s));
  return w.finish(e.header.max_error, out);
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

Status segmentChunkBytes(const Segment& segment, const WriteOptions& options, uint64_t* bytes,
                         std::vector<uint8_t>* out) {
  if (options.zstd_level < 0 || options.zstd_level > ZSTD_maxCLevel())
    return Status(ErrorCode::InvalidArgument, "segmentChunkBytes: zstd_level " + std::to_string(options.zstd_level) +
                                                  " is not in 0.." + std::to_string(ZSTD_maxCLevel()));
  std::unique_ptr<ZSTD_CCtx, CctxDeleter> cctx(ZSTD_createCCtx());
  if (!cctx) return Status(ErrorCode::Internal, "segmentChunkBytes: cannot create a zstd context");
  uint64_t total_raw = 0;
  std::vector<uint8_t> chunk;
  int kept = 0;
  PDEANIM_RETURN_IF_ERROR(segmentChunk(segment, options, cctx.get(), &total_raw, &chunk, &kept));
  *bytes = chunk.size();
  if (out) *out = std::move(chunk);
  return Status();
}

}  // namespace pdeanim
