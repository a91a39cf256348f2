// pdeanim tools — the PDEANIM_mesh_animation glTF extension (spec/gltf/PDEANIM_mesh_animation/):
// a .pdeanim file carried whole in a bufferView of a .glb and played by a loader that has
// the extension, on top of a plain glTF mesh that every other loader shows.
#pragma once

#include <cstdint>
#include <vector>

#include "format/status.h"

namespace pdeanim::io {

// Adds the extension to `glb`, a .glb written by writeGltfMorph (one node, one mesh, one
// primitive, buffer 0 the GLB's BIN chunk, Float32 positions): `pdeanim` (a whole .pdeanim
// file, t_start..t_end its time range) goes into a new bufferView at the end of buffer 0;
// the primitive's extension names it; the animation that drives it is the glb's own
// morph-target animation (the fallback, if it has one) or a new one whose only channel
// holds the node's scale at 1 over [t_start, t_end] (glTF needs a channel; the clip's
// length is the animation's). The glb's JSON gets "extensionsUsed", never
// "extensionsRequired": a loader without the extension shows the first frame (or plays
// the morph targets).
Status embedPdeanimAnimation(const std::vector<uint8_t>& pdeanim, double t_start, double t_end, std::vector<uint8_t>* glb);

}  // namespace pdeanim::io
