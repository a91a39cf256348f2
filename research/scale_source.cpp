// A procedural wave bar (tools/sim/procedural.h) written frame by frame: mesh.obj +
// anim.pc2 + meta.json for inputs too large for `pdeanim simulate`, which holds the whole
// animation (the scale benchmark's 1M-vertex x 1000-frame case).
//   pdeanim_scale_source RINGS SIDES FRAMES OUT_DIR
#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "tools/io/animation_io.h"
#include "tools/sim/procedural.h"

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: pdeanim_scale_source RINGS SIDES FRAMES OUT_DIR\n");
    return 2;
  }
  pdeanim::sim::BarOptions o;
  o.motion = pdeanim::sim::Motion::Wave;
  o.rings = static_cast<uint32_t>(std::atoi(argv[1]));
  o.sides = static_cast<uint32_t>(std::atoi(argv[2]));
  o.frames = static_cast<uint32_t>(std::atoi(argv[3]));
  const std::string dir = argv[4];
  ::mkdir(dir.c_str(), 0755);
  pdeanim::sim::BarFrames frames(o);
  std::vector<float> frame(3ull * frames.vertexCount());
  pdeanim::io::Pc2Writer pc2;
  pdeanim::Status st = pc2.open(dir + "/anim.pc2", frames.vertexCount(), frames.frameCount());
  for (uint32_t f = 0; st.ok() && f < frames.frameCount(); ++f) {
    frames.next(frame.data());
    if (f == 0) st = pdeanim::io::writeObj(dir + "/mesh.obj", frame.data(), frames.vertexCount(), frames.triangles());
    if (st.ok()) st = pc2.writeSample(frame.data());
  }
  if (st.ok()) st = pc2.close();
  if (!st.ok()) {
    std::fprintf(stderr, "pdeanim_scale_source: %s\n", st.toString().c_str());
    return 1;
  }
  std::FILE* meta = std::fopen((dir + "/meta.json").c_str(), "w");
  if (!meta) return 1;
  std::fprintf(meta, "{\"fps\": %g, \"vertices\": %u, \"frames\": %u}\n", o.fps, frames.vertexCount(), frames.frameCount());
  std::fclose(meta);
  std::printf("%s: %u vertices x %u frames\n", dir.c_str(), frames.vertexCount(), frames.frameCount());
  return 0;
}
