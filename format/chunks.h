// pdeanim format (internal) — file header, chunk framing, checksums, zstd, footer
// (spec/pdeanim-format.md, "File structure", "Chunk", "Footer").
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "format/pdeanim_format.h"

namespace pdeanim {

// "Magic_Number" of the file header: 0x89 'P' 'D' 'A' '\r' '\n' 0x1A '\n' (PNG-style).
extern const uint8_t kFileMagic[8];
// "Footer_Magic", the last 8 bytes of every file: 0x89 'P' 'D' 'A' 'E' 'N' 'D' '\n'... see chunks.cpp.
extern const uint8_t kFooterMagic[8];

// "Chunk_Header" fields.
struct ChunkHeader {
  uint32_t type = 0;
  uint32_t flags = 0;
  uint32_t stored_size = 0;
  uint32_t raw_size = 0;
  uint64_t totalSize() const { return kChunkHeaderSize + uint64_t(stored_size) + kChunkTrailerSize; }
};

// "Footer" fields.
struct Footer {
  uint64_t seek_offset = 0;  // "Seek_Chunk_Offset"
  uint32_t seek_size = 0;    // "Seek_Chunk_Size"
};

// "chunk 'SEGM' #3 at offset 1234" (ordinal < 0: no #).
std::string chunkContext(uint32_t type, uint64_t offset, long ordinal = -1);
// Status with "<prefix>: " in front of its message (ok stays ok).
Status withContext(const Status& s, const std::string& prefix);

// The minor version of format 2 a parsed file header declares, 0 for a 1.0 file (which
// holds only what 2.0 defines). 2.1: "Q_Bytes" 5; 2.2: header coding flags,
// "Motion_Coding" 3, 'SEGR', time kinds HermiteJump and 8-10 (value-only knots).
inline uint16_t versionMinor(const uint8_t* file_header) {
  return file_header[8] == 2 ? static_cast<uint16_t>(file_header[10] | (file_header[11] << 8)) : 0;
}

// Checks the 16-byte file header given the first `available` bytes of the file (which
// may be fewer than 16: then Truncated, unless the bytes already differ from the magic,
// which is BadMagic).
Status parseFileHeader(const uint8_t* data, size_t available);

// Decodes and checks a 16-byte chunk header at file offset `offset`: type letters,
// reserved flags, stored == raw for an uncompressed payload, sizes <= limits.
Status parseChunkHeader(const uint8_t* p, uint64_t offset, const Limits& limits, ChunkHeader* out);

// Verifies the chunk's "Checksum" (XXH32, seed 0, over header + stored payload).
// chunk points at the header; totalSize() bytes must be readable.
Status verifyChunkChecksum(const uint8_t* chunk, const ChunkHeader& header, uint64_t offset);

// The raw payload of a verified chunk: for an uncompressed one, *payload points into
// the chunk; for a zstd one, it is decompressed into *storage (which must be exactly one
// zstd frame declaring raw_size bytes of content).
Status chunkPayload(const uint8_t* chunk, const ChunkHeader& header, uint64_t offset,
                    std::vector<uint8_t>* storage, const uint8_t** payload);

// Checks the 24-byte footer at file offset `offset`: magic and "Footer_Checksum".
Status parseFooter(const uint8_t* p, uint64_t offset, Footer* out);

// Reads the chunk starting at `offset` of a complete buffer: header, bounds and checksum.
Status readChunkAt(const uint8_t* data, size_t size, uint64_t offset, const Limits& limits,
                   ChunkHeader* out);

// --- Writing ---------------------------------------------------------------------

void appendFileHeader(std::vector<uint8_t>* out);
// Appends one chunk; compresses the payload with zstd at `zstd_level` (0 = never) and
// keeps the compressed form only if it is smaller. Returns Internal on a zstd failure.
Status appendChunk(std::vector<uint8_t>* out, uint32_t type, const std::vector<uint8_t>& payload,
                   int zstd_level, void* zstd_cctx);
void appendFooter(std::vector<uint8_t>* out, uint64_t seek_offset, uint32_t seek_size);

}  // namespace pdeanim
