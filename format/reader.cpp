// readEncoded, listChunks, readFile, RandomAccessReader, and the small pure helpers of the
// public header (encodedEqual, segmentForTime).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "format/assemble.h"
#include "format/bytes.h"
#include "format/chunks.h"
#include "format/payloads.h"
#include "format/term_coding.h"
#include "format/grid_frame_reader.h"
#include "format/pdeanim_format.h"
#include "format/validate.h"

namespace pdeanim {
namespace {

ChunkInfo chunkInfoAt(const ChunkHeader& h, uint64_t offset) {
  ChunkInfo info;
  info.type = h.type;
  info.flags = h.flags;
  info.offset = offset;
  info.stored_size = h.stored_size;
  info.raw_size = h.raw_size;
  return info;
}

// Walks a complete file: file header, then chunks from offset 16 through 'SEEK', then
// the footer, which must end the data. For each chunk, in this order (the same order as
// StreamReader, so both report the same error for the same bytes): header checks, the
// total raw-size limit, bounds, checksum; then visit(info, header, chunk_bytes).
template <typename Visit>
Status walkFile(const uint8_t* data, size_t size, const Limits& limits, Visit visit) {
  PDEANIM_RETURN_IF_ERROR(parseFileHeader(data, size));
  uint64_t offset = kFileHeaderSize, total_raw = 0;
  while (true) {
    if (size - offset < kChunkHeaderSize)
      return Status(ErrorCode::Truncated, "chunk at offset " + std::to_string(offset) +
                                              ": file ends inside the chunk header (no 'SEEK' chunk and footer)");
    ChunkHeader h;
    PDEANIM_RETURN_IF_ERROR(parseChunkHeader(data + offset, offset, limits, &h));
    total_raw += h.raw_size;
    if (total_raw > limits.max_total_decoded_bytes)
      return Status(ErrorCode::LimitExceeded, chunkContext(h.type, offset) + ": decoded size exceeds the limit of " +
                                                  std::to_string(limits.max_total_decoded_bytes) + " bytes");
    if (h.totalSize() > size - offset)
      return Status(ErrorCode::Truncated, chunkContext(h.type, offset) + ": file ends inside the chunk (" +
                                              std::to_string(h.totalSize()) + " bytes, " +
                                              std::to_string(size - offset) + " left)");
    PDEANIM_RETURN_IF_ERROR(verifyChunkChecksum(data + offset, h, offset));
    const ChunkInfo info = chunkInfoAt(h, offset);
    PDEANIM_RETURN_IF_ERROR(visit(info, h, data + offset));
    offset += h.totalSize();
    if (h.type == kChunkSeek) {
      if (size - offset < kFooterSize)
        return Status(ErrorCode::Truncated, "footer at offset " + std::to_string(offset) + ": file ends inside the footer");
      Footer f;
      PDEANIM_RETURN_IF_ERROR(parseFooter(data + offset, offset, &f));
      if (f.seek_offset != info.offset || f.seek_size != info.totalSize())
        return Status(ErrorCode::Corrupt, "footer at offset " + std::to_string(offset) +
                                              ": does not point at the 'SEEK' chunk at offset " +
                                              std::to_string(info.offset));
      offset += kFooterSize;
      if (offset != size)
        return Status(ErrorCode::Corrupt, std::to_string(size - offset) + " trailing bytes after the footer at offset " +
                                              std::to_string(offset));
      return Status();
    }
  }
}

template <typename T>
bool sameBits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

bool sameHeader(const Header& a, const Header& b) {
  return a.flags == b.flags && a.vertex_count == b.vertex_count && a.triangle_count == b.triangle_count &&
         a.curve_count == b.curve_count && a.segment_count == b.segment_count && a.frame_count == b.frame_count &&
         doubleBits(a.fps) == doubleBits(b.fps) && doubleBits(a.t_start) == doubleBits(b.t_start) &&
         doubleBits(a.t_end) == doubleBits(b.t_end) && sameBits(a.bbox_min, b.bbox_min) &&
         sameBits(a.bbox_max, b.bbox_max) && floatBits(a.max_error) == floatBits(b.max_error) &&
         floatBits(a.error_bound) == floatBits(b.error_bound) && a.u_bits == b.u_bits && a.param == b.param;
}

bool sameCurve(const Curve& a, const Curve& b) {
  if (a.vertices != b.vertices || a.param != b.param || a.uq != b.uq || a.offset_exp != b.offset_exp ||
      a.offsets != b.offsets)
    return false;
  for (int x = 0; x < 3; ++x) {
    if (a.bases[x].size() != b.bases[x].size()) return false;
    for (size_t i = 0; i < a.bases[x].size(); ++i)
      if (a.bases[x][i].kind != b.bases[x][i].kind || floatBits(a.bases[x][i].k) != floatBits(b.bases[x][i].k))
        return false;
  }
  return true;
}

bool sameMotion(const Motion& a, const Motion& b) {
  return a.part_count == b.part_count && a.knot_count == b.knot_count && a.knot_step == b.knot_step && a.vertex_part == b.vertex_part &&
         sameBits(a.pivot.size(), b.pivot.size()) &&
         (a.pivot.empty() || std::memcmp(a.pivot.data(), b.pivot.data(), a.pivot.size() * sizeof(a.pivot[0])) == 0) &&
         a.rot_exp == b.rot_exp && a.trans_exp == b.trans_exp && a.rot == b.rot && a.trans == b.trans;
}

bool sameSegment(const Segment& a, const Segment& b) {
  if (a.grid != b.grid || floatBits(a.grid_step) != floatBits(b.grid_step) || a.grid_predictor != b.grid_predictor ||
      a.grid_q != b.grid_q)
    return false;
  if (doubleBits(a.t0) != doubleBits(b.t0) || doubleBits(a.t1) != doubleBits(b.t1) ||
      a.frame_begin != b.frame_begin || a.frame_end != b.frame_end || a.term_offsets != b.term_offsets ||
      a.terms.size() != b.terms.size())
    return false;
  for (size_t i = 0; i < a.terms.size(); ++i) {
    const Term& x = a.terms[i];
    const Term& y = b.terms[i];
    if (x.basis != y.basis || x.time != y.time || floatBits(x.m) != floatBits(y.m) || x.step_exp != y.step_exp ||
        x.q != y.q)
      return false;
  }
  return true;
}

// Largest i with t0(i) <= t after clamping t to [t0(0), t1(n-1)]; NaN -> 0.
template <typename T0, typename T1>
size_t findByTime(size_t n, double t, T0 t0, T1 t1) {
  if (n == 0 || std::isnan(t)) return 0;
  if (t < t0(0)) t = t0(0);
  if (t > t1(n - 1)) t = t1(n - 1);
  size_t lo = 0, hi = n;  // invariant: t0(lo) <= t, and t0(hi) > t or hi == n
  while (hi - lo > 1) {
    const size_t mid = lo + (hi - lo) / 2;
    if (t0(mid) <= t) lo = mid; else hi = mid;
  }
  return lo;
}

}  // namespace

Status readEncoded(const uint8_t* data, size_t size, Encoded* out, const Limits& limits) {
  if (data == nullptr && size != 0) return Status(ErrorCode::InvalidArgument, "readEncoded: null data");
  detail::Assembler assembler(limits);
  std::vector<uint8_t> storage;
  PDEANIM_RETURN_IF_ERROR(walkFile(data, size, limits, [&](const ChunkInfo& info, const ChunkHeader& h, const uint8_t* chunk) {
    assembler.setVersionMinor(versionMinor(data));  // walkFile parsed the file header
    const uint8_t* payload = nullptr;
    PDEANIM_RETURN_IF_ERROR(chunkPayload(chunk, h, info.offset, &storage, &payload));
    return assembler.onChunk(info, payload);
  }));
  PDEANIM_RETURN_IF_ERROR(assembler.onEnd());
  *out = std::move(assembler.mutableEncoded());
  return Status();
}

Status listChunks(const uint8_t* data, size_t size, std::vector<ChunkInfo>* out, const Limits& limits) {
  out->clear();
  if (data == nullptr && size != 0) return Status(ErrorCode::InvalidArgument, "listChunks: null data");
  return walkFile(data, size, limits, [&](const ChunkInfo& info, const ChunkHeader&, const uint8_t*) {
    out->push_back(info);
    return Status();
  });
}

Status measureFile(const uint8_t* data, size_t size, FileBytes* out, const Limits& limits) {
  *out = FileBytes();
  std::vector<ChunkInfo> chunks;
  PDEANIM_RETURN_IF_ERROR(listChunks(data, size, &chunks, limits));
  out->header = kFileHeaderSize + kFooterSize;
  for (const ChunkInfo& c : chunks) {
    const uint64_t n = c.totalSize();
    switch (c.type) {
      case kChunkHead: out->header += n; break;
      case kChunkTopo: out->topology += n; break;
      case kChunkCrvs: out->curves += n; break;
      case kChunkParm: out->parameters += n; break;
      case kChunkDetl: out->detail += n; break;
      case kChunkPart: case kChunkMotn: out->motion += n; break;
      case kChunkCuts: out->cuts += n; break;
      case kChunkSegm: case kChunkSegg: case kChunkSegr: case kChunkSegq: out->coefficients += n; break;
      case kChunkMeta: out->metadata += n; break;
      case kChunkSeek: out->seek += n; break;
      default: out->other += n; break;
    }
  }
  return Status();
}

Status readFile(const std::string& path, std::vector<uint8_t>* out) {
  out->clear();
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Status(ErrorCode::Io, "cannot open '" + path + "': " + std::strerror(errno));
  struct stat st;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return Status(ErrorCode::Io, "'" + path + "' is not a readable regular file");
  }
  out->resize(static_cast<size_t>(st.st_size));
  size_t got = 0;
  while (got < out->size()) {
    const ssize_t n = ::read(fd, out->data() + got, out->size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      ::close(fd);
      out->clear();
      return Status(ErrorCode::Io, "cannot read '" + path + "': " + (n == 0 ? "file shrank while reading" : std::strerror(err)));
    }
    got += static_cast<size_t>(n);
  }
  ::close(fd);
  return Status();
}

