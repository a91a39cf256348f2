// pdeanim paper — paper mode (see codec/paper/paper.h).
#include "codec/paper/paper.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "runtime/basis.h"
#include "codec/encode_util.h"
#include "runtime/evaluate.h"
#include "codec/paper/fit.h"
#include "codec/parameterization.h"

namespace pdeanim {
namespace {

Status encodeKeyframes(const Animation& anim, const PaperOptions& options, const Bounds& bounds, Encoded* out,
                       EncodeStats* stats) {
  const int last = static_cast<int>(anim.frame_count) - 1;
  const int ka = options.keyframe_a >= 0 ? options.keyframe_a : 0;
  const int kb = options.keyframe_b >= 0 ? options.keyframe_b : last;
  if (ka > last || kb > last || (kb <= ka && last > 0))
    return Status(ErrorCode::InvalidArgument, "keyframes must satisfy 0 <= A < B < frame count");
  std::vector<Chain> chains;
  PDEANIM_RETURN_IF_ERROR(prepareCurves(anim, options.curves, options.curve_length, 70, &chains));
  const uint32_t u_bits = 16;
  const uint32_t curve_count = static_cast<uint32_t>(chains.size());
  const std::vector<uint32_t> keys = {static_cast<uint32_t>(ka), static_cast<uint32_t>(kb)};
  out->curves.resize(curve_count);
  Segment seg;
  // The file covers source frames ka..kb: they are its frames 0..kb-ka, frame f at
  // t_start + f / fps (spec "Frame count"; the reader checks frame_count against it).
  seg.frame_begin = 0;
  seg.frame_end = static_cast<uint32_t>(kb - ka);
  seg.t0 = ka / anim.fps;
  seg.t1 = kb / anim.fps;
  std::vector<std::array<Term, 3>> terms(curve_count);
  std::vector<double> errs(curve_count, 0.0);
  parallelFor(curve_count, std::max<uint32_t>(1, options.threads), [&](uint32_t c) {
    Curve& curve = out->curves[c];
    curve.vertices = chains[c];
    curve.param = options.param;
    const size_t n = chains[c].size();
    std::vector<double> u = curve.param == ParamKind::PerAxis ? paperParam(chains[c], anim, keys)
                                                              : chordParam(chains[c], anim.frame(ka));
    quantizeU(u, u_bits, &curve.uq);
    const double u_scale = 1.0 / static_cast<double>((1u << u_bits) - 1u);
    for (int a = 0; a < 3; ++a) {
      std::vector<double> ua(n), samples(2 * n);
      for (size_t i = 0; i < n; ++i) {
        ua[i] = curve.uq[curve.uIndex(a, static_cast<uint32_t>(i))] * u_scale;
        samples[i] = anim.frame(ka)[3 * chains[c][i] + a];
        samples[n + i] = anim.frame(kb)[3 * chains[c][i] + a];
      }
      const double tau[2] = {0.0, 1.0};
      AxisFit fit = fitAxis(ua.data(), static_cast<int>(n), tau, 2, samples.data(), FitOptions());
      // Keep M and K exactly as stored (float32) and refit the coefficients for them.
      const float m = static_cast<float>(fit.m), k = static_cast<float>(fit.k);
      curve.bases[a] = {SpaceBasis{formSpaceKind(fit.form), k}};
      Term t;
      t.basis = 0;
      t.time = formTimeKind(fit.form);
      t.m = m;
      const TermSpec spec{t.time, formSpaceKind(fit.form), static_cast<double>(m), static_cast<double>(k)};
      fitTerms(ua.data(), static_cast<int>(n), tau, 2, samples.data(), &spec, 1, fit.c);
      // ~24 significant bits per coefficient: paper mode has no bound to budget for.
      double cmax = 0;
      for (double v : fit.c) cmax = std::max(cmax, std::fabs(v));
      const int e = cmax > 0 ? static_cast<int>(std::ceil(std::log2(cmax))) - 24 : -24;
      t.step_exp = static_cast<int8_t>(std::max(-127, std::min(127, e)));
      for (int j = 0; j < 8; ++j)
        if (!quantize(fit.c[j], t.step_exp, &t.q[j])) t.q[j] = 0;
      terms[c][a] = t;
    }
  });
  seg.term_offsets.push_back(0);
  for (uint32_t c = 0; c < curve_count; ++c)
    for (int a = 0; a < 3; ++a) {
      seg.terms.push_back(terms[c][a]);
      seg.term_offsets.push_back(static_cast<uint32_t>(seg.terms.size()));
    }
  out->segments.push_back(std::move(seg));
  out->header.u_bits = static_cast<uint8_t>(u_bits);
  out->header.t_start = ka / anim.fps;
  out->header.t_end = kb / anim.fps;
  stats->chord_curves = options.param == ParamKind::Chord ? curve_count : 0;
  stats->per_axis_curves = curve_count - stats->chord_curves;
  PDEANIM_RETURN_IF_ERROR(finishHeader(anim, bounds, 0.0, 0.0, out));
  out->header.frame_count = static_cast<uint32_t>(kb - ka + 1);  // the frames the file covers
  return Status();
}

}  // namespace

Status encodePaper(const Animation& anim, const PaperOptions& options, Encoded* out, EncodeStats* stats) {
  EncodeStats local;
  if (!stats) stats = &local;
  Bounds bounds;
  PDEANIM_RETURN_IF_ERROR(startEncode(anim, out, stats, &bounds));
  stats->reference_length = stats->bbox_diagonal > 0 ? stats->bbox_diagonal : 1.0;
  PDEANIM_RETURN_IF_ERROR(encodeKeyframes(anim, options, bounds, out, stats));
  // No bound to meet: the error reached, measured as a decoder will see it.
  Evaluator ev;
  PDEANIM_RETURN_IF_ERROR(ev.init(*out));
  PDEANIM_RETURN_IF_ERROR(measureError(ev, anim, &stats->errors));
  out->header.max_error = static_cast<float>(stats->errors.max);
  stats->attempts = 1;
  countResult(*out, stats);
  return Status();
}

Status encodePaperFile(const Animation& anim, const PaperOptions& options, const std::string& metadata_json,
                       EncodeResult* result) {
  *result = EncodeResult();
  const auto start = std::chrono::steady_clock::now();
  Encoded encoded;
  PDEANIM_RETURN_IF_ERROR(encodePaper(anim, options, &encoded, &result->stats));
  PDEANIM_RETURN_IF_ERROR(serializeVerified(&encoded, metadata_json, result));
  result->encode_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return Status();
}

}  // namespace pdeanim
