// pdeanim format — the public header of format/: the .pdeanim container, format 2.4
// (spec/pdeanim-format.md; readers accept 1.0 to 2.4). format/ moves bytes: chunks, checksums, zstd and the
// quantized arrays of an Encoded (format/encoded.h). It never includes codec/.
//
// Safety: every reader here (readEncoded, listChunks, RandomAccessReader, StreamReader,
// StreamDecoder) is meant for untrusted input. It never reads outside the span it was
// given, checks every count against Limits and against the bytes that remain before
// allocating, verifies each chunk's XXH32 before decompressing it, and reports every
// failure as a Status (no exceptions, no asserts on input). Errors name the chunk and
// its file offset: "Corrupt: chunk 'SEGM' #3 at offset 1234: curve 0 axis 1 term 2: ...".
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "format/encoded.h"
#include "format/status.h"

namespace pdeanim {

// --- Chunk types -------------------------------------------------------------------

// A chunk type is four ASCII letters; the u32 is their bytes in file order read
// little-endian, so kChunkHead's bytes on disk are "HEAD". An uppercase first letter
// means critical (a decoder that does not know it must fail), lowercase means
// skippable (an unknown one is skipped).
constexpr uint32_t chunkTypeFromChars(char a, char b, char c, char d) {
  return static_cast<uint32_t>(static_cast<uint8_t>(a)) | (static_cast<uint32_t>(static_cast<uint8_t>(b)) << 8) |
         (static_cast<uint32_t>(static_cast<uint8_t>(c)) << 16) |
         (static_cast<uint32_t>(static_cast<uint8_t>(d)) << 24);
}
constexpr uint32_t kChunkHead = chunkTypeFromChars('H', 'E', 'A', 'D');  // Header fields
constexpr uint32_t kChunkTopo = chunkTypeFromChars('T', 'O', 'P', 'O');  // triangles
constexpr uint32_t kChunkCrvs = chunkTypeFromChars('C', 'R', 'V', 'S');  // curve chains + space bases
constexpr uint32_t kChunkParm = chunkTypeFromChars('P', 'A', 'R', 'M');  // param kinds + quantized u
constexpr uint32_t kChunkDetl = chunkTypeFromChars('D', 'E', 'T', 'L');  // static per-point offsets
constexpr uint32_t kChunkPart = chunkTypeFromChars('P', 'A', 'R', 'T');  // 2.0: vertex parts + pivots
constexpr uint32_t kChunkMotn = chunkTypeFromChars('M', 'O', 'T', 'N');  // 2.0: part motion knots
constexpr uint32_t kChunkCuts = chunkTypeFromChars('C', 'U', 'T', 'S');  // 2.3: clip cuts (frame intervals with a jump)
constexpr uint32_t kChunkMeta = chunkTypeFromChars('m', 'e', 't', 'a');  // UTF-8 JSON (skippable)
constexpr uint32_t kChunkSegm = chunkTypeFromChars('S', 'E', 'G', 'M');  // one time segment
constexpr uint32_t kChunkSegg = chunkTypeFromChars('S', 'E', 'G', 'G');  // 2.0: one grid segment
constexpr uint32_t kChunkSegr = chunkTypeFromChars('S', 'E', 'G', 'R');  // 2.2: one segment, range coded
constexpr uint32_t kChunkSegq = chunkTypeFromChars('S', 'E', 'G', 'Q');  // 2.4: 'SEGR' with rANS q values
inline bool chunkIsSegment(uint32_t type) {
  return type == kChunkSegm || type == kChunkSegg || type == kChunkSegr || type == kChunkSegq;
}
constexpr uint32_t kChunkCorr = chunkTypeFromChars('C', 'O', 'R', 'R');  // reserved for v1.x corrections
constexpr uint32_t kChunkSeek = chunkTypeFromChars('S', 'E', 'E', 'K');  // seek table

// Chunk flags (spec "Chunk"): bit 0 = payload is one zstd frame. Bits 1..31 reserved.
constexpr uint32_t kChunkFlagZstd = 1u;
// A compressed chunk's "Raw_Size" is at most this many times its "Stored_Size" (spec §6),
// so that a file of N bytes never inflates to more than kMaxInflateRatio * N bytes and a
// reader can refuse a decompression bomb from its header alone. Encoder-written chunks
// stay far below it (spec §6 gives the measurement); a writer stores a chunk raw rather
// than exceed it.
constexpr uint32_t kMaxInflateRatio = 1024;

// "HEAD" for a type of four letters; other bytes are shown as \xNN.
std::string chunkTypeName(uint32_t type);
inline bool chunkIsCritical(uint32_t type) { return (type & 0x20u) == 0; }  // first letter uppercase

// Fixed structure sizes (bytes).
constexpr size_t kFileHeaderSize = 16;
constexpr size_t kChunkHeaderSize = 16;   // type, flags, stored size, raw size
constexpr size_t kChunkTrailerSize = 4;   // XXH32
constexpr size_t kFooterSize = 24;

// --- Limits --------------------------------------------------------------------------

// What a reader accepts. Every count and size read from a file is checked against these
// before anything is allocated; exceeding one is ErrorCode::LimitExceeded. The defaults
// admit any animation the encoder can reasonably produce (16M vertices) while bounding
// memory; a server decoding untrusted uploads should lower them.
struct Limits {
  uint32_t max_vertices = 1u << 24;
  uint32_t max_triangles = 1u << 25;
  uint32_t max_curves = 1u << 24;
  uint32_t max_segments = 1u << 20;
  // v1.0 decoders support up to 8 (the reference Evaluator's limit; spec "Limits"), so
  // writers never exceed it; the format's hard cap is 256 (a basis index is one byte).
  uint32_t max_bases_per_curve_axis = 8;
  uint32_t max_terms_per_curve_axis = 1024;
  uint64_t max_chunk_size = 1ull << 30;            // stored and raw payload bytes of one chunk
  uint64_t max_total_decoded_bytes = 1ull << 32;   // sum of raw payload bytes of all chunks
  uint32_t max_metadata_bytes = 1u << 20;          // 'meta' JSON
};

// --- Validation, writing, reading ---------------------------------------------------

// Every structural invariant of an Encoded (spec "Invariants"): header fields in range
// (flags == 0, u_bits 1..24, fps > 0, finite times/bbox/errors, counts >= 1 where
// required and <= limits); counts equal to the array sizes; triangles < vertex_count;
// curve vertices a permutation of [0, vertex_count); uq sizes per param kind, values
// < 2^u_bits, header.param consistent with the curves; offsets empty or 3N; enum values
// valid; K and M finite and >= 0 where used; 1..max_bases_per_curve_axis (<= 256) space
// bases per curve and axis; term_offsets with 3*curve_count+1 entries, [0] = 0,
// non-decreasing, last = terms.size(); basis indices in range; Hermite chains well
// formed (per curve, axis and basis: one HermiteStart or HermiteCont first, then >= 1
// HermiteEnd with knots 0 < k_1 < ... < k_K = 1, a HermiteJump only between two
// HermiteEnd terms of the chain; HermiteCont has q = 0, step_exp = 0
// and follows a segment holding a chain on the same curve, axis and basis); segments
// contiguous (t1 of one == t0 of the next), each with t0 < t1 (t0 == t1 only for a
// single segment), covering [t_start, t_end]; frame ranges inside [0, frame_count);
// metadata valid UTF-8 and <= max_metadata_bytes.
// Returns Corrupt (ReservedBitSet, LimitExceeded) naming the first violation.
Status validateEncoded(const Encoded& encoded, const Limits& limits = Limits());

// The writer's choices below: Auto writes a chunk each way the format defines and keeps
// the smaller; the other values force one way, so that tests pin every coding a reader
// must accept. Each names the payload coding it chooses (format/payloads.h).
// How 'SEGM' chunks store their q values (2.1, QCoding).
enum class QCodingChoice : uint8_t { Auto, Planes, Coded };
// How 'CRVS' stores its chain steps (2.2): vertex deltas or neighbour ranks.
enum class ChainCoding : uint8_t { Auto, Deltas, Neighbours };
// How 'PART' orders "Vertex_Parts" (2.2): by vertex or along the chains.
enum class PartOrder : uint8_t { Auto, Vertices, Chains };

// How the 'MOTN' chunk stores its knots (2.2, MotionCoding): Varints is the 2.0 layout,
// Stream the range-coded "Motion_Stream".
enum class MotionCodingChoice : uint8_t { Auto, Varints, Stream };

// Whether a segment may be stored as 'SEGR' (2.2: term fields and q values range coded):
// Auto keeps it where that chunk is smaller than the 'SEGM' chosen by segm_q_coding;
// Never, Always (where a decoder accepts it, kMaxCodedTermsPerByte) force one way.
enum class SegrCoding : uint8_t { Auto, Never, Always };

// The 2.4 codings: Auto writes a 'SEGQ' (its q values rANS coded, spec §8.15) where
// segr_coding would write a 'SEGR', and offers a "Motion_Coding" 4 'MOTN' ("Motion_Rans",
// §8.11) beside the range-coded one (the smallest 'MOTN' is kept;
// MotionCodingChoice::Stream forces it); Never writes both as 2.2 did.
enum class RansCoding : uint8_t { Auto, Never };

// How 'TOPO' stores the triangles (2.2): Auto writes "Topology_Method" 0 and, when
// meshoptimizer's codec reproduces the triangles exactly, 1, and keeps the smaller chunk;
// Delta forces method 0; Meshopt forces 1 where it reproduces them.
enum class TopoCoding : uint8_t { Auto, Delta, Meshopt };

struct WriteOptions {
  int zstd_level = 19;  // 1..22; 0 stores every chunk uncompressed
  QCodingChoice segm_q_coding = QCodingChoice::Auto;
  // 'CRVS' chain steps: Auto keeps the smaller chunk of vertex deltas and (2.2)
  // neighbour ranks; the others force one (tests).
  ChainCoding chain_coding = ChainCoding::Auto;
  PartOrder part_order = PartOrder::Auto;  // Auto: the smaller 'PART' chunk (ties: vertex order)
  MotionCodingChoice motn_coding = MotionCodingChoice::Auto;
  SegrCoding segr_coding = SegrCoding::Auto;
  RansCoding rans_coding = RansCoding::Auto;  // (2.4)
  TopoCoding topo_coding = TopoCoding::Auto;
};

// Serializes a valid Encoded to a complete .pdeanim file (replacing *out). Refuses
// invalid input (InvalidArgument with validateEncoded's message; LimitExceeded if it
// exceeds the default Limits a reader applies). Each chunk is zstd-compressed only if
// that makes it smaller; each 'SEGM' stores its q values as byte planes or range coded,
// whichever chunk is smaller (options.segm_q_coding); 'TOPO' keeps the smaller of its two
// methods (options.topo_coding); 'MOTN' stores its knots as varints, range coded or
// (2.4) rANS coded (options.motn_coding, options.rans_coding) and each segment may be a
// 'SEGQ' (2.4) or 'SEGR' instead (options.segr_coding, options.rans_coding), each where
// smaller. The file has the lowest version that defines what it holds (encoded.h
// kFormatVersionMinor). Deterministic for a given zstd version,
// meshoptimizer version and level.
// Fields an Encoded ignores are not stored and read back as 0: Term::m unless the time
// kind is Exp, Trig or HermiteEnd; SpaceBasis::k of Poly bases; Curve::offset_exp of a
// curve without offsets. (HermiteCont terms have q = 0, step_exp = 0 by definition.)
Status writeEncoded(const Encoded& encoded, const WriteOptions& options, std::vector<uint8_t>* out);

// The bytes of the 'TOPO' chunk writeEncoded would write for these triangles (its
// header and checksum included), so that an encoder can compare triangle orders.
Status topologyChunkBytes(const std::vector<uint32_t>& triangles, const WriteOptions& options, uint64_t* bytes);

// writeEncoded a segment at a time, for a writer that does not hold every segment (the
// streaming encoder, codec/plan.h): begin() checks `static_part` as writeEncoded checks an
// Encoded (its segments are placeholders giving the segment times) and writes the file
// header and the static chunks; addSegment() encodes each segment in time order, with the
// times of the static part's; finish() writes the seek table and the footer, with
// Max_Error in 'HEAD' set to max_error. The bytes are writeEncoded's for the same content
// (writeEncoded is this writer). The segments are not validated here: read the file back.
class SegmentedWriter {
 public:
  SegmentedWriter();
  ~SegmentedWriter();
  Status begin(const Encoded& static_part, const WriteOptions& options);
  Status addSegment(const Segment& segment);
  Status finish(float max_error, std::vector<uint8_t>* out);