bool encodedEqual(const Encoded& a, const Encoded& b) {
  if (!sameHeader(a.header, b.header) || a.triangles != b.triangles || a.metadata_json != b.metadata_json || a.cuts != b.cuts ||
      a.curves.size() != b.curves.size() || a.segments.size() != b.segments.size() || !sameMotion(a.motion, b.motion))
    return false;
  for (size_t i = 0; i < a.curves.size(); ++i)
    if (!sameCurve(a.curves[i], b.curves[i])) return false;
  for (size_t i = 0; i < a.segments.size(); ++i)
    if (!sameSegment(a.segments[i], b.segments[i])) return false;
  return true;
}

size_t segmentForTime(const std::vector<Segment>& s, double t) {
  return findByTime(s.size(), t, [&](size_t i) { return s[i].t0; }, [&](size_t i) { return s[i].t1; });
}

// --- RandomAccessReader -------------------------------------------------------------------------

Status RandomAccessReader::open(const uint8_t* data, size_t size, const Limits& limits) {
  open_ = verified_ = false;
  static_ = Encoded();
  basis_counts_.clear();
  seek_.clear();
  topo_offset_ = motn_offset_ = 0;
  data_ = data;
  size_ = size;
  limits_ = limits;
  if (data == nullptr && size != 0) return Status(ErrorCode::InvalidArgument, "RandomAccessReader::open: null data");
  PDEANIM_RETURN_IF_ERROR(parseFileHeader(data, size));
  if (size < kFileHeaderSize + kFooterSize)
    return Status(ErrorCode::Truncated, "file of " + std::to_string(size) + " bytes is too short for a footer");

  // "Footer": the last 24 bytes. A file without it is truncated or has trailing bytes.
  const uint64_t footer_offset = size - kFooterSize;
  Footer f;
  Status fs = parseFooter(data + footer_offset, footer_offset, &f);
  if (!fs.ok())
    return Status(fs.code(), fs.message() + " (the file is truncated, has trailing bytes, or is damaged)");
  if (f.seek_offset < kFileHeaderSize || f.seek_offset > footer_offset || footer_offset - f.seek_offset != f.seek_size)
    return Status(ErrorCode::Corrupt, "footer at offset " + std::to_string(footer_offset) +
                                          ": 'SEEK' chunk offset/size do not end at the footer");
  ChunkHeader seek_header;
  PDEANIM_RETURN_IF_ERROR(readChunkAt(data, size, f.seek_offset, limits, &seek_header));
  const std::string seek_where = chunkContext(seek_header.type, f.seek_offset);
  if (seek_header.type != kChunkSeek || seek_header.totalSize() != f.seek_size)
    return Status(ErrorCode::Corrupt, seek_where + ": the footer points at a chunk that is not the 'SEEK' chunk");
  if ((seek_header.flags & kChunkFlagZstd) != 0)
    return Status(ErrorCode::Corrupt, seek_where + ": must be stored uncompressed");

  // Static chunks: from the file header up to the first 'SEGM' (whose header is only peeked).
  version_minor_ = versionMinor(data);
  detail::Assembler assembler(limits);
  assembler.setVersionMinor(versionMinor(data));
  std::vector<uint8_t> storage;
  uint64_t offset = kFileHeaderSize, total_raw = 0;
  while (true) {
    if (offset >= f.seek_offset)
      return Status(ErrorCode::Corrupt, "no 'SEGM' chunk before the 'SEEK' chunk at offset " + std::to_string(f.seek_offset));
    if (f.seek_offset - offset >= kChunkHeaderSize && chunkIsSegment(loadLE32(data + offset))) break;
    ChunkHeader h;
    PDEANIM_RETURN_IF_ERROR(readChunkAt(data, f.seek_offset, offset, limits, &h));  // must end before 'SEEK'
    total_raw += h.raw_size;
    if (total_raw > limits.max_total_decoded_bytes)
      return Status(ErrorCode::LimitExceeded, chunkContext(h.type, offset) + ": decoded size exceeds the limit");
    const uint8_t* payload = nullptr;
    PDEANIM_RETURN_IF_ERROR(chunkPayload(data + offset, h, offset, &storage, &payload));
    const ChunkInfo info = chunkInfoAt(h, offset);
    PDEANIM_RETURN_IF_ERROR(assembler.onChunk(info, payload));
    if (h.type == kChunkTopo) topo_offset_ = offset;
    if (h.type == kChunkMotn) motn_offset_ = offset;
    offset += h.totalSize();
  }
  if (!assembler.staticReady())
    return Status(ErrorCode::Corrupt, chunkContext(loadLE32(data + offset), offset) +
                                          ": before 'HEAD', 'TOPO', 'CRVS', 'PARM' and 'DETL' (and 'MOTN' after 'PART', 'CUTS' with frame interpolation)");
  static_ = std::move(assembler.mutableEncoded());
  const Header& h = static_.header;
  // What loadSegment validates a segment against (kept when the static part is released).
  basis_counts_.resize(3 * static_.curves.size());
  for (size_t c = 0; c < static_.curves.size(); ++c)
    for (int a = 0; a < 3; ++a) basis_counts_[3 * c + a] = static_cast<uint16_t>(static_.curves[c].bases[a].size());

  // "Seek table": one entry per segment, tiling [first 'SEGM', 'SEEK') in time order.
  const uint8_t* payload = nullptr;
  PDEANIM_RETURN_IF_ERROR(chunkPayload(data + f.seek_offset, seek_header, f.seek_offset, &storage, &payload));
  PDEANIM_RETURN_IF_ERROR(withContext(decodeSeek(payload, seek_header.raw_size, h, &seek_), seek_where));
  uint64_t next = offset;  // the first 'SEGM' chunk
  for (size_t i = 0; i < seek_.size(); ++i) {
    const SeekEntry& e = seek_[i];
    const std::string where = seek_where + ": entry " + std::to_string(i);
    if (i == 0 ? e.offset != next : e.offset < next)
      return Status(ErrorCode::Corrupt, where + ": offset " + std::to_string(e.offset) + " is not where the segment can start");
    if (e.size < kChunkHeaderSize + kChunkTrailerSize || e.size > f.seek_offset || e.offset > f.seek_offset - e.size)
      return Status(ErrorCode::Corrupt, where + ": chunk does not fit before the 'SEEK' chunk");
    next = e.offset + e.size;
    if (!std::isfinite(e.t0) || !std::isfinite(e.t1) || e.t0 > e.t1 || (e.t0 == e.t1 && seek_.size() != 1))
      return Status(ErrorCode::Corrupt, where + ": t0, t1 are not finite with t0 < t1 (or t0 == t1 for a single segment)");
    if (i == 0 ? e.t0 != h.t_start : e.t0 != seek_[i - 1].t1)
      return Status(ErrorCode::Corrupt, where + ": segments are not contiguous from t_start");
    if (i + 1 == seek_.size() && e.t1 != h.t_end)
      return Status(ErrorCode::Corrupt, where + ": last segment does not end at t_end");
  }
  open_ = true;
  return Status();
}

