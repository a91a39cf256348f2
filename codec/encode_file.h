// pdeanim codec — the encoder's one entry point for a file: Animation -> the bytes of a
// verified .pdeanim. This is what the CLI, the bench, the demo and a C++ user call; it
// holds the whole encoder policy (the part-count search, the grid fallback, the triangle
// order, the read-back check), so every caller gets the same file for the same options.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "codec/encode.h"
#include "format/pdeanim_format.h"

namespace pdeanim {

struct EncodeResult {
  std::vector<uint8_t> bytes;    // the verified file
  EncodeStats stats;             // stats.errors: of `bytes`, every source frame
  double encode_seconds = 0.0;
};

// Encodes `anim` and serializes it with `metadata_json` (spec §8.1 'META'). The bytes read
// back to exactly the encoded data, whose errors encode() measured with the runtime
// Evaluator on every source frame (stats.errors): never bytes that violate the bound.
// options.parts < 0 (automatic motion frames): each of partCandidates() (codec/parts.h) is
// encoded, with its grid fallback, from every 4th frame (animations of 64 frames or more),
// those within 12 % of the smallest of these from every frame, and the smallest file
// (compared at zstd level 3) is kept (spec/rationale.md, "Part counts"). The file does not
// depend on options.threads; with threads the candidates run at the same time.
// options.grid_fallback: segments become quantized positions (spec "Grid segments")
// where that is smaller. Unless options.keep_triangle_order, the triangles are stored in
// the order of smallestTriangleOrder() (codec/triangle_order.h).
Status encodeFile(const Animation& anim, const EncodeOptions& options, const std::string& metadata_json,
                  EncodeResult* result);

// The bytes of `encoded` (with metadata_json), checked to read back to exactly it, so
// the file evaluates to exactly what the encoder measured. Used by encodeFile and by the
// paper's reproduction (codec/paper/paper.h, encodePaperFile).
Status serializeVerified(Encoded* encoded, const std::string& metadata_json, EncodeResult* result);

}  // namespace pdeanim
