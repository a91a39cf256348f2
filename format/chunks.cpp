#include "format/chunks.h"

#include <xxhash.h>
#include <zstd.h>

#include <cstring>

#include "format/bytes.h"

namespace pdeanim {

// 0x89: not ASCII, so a 7-bit channel that strips bit 7 corrupts it and no text file
// starts this way; "PDA" names the format; "\r\n" is damaged by CRLF -> LF conversion;
// 0x1A (Ctrl-Z) stops a DOS "type"; the final "\n" is damaged by LF -> CRLF conversion.
const uint8_t kFileMagic[8] = {0x89, 'P', 'D', 'A', 0x0D, 0x0A, 0x1A, 0x0A};
// Different from kFileMagic so that the start and the end of a file can never be mistaken
// for each other; again a non-ASCII first byte.
const uint8_t kFooterMagic[8] = {0x89, 'P', 'D', 'A', 'E', 'N', 'D', 0x0A};

namespace {

bool isLetter(uint8_t c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }

std::string hex32(uint32_t v) {
  static const char kHex[] = "0123456789abcdef";
  std::string h;
  for (int s = 28; s >= 0; s -= 4) h.push_back(kHex[(v >> s) & 15]);
  return h;
}

}  // namespace

std::string chunkTypeName(uint32_t type) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const uint8_t c = static_cast<uint8_t>(type >> (8 * i));
    if (c >= 0x20 && c < 0x7F && c != '\'' && c != '\\') {
      s.push_back(static_cast<char>(c));
    } else {
      static const char kHex[] = "0123456789abcdef";
      s += "\\x";
      s.push_back(kHex[c >> 4]);
      s.push_back(kHex[c & 15]);
    }
  }
  return s;
}

std::string chunkContext(uint32_t type, uint64_t offset, long ordinal) {
  std::string s = "chunk '" + chunkTypeName(type) + "'";
  if (ordinal >= 0) s += " #" + std::to_string(ordinal);
  return s + " at offset " + std::to_string(offset);
}

Status withContext(const Status& s, const std::string& prefix) {
  if (s.ok()) return s;
  return Status(s.code(), prefix + ": " + s.message());
}

Status parseFileHeader(const uint8_t* data, size_t available) {
  // "Magic_Number": compare what we have first, so a wrong file fails as BadMagic even
  // when it is shorter than the header.
  const size_t n = available < 8 ? available : 8;
  if (n > 0 && std::memcmp(data, kFileMagic, n) != 0)
    return Status(ErrorCode::BadMagic, "file header at offset 0: not a .pdeanim file (magic mismatch)");
  if (available < kFileHeaderSize)
    return Status(ErrorCode::Truncated, "file header at offset 0: file ends after " + std::to_string(available) +
                                            " of 16 header bytes");
  // "Version_Major", "Version_Minor": same major, minor <= ours.
  const uint16_t major = loadLE16(data + 8), minor = loadLE16(data + 10);
  // 1.0 files are 2.0 files without motion frames and still decode (spec "Versions").
  const bool v1 = major == kFormatVersionOldestMajor && minor == 0;
  if (!v1 && (major != kFormatVersionMajor || minor > kFormatVersionMinor))
    return Status(ErrorCode::UnsupportedVersion,
                  "file header at offset 0: format version " + std::to_string(major) + "." + std::to_string(minor) +
                      ", this decoder reads 1.0 and " + std::to_string(kFormatVersionMajor) + ".0 to " +
                      std::to_string(kFormatVersionMajor) + "." + std::to_string(kFormatVersionMinor));
  // "Reserved" (u32): must be zero.
  const uint32_t reserved = loadLE32(data + 12);
  if (reserved != 0)
    return Status(ErrorCode::ReservedBitSet,
                  "file header at offset 12: reserved field is " + std::to_string(reserved) + ", must be 0");
  return Status();
}