size_t RandomAccessReader::findSegment(double t) const {
  return findByTime(seek_.size(), t, [&](size_t i) { return seek_[i].t0; }, [&](size_t i) { return seek_[i].t1; });
}

DecodeScratch::DecodeScratch() : buffers_(new DecodeBuffers()) {}
DecodeScratch::~DecodeScratch() = default;
DecodeScratch::DecodeScratch(DecodeScratch&&) noexcept = default;
DecodeScratch& DecodeScratch::operator=(DecodeScratch&&) noexcept = default;
size_t DecodeScratch::heldBytes() const { return buffers_ ? buffers_->heldBytes() : 0; }
void DecodeScratch::release() { buffers_.reset(new DecodeBuffers()); }

Status RandomAccessReader::loadSegment(size_t index, Segment* out) const {
  DecodeScratch scratch;
  return loadSegment(index, out, &scratch);
}

Status RandomAccessReader::loadSegment(size_t index, Segment* out, DecodeScratch* scratch) const {
  if (!open_) return Status(ErrorCode::InvalidArgument, "RandomAccessReader::loadSegment: index is not open");
  if (index >= seek_.size())
    return Status(ErrorCode::InvalidArgument, "RandomAccessReader::loadSegment: segment " + std::to_string(index) + " of " +
                                                  std::to_string(seek_.size()));
  const SeekEntry& e = seek_[index];
  ChunkHeader h;
  PDEANIM_RETURN_IF_ERROR(readChunkAt(data_, size_, e.offset, limits_, &h));
  // Named by its real type ('SEGM', 'SEGG', 'SEGR' or 'SEGQ'), as readEncoded names it.
  const std::string where = chunkContext(h.type, e.offset, static_cast<long>(index));
  if (!chunkIsSegment(h.type) || h.totalSize() != e.size)
    return Status(ErrorCode::Corrupt, where + ": the seek table entry does not point at a 'SEGM', 'SEGG', 'SEGR' or 'SEGQ' chunk of " +
                                          std::to_string(e.size) + " bytes");
  std::vector<uint8_t> storage;
  const uint8_t* payload = nullptr;
  PDEANIM_RETURN_IF_ERROR(chunkPayload(data_ + e.offset, h, e.offset, &storage, &payload));
  Segment s;
  if (h.type == kChunkSegg)
    PDEANIM_RETURN_IF_ERROR(withContext(decodeGridSegment(payload, h.raw_size, static_.header, &s), where));
  else if (h.type == kChunkSegr || h.type == kChunkSegq)
    PDEANIM_RETURN_IF_ERROR(withContext(decodeCodedSegmentChecked(h.type, payload, h.raw_size, static_.header.curve_count,
                                                                  limits_, version_minor_, &s, scratch->buffers()),
                                        where));
  else
    PDEANIM_RETURN_IF_ERROR(withContext(decodeSegment(payload, h.raw_size, static_.header.curve_count, limits_, version_minor_,
                                                      &s, nullptr, scratch->buffers()), where));
  // The previous segment is not read (random access touches one chunk), so the
  // HermiteCont checks that need it are left to readEncoded / StreamDecoder.
  if (!verified_)
    PDEANIM_RETURN_IF_ERROR(withContext(validateSegment(static_.header, basis_counts_, s, index, nullptr, limits_), where));
  if (doubleBits(s.t0) != doubleBits(e.t0) || doubleBits(s.t1) != doubleBits(e.t1))
    return Status(ErrorCode::Corrupt, where + ": t0, t1 differ from the seek table");
  *out = std::move(s);
  return Status();
}

