// pdeanim tools — encode (which measures its result with the runtime Evaluator on every
// source frame and guarantees the bound), write to bytes, check that the bytes read back
// to exactly what was encoded; choose the part count and the grid fallback by file size.
// Shared by `encode`, `demo` and `bench`.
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

// Encodes and serializes with `metadata_json`; the bytes read back to exactly the
// encoded data, whose errors encode() measured (stats.errors). Auto mode never returns
// bytes that violate the bound; paper mode reports the error it reached.
// options.parts < 0 (automatic motion frames): encodes with each of partCandidates()
// and keeps the smallest file.
std::vector<int> partCandidates(const Animation& anim);

Status encodeVerified(const Animation& anim, const EncodeOptions& options, const std::string& metadata_json,
                      EncodeResult* result);

}  // namespace pdeanim
