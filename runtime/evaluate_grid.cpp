// The Evaluator's grid segments (spec §12.12): quantized positions per source frame, all of
// them or two at a time decoded forward from a GridFrameReader.
#include "runtime/evaluate_internal.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <string>

namespace pdeanim {

using namespace evaluate_detail;

Status EvaluatorCore::setGridSegment(uint32_t index, GridFrameReader reader, bool forward_only) {
  PreparedSegment p;
  PDEANIM_RETURN_IF_ERROR(prepareGridSegment(index, std::move(reader), forward_only, &p));
  installSegment(&p);
  return Status();
}

Status EvaluatorCore::prepareGridSegment(uint32_t index, GridFrameReader reader, bool forward_only,
                                         PreparedSegment* out) const {
  if (index >= segment_count_) return Status(ErrorCode::InvalidArgument, "segment index out of range");
  const Segment& f = reader.segment();
  if (!f.grid || f.frame_end < f.frame_begin || reader.valuesPerFrame() != 3ull * vertex_count_ ||
      !(f.grid_step >= kGridMinStep && f.grid_step <= kGridMaxStep))
    return corrupt("grid segment does not match the vertices");
  if (!std::isfinite(f.t0) || !std::isfinite(f.t1) || f.t1 < f.t0) return corrupt("segment has a bad time range");
  SegmentData sd;
  sd.t0 = f.t0;
  sd.t1 = f.t1;
  sd.grid = true;
  sd.frame_begin = f.frame_begin;
  sd.frames = reader.frameCount();
  sd.grid_step = f.grid_step;
  sd.windowed = true;
  sd.forward_only = forward_only;
  sd.grid_q.assign(std::min<size_t>(2, sd.frames) * reader.valuesPerFrame(), 0);
  sd.reader = std::move(reader);
  if (sd.reader.nextFrame() != 0 && !sd.reader.rewind())
    return Status(ErrorCode::InvalidArgument, "setGridSegment: the reader has dropped its first frames");
  sd.loaded = true;
  out->index = index;
  out->data = std::make_unique<SegmentData>(std::move(sd));
  return Status();
}

const int32_t* EvaluatorCore::SegmentData::windowFrame(uint32_t k) const {
  if (!windowed || window == 0) return nullptr;
  const size_t n = reader.valuesPerFrame();
  const uint32_t newest_frame = reader.nextFrame() - 1;
  if (k == newest_frame) return grid_q.data() + newest * n;
  if (window == 2 && k + 1 == newest_frame) return grid_q.data() + (1 - newest) * n;
  return nullptr;
}

uint32_t EvaluatorCore::gridDecodeTarget(const SegmentData& seg, double t) const {
  uint32_t first = 0, last = 0;
  gridFramesFor(seg, t, &first, &last);
  return std::max<uint32_t>(last, seg.frames > 1 ? 1 : 0);
}

Status EvaluatorCore::prepareGrid(double t, uint32_t* decoded) {
  if (decoded) *decoded = 0;
  if (std::isfinite(t)) t = policyTime(t);
  const int si = segmentForPolicyTime(t);
  if (si < 0) return Status(ErrorCode::NotAvailable, "no loaded segment holds t = " + std::to_string(t));
  SegmentData& seg = segments_[si];
  if (!seg.windowed) return Status();
  const double tg = gridTime(seg, t);
  if (gridFramesHeld(seg, tg)) return Status();
  const uint32_t target = gridDecodeTarget(seg, tg);
  if (target >= seg.reader.framesHeld())
    return Status(ErrorCode::NotAvailable, "the grid frames around t = " + std::to_string(t) + " are not held (loadGridSegment's until)");
  if (seg.reader.nextFrame() > target) {  // a backward seek: from the segment's first frame
    if (!seg.reader.rewind())
      return Status(ErrorCode::NotAvailable, "the grid frames around t = " + std::to_string(t) + " were dropped (forward_only)");
    seg.window = 0;
  }
  const size_t n = seg.reader.valuesPerFrame();
  int32_t* half[2] = {seg.grid_q.data(), seg.grid_q.data() + (seg.frames > 1 ? n : 0)};
  while (seg.reader.nextFrame() <= target) {
    const uint32_t f = seg.reader.nextFrame();
    // Window 0: into half 0; 1: the free half; 2: over the older frame (in place).
    const uint8_t out = seg.window == 0 ? 0 : static_cast<uint8_t>(1 - seg.newest);
    const Status st = seg.reader.decodeNext(f >= 1 ? half[seg.newest] : nullptr, f >= 2 ? half[1 - seg.newest] : nullptr,
                                            half[out]);
    if (!st.ok()) {
      if (!seg.reader.rewind()) seg = SegmentData();  // the frames before are gone: set it again
      else seg.window = 0;
      return st;
    }
    seg.newest = out;
    seg.window = std::min<uint32_t>(2, seg.window + 1);
    if (decoded) ++*decoded;
  }
  if (seg.forward_only) seg.reader.dropDecoded();
  return Status();
}

void EvaluatorCore::gridCoordinate(const SegmentData& seg, double t_start, double fps, double t, uint32_t* k_out,
                               double* w_out) {
  // Frame coordinate of t among the segment's frames (spec "Grid segments"), snapped to
  // a frame within 1e-9 so that source frame times are exact.
  double s = (t - t_start) * fps - seg.frame_begin;
  const double last = static_cast<double>(seg.frames - 1);
  if (!(s > 0)) s = 0;
  if (s > last) s = last;
  const double r = std::nearbyint(s);
  if (std::fabs(s - r) < 1e-9) s = r;
  uint32_t k = static_cast<uint32_t>(s);
  if (k + 1 >= seg.frames) k = seg.frames > 1 ? seg.frames - 2 : 0;
  *k_out = k;
  *w_out = s - k;
}

void EvaluatorCore::gridFramesFor(const SegmentData& seg, double t, uint32_t* first, uint32_t* last) const {
  double w = 0;
  gridCoordinate(seg, t_start_, fps_, t, first, &w);
  *last = (w == 0.0 || seg.frames == 1) ? *first : *first + 1;
}

bool EvaluatorCore::gridFramesHeld(const SegmentData& seg, double t) const {
  if (!seg.windowed) return true;
  uint32_t first = 0, last = 0;
  gridFramesFor(seg, t, &first, &last);
  return seg.windowFrame(first) && seg.windowFrame(last);
}

void EvaluatorCore::evaluateGrid(const SegmentData& seg, double t, float* positions, size_t lo, size_t hi) const {
  uint32_t k = 0;
  double w = 0;
  gridCoordinate(seg, t_start_, fps_, t, &k, &w);
  const size_t n = 3 * static_cast<size_t>(vertex_count_);
  hi = std::min(hi, n);
  if (!seg.grid_off.empty()) {  // q = base + offset: the same integers as grid_q
    const int32_t* base = seg.grid_base.data();
    const uint16_t* oa = seg.grid_off.data() + k * n;
    if (w == 0.0 || seg.frames == 1) {
      for (size_t i = lo; i < hi; ++i) positions[i] = static_cast<float>((base[i] + static_cast<int32_t>(oa[i])) * seg.grid_step);
      return;
    }
    const uint16_t* ob = oa + n;
    for (size_t i = lo; i < hi; ++i)
      positions[i] = static_cast<float>((1.0 - w) * ((base[i] + static_cast<int32_t>(oa[i])) * seg.grid_step) +
                                        w * ((base[i] + static_cast<int32_t>(ob[i])) * seg.grid_step));
    return;
  }
  // Every frame in grid_q, or (setGridSegment) the two held (evaluate() checked them).
  const int32_t* a = seg.windowed ? seg.windowFrame(k) : seg.grid_q.data() + k * n;
  if (!a) return;
  if (w == 0.0 || seg.frames == 1) {
    for (size_t i = lo; i < hi; ++i) positions[i] = static_cast<float>(a[i] * seg.grid_step);
    return;
  }
  const int32_t* b = seg.windowed ? seg.windowFrame(k + 1) : a + n;
  if (!b) return;
  for (size_t i = lo; i < hi; ++i)
    positions[i] = static_cast<float>((1.0 - w) * (a[i] * seg.grid_step) + w * (b[i] * seg.grid_step));
}

}  // namespace pdeanim