bool RandomAccessReader::segmentIsGrid(size_t index) const {
  // open() checked that every entry's chunk lies inside the file.
  return open_ && index < seek_.size() && loadLE32(data_ + seek_[index].offset) == kChunkSegg;
}

Status RandomAccessReader::loadGridSegment(size_t index, GridFrameReader* out, double until) const {
  if (!open_) return Status(ErrorCode::InvalidArgument, "RandomAccessReader::loadGridSegment: index is not open");
  if (index >= seek_.size())
    return Status(ErrorCode::InvalidArgument, "RandomAccessReader::loadGridSegment: segment " + std::to_string(index) + " of " +
                                                  std::to_string(seek_.size()));
  const SeekEntry& e = seek_[index];
  ChunkHeader h;
  PDEANIM_RETURN_IF_ERROR(readChunkAt(data_, size_, e.offset, limits_, &h));
  const std::string where = chunkContext(h.type, e.offset, static_cast<long>(index));
  if (h.type != kChunkSegg || h.totalSize() != e.size)
    return Status(ErrorCode::Corrupt, where + ": the seek table entry does not point at a 'SEGG' chunk of " +
                                          std::to_string(e.size) + " bytes");
  GridFrameReader g;
  std::vector<uint8_t> storage;  // a compressed chunk's payload, while it is packed
  const uint8_t* payload = nullptr;
  PDEANIM_RETURN_IF_ERROR(chunkPayload(data_ + e.offset, h, e.offset, &storage, &payload));
  // The fields as decodeGridSegment reads and validateSegment checks them.
  const Header& hd = static_.header;
  Segment& s = g.seg_;
  ByteReader r(payload, h.raw_size);
  r.f64(&s.t0);
  r.f64(&s.t1);
  r.le32(&s.frame_begin);
  r.le32(&s.frame_end);
  r.f32(&s.grid_step);
  r.u8(&s.grid_predictor);
  if (!r.ok()) return withContext(r.status(), where);
  if (s.frame_begin > s.frame_end || s.frame_end >= hd.frame_count)
    return Status(ErrorCode::Corrupt, where + ": frame range is not inside [0, frame_count)");
  if (s.grid_predictor < 1 || s.grid_predictor > 4)
    return Status(ErrorCode::Corrupt, where + ": grid predictor is not 1 to 4");
  if (!(s.grid_step >= kGridMinStep && s.grid_step <= kGridMaxStep))
    return Status(ErrorCode::Corrupt, where + ": grid step is not a finite number in [2^-40, 2^30]");
  const uint64_t values = 3ull * hd.vertex_count * (uint64_t(s.frame_end) - s.frame_begin + 1);
  if (!r.need(values, "grid positions")) return withContext(r.status(), where);  // a byte per value at least
  if (doubleBits(s.t0) != doubleBits(e.t0) || doubleBits(s.t1) != doubleBits(e.t1))
    return Status(ErrorCode::Corrupt, where + ": t0, t1 differ from the seek table");
  s.grid = true;
  g.vertex_count_ = hd.vertex_count;
  g.residual_bytes_ = r.remaining();
  const uint32_t frames = g.frameCount();
  g.frames_held_ = frames;
  if (storage.empty()) {
    g.file_residuals_ = payload + GridFrameReader::kResidualsAt;  // read in the file
  } else {
    // Frames up to the one after `until`'s (evaluateGrid interpolates between frames
    // floor((t - t_start) fps) and the next), with a frame of margin for rounding.
    if (until < std::numeric_limits<double>::infinity()) {
      const double last = std::ceil((until - hd.t_start) * hd.fps) + 2.0 - s.frame_begin;
      if (!(last >= 1.0)) g.frames_held_ = std::min<uint32_t>(2, frames);
      else if (last < frames - 1.0) g.frames_held_ = static_cast<uint32_t>(last) + 1;
    }
    const uint64_t held = 3ull * hd.vertex_count * g.frames_held_;
    PDEANIM_RETURN_IF_ERROR(withContext(g.pack(payload + GridFrameReader::kResidualsAt, r.remaining(), values, held), where));
  }
  g.load_bytes_ = storage.size() + g.packed_.size();
  *out = std::move(g);
  return Status();
}

