// The Evaluator's motion frames (spec §12.10): the packed knots, and the knots held for a
// window of time.
#include "runtime/evaluate_internal.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <string>

namespace pdeanim {

using namespace evaluate_detail;

Status EvaluatorCore::setMotion(const Motion& motion) {
  if (!motion.empty()) {
    if (motion.vertex_part.size() != vertex_count_ || motion.pivot.size() != motion.part_count ||
        motion.rot_exp.size() != motion.part_count ||
        motion.rot.size() != 3ull * motion.part_count * motion.knot_count ||
        motion.trans.size() != motion.rot.size() || motion.knot_count == 0 || motion.knot_step == 0)
      return corrupt("motion frames do not match the vertices");
    for (uint32_t p : motion.vertex_part)
      if (p >= motion.part_count) return corrupt("a vertex's part is out of range");
  }
  motion_ = motion;
  // Each point's part in curve order (parts < 2^16: format Limits), read by evaluate()
  // instead of vertex_part[vertex].
  point_part_.clear();
  const bool have_curves = chain16_.size() + chain32_.size() == vertex_count_;  // not for all-grid files
  if (!motion.empty() && have_curves) {
    if (motion.part_count > 65536u) return corrupt("too many motion parts for the evaluator");
    point_part_.resize(vertex_count_);
    for (size_t i = 0; i < vertex_count_; ++i)
      point_part_[i] = static_cast<uint16_t>(motion.vertex_part[chain16_.empty() ? chain32_[i] : chain16_[i]]);
    std::vector<uint32_t>().swap(motion_.vertex_part);
  }
  rot_ = PackedKnots();
  trans_ = PackedKnots();
  // The knots packed (the same values, so the same transforms): offsets from a minimum per
  // block of knots, mostly one byte each (|q| <= 2^24; setMotion's caller validated it).
  if (!motion.empty() && motion.rot.size() < PackedKnots::kMaxValues) {
    if (!motionKnotsInRange(motion)) return corrupt("a motion knot value exceeds 2^24 in magnitude");
    rot_.pack(motion.rot, motion.part_count, motion.knot_count);
    trans_.pack(motion.trans, motion.part_count, motion.knot_count);
    std::vector<int32_t>().swap(motion_.rot);
    std::vector<int32_t>().swap(motion_.trans);
  }
  return Status();
}

uint32_t EvaluatorCore::motionInterval(double t) const {
  const uint32_t n = motion_.knot_count;
  const uint32_t k = static_cast<uint32_t>(motionKnotCoordinate(motion_, t_start_, fps_, t));
  return n >= 2 ? std::min(k, n - 2) : 0u;
}

void EvaluatorCore::motionKnotsFor(double t0, double t1, uint32_t* first, uint32_t* last) const {
  const uint32_t n = motion_.knot_count;
  *first = 1;
  *last = 0;
  if (motion_.empty() || n == 0) return;
  // motionInterval is non-decreasing in t.
  const uint32_t k0 = motionInterval(std::min(t0, t1)), k1 = motionInterval(std::max(t0, t1));
  // It reads knots k-1 .. k+2; one more each side as a margin.
  *first = k0 >= 2 ? k0 - 2 : 0;
  *last = static_cast<uint32_t>(std::min<uint64_t>(n - 1, uint64_t(k1) + 3));
}

bool EvaluatorCore::motionKnotsCover(double t) const {
  if (motion_.empty() || !motion_.rot.empty()) return true;  // none, or all held unpacked
  const uint32_t n = motion_.knot_count;
  const uint32_t k = motionInterval(t);
  return rot_.covers(k >= 1 ? k - 1 : 0, std::min(k + 2, n - 1)) && trans_.covers(k >= 1 ? k - 1 : 0, std::min(k + 2, n - 1));
}

bool EvaluatorCore::motionKnotsHeld(uint32_t* first, uint32_t* last) const {
  *first = 1;
  *last = 0;
  if (motion_.empty()) return false;
  if (!motion_.rot.empty()) {
    *first = 0;
    *last = motion_.knot_count - 1;
  } else if (rot_.knotCount() > 0) {
    *first = rot_.firstKnot();
    *last = rot_.firstKnot() + rot_.knotCount() - 1;
  }
  return *first <= *last;
}

Status EvaluatorCore::setMotionKnots(const Motion& knots, uint32_t first, uint32_t last) {
  PackedKnots rot, trans;
  PDEANIM_RETURN_IF_ERROR(packMotionKnots(knots, first, last, &rot, &trans));
  installMotionKnots(&rot, &trans);
  return Status();
}

void EvaluatorCore::installMotionKnots(PackedKnots* rot, PackedKnots* trans) {
  std::vector<int32_t>().swap(motion_.rot);
  std::vector<int32_t>().swap(motion_.trans);
  rot_ = std::move(*rot);
  trans_ = std::move(*trans);
  *rot = PackedKnots();
  *trans = PackedKnots();
}

Status EvaluatorCore::packMotionKnots(const Motion& knots, uint32_t first, uint32_t last, PackedKnots* rot,
                                      PackedKnots* trans) const {
  if (motion_.empty()) return Status(ErrorCode::InvalidArgument, "setMotionKnots: the file has no motion frames");
  const uint32_t n = motion_.knot_count;
  if (knots.part_count != motion_.part_count || knots.knot_count != n || knots.knot_step != motion_.knot_step ||
      knots.trans_exp != motion_.trans_exp || knots.rot_exp != motion_.rot_exp ||
      knots.rot.size() != 3ull * knots.part_count * n || knots.trans.size() != knots.rot.size())
    return Status(ErrorCode::InvalidArgument, "setMotionKnots: the knots do not match the static part's motion frames");
  if (!motionKnotsInRange(knots)) return corrupt("a motion knot value exceeds 2^24 in magnitude");
  if (first <= last && (last >= n || 3ull * knots.part_count * (last - first + 1) >= PackedKnots::kMaxValues))
    return Status(ErrorCode::InvalidArgument, "setMotionKnots: knot range out of bounds");
  *rot = PackedKnots();
  *trans = PackedKnots();
  if (first <= last) {
    rot->pack(knots.rot, knots.part_count, n, first, last - first + 1);
    trans->pack(knots.trans, knots.part_count, n, first, last - first + 1);
  }
  return Status();
}

void EvaluatorCore::releaseMotionKnots() {
  if (motion_.empty()) return;
  std::vector<int32_t>().swap(motion_.rot);
  std::vector<int32_t>().swap(motion_.trans);
  rot_ = PackedKnots();
  trans_ = PackedKnots();
}

}  // namespace pdeanim
