// pdeanim codec — helpers shared by the encoder and the paper's mode (codec/encode_util.h).
#include "codec/encode_util.h"

#include <algorithm>
#include <cmath>

namespace pdeanim {

Status startEncode(const Animation& anim, Encoded* out, EncodeStats* stats, Bounds* first) {
  PDEANIM_RETURN_IF_ERROR(validateAnimation(anim));
  if (!out) return Status(ErrorCode::InvalidArgument, "null output");
  *out = Encoded();
  *stats = EncodeStats();
  *first = frameBounds(anim, 0);
  stats->bbox_diagonal = first->diagonal();
  return Status();
}

void countResult(const Encoded& out, EncodeStats* stats) {
  stats->curves = out.header.curve_count;
  stats->segments = out.header.segment_count;
  for (const Segment& s : out.segments) stats->terms += static_cast<uint32_t>(s.terms.size());
}

bool quantize(double c, int e, int32_t* q) {
  const double v = std::ldexp(c, -e);
  if (!(std::fabs(v) < 2.0e9)) return false;
  *q = static_cast<int32_t>(std::llround(v));
  return true;
}

void quantizeU(const std::vector<double>& u, uint32_t u_bits, std::vector<uint32_t>* uq) {
  const double scale = static_cast<double>((1u << u_bits) - 1u);
  uq->resize(u.size());
  for (size_t i = 0; i < u.size(); ++i)
    (*uq)[i] = static_cast<uint32_t>(std::llround(std::min(1.0, std::max(0.0, u[i])) * scale));
}

Status finishHeader(const Animation& anim, const Bounds& bounds, double bound_abs, double fit_error, Encoded* out) {
  Header& h = out->header;
  h.vertex_count = anim.vertex_count;
  h.triangle_count = static_cast<uint32_t>(anim.triangles.size() / 3);
  h.curve_count = static_cast<uint32_t>(out->curves.size());
  h.segment_count = static_cast<uint32_t>(out->segments.size());
  h.frame_count = anim.frame_count;
  h.fps = anim.fps;
  for (int a = 0; a < 3; ++a) {
    h.bbox_min[a] = bounds.min[a];
    h.bbox_max[a] = bounds.max[a];
  }
  h.max_error = static_cast<float>(fit_error);
  h.error_bound = static_cast<float>(bound_abs);
  bool any_chord = false, any_axis = false;
  for (const Curve& c : out->curves) (c.param == ParamKind::Chord ? any_chord : any_axis) = true;
  h.param = any_chord && any_axis ? 2 : (any_axis ? 1 : 0);
  out->triangles = anim.triangles;
  return Status();
}

Status prepareCurves(const Animation& anim, const std::vector<Chain>& given, uint32_t curve_length,
                     uint32_t default_length, std::vector<Chain>* chains) {
  if (!given.empty()) {
    if (!coversExactlyOnce(anim.vertex_count, given))
      return Status(ErrorCode::InvalidArgument, "the given curves do not cover every vertex exactly once");
    for (const Chain& c : given)
      if (c.empty()) return Status(ErrorCode::InvalidArgument, "the given curves include an empty curve");
    *chains = given;
    return Status();
  }
  CurveOptions co;
  co.target_length = curve_length ? curve_length : default_length;
  *chains = extractCurves(anim.vertex_count, anim.triangles, anim.frame(0), co);
  if (!coversExactlyOnce(anim.vertex_count, *chains))
    return Status(ErrorCode::Internal, "curve extraction did not cover every vertex exactly once");
  return Status();
}

}  // namespace pdeanim
