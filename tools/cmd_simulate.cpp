// pdeanim simulate — an XPBD scene or a procedural bar written as mesh.obj + anim.pc2 +
// meta.json (tools/sim_input.h), the project's own test input.
#include <algorithm>
#include <cstdio>
#include <memory>

#include "tools/commands.h"
#include "tools/sim_input.h"

namespace pdeanim::cli {
namespace {

int runSimulate(const SimArgs& a) {
  Input in;
  if (const int rc = makeInput("simulate", a, 1, &in)) return rc;
  io::OutputFiles outputs;
  Status st = stageSource(in, a.out_dir, &outputs);
  if (st.ok()) st = outputs.commit();
  if (!st.ok()) return fail("simulate", st);
  const Animation& anim = in.anim;
  std::printf("wrote %s/{mesh.obj,anim.pc2,meta.json}: %s, %u vertices, %u frames at %g fps\n", a.out_dir.c_str(),
              in.name.c_str(), anim.vertex_count, anim.frame_count, anim.fps);
  std::printf("simulation time: %.3f s (%.2f ms per frame)\n", in.sim_seconds,
              1e3 * in.sim_seconds / std::max<uint32_t>(anim.frame_count - 1, 1));
  return 0;
}

}  // namespace

void addSimulateCommand(CLI::App& app, int* exit_code) {
  auto s = std::make_shared<SimArgs>();
  CLI::App* sim = app.add_subcommand("simulate", "Simulate an XPBD scene (or a procedural bar): mesh.obj + anim.pc2 + meta.json");
  addInputOptions(sim, s.get());
  sim->add_option("-o,--out-dir", s->out_dir, "Output directory")->required();
  sim->callback([s, exit_code] { *exit_code = runSimulate(*s); });
}

}  // namespace pdeanim::cli