 private:
  struct State;
  std::unique_ptr<State> st_;
};
// The bytes of the chunk writeEncoded would write for this segment ('SEGM', 'SEGR', 'SEGQ'
// or 'SEGG', header and checksum included; the segment is not validated), so that an
// encoder can compare ways of storing one segment without writing the file. chunk (if
// given) gets the chunk itself.
Status segmentChunkBytes(const Segment& segment, const WriteOptions& options, uint64_t* bytes,
                         std::vector<uint8_t>* chunk = nullptr);
// The same triangles, each rotated (orientation kept) the way meshoptimizer's index codec
// ('TOPO' "Topology_Method" 1, spec §8.2) gives it back, so that writeEncoded can store
// them with method 1: the codec starts a triangle at the corner its FIFOs predict. A few
// passes reach a fixed point; if not, the result is still a rotation of the input (the
// writer checks exactness and falls back to method 0). Indices are not checked.
std::vector<uint32_t> rotateTrianglesForTopo(std::vector<uint32_t> triangles);

// Reads and fully validates a complete file held in data[0, size) (non-owning; not
// retained). On success *out equals what the writer was given (bitwise for floats,
// ignored fields 0). On failure *out is left untouched.
Status readEncoded(const uint8_t* data, size_t size, Encoded* out, const Limits& limits = Limits());

// Reads a whole file into *out. Io if it cannot be opened or read.
Status readFile(const std::string& path, std::vector<uint8_t>* out);

// True if a and b hold the same values (floats and doubles compared by bit pattern).
bool encodedEqual(const Encoded& a, const Encoded& b);

// The segment a time t belongs to (spec "Evaluation: which segment"): t is clamped to
// [segments[0].t0, segments.back().t1]; segment i covers [t0_i, t1_i), the last one
// also its t1; i.e. the largest i with t0_i <= t. NaN gives 0. segments must be
// non-empty, contiguous and in time order (as validateEncoded requires).
size_t segmentForTime(const std::vector<Segment>& segments, double t);

// --- Chunk table --------------------------------------------------------------------

struct ChunkInfo {
  uint32_t type = 0;
  uint32_t flags = 0;
  uint64_t offset = 0;        // of the chunk's first header byte in the file
  uint32_t stored_size = 0;   // payload bytes in the file
  uint32_t raw_size = 0;      // payload bytes after decompression
  uint64_t totalSize() const { return kChunkHeaderSize + stored_size + kChunkTrailerSize; }
};

// Lists every chunk of a complete file in file order, checking the file header, each
// chunk's framing and checksum, and the footer (no decompression, no payload decoding:
// use readEncoded to validate contents). Fails on any framing error or trailing bytes.
Status listChunks(const uint8_t* data, size_t size, std::vector<ChunkInfo>* out,
                  const Limits& limits = Limits());

// Where a file's bytes go, by kind of data (every byte counted once; the fields add up
// to the file size). For `pdeanim info` and size reports.
struct FileBytes {
  uint64_t header = 0;        // file header + 'HEAD' chunk + footer
  uint64_t topology = 0;      // 'TOPO'
  uint64_t curves = 0;        // 'CRVS': curve chains and space bases
  uint64_t parameters = 0;    // 'PARM': param kinds and quantized u
  uint64_t detail = 0;        // 'DETL': static per-point offsets (the detail layer)
  uint64_t motion = 0;        // 'PART' + 'MOTN': motion frames (2.0)
  uint64_t cuts = 0;          // 'CUTS': clip cuts (2.3)
  uint64_t coefficients = 0;  // every segment chunk: 'SEGM', 'SEGR', 'SEGQ', 'SEGG'
  uint64_t metadata = 0;      // 'meta'
  uint64_t seek = 0;          // 'SEEK'
  uint64_t other = 0;         // unknown skippable chunks
  uint64_t total() const {
    return header + topology + curves + parameters + detail + motion + cuts + coefficients + metadata + seek + other;
  }
};
// Accounts the chunks of a complete file (framing checked as by listChunks).
Status measureFile(const uint8_t* data, size_t size, FileBytes* out, const Limits& limits = Limits());

// --- Random access --------------------------------------------------------------------

struct SeekEntry {
  double t0 = 0.0, t1 = 0.0;  // the segment's time range, equal to its chunk's t0, t1
  uint64_t offset = 0;        // file offset of the segment's chunk ('SEGM', 'SEGR', 'SEGQ' or 'SEGG')
  uint32_t size = 0;          // the chunk's total bytes (header + payload + checksum)
};

// A grid segment decoded one source frame at a time (format/grid_frame_reader.h).
class GridFrameReader;

// Random access over a complete file held in memory: open() reads only the file
// header, the footer, the 'SEEK' chunk and the static chunks before the first 'SEGM';
// loadSegment() then reads, verifies and decodes exactly one 'SEGM' chunk. The span
// passed to open() is not copied and must outlive the index.
// What RandomAccessReader::loadSegment and loadMotionKnots decode with (the range
// decoders' zero-padded copy of the stream, their contexts, the decoded residuals;
// format/range_coder.h), kept from one call to the next by a caller that loads
// repeatedly: re-initialised per call, not re-allocated. One scratch serves one call at a
// time; the overloads without one use their own, and so may run on several threads at once.
struct DecodeBuffers;
class DecodeScratch {
 public:
  DecodeScratch();
  ~DecodeScratch();
  DecodeScratch(DecodeScratch&&) noexcept;
  DecodeScratch& operator=(DecodeScratch&&) noexcept;
  // Bytes its buffers hold (their capacity), and their release.
  size_t heldBytes() const;
  void release();
  DecodeBuffers* buffers() { return buffers_.get(); }

