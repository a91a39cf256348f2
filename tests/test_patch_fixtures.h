// Editing a valid .pdeanim the way a hostile file would be made: change one chunk's raw
// payload and write the file again with every checksum, the seek table and the footer
// repaired (so that only the edited value is wrong, if anything).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "tests/test_format_fixtures.h"

namespace pdeanim::fixtures {

// The file with the raw payload of its nth chunk of `type` passed through edit(), all
// chunks stored raw. Empty if the file does not split or has no such chunk.
inline std::vector<uint8_t> patchChunk(const std::vector<uint8_t>& file, uint32_t type, size_t nth,
                                       const std::function<void(std::vector<uint8_t>*)>& edit) {
  std::vector<RawChunk> chunks = splitFile(file);
  for (RawChunk& c : chunks)
    if (c.type == type && nth-- == 0) {
      edit(&c.payload);
      return joinFile(chunks, true, 0);
    }
  return {};
}

// Inserts a chunk before the nth chunk of the file (checksums, seek table and footer
// repaired); the chunk's framing is given as is: `stored` is written as its payload with
// the header's flags and Raw_Size, so a test can claim any raw size.
inline std::vector<uint8_t> insertChunk(const std::vector<uint8_t>& file, size_t before, uint32_t type, uint32_t flags,
                                        uint32_t raw_size, const std::vector<uint8_t>& stored) {
  std::vector<RawChunk> chunks = splitFile(file);
  if (before > chunks.size()) return {};
  std::vector<uint8_t> joined = joinFile(chunks, true, 0);
  // Find the byte offset of chunk `before` in the joined file and splice the new chunk in.
  std::vector<ChunkInfo> info;
  if (!listChunks(joined.data(), joined.size(), &info).ok() || before >= info.size()) return {};
  const size_t at = static_cast<size_t>(info[before].offset);
  std::vector<uint8_t> chunk;
  putLE32(&chunk, type);
  putLE32(&chunk, flags);
  putLE32(&chunk, static_cast<uint32_t>(stored.size()));
  putLE32(&chunk, raw_size);
  putBytes(&chunk, stored.data(), stored.size());
  putLE32(&chunk, XXH32(chunk.data(), chunk.size(), 0));
  // Re-join with the new chunk as an opaque entry: rebuild the seek table by shifting
  // every segment offset after `at`.
  std::vector<uint8_t> out(joined.begin(), joined.begin() + at);
  out.insert(out.end(), chunk.begin(), chunk.end());
  out.insert(out.end(), joined.begin() + at, joined.end());
  const size_t shift = chunk.size();
  // The 'SEEK' chunk and the footer moved: rewrite the seek entries and the footer.
  const size_t seek_at = static_cast<size_t>(info.back().offset) + shift;
  std::vector<SeekEntry> seek;
  for (const ChunkInfo& c : info)
    if (chunkIsSegment(c.type)) {
      SeekEntry e;
      const size_t o = static_cast<size_t>(c.offset) + (c.offset >= at ? shift : 0);
      const uint8_t* p = out.data() + o + kChunkHeaderSize;  // joinFile stores payloads raw
      e.t0 = bitsDouble(loadLE64(p));
      e.t1 = bitsDouble(loadLE64(p + 8));
      e.offset = o;
      e.size = static_cast<uint32_t>(c.totalSize());
      seek.push_back(e);
    }
  std::vector<uint8_t> payload;
  encodeSeek(seek, &payload);
  out.resize(seek_at);
  std::vector<uint8_t> tail;
  appendChunk(&tail, kChunkSeek, payload, 0, nullptr);
  out.insert(out.end(), tail.begin(), tail.end());
  appendFooter(&out, seek_at, static_cast<uint32_t>(tail.size()));
  return out;
}

}  // namespace pdeanim::fixtures
