// pdeanim codec — helpers shared by the encoder and the paper's mode (codec/encode_util.h).
#include "codec/encode_util.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "runtime/basis.h"

namespace pdeanim {

namespace {

// The largest coordinate magnitude an encode accepts. Every value a file stores is at
// most 2^64 in magnitude (spec §9, item 12); curve coefficients, part pivots and
// translations and grid values reach a few times the largest coordinate, so inputs are
// kept 2^8 below that.
constexpr int kMaxCoordinateExp = 56;

// BadInput naming the first coordinate beyond 2^kMaxCoordinateExp and how far over the
// largest one is.
Status checkCoordinatesRepresentable(const Animation& anim) {
  const double limit = std::ldexp(1.0, kMaxCoordinateExp);
  double largest = 0.0;
  size_t first = SIZE_MAX;
  for (size_t i = 0; i < anim.positions.size(); ++i) {
    const double v = std::fabs(static_cast<double>(anim.positions[i]));
    if (v > limit && first == SIZE_MAX) first = i;
    largest = std::max(largest, v);
  }
  if (first == SIZE_MAX) return Status();
  const size_t per = 3 * static_cast<size_t>(std::max<uint32_t>(anim.vertex_count, 1));
  char text[360];
  std::snprintf(text, sizeof text,
                "coordinate %.4g (frame %zu, vertex %zu, axis %c) is beyond the largest magnitude the format "
                "stores, 2^%d = %.4g (spec: every stored value is at most 2^64, with room for the fitted "
                "coefficients); the largest coordinate, %.4g, is %.3g times over: scale the scene down",
                static_cast<double>(anim.positions[first]), first / per, first % per / 3, "xyz"[first % 3],
                kMaxCoordinateExp, limit, largest, largest / limit);
  return Status(ErrorCode::BadInput, text);
}

}  // namespace

Status startEncode(const Animation& anim, Encoded* out, EncodeStats* stats, Bounds* first) {
  PDEANIM_RETURN_IF_ERROR(validateAnimation(anim));
  PDEANIM_RETURN_IF_ERROR(checkCoordinatesRepresentable(anim));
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
  const double v = timesPow2(c, -e);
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
  h.param = headerParam(out->curves);
  out->triangles = anim.triangles;
  return Status();
}

std::vector<std::pair<uint32_t, uint32_t>> segmentSpans(uint32_t frame_count, uint32_t segment_frames) {
  const uint32_t last = frame_count - 1, len = std::max<uint32_t>(1, segment_frames);
  std::vector<std::pair<uint32_t, uint32_t>> spans;
  if (last == 0) spans.push_back({0, 0});
  for (uint32_t f = 0; f < last; f += len) spans.push_back({f, std::min(last, f + len)});
  return spans;
}

uint8_t headerParam(const std::vector<Curve>& curves) {
  bool any_chord = false, any_axis = false;
  for (const Curve& c : curves) (c.param == ParamKind::Chord ? any_chord : any_axis) = true;
  return any_chord && any_axis ? 2 : (any_axis ? 1 : 0);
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

void makeValueTable(const std::vector<double>& k, bool free_start, const std::vector<double>& tau, ValueTable* table) {
  const int Kn = static_cast<int>(k.size()) - 1;
  table->k = k;
  table->free_start = free_start;
  table->frames.resize(tau.size());
  table->ratio.assign(static_cast<size_t>(Kn) + 1, 0.0);
  for (int p = 2; p <= Kn; ++p) table->ratio[p] = (k[p] - k[p - 1]) / (k[p - 1] - k[p - 2]);
  int p = 1;
  for (size_t j = 0; j < tau.size(); ++j) {
    const double t = tau[j];
    while (p < Kn && t >= k[p]) ++p;
    const double lo = k[p - 1], hi = k[p];
    double h[4];
    hermiteFunctions((t - lo) / (hi - lo), h);
    ValueTable::Frame& f = table->frames[j];
    f.p = p;
    f.h00 = h[0];
    f.h10 = h[1];
    f.h01 = h[2];
    f.h11 = h[3];
  }
}

void valueKnotSlopes(const ValueTable& table, const double* x, double sv, double se, double* V, double* E, double* e0) {
  const std::vector<double>& k = table.k;
  const int Kn = table.K();
  const int k0 = table.free_start ? 0 : 1;
  if (!table.free_start) V[0] = sv;
  for (int i = k0; i <= Kn; ++i) V[i] = x[i - k0];
  *e0 = table.free_start ? (V[1] - V[0]) / (k[1] - k[0]) * (k[1] - k[0]) : se;
  E[0] = 0.0;
  for (int i = 1; i <= Kn; ++i) {  // E[i]: s-slope at knot i for the piece ending there
    const int lo = i - 1, hi = i < Kn ? i + 1 : Kn;
    E[i] = (V[hi] - V[lo]) / (k[hi] - k[lo]) * (k[i] - k[i - 1]);
  }
}

void valueDesign(const ValueTable& table, std::vector<ValueRow>* rows) {
  const std::vector<double>& k = table.k;
  const int Kn = table.K();
  const int k0 = table.free_start ? 0 : 1;
  rows->resize(table.frames.size());
  // One frame's trajectory for V = the unit vector at knot u (u < 0: none) and start
  // slope se, with valueKnotSlopes' and valueAt's expressions (zeros included: x + 0 is exact, and
  // the signs of zeros do not matter, a zero weight is left out).
  // The slopes depend on the unit's knot, not on the frame: per knot i, E_i for the unit
  // at its upper neighbour, at its lower one and elsewhere (the same expressions once).
  std::vector<double> slope(3 * (static_cast<size_t>(Kn) + 1), 0.0);
  for (int i = 1; i <= Kn; ++i) {
    const int lo = i - 1, hi = i < Kn ? i + 1 : Kn;
    const double one = 1.0, zero = 0.0;
    slope[3 * i] = (one - zero) / (k[hi] - k[lo]) * (k[i] - k[i - 1]);
    slope[3 * i + 1] = (zero - one) / (k[hi] - k[lo]) * (k[i] - k[i - 1]);
    slope[3 * i + 2] = (zero - zero) / (k[hi] - k[lo]) * (k[i] - k[i - 1]);
  }
  const double one = 1.0, zero = 0.0;
  const double e0_of[3] = {(one - zero) / (k[1] - k[0]) * (k[1] - k[0]), (zero - one) / (k[1] - k[0]) * (k[1] - k[0]),
                           (zero - zero) / (k[1] - k[0]) * (k[1] - k[0])};
  auto unit = [&](const ValueTable::Frame& f, int u, double se) {
    auto V = [u](int i) { return i == u ? 1.0 : 0.0; };
    auto E = [&](int i) {
      const int lo = i - 1, hi = i < Kn ? i + 1 : Kn;
      return slope[3 * i + (u == hi ? 0 : u == lo ? 1 : 2)];
    };
    const int p = f.p;
    const double e0 = table.free_start ? e0_of[u == 1 ? 0 : u == 0 ? 1 : 2] : se;
    const double es = p == 1 ? e0 : E(p - 1) * table.ratio[p];
    return V(p - 1) * f.h00 + es * f.h10 + V(p) * f.h01 + E(p) * f.h11;
  };
  for (size_t j = 0; j < table.frames.size(); ++j) {
    const ValueTable::Frame& f = table.frames[j];
    ValueRow& row = (*rows)[j];
    row = ValueRow();
    for (int i = std::max(k0, f.p - 2); i <= std::min(Kn, f.p + 1); ++i) {
      const double w = unit(f, i, 0.0);
      if (w != 0.0) {
        row.col[row.count] = i - k0;
        row.w[row.count++] = w;
      }
    }
    if (!table.free_start) {
      row.sv = unit(f, 0, 0.0);
      row.se = unit(f, -1, 1.0);
    }
  }
}

}  // namespace pdeanim