Status GridFrameReader::pack(const uint8_t* residuals, size_t size, uint64_t values, uint64_t held) {
  ByteReader r(residuals, size);
  std::vector<uint8_t> out;
  out.reserve(static_cast<size_t>(std::min<uint64_t>(size, held * 4) / 2 + 16));
  for (uint64_t i = 0; i < held; i += kPackBlock) {
    const uint32_t n = static_cast<uint32_t>(std::min<uint64_t>(kPackBlock, held - i));
    uint32_t z[kPackBlock];
    uint32_t any = 0;
    for (uint32_t j = 0; j < n; ++j) {
      if (!r.varint(&z[j])) return withContext(r.status(), "Grid_Residuals");
      any |= z[j];
    }
    const uint32_t w = any ? 32 - static_cast<uint32_t>(__builtin_clz(any)) : 0;
    out.push_back(static_cast<uint8_t>(w));
    uint64_t acc = 0;
    uint32_t bits = 0;
    for (uint32_t j = 0; j < n; ++j) {  // LSB first
      acc |= static_cast<uint64_t>(z[j]) << bits;
      bits += w;
      for (; bits >= 8; bits -= 8, acc >>= 8) out.push_back(static_cast<uint8_t>(acc));
    }
    if (bits > 0) out.push_back(static_cast<uint8_t>(acc));
  }
  if (held == values && !r.atEnd())
    return Status(ErrorCode::Corrupt, std::to_string(r.remaining()) + " bytes after the grid segment's last value");
  out.resize(out.size() + 8, 0);  // decodeNext reads 8 bytes at a value's first byte
  out.shrink_to_fit();
  packed_ = std::move(out);
  return Status();
}

