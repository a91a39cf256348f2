// pdeanim codec — parameter values u along a curve (spec §8.4 'PARM'; the paper's Eqs. 9-10).
#pragma once

#include <cstdint>
#include <vector>

#include "codec/curves.h"
#include "codec/animation.h"

namespace pdeanim {

// One chord-length u per point in [0,1] (u_0 = 0, u_{N-1} = 1), measured on `frame`
// (vertex_count*3 floats). A 1-point chain gets u = {0}; a zero-length chain gets
// uniform spacing.
std::vector<double> chordParam(const Chain& chain, const float* frame);

// The paper's per-axis u (Eqs. 9-10): u_n = (w_n - w_min)/(w_max - w_min) per axis and
// keyframe, averaged over the given frames. Returns 3N values, axis-major (x then y
// then z). An axis with w_max == w_min on a keyframe contributes chord u for that axis.
// Every value is in [0,1]. frames must be < anim.frame_count (asserted; out-of-range
// frames are skipped in release builds); an empty list means {0}. A 1-point chain gets
// u = {0, 0, 0}.
std::vector<double> paperParam(const Chain& chain, const Animation& anim, const std::vector<uint32_t>& frames);

}  // namespace pdeanim
