// pdeanim codec — the motion-frame part of the closed-form model (spec "Motion frames"),
// written once: the encoder computes the residual its curves carry with exactly these
// transforms, and the runtime Evaluator applies them.
#pragma once

#include <cstdint>
#include <vector>

#include "format/encoded.h"

namespace pdeanim {

// One part's transform at one time: x = M l + o, M row-major, in float as the runtime
// applies it (o = c + T - M c, computed in double, then rounded).
struct PartTransform {
  float m[9];
  float o[3];
};

// R = exp([v]x) (Rodrigues), row-major, in double.
void rotationFromVector(const double v[3], double r[9]);

// The knot coordinate s = (t - t_start) * fps / knot_step of time t, clamped to [0, knot_count - 1]
// and snapped to the nearest integer when within 1e-9 of it (so a source frame time
// always lands exactly on its knot).
double motionKnotCoordinate(const Motion& motion, double t_start, double fps, double t);

// The transforms of every part at time t (Catmull-Rom interpolation of the rotation
// vectors and translations between knots). out gets part_count entries.
void motionAt(const Motion& motion, double t_start, double fps, double t, std::vector<PartTransform>* out);
// The same with the knot values given apart ([part][knot][axis] as Motion::rot, trans;
// motion's own rot and trans are not read): the runtime keeps them as int16 when they fit.
void motionAt(const Motion& motion, const int16_t* rot, const int16_t* trans, double t_start, double fps, double t,
              std::vector<PartTransform>* out);

// positions (vertex_count * 3 floats) hold the curves' local positions l; replaces them
// by x = M l + o of each vertex's part.
void applyMotion(const Motion& motion, const std::vector<PartTransform>& transforms, float* positions);

}  // namespace pdeanim