namespace {

// One frame of grid values from its residuals (next(&d) gives them in order, false when
// it cannot), with the predictions of decodeGridSegment (predictGrid) over the frames
// before it. out may be prev2: old[] keeps prev2[j - 3] after out[j - 3] replaced it.
// Returns 0, 1 if next() failed, or 2 for a value beyond 2^30 (*bad).
template <typename Next>
int decodeGridFrame(Next next, uint32_t f, uint8_t order, size_t n, const int32_t* p1, const int32_t* p2, int32_t* out,
                    int64_t* bad) {
  int32_t old[3] = {0, 0, 0};
  for (size_t j = 0; j < n; ++j) {
    int32_t d = 0;
    if (!next(&d)) return 1;
    int64_t pred;
    if (f == 0) {
      pred = j >= 3 ? out[j - 3] : 0;  // first frame: the previous vertex, same axis
    } else {
      const int64_t a = p1[j];
      const int64_t b = f >= 2 ? p2[j] : 0;
      if (order == 2 && f >= 2) pred = 2 * a - b;
      else if (order == 3 && j >= 3) pred = a + out[j - 3] - p1[j - 3];
      else if (order == 4 && j >= 3 && f >= 2) pred = 2 * a - b + (int64_t(out[j - 3]) - (2 * int64_t(p1[j - 3]) - old[j % 3]));
      else pred = a;
      if (f >= 2) old[j % 3] = p2[j];
    }
    const int64_t v = pred + d;
    if (v > kGridMaxQ || v < -kGridMaxQ) {
      *bad = v;
      return 2;
    }
    out[j] = static_cast<int32_t>(v);
  }
  return 0;
}

}  // namespace