Status parseChunkHeader(const uint8_t* p, uint64_t offset, const Limits& limits, ChunkHeader* out) {
  out->type = loadLE32(p);            // "Chunk_Type"
  out->flags = loadLE32(p + 4);       // "Chunk_Flags"
  out->stored_size = loadLE32(p + 8); // "Stored_Size"
  out->raw_size = loadLE32(p + 12);   // "Raw_Size"
  const std::string where = chunkContext(out->type, offset);
  for (int i = 0; i < 4; ++i)
    if (!isLetter(p[i])) return Status(ErrorCode::Corrupt, where + ": chunk type is not four ASCII letters");
  if ((out->flags & ~kChunkFlagZstd) != 0)
    return Status(ErrorCode::ReservedBitSet, where + ": reserved chunk flag bits set (flags 0x" + hex32(out->flags) + ")");
  if (out->stored_size > limits.max_chunk_size || out->raw_size > limits.max_chunk_size)
    return Status(ErrorCode::LimitExceeded, where + ": payload of " + std::to_string(out->stored_size) + " stored / " +
                                                std::to_string(out->raw_size) + " raw bytes exceeds the limit of " +
                                                std::to_string(limits.max_chunk_size));
  if ((out->flags & kChunkFlagZstd) == 0 && out->stored_size != out->raw_size)
    return Status(ErrorCode::Corrupt, where + ": uncompressed chunk with stored size " +
                                          std::to_string(out->stored_size) + " != raw size " +
                                          std::to_string(out->raw_size));
  if ((out->flags & kChunkFlagZstd) != 0 && out->raw_size == 0)
    return Status(ErrorCode::Corrupt, where + ": compressed chunk with raw size 0");
  // The inflate ratio (spec §6): checked here, from the header, before anything is allocated.
  if ((out->flags & kChunkFlagZstd) != 0 && out->raw_size > uint64_t{kMaxInflateRatio} * out->stored_size)
    return Status(ErrorCode::Corrupt, where + ": raw size " + std::to_string(out->raw_size) + " is more than " +
                                          std::to_string(kMaxInflateRatio) + " times the stored size " +
                                          std::to_string(out->stored_size) + " (the format's inflate limit)");
  // 'meta' against its own limit (spec §10) before its payload is inflated.
  if (out->type == kChunkMeta && out->raw_size > limits.max_metadata_bytes)
    return Status(ErrorCode::LimitExceeded, where + ": metadata of " + std::to_string(out->raw_size) +
                                                " bytes exceeds the limit of " + std::to_string(limits.max_metadata_bytes));
  return Status();
}

// A fuzzing build (tests/fuzz/CMakeLists.txt) skips the checksum comparisons, as zstd
// and libpng do, so that mutated inputs reach the payload decoders instead of stopping
// at the first checksum. Never defined in a normal build.
#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
constexpr bool kCheckChecksums = false;
#else
constexpr bool kCheckChecksums = true;
#endif

Status verifyChunkChecksum(const uint8_t* chunk, const ChunkHeader& header, uint64_t offset) {
  const size_t covered = kChunkHeaderSize + header.stored_size;
  const uint32_t expected = loadLE32(chunk + covered);  // "Checksum"
  const uint32_t actual = XXH32(chunk, covered, 0);
  if (kCheckChecksums && expected != actual)
    return Status(ErrorCode::ChecksumMismatch, chunkContext(header.type, offset) + ": checksum mismatch");
  return Status();
}

Status chunkPayload(const uint8_t* chunk, const ChunkHeader& header, uint64_t offset,
                    std::vector<uint8_t>* storage, const uint8_t** payload) {
  const uint8_t* stored = chunk + kChunkHeaderSize;
  if ((header.flags & kChunkFlagZstd) == 0) {
    *payload = stored;
    return Status();
  }
  // A compressed unknown skippable chunk is skipped (spec §4): nothing reads it, so it is
  // not inflated (*payload is null); its framing and checksum were verified.
  if (!chunkIsCritical(header.type) && header.type != kChunkMeta) {
    *payload = nullptr;
    return Status();
  }
  const std::string where = chunkContext(header.type, offset);
  // Exactly one zstd frame that declares its content size, equal to "Raw_Size". The size
  // was checked against the limits and the inflate ratio already, so this allocation is bounded.
  const unsigned long long content = ZSTD_getFrameContentSize(stored, header.stored_size);
  if (content == ZSTD_CONTENTSIZE_ERROR)
    return Status(ErrorCode::Corrupt, where + ": payload is not a zstd frame");
  if (content == ZSTD_CONTENTSIZE_UNKNOWN || content != header.raw_size)
    return Status(ErrorCode::Corrupt, where + ": zstd frame content size does not match raw size " +
                                          std::to_string(header.raw_size));
  const size_t frame = ZSTD_findFrameCompressedSize(stored, header.stored_size);
  if (ZSTD_isError(frame) || frame != header.stored_size)
    return Status(ErrorCode::Corrupt, where + ": payload is not exactly one zstd frame");
  storage->resize(header.raw_size);
  const size_t got = ZSTD_decompress(storage->data(), storage->size(), stored, header.stored_size);
  if (ZSTD_isError(got))
    return Status(ErrorCode::Corrupt, where + ": zstd: " + ZSTD_getErrorName(got));
  if (got != header.raw_size)
    return Status(ErrorCode::Corrupt, where + ": zstd frame decompressed to " + std::to_string(got) +
                                          " bytes, raw size is " + std::to_string(header.raw_size));
  *payload = storage->data();
  return Status();
}

