// pdeanim format — the payload of 'SEGG' (spec §8.12): grid segments.
#include "format/payloads.h"

#include <algorithm>
#include <string>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/motion_coding.h"
#include "format/payload_util.h"
#include "format/q_coding.h"
#include "format/validate.h"

namespace pdeanim {

// --- 'SEGG' (2.0) -----------------------------------------------------------------

namespace {
// Prediction of value i (frame-major, stride 3V per frame) of a grid segment.
inline int64_t predictGrid(const int32_t* q, size_t i, size_t per_frame, uint8_t order) {
  if (i < per_frame) return i >= 3 ? q[i - 3] : 0;  // first frame: the previous vertex, same axis
  const size_t v = i % per_frame;                   // 3 * vertex + axis
  if (order == 2 && i >= 2 * per_frame) return 2 * int64_t(q[i - per_frame]) - q[i - 2 * per_frame];
  // 3: the previous frame plus the previous vertex's motion since then (neighbours move together).
  if (order == 3 && v >= 3) return int64_t(q[i - per_frame]) + q[i - 3] - q[i - per_frame - 3];
  // 4: order 2 plus the previous vertex's deviation from its own order-2 prediction.
  if (order == 4 && v >= 3 && i >= 2 * per_frame)
    return 2 * int64_t(q[i - per_frame]) - q[i - 2 * per_frame] +
           (int64_t(q[i - 3]) - (2 * int64_t(q[i - per_frame - 3]) - q[i - 2 * per_frame - 3]));
  return q[i - per_frame];
}
}  // namespace

bool gridResidualsFit(const Segment& s, uint32_t vertex_count) {
  const size_t per_frame = 3 * static_cast<size_t>(vertex_count);
  for (size_t i = 0; i < s.grid_q.size(); ++i) {
    const int64_t d = s.grid_q[i] - predictGrid(s.grid_q.data(), i, per_frame, s.grid_predictor);
    if (d < INT32_MIN || d > INT32_MAX) return false;
  }
  return true;
}

void encodeGridSegment(const Segment& s, std::vector<uint8_t>* out) {
  putF64(out, s.t0);
  putF64(out, s.t1);
  putLE32(out, s.frame_begin);
  putLE32(out, s.frame_end);
  putF32(out, s.grid_step);  // "Grid_Step"
  const size_t frames = s.frame_end - s.frame_begin + 1;
  const size_t per_frame = frames ? s.grid_q.size() / frames : 0;
  putU8(out, s.grid_predictor);  // "Grid_Predictor"
  for (size_t i = 0; i < s.grid_q.size(); ++i)  // "Grid_Residuals" (validateEncoded: each fits an int32)
    putZigzag(out, static_cast<int32_t>(s.grid_q[i] - predictGrid(s.grid_q.data(), i, per_frame, s.grid_predictor)));
}

Status decodeGridSegment(const uint8_t* p, size_t size, const Header& h, Segment* s) {
  ByteReader r(p, size);
  r.f64(&s->t0);
  r.f64(&s->t1);
  r.le32(&s->frame_begin);
  r.le32(&s->frame_end);
  r.f32(&s->grid_step);
  uint8_t order = 0;
  r.u8(&order);
  if (!r.ok()) return r.status();
  if (s->frame_begin > s->frame_end || s->frame_end >= h.frame_count)
    return Status(ErrorCode::Corrupt, "frame range [" + std::to_string(s->frame_begin) + ", " +
                                          std::to_string(s->frame_end) + "] is not inside [0, frame_count)");
  if (order < 1 || order > 4)
    return Status(ErrorCode::Corrupt, "grid predictor " + std::to_string(order) + " is not 1 to 4");
  const uint64_t per_frame = 3ull * h.vertex_count;
  const uint64_t values = per_frame * (uint64_t(s->frame_end) - s->frame_begin + 1);
  if (!r.need(values, "grid positions")) return r.status();
  s->grid = true;
  s->grid_predictor = order;
  s->terms.clear();
  s->term_offsets.clear();
  s->grid_q.assign(values, 0);
  for (uint64_t i = 0; i < values; ++i) {
    int32_t d = 0;
    if (!r.zigzag(&d)) break;
    const int64_t v = predictGrid(s->grid_q.data(), i, per_frame, order) + d;
    if (v > kGridMaxQ || v < -kGridMaxQ)
      return Status(ErrorCode::Corrupt, "grid value " + std::to_string(v) + " exceeds 2^30 in magnitude");
    s->grid_q[i] = static_cast<int32_t>(v);
  }
  return finishReader(r);
}

}  // namespace pdeanim
