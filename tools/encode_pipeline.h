// pdeanim tools — encode, write to bytes, decode those bytes with the runtime path and
// check the bound on every source frame; shared by `encode`, `demo` and `bench`.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "codec/encode.h"
#include "format/pdeanim_format.h"

namespace pdeanim {

struct EncodeResult {
  std::vector<uint8_t> bytes;    // the verified file
  EncodeStats stats;
  ErrorStats errors;             // measured by decoding `bytes`, every source frame
  double encode_seconds = 0.0;
  uint32_t attempts = 0;         // encodes needed to meet the bound (tightened retries)
};

// Encodes, serializes with `metadata_json`, decodes the bytes and measures the error on
// every source frame. Auto mode: if the decoded error exceeds the bound the encode is
// repeated with a tighter internal target; never returns bytes that violate the bound
// (ErrorCode::Internal instead). Paper mode: no bound, the reached error is reported.
// options.parts < 0 (automatic motion frames): encodes with each of partCandidates()
// and keeps the smallest file.
std::vector<int> partCandidates(const Animation& anim);

Status encodeVerified(const Animation& anim, const EncodeOptions& options, const std::string& metadata_json,
                      EncodeResult* result);

}  // namespace pdeanim