Status parseFooter(const uint8_t* p, uint64_t offset, Footer* out) {
  const std::string where = "footer at offset " + std::to_string(offset);
  if (std::memcmp(p + 16, kFooterMagic, 8) != 0)
    return Status(ErrorCode::Corrupt, where + ": footer magic mismatch");
  if (kCheckChecksums && loadLE32(p + 12) != XXH32(p, 12, 0))  // "Footer_Checksum" over the first 12 bytes
    return Status(ErrorCode::ChecksumMismatch, where + ": footer checksum mismatch");
  out->seek_offset = loadLE64(p);      // "Seek_Chunk_Offset"
  out->seek_size = loadLE32(p + 8);    // "Seek_Chunk_Size"
  return Status();
}

Status readChunkAt(const uint8_t* data, size_t size, uint64_t offset, const Limits& limits, ChunkHeader* out) {
  if (offset > size || size - offset < kChunkHeaderSize)
    return Status(ErrorCode::Truncated, "chunk at offset " + std::to_string(offset) + ": file ends inside the chunk header");
  PDEANIM_RETURN_IF_ERROR(parseChunkHeader(data + offset, offset, limits, out));
  if (out->totalSize() > size - offset)
    return Status(ErrorCode::Truncated, chunkContext(out->type, offset) + ": file ends inside the chunk (" +
                                            std::to_string(out->totalSize()) + " bytes, " +
                                            std::to_string(size - offset) + " left)");
  return verifyChunkChecksum(data + offset, *out, offset);
}

void appendFileHeader(std::vector<uint8_t>* out) {
  putBytes(out, kFileMagic, 8);
  putLE16(out, kFormatVersionMajor);
  putLE16(out, kFormatVersionMinor);
  putLE32(out, 0);  // "Reserved"
}

Status appendChunk(std::vector<uint8_t>* out, uint32_t type, const std::vector<uint8_t>& payload,
                   int zstd_level, void* zstd_cctx) {
  if (payload.size() > 0xFFFFFFFFu) return Status(ErrorCode::LimitExceeded, "chunk payload over 4 GiB");
  std::vector<uint8_t> compressed;
  bool use_zstd = false;
  if (zstd_level > 0 && !payload.empty()) {
    compressed.resize(ZSTD_compressBound(payload.size()));
    const size_t n = ZSTD_compressCCtx(static_cast<ZSTD_CCtx*>(zstd_cctx), compressed.data(), compressed.size(),
                                       payload.data(), payload.size(), zstd_level);
    if (ZSTD_isError(n)) return Status(ErrorCode::Internal, std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
    compressed.resize(n);
    // Keep raw unless compression actually helps, and never beyond the inflate ratio (spec §6).
    use_zstd = n < payload.size() && payload.size() <= uint64_t{kMaxInflateRatio} * n;
  }
  const std::vector<uint8_t>& stored = use_zstd ? compressed : payload;
  const size_t start = out->size();
  putLE32(out, type);
  putLE32(out, use_zstd ? kChunkFlagZstd : 0u);
  putLE32(out, static_cast<uint32_t>(stored.size()));
  putLE32(out, static_cast<uint32_t>(payload.size()));
  putBytes(out, stored.data(), stored.size());
  putLE32(out, XXH32(out->data() + start, out->size() - start, 0));
  return Status();
}

void appendFooter(std::vector<uint8_t>* out, uint64_t seek_offset, uint32_t seek_size) {
  const size_t start = out->size();
  putLE64(out, seek_offset);
  putLE32(out, seek_size);
  putLE32(out, XXH32(out->data() + start, 12, 0));
  putBytes(out, kFooterMagic, 8);
}

}  // namespace pdeanim