 private:
  std::unique_ptr<DecodeBuffers> buffers_;
};

class RandomAccessReader {
 public:
  Status open(const uint8_t* data, size_t size, const Limits& limits = Limits());

  // Header, triangles, curves and metadata; segments is empty.
  const Encoded& staticPart() const { return static_; }
  const std::vector<SeekEntry>& seekTable() const { return seek_; }
  size_t segmentCount() const { return seek_.size(); }
  // As segmentForTime, over the seek table. Requires a successful open().
  size_t findSegment(double t) const;
  // Decodes segment i into *out, validated against the static part and the seek table.
  // (Whether a HermiteCont chain continues a chain of segment index-1 is not checked:
  // that needs the previous segment, which readEncoded and StreamDecoder check.)
  Status loadSegment(size_t index, Segment* out) const;
  Status loadSegment(size_t index, Segment* out, DecodeScratch* scratch) const;
  // True if segment i is stored as a grid segment ('SEGG').
  bool segmentIsGrid(size_t index) const;
  // Segment i, a 'SEGG', as a frame-by-frame reader (its fields validated as by
  // loadSegment; each frame's values when decoded). Corrupt if it is not a 'SEGG'.
  // until (seconds): a compressed chunk's reader holds only the frames up to the second
  // at or after `until` (the rest are checked when a later load holds them).
  Status loadGridSegment(size_t index, GridFrameReader* out,
                         double until = std::numeric_limits<double>::infinity()) const;
  // The triangles ('TOPO') and the motion knots ('MOTN': knot_count, knot_step, the
  // exponents, rot and trans; part_count as the file's, vertex_part and pivot left
  // empty) decoded again from the file, checked as at open(): for a caller that
  // released them (releaseStaticBulk) and wants them back, or only a part of them.
  Status loadTriangles(std::vector<uint32_t>* out) const;
  Status loadMotionKnots(Motion* out) const;
  Status loadMotionKnots(Motion* out, DecodeScratch* scratch) const;
  // Frees what loadSegment does not need of the static part (triangles, curves, motion
  // frames), keeping the header, the number of space bases per curve and axis and the
  // seek table: for a caller that has taken the static part over (the C API's lazy
  // handle, whose Evaluator holds it). staticPart() then holds only the header (and
  // metadata); loadSegment validates exactly as before.
  void releaseStaticBulk();
  // Bytes the index holds (its vectors' sizes; the file is the caller's).
  size_t heldBytes() const;
  // The caller has checked these very bytes with readEncoded (which validates every
  // segment as loadSegment does) and they cannot change while the index lives (its own
  // copy): loadSegment then decodes without validating again. The decoding itself keeps
  // every check it makes on any input.
  void setVerified() { verified_ = true; }

