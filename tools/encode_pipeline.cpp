#include "tools/encode_pipeline.h"

#include <chrono>

#include "codec/evaluate.h"

namespace pdeanim {

Status encodeVerified(const Animation& anim, const EncodeOptions& options, const std::string& metadata_json,
                      EncodeResult* result) {
  *result = EncodeResult();
  const auto start = std::chrono::steady_clock::now();
  EncodeOptions opts = options;
  double tighten = 1.0, bound = 0.0;
  for (uint32_t attempt = 1; attempt <= 4; ++attempt) {
    result->attempts = attempt;
    Encoded encoded;
    PDEANIM_RETURN_IF_ERROR(encode(anim, opts, &encoded, &result->stats));
    encoded.metadata_json = metadata_json;
    std::vector<uint8_t> bytes;
    PDEANIM_RETURN_IF_ERROR(writeEncoded(encoded, WriteOptions(), &bytes));
    // Verify through the runtime path: parse the bytes, build the Evaluator, evaluate
    // every source frame.
    Encoded decoded;
    PDEANIM_RETURN_IF_ERROR(readEncoded(bytes.data(), bytes.size(), &decoded));
    Evaluator evaluator;
    PDEANIM_RETURN_IF_ERROR(evaluator.init(decoded));
    PDEANIM_RETURN_IF_ERROR(measureError(evaluator, anim, &result->errors));
    if (attempt == 1) bound = result->stats.bound_abs;
    result->stats.bound_abs = bound;
    if (options.mode == EncodeMode::Paper || result->errors.max <= bound) {
      // Record the verified error in the header (the coefficients do not change).
      decoded.header.max_error = static_cast<float>(result->errors.max);
      encoded.header.max_error = decoded.header.max_error;
      // error_bound is the bound that was asked for (spec §8.1), not the tightened
      // internal target of a retry.
      if (options.mode != EncodeMode::Paper) encoded.header.error_bound = static_cast<float>(bound);
      PDEANIM_RETURN_IF_ERROR(writeEncoded(encoded, WriteOptions(), &result->bytes));
      result->encode_seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      return Status();
    }
    // The float runtime missed the bound the double-precision fit met: tighten, retry.
    tighten *= 0.8;
    opts.max_error_abs = bound * tighten;
  }
  return Status(ErrorCode::Internal, "the decoded error " + std::to_string(result->errors.max) +
                                         " exceeds the bound " + std::to_string(bound) +
                                         " after 4 attempts; no file written");
}

}  // namespace pdeanim

