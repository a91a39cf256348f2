#include "runtime/frame_sampler.h"

#include <algorithm>
#include <cmath>

namespace pdeanim {

Status FrameSampler::init(const Evaluator* evaluator, const Header& header, const std::vector<uint32_t>& cuts) {
  if (!evaluator) return Status(ErrorCode::InvalidArgument, "FrameSampler: no evaluator");
  if (!(header.fps > 0) || header.frame_count == 0)
    return Status(ErrorCode::InvalidArgument, "FrameSampler: the header has no frames");
  ev_ = evaluator;
  t_start_ = header.t_start;
  fps_ = header.fps;
  frames_ = header.frame_count;
  vertices_ = evaluator->vertexCount();
  interpolate_ = (header.flags & kHeaderFlagFrameInterpolation) != 0;
  cuts_ = cuts;
  clear();
  return Status();
}

void FrameSampler::clear() {
  for (Held& h : held_) {
    h.frame = -1;
    h.used = 0;
  }
}

size_t FrameSampler::memoryBytes() const {
  size_t n = 0;
  for (const Held& h : held_) n += h.p.size() * sizeof(float);
  return n;
}

double FrameSampler::frameTime(int64_t f) const { return t_start_ + static_cast<double>(f) / fps_; }

bool FrameSampler::cutAfter(int64_t frame) const {
  return frame >= 0 && std::binary_search(cuts_.begin(), cuts_.end(), static_cast<uint32_t>(frame));
}

void FrameSampler::weights(double t, int64_t* first, float w[4], bool* exact) const {
  // spec §12.13: the frame coordinate s of t, snapped to a frame within 1e-9 so that
  // source frame times give exactly the verified frame positions.
  const double last = static_cast<double>(frames_ - 1);
  double s = (ev_->policyTime(t) - t_start_) * fps_;
  if (!(s > 0)) s = 0;
  if (s > last) s = last;
  const double r = std::nearbyint(s);
  if (std::fabs(s - r) < 1e-9) s = r;
  if (s == r || frames_ == 1) {
    *first = static_cast<int64_t>(r) - 1;
    w[0] = 0.0f, w[1] = 1.0f, w[2] = 0.0f, w[3] = 0.0f;
    *exact = true;
    return;
  }
  int64_t k = static_cast<int64_t>(std::floor(s));
  if (k > static_cast<int64_t>(frames_) - 2) k = static_cast<int64_t>(frames_) - 2;
  const double u = s - static_cast<double>(k);
  const double u2 = u * u, u3 = u2 * u;
  double c0 = 0.5 * (2.0 * u2 - u - u3);
  double c1 = 0.5 * (2.0 - 5.0 * u2 + 3.0 * u3);
  double c2 = 0.5 * (u + 4.0 * u2 - 3.0 * u3);
  double c3 = 0.5 * (u3 - u2);
  if (cutAfter(k)) {
    // The jump lies inside this interval, and no frame says where: a straight line.
    c0 = 0.0, c1 = 1.0 - u, c2 = u, c3 = 0.0;
  } else {
    // One-sided at the file's ends and next to a cut: the missing neighbour is the
    // reflection 2 X(end) - X(next), folded into the weights.
    if (k == 0 || cutAfter(k - 1)) {
      c1 += 2.0 * c0;
      c2 -= c0;
      c0 = 0.0;
    }
    if (k + 2 == static_cast<int64_t>(frames_) || cutAfter(k + 1)) {
      c2 += 2.0 * c3;
      c1 -= c3;
      c3 = 0.0;
    }
  }
  *first = k - 1;
  w[0] = static_cast<float>(c0), w[1] = static_cast<float>(c1), w[2] = static_cast<float>(c2),
  w[3] = static_cast<float>(c3);
  *exact = false;
}

int FrameSampler::timesFor(double t, double times[4]) const {
  if (!interpolate_) {
    times[0] = ev_->policyTime(t);
    return 1;
  }
  int64_t first = 0;
  float w[4];
  bool exact = false;
  weights(t, &first, w, &exact);
  int n = 0;
  for (int i = 0; i < 4; ++i)
    if (w[i] != 0.0f) times[n++] = frameTime(first + i);
  return n;
}

Status FrameSampler::frame(int64_t f, const float** out) {
  Held* victim = &held_[0];
  for (Held& h : held_) {
    if (h.frame == f) {
      h.used = ++clock_;
      *out = h.p.data();
      return Status();
    }
    if (h.used < victim->used) victim = &h;
  }
  victim->p.resize(3 * static_cast<size_t>(vertices_));
  victim->frame = -1;
  PDEANIM_RETURN_IF_ERROR(evaluateFrame(f, victim->p.data()));
  victim->frame = f;
  victim->used = ++clock_;
  *out = victim->p.data();
  return Status();
}

namespace {

template <bool kOuterLeft, bool kOuterRight>
void blend(const float* const p[4], const float w[4], size_t begin, size_t end, float* out) {
  const float w0 = w[0], w1 = w[1], w2 = w[2], w3 = w[3];
  const float* p0 = p[0];
  const float* p1 = p[1];
  const float* p2 = p[2];
  const float* p3 = p[3];
  for (size_t i = begin; i < end; ++i) {
    const float a = kOuterLeft ? w0 * p0[i] : 0.0f;
    const float d = kOuterRight ? w3 * p3[i] : 0.0f;
    out[i] = ((a + w1 * p1[i]) + w2 * p2[i]) + d;
  }
}

// spec §12.13 step 4 over values [begin, end): every product and sum rounded to binary32
// in this order, no FMA; a tap of weight 0 (only the outer two can be) adds +0.
void blendValues(const float* const p[4], const float w[4], size_t begin, size_t end, float* out) {
  if (p[0] && p[3])
    blend<true, true>(p, w, begin, end, out);
  else if (p[0])
    blend<true, false>(p, w, begin, end, out);
  else if (p[3])
    blend<false, true>(p, w, begin, end, out);
  else
    blend<false, false>(p, w, begin, end, out);
}

}  // namespace

bool FrameSampler::between(double t) const {
  if (!interpolate_ || !std::isfinite(t)) return false;
  int64_t first = 0;
  float w[4];
  bool exact = false;
  weights(t, &first, w, &exact);
  return !exact;
}

Status FrameSampler::evaluateFrame(int64_t f, float* positions) const {
  const double t = frameTime(f);
  return source_ ? source_(t, positions) : ev_->evaluate(t, positions);
}

double FrameSampler::closedTime(double t) const {
  if (!interpolate_ || !std::isfinite(t)) return t;
  int64_t first = 0;
  float w[4];
  bool exact = false;
  weights(t, &first, w, &exact);
  return exact ? frameTime(first + 1) : t;
}

const float* FrameSampler::held(int64_t f) const {
  for (const Held& h : held_)
    if (h.frame == f) return h.p.data();
  return nullptr;
}

Status FrameSampler::evaluate(double t, float* positions, float* normals) {
  if (!ev_) return Status(ErrorCode::InvalidArgument, "FrameSampler: not initialized");
  if (!std::isfinite(t)) return Status(ErrorCode::BadInput, "FrameSampler: t is not finite");
  auto at = [&](double time) {
    if (!source_) return ev_->evaluate(time, positions, normals);
    PDEANIM_RETURN_IF_ERROR(source_(time, positions));
    return normals ? ev_->normalsOf(positions, normals) : Status();
  };
  if (!interpolate_) return at(t);
  int64_t first = 0;
  float w[4];
  bool exact = false;
  weights(t, &first, w, &exact);
  // A source frame: the evaluator's own result (also with normals), bit for bit.
  if (exact) return at(frameTime(first + 1));
  const size_t n = 3 * static_cast<size_t>(vertices_);
  if (hold_frames_) {
    const float* p[4] = {nullptr, nullptr, nullptr, nullptr};
    for (int i = 0; i < 4; ++i)
      if (w[i] != 0.0f) PDEANIM_RETURN_IF_ERROR(frame(first + i, &p[i]));
    blendValues(p, w, 0, n, positions);
  } else {
    // The same sum, accumulated in `positions` tap by tap in the spec's order (a tap of
    // weight 0 adds +0), through one transient frame instead of four held ones.
    std::vector<float> x(n);
    for (int j = 0; j < 4; ++j) {
      if (w[j] != 0.0f) PDEANIM_RETURN_IF_ERROR(evaluateFrame(first + j, x.data()));
      const float wj = w[j];
      if (j == 0)
        for (size_t i = 0; i < n; ++i) positions[i] = wj != 0.0f ? wj * x[i] : 0.0f;
      else if (wj != 0.0f)
        for (size_t i = 0; i < n; ++i) positions[i] = positions[i] + wj * x[i];
      else
        for (size_t i = 0; i < n; ++i) positions[i] = positions[i] + 0.0f;
    }
  }
  if (normals) PDEANIM_RETURN_IF_ERROR(ev_->normalsOf(positions, normals));
  return Status();
}

Status FrameSampler::prepare(double t) {
  if (!between(t)) return Status();
  int64_t first = 0;
  float w[4];
  bool exact = false;
  weights(t, &first, w, &exact);
  const float* p = nullptr;
  for (int i = 0; i < 4; ++i)
    if (w[i] != 0.0f) PDEANIM_RETURN_IF_ERROR(frame(first + i, &p));
  return Status();
}

Status FrameSampler::evaluateRange(double t, uint32_t first_vertex, uint32_t count, float* positions) const {
  if (!between(t)) return Status(ErrorCode::InvalidArgument, "FrameSampler::evaluateRange: t is not between frames");
  if (uint64_t(first_vertex) + count > vertices_)
    return Status(ErrorCode::InvalidArgument, "FrameSampler::evaluateRange: the range exceeds the vertex count");
  int64_t first = 0;
  float w[4];
  bool exact = false;
  weights(t, &first, w, &exact);
  const float* p[4] = {nullptr, nullptr, nullptr, nullptr};
  for (int i = 0; i < 4; ++i)
    if (w[i] != 0.0f && !(p[i] = held(first + i)))
      return Status(ErrorCode::NotAvailable, "FrameSampler::evaluateRange: the frames around t are not held (prepare)");
  blendValues(p, w, 3 * size_t{first_vertex}, 3 * (size_t{first_vertex} + count), positions);
  return Status();
}

}  // namespace pdeanim