void GridFrameReader::dropDecoded() {
  if (file_residuals_ || cursor_ == 0) return;
  packed_.erase(packed_.begin(), packed_.begin() + static_cast<long>(cursor_));
  if (packed_.capacity() > 2 * packed_.size()) packed_.shrink_to_fit();
  cursor_ = 0;
  dropped_ = true;
}

Status GridFrameReader::decodeNext(const int32_t* p1, const int32_t* p2, int32_t* out) {
  const uint32_t f = next_;
  if (f >= frameCount()) return Status(ErrorCode::InvalidArgument, "GridFrameReader: past the segment's last frame");
  if (f >= frames_held_)
    return Status(ErrorCode::NotAvailable, "grid frame " + std::to_string(f) + " is not held (loadGridSegment's until)");
  if (!out || (f >= 1 && !p1) || (f >= 2 && !p2) || (f >= 1 && p1 == out))
    return Status(ErrorCode::InvalidArgument, "GridFrameReader: missing or aliased frame buffers");
  const size_t n = valuesPerFrame();
  const std::string where = "grid frame " + std::to_string(f);
  int64_t bad = 0;
  int result = 0;
  if (file_residuals_) {  // varints in the file
    ByteReader r(file_residuals_ + cursor_, residual_bytes_ - cursor_);
    result = decodeGridFrame([&](int32_t* d) { return r.zigzag(d); }, f, seg_.grid_predictor, n, p1, p2, out, &bad);
    if (result == 1) return withContext(r.status(), where);
    if (result == 0 && f + 1 == frameCount() && !r.atEnd())
      return Status(ErrorCode::Corrupt, std::to_string(r.remaining()) + " bytes after the grid segment's last frame");
    if (result == 0) cursor_ += r.position();
  } else {  // packed blocks (pack() checked the count: every value is there)
    size_t block = cursor_;
    uint32_t in = in_block_;
    const uint8_t* p = packed_.data();
    const size_t limit = packed_.size() < 8 ? 0 : packed_.size() - 8;  // before the padding
    result = decodeGridFrame(
        [&](int32_t* d) {
          if (block >= limit) return false;
          const uint32_t w = p[block];
          const uint64_t bit = static_cast<uint64_t>(in) * w;
          const size_t at = block + 1 + static_cast<size_t>(bit >> 3);
          if (w > 32 || at > limit) return false;  // 8 bytes readable at `at`
          const uint64_t x = loadLE64(p + at) >> (bit & 7);
          *d = zigzagDecode(static_cast<uint32_t>(w == 32 ? x : x & ((uint64_t(1) << w) - 1)));
          if (++in == kPackBlock) block += 1 + 4 * static_cast<size_t>(w), in = 0;
          return true;
        },
        f, seg_.grid_predictor, n, p1, p2, out, &bad);
    if (result == 1) return Status(ErrorCode::Internal, where + ": the packed residuals end early");
    if (result == 0) cursor_ = block, in_block_ = in;
  }
  if (result == 2)
    return Status(ErrorCode::Corrupt, where + ": value " + std::to_string(bad) + " exceeds 2^30 in magnitude");
  ++next_;
  return Status();
}