 private:
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
  Limits limits_;
  uint16_t version_minor_ = 0;  // the file's (versionMinor()): 2.1 "Q_Bytes" 5, 2.2 HermiteJump
  Encoded static_;
  std::vector<uint16_t> basis_counts_;  // per curve and axis (<= 256): what loadSegment validates against
  std::vector<SeekEntry> seek_;
  uint64_t topo_offset_ = 0, motn_offset_ = 0;  // file offsets of 'TOPO' and 'MOTN' (0: none)
  bool open_ = false;
  bool verified_ = false;
};

// --- Streaming -----------------------------------------------------------------------

struct StreamChunk {
  ChunkInfo info;
  // The raw payload (decompressed if it was compressed); empty for a compressed unknown
  // skippable chunk, which is skipped without being inflated (spec §4).
  std::vector<uint8_t> payload;
};

// Incremental chunk framing: feed bytes in pieces of any size; each chunk is yielded
// (via nextChunk) as soon as its last byte has arrived and its checksum verified. It
// checks the file header, chunk framing, total-size limits and the footer (which must
// follow the 'SEEK' chunk and end the input). The first error is sticky: every later
// feed() returns it. Buffers at most one chunk plus the chunks not yet taken.
class StreamReader {
 public:
  explicit StreamReader(const Limits& limits = Limits());

