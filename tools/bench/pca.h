// pdeanim bench — the PCA baseline (Alexa & Müller, "Representing Animations by
// Principal Components", 2000) and the lossless raw-zstd baseline.
//
// PCA: the frames form an F x 3V matrix; its mean row is removed, the k leading
// principal components are found through the F x F Gram matrix (A A^T, so the cost is
// F^2 * 3V, not (3V)^2 — F << 3V here), and the file stores the mean (float32), the k
// basis vectors and the F x k coefficients as 16-bit integers (one scale per basis
// vector / per component), the triangles, all through zstd -19. k is the smallest
// that meets the bound (binary search over the measured, quantized reconstruction).
#pragma once

#include <cstdint>
#include <vector>

#include "codec/animation.h"
#include "format/status.h"

namespace pdeanim::bench {

// The principal components of one animation, computed once, encoded at many k.
struct PcaModel {
  uint32_t vertex_count = 0, frame_count = 0;
  std::vector<double> mean;         // 3V
  std::vector<double> basis;        // kmax x 3V, unit rows, leading first
  std::vector<double> coefficients; // F x kmax
  uint32_t kmax = 0;                // numerical rank of the centred frames (<= F - 1)
};

Status pcaAnalyze(const Animation& anim, PcaModel* model);

// The serialized PCA file (zstd -19) for the first k components.
Status pcaEncode(const PcaModel& model, const std::vector<uint32_t>& triangles, uint32_t k,
                 std::vector<uint8_t>* bytes);
// Decodes a PCA file into frames (F x V x 3) and triangles.
Status pcaDecode(const uint8_t* data, size_t size, Animation* anim);

struct PcaResult {
  std::vector<uint8_t> bytes;
  uint32_t k = 0;
  bool meets = false;   // false: even kmax exceeds the bound (bytes are those of kmax)
  double max_error = 0; // of the returned file, scene units
};

// The smallest k whose decoded max vertex error is <= bound_abs.
Status pcaEncodeForBound(const PcaModel& model, const Animation& anim, double bound_abs, PcaResult* result);

// raw-zstd: the float32 frames and uint32 triangles through zstd -19 (lossless).
Status rawZstdEncode(const Animation& anim, std::vector<uint8_t>* bytes);
Status rawZstdDecode(const uint8_t* data, size_t size, Animation* anim);

}  // namespace pdeanim::bench
