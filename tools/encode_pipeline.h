// pdeanim tools — encode (which measures its result with the runtime Evaluator on every
// source frame and guarantees the bound), write to bytes, check that the bytes read back
// to exactly what was encoded; choose the part count and the grid fallback by file size.
// Shared by `encode`, `demo` and `bench`.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "codec/encode.h"
#include "codec/parts.h"
#include "codec/paper/paper.h"
#include "format/pdeanim_format.h"

namespace pdeanim {

struct EncodeResult {
  std::vector<uint8_t> bytes;    // the verified file
  EncodeStats stats;             // stats.errors: of `bytes`, every source frame
  double encode_seconds = 0.0;
};

// Encodes and serializes with `metadata_json`; the bytes read back to exactly the
// encoded data, whose errors encode() measured (stats.errors); never bytes that violate
// the bound.
// options.parts < 0 (automatic motion frames): encodes with each of partCandidates()
// (codec/parts.h) and keeps the smallest file.
Status encodeVerified(const Animation& anim, const EncodeOptions& options, const std::string& metadata_json,
                      EncodeResult* result);

// The paper's method (codec/paper/paper.h), serialized and read back the same way; it
// has no bound and reports the error it reached (stats.errors).
Status encodePaperVerified(const Animation& anim, const PaperOptions& options, const std::string& metadata_json,
                           EncodeResult* result);

}  // namespace pdeanim
