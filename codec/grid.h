// pdeanim codec — the plain fallback: a segment as quantized world positions on a grid
// ('SEGG', spec "Grid segments"), for where the model does not pay (tight bounds, a
// source that is itself on a grid). Encoder side.
#pragma once

#include <cstdint>

#include "codec/animation.h"

namespace pdeanim {

// The coarsest power-of-two grid 2^k (k in -24..0) that holds every coordinate of the
// animation exactly, or 0 if there is none (e.g. MD3's 1/64 steps give 2^-6).
double detectSourceGrid(const Animation& anim);

// The grid step for a bound: the source grid if it is at least as fine as the step the
// bound allows (then the segment is lossless), else the largest power of two s with
// s * sqrt(3) / 2 <= bound (the farthest a point is from its grid point).
double gridStepForBound(double bound, double source_grid);

// A grid segment for source frames [frame_begin, frame_end], times as given. Fails
// (InvalidArgument) if a coordinate does not fit the grid's value range.
Status makeGridSegment(const Animation& anim, uint32_t frame_begin, uint32_t frame_end, double t0, double t1,
                       double step, Segment* out);

}  // namespace pdeanim
