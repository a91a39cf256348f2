// pdeanim format (internal) — "Motion_Stream" (2.2): the knot values of a 'MOTN' chunk
// range coded with adaptive contexts (spec/pdeanim-format.md §8.11).
//
// Same channels, same order and the same quantized values as the 2.0 varint layout
// (part by part, channels r_x r_y r_z T_x T_y T_z, K knots each), but every channel's
// "Predictor" and its K residuals are coded with the binarization of range_coder.h in
// contexts chosen from values the decoder already holds (motionContext()).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "format/encoded.h"
#include "format/status.h"

namespace pdeanim {

// "Motion_Coding": the byte where a 2.0 'MOTN' holds channel 0's "Predictor" (0..2);
// 3 (2.2) says that "Motion_Stream" fills the rest of the payload.
constexpr uint8_t kMotionCodingStream = 3;
// 4 (2.4): "Motion_Rans" fills the rest: the same predictors, residuals and contexts, the
// residuals' classes by static rANS (format/rans.h) with spec/motion_class_frequencies.inc.
constexpr uint8_t kMotionCodingRans = 4;
// Predictors of the coded layout: 0..2 as in 2.0, 3 damped second order.
constexpr int kMotionStreamPredictors = 4;
// A decoder refuses a stream that claims more than this many values per byte: no
// encoder gets near it (a value costs >= 1 context bit, and a bit >= 0.011 bits at the
// coder's most skewed probability 4065/4096, i.e. <= 727 values a byte), and it bounds
// what a short stream can make a decoder allocate and do.
constexpr uint64_t kMaxCodedValuesPerByte = 1024;

// Appends the "Motion_Stream" of m's knots (m valid: rot/trans of 3 P K values).
void encodeMotionStream(const Motion& m, std::vector<uint8_t>* out);
// Decodes exactly `size` bytes into m->rot, m->trans (m holds part_count, knot_count,
// and rot/trans already sized 3 P K). Corrupt on a stream that is not exactly the coding
// of that many values, on a predictor > 3 and on a knot value beyond +-2^24.
// buffers: reused from one call to the next (range_coder.h DecodeBuffers), or null.
struct DecodeBuffers;
Status decodeMotionStream(const uint8_t* p, size_t size, Motion* m, DecodeBuffers* buffers = nullptr);
// The same as "Motion_Rans" (2.4): each channel's predictor as 2 raw bits.
void encodeMotionRans(const Motion& m, std::vector<uint8_t>* out);
Status decodeMotionRans(const uint8_t* p, size_t size, Motion* m, DecodeBuffers* buffers = nullptr);

// Measurements (research/q_table_train.cpp --motion): the residuals "Motion_Stream" codes,
// as class symbols min(class, 15) counted per "Motion_Context" (800 of them) into *counts,
// plus the raw bits a sign-and-low-bits coding of them would take (*raw_bits, added to).
constexpr int kMotionContextCount = 2 * kMotionStreamPredictors * 10 * 10;
void countMotionClasses(const Motion& m, std::vector<std::array<uint64_t, 16>>* counts, uint64_t* raw_bits);

}  // namespace pdeanim
