// pdeanim codec (internal) — what the encoder's stages share: the per-curve work record,
// the constants of the bound budget and the stages' entry points. The stages:
//   encode_space.cpp    a curve's space description (u, bases, static offsets, shape error)
//   encode_hermite.cpp  value + slope (Hermite) time chains, with clip-cut jumps
//   encode_value.cpp    value-only (Catmull-Rom) time chains (format 2.2)
//   encode.cpp          the driver: curves, parts, segments, the bound loop
//   error_stats.cpp     the error measures of a decode against the source
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "codec/animation.h"
#include "runtime/basis.h"
#include "codec/curves.h"
#include "codec/cuts.h"
#include "codec/encode.h"
#include "codec/encode_util.h"
#include "codec/lsq.h"
#include "codec/parameterization.h"

namespace pdeanim::encoder {

inline constexpr double kTargetFraction = 0.99;   // internal target vs bound: room for float evaluation
inline constexpr double kSpatialFraction = 0.85;  // share of the bound a curve's shape fit may use (spec/rationale.md, "Encoder constants")
inline constexpr double kSlopeWeight = 0.05;      // slope-row weight per sqrt(frames of the piece) (spec/rationale.md, "Encoder constants")
inline constexpr int kQuantTries = 10;            // step exponents tried per fit, coarse to fine

struct CurveWork {
  Chain chain;
  ParamKind param = ParamKind::Chord;
  std::vector<uint32_t> uq;
  // Space bases per axis: Poly, optionally one ExpTrig(K) (the PDE's space functions).
  int nb = 1;
  float k = 0.0f;
  std::vector<double> s[3];     // per axis: S of basis beta at n*4*nb + 4*beta + b (dequantized u)
  int offset_exp = 0;
  std::vector<int32_t> offsets; // 3N (axis-major) quantized static offsets, or empty
  std::vector<double> off[3];   // their dequantized values per axis (zeros if none)
  // Encoder state along the Hermite chain: the last piece's end (value, s-slope)
  // coefficients and its duration in seconds.
  double end_c[3][16] = {};   // per axis: basis-major, 8 per basis
  double end_seconds = 0.0;
  bool started = false;
  // Output: per segment, per axis, the chain's terms.
  std::vector<std::array<std::vector<Term>, 3>> terms;
  double fit_error = 0.0;  // largest fitted error; < 0 if some piece missed the target
};

// Replaces every curve whose fit failed (error < 0) and has more than one point by the
// pieces `refit` makes of it (refit also fits them and returns their errors), until
// all fit or only single points fail. Deterministic: curves are visited in order.
template <class Refit>
void refitFailedCurves(std::vector<CurveWork>* work, std::vector<double>* errors, Refit&& refit) {
  for (size_t c = 0; c < work->size(); ++c) (*work)[c].fit_error = (*errors)[c];
  for (bool again = true; again;) {
    again = false;
    std::vector<CurveWork> next;
    for (CurveWork& cw : *work) {
      if (cw.fit_error >= 0 || cw.chain.size() <= 1) {
        next.push_back(std::move(cw));
        continue;
      }
      std::vector<CurveWork> pieces;
      const std::vector<double> piece_errors = refit(cw, &pieces);
      for (size_t k = 0; k < pieces.size(); ++k) {
        pieces[k].fit_error = piece_errors[k];
        again |= piece_errors[k] < 0 && pieces[k].chain.size() > 1;
        next.push_back(std::move(pieces[k]));
      }
    }
    *work = std::move(next);
  }
  errors->clear();
}

// One curve's fit of one piece.
struct PieceFit {
  bool ok = false;
  double max_error = 0.0;
  int step_exp = 0;
  int32_t q[3][32] = {};      // per axis: [start 8*nb (if free)] then end 8*nb
};


// Space (encode_space.cpp).
uint32_t chooseUBits(double bound, double extent);
void buildBasisValues(CurveWork* cw, uint32_t u_bits);
void makeOffsets(const Animation& anim, CurveWork* cw, double target);
double spatialError(const Animation& anim, const CurveWork& cw);
// A curve as the file stores it (chain, u, offsets, bases) from its work record, and back:
// the record of a stored curve, its space functions and offsets dequantized as the
// Evaluator does (what the range encoder fits a plan's curves with).
Curve curveOf(CurveWork&& cw);
CurveWork curveWork(const Curve& curve, uint32_t u_bits);

// Hermite chains (encode_hermite.cpp). The time fit of one curve over the segments
// (source frame ranges), with a jump at the cuts where that makes the chain cheaper;
// returns the largest fitted error, negative if a segment could not meet the target.
Term makeTerm(TimeKind kind, int step_exp, const int32_t* q, float m = 0.0f);
double encodeCurveChainChoosingCuts(const Animation& anim, const std::vector<std::pair<uint32_t, uint32_t>>& segments,
                                    const std::vector<uint8_t>& cut, double target, CurveWork* cw);

// Value chains (encode_value.cpp), the same contract.
// One curve's per-frame space coefficients (the time fit's right-hand sides), coef[a][f * 4 nb + j].
void frameCoefficients(const Animation& anim, const CurveWork& cw, std::vector<double> coef[3]);
// Where a curve's Value chains end after a segment: what the next segment continues (ValueCont).
struct ValueChainState {
  bool can_continue = false;  // false: the next segment starts its chains (ValueStart)
  double end_v[3][16] = {}, end_e[3][16] = {};
  double end_seconds = 0.0;
};
// One segment [f0, f1] (source frames) of one curve's Value chains, from `anim`, whose
// frame 0 is source frame frame_base, and coef = frameCoefficients(anim); continues
// *state (and updates it). Appends the terms to *out. Returns the fitted error, < 0 if
// the segment could not meet the target.
double encodeCurveValueSegment(const Animation& anim, uint32_t frame_base, const std::vector<double> coef[3],
                               uint32_t f0, uint32_t f1, double target, bool fast_refit, ValueChainState* state,
                               CurveWork* cw, std::array<std::vector<Term>, 3>* out);
double encodeCurveValueChain(const Animation& anim, const std::vector<std::pair<uint32_t, uint32_t>>& segments,
                             double target, bool fast_refit, CurveWork* cw);

}  // namespace pdeanim::encoder
