// pdeanim paper — the paper's method as an encoder ("paper mode"): one time segment
// between two keyframes, one closed-form term (form 1..4, M, K, eight coefficients)
// per curve and axis, fitted by variable projection (codec/paper/fit.h). It has no
// error bound; it reports the error it reaches, measured with the runtime Evaluator on
// every frame it covers. It reproduces the paper; the codec is codec/encode.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "codec/curves.h"
#include "codec/encode.h"
#include "codec/encode_file.h"
#include "codec/animation.h"

namespace pdeanim {

struct PaperOptions {
  int keyframe_a = -1, keyframe_b = -1;   // the two keyframes (default first and last)
  ParamKind param = ParamKind::PerAxis;   // u per axis (the paper's) or chord length
  uint32_t curve_length = 0;              // target points per curve; 0 = 70 (the paper's 67-71)
  std::vector<Chain> curves;              // explicit curves (must cover every vertex once); empty = extract
  uint32_t threads = 1;                   // the output does not depend on it
};

// Encodes frames keyframe_a..keyframe_b of `anim` (the file covers those frames).
// stats->errors: measured by the runtime Evaluator on every covered frame; header.max_error
// is that maximum; header.error_bound is 0 (no bound).
Status encodePaper(const Animation& anim, const PaperOptions& options, Encoded* out, EncodeStats* stats);

// encodePaper serialized with `metadata_json` and read back like encodeFile's output
// (serializeVerified); it has no bound and reports the error it reached (stats.errors).
Status encodePaperFile(const Animation& anim, const PaperOptions& options, const std::string& metadata_json,
                       EncodeResult* result);

}  // namespace pdeanim