  Status feed(const uint8_t* data, size_t size);
  // Takes the oldest completed chunk. False if none is pending.
  bool nextChunk(StreamChunk* out);
  // The footer has arrived and checked out; no further bytes are allowed.
  // After the file header: its minor version (0 for 1.0; 2.1 'SEGM' chunks may hold
  // "Q_Bytes" 5, 2.2 ones HermiteJump terms).
  uint16_t versionMinor() const { return version_minor_; }
  bool done() const { return stage_ == Stage::Done; }
  // Call at the end of input: Ok if done(), the sticky error, or Truncated.
  Status finish() const;
  uint64_t bytesConsumed() const { return consumed_; }

 private:
  enum class Stage { FileHeader, ChunkHeader, ChunkBody, Footer, Done };
  Status fail(Status s);
  Status completeChunk();

  Limits limits_;
  uint16_t version_minor_ = 0;
  Stage stage_ = Stage::FileHeader;
  Status error_;
  std::vector<uint8_t> pending_;  // bytes of the structure being assembled
  size_t need_ = kFileHeaderSize; // bytes pending_ must reach before the next step
  uint64_t consumed_ = 0;         // file offset of the first byte after pending_
  uint64_t structure_offset_ = 0; // file offset of pending_[0]
  uint64_t total_raw_ = 0;
  uint64_t seek_offset_ = 0, seek_size_ = 0;
  std::deque<StreamChunk> ready_;
};

namespace detail {
class Assembler;
}

// Decodes a stream into an Encoded as it arrives: the static part (header, triangles,
// curves with u, bases and offsets) becomes available first, then one segment per 'SEGM' chunk. Each piece is
// validated when it arrives, so what is available can be evaluated. After all bytes
// (done()), encoded() equals what readEncoded returns for the same bytes.
class StreamDecoder {
 public:
  explicit StreamDecoder(const Limits& limits = Limits());
  ~StreamDecoder();
  StreamDecoder(StreamDecoder&&) noexcept;
  StreamDecoder& operator=(StreamDecoder&&) noexcept;

  Status feed(const uint8_t* data, size_t size);
  // 'HEAD', 'TOPO', 'CRVS', 'PARM', 'DETL' decoded and validated: header, triangles
  // and curves of encoded() are final. (metadata_json is final once
  // segmentsAvailable() > 0.)
  bool staticReady() const;
  // Segments [0, segmentsAvailable()) of encoded() are final and validated.
  size_t segmentsAvailable() const;
  // The segment for time t (see segmentForTime), or NotAvailable if the static part or
  // that segment has not arrived yet.
  Status segmentForTime(double t, size_t* index) const;
  bool done() const;
  // Call at the end of input: Ok if the whole file arrived and checked out.
  Status finish() const;
  const Encoded& encoded() const;

 private:
  StreamReader reader_;
  std::unique_ptr<detail::Assembler> assembler_;
  Status error_;
};

}  // namespace pdeanim