namespace {

// The chunk that open() recorded at `offset` ('TOPO', 'MOTN'), read again: its header, and
// its payload (decompressed into *storage when it is compressed). Corrupt if it is not of `type`.
Status chunkOfTypeAt(const uint8_t* data, size_t size, uint64_t offset, const Limits& limits, uint32_t type,
                     const std::string& where, ChunkHeader* h, std::vector<uint8_t>* storage, const uint8_t** payload) {
  PDEANIM_RETURN_IF_ERROR(readChunkAt(data, size, offset, limits, h));
  if (h->type != type) return Status(ErrorCode::Corrupt, where + ": not the '" + chunkTypeName(type) + "' chunk");
  return chunkPayload(data + offset, *h, offset, storage, payload);
}

}  // namespace

Status RandomAccessReader::loadTriangles(std::vector<uint32_t>* out) const {
  if (!open_ || topo_offset_ == 0) return Status(ErrorCode::InvalidArgument, "RandomAccessReader::loadTriangles: index is not open");
  const std::string where = chunkContext(kChunkTopo, topo_offset_);
  ChunkHeader h;
  std::vector<uint8_t> storage;
  const uint8_t* payload = nullptr;
  PDEANIM_RETURN_IF_ERROR(chunkOfTypeAt(data_, size_, topo_offset_, limits_, kChunkTopo, where, &h, &storage, &payload));
  std::vector<uint32_t> t;
  PDEANIM_RETURN_IF_ERROR(withContext(decodeTopo(payload, h.raw_size, static_.header, version_minor_ >= 2, &t), where));
  PDEANIM_RETURN_IF_ERROR(withContext(validateTriangles(static_.header, t), where));
  *out = std::move(t);
  return Status();
}

Status RandomAccessReader::loadMotionKnots(Motion* out) const {
  DecodeScratch scratch;
  return loadMotionKnots(out, &scratch);
}

Status RandomAccessReader::loadMotionKnots(Motion* out, DecodeScratch* scratch) const {
  if (!open_) return Status(ErrorCode::InvalidArgument, "RandomAccessReader::loadMotionKnots: index is not open");
  if (motn_offset_ == 0) return Status(ErrorCode::NotAvailable, "the file has no motion frames");
  const std::string where = chunkContext(kChunkMotn, motn_offset_);
  ChunkHeader h;
  std::vector<uint8_t> storage;
  const uint8_t* payload = nullptr;
  PDEANIM_RETURN_IF_ERROR(chunkOfTypeAt(data_, size_, motn_offset_, limits_, kChunkMotn, where, &h, &storage, &payload));
  Motion m;
  m.part_count = static_.motion.part_count;
  PDEANIM_RETURN_IF_ERROR(
      withContext(decodeMotion(payload, h.raw_size, static_.header, &m, version_minor_ >= 2, nullptr, limits_,
                               scratch->buffers(), version_minor_ >= 4), where));
  // The knots as open() validated them (validateMotion): same counts and exponents, |q| <= 2^24.
  const Motion& s = static_.motion;
  if (m.knot_count != s.knot_count || m.knot_step != s.knot_step || m.trans_exp != s.trans_exp || m.rot_exp != s.rot_exp ||
      m.rot.size() != 3ull * m.part_count * m.knot_count || m.trans.size() != m.rot.size())
    return Status(ErrorCode::Corrupt, where + ": differs from the motion frames read at open");
  if (!motionKnotsInRange(m)) return Status(ErrorCode::Corrupt, where + ": a knot value exceeds 2^24 in magnitude");
  *out = std::move(m);
  return Status();
}

void RandomAccessReader::releaseStaticBulk() {
  if (!open_) return;
  std::vector<uint32_t>().swap(static_.triangles);
  std::vector<Curve>().swap(static_.curves);
  Motion& m = static_.motion;
  std::vector<uint32_t>().swap(m.vertex_part);
  std::vector<int32_t>().swap(m.rot);
  std::vector<int32_t>().swap(m.trans);
}

size_t RandomAccessReader::heldBytes() const {
  size_t bytes = seek_.size() * sizeof(SeekEntry) + static_.triangles.size() * sizeof(uint32_t) +
                 static_.curves.size() * sizeof(Curve) + static_.metadata_json.size() + basis_counts_.size() * sizeof(uint16_t);
  for (const Curve& c : static_.curves) {
    bytes += (c.vertices.size() + c.uq.size()) * sizeof(uint32_t) + c.offsets.size() * sizeof(int32_t);
    for (const auto& b : c.bases) bytes += b.size() * sizeof(SpaceBasis);
  }
  const Motion& m = static_.motion;
  bytes += m.vertex_part.size() * sizeof(uint32_t) + (m.rot.size() + m.trans.size()) * sizeof(int32_t) +
           m.pivot.size() * sizeof(m.pivot[0]) + m.rot_exp.size();
  return bytes;
}

}  // namespace pdeanim
