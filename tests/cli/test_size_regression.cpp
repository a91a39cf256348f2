// Size regression: the bytes pdeanim writes (at two bounds, and in paper mode) for two
// procedural inputs, compared exactly with tests/regression/sizes.csv (like zstd's
// tests/regression/results.csv). A change of these numbers is a deliberate commit:
//
//   PDEANIM_UPDATE_SIZES=1 build/bin/pdeanim_cli_tests --gtest_filter='SizeRegression.*'
//
// rewrites the file (then review `git diff tests/regression/sizes.csv` and commit it).
// Only pdeanim's own bytes are pinned: the baselines (draco, gltf-*, pca, raw-zstd) change
// with Debian's library versions, so their sizes belong to the bench report (bench/).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "tools/io/output_files.h"
#include "format/pdeanim_format.h"
#include "tools/bench/bench_run.h"
#include "tools/sim/procedural.h"

namespace pdeanim {
namespace {

const std::string kSizesPath = std::string(PDEANIM_REGRESSION_DIR) + "/sizes.csv";

std::map<std::string, size_t> measure() {
  std::map<std::string, size_t> out;
  struct Input {
    const char* name;
    sim::Motion motion;
  };
  for (const Input in : {Input{"bar-twist", sim::Motion::Twist}, Input{"bar-wave", sim::Motion::Wave}}) {
    sim::BarOptions o;
    o.rings = 21;
    o.sides = 8;
    o.frames = 40;
    o.motion = in.motion;
    const Animation anim = sim::makeBar(o);
    bench::BenchOptions bo;
    bo.bounds = {1e-2, 1e-3};
    bo.methods = {bench::Method::Pdeanim, bench::Method::PdeanimPaper};
    bench::SceneResult r;
    const Status st = bench::benchScene(in.name, anim, bo, &r);
    EXPECT_TRUE(st.ok()) << st.toString();
    for (const auto& row : r.rows) out[row.scene + "," + row.method + "," + row.setting] = row.bytes;
  }
  return out;
}

TEST(SizeRegression, BytesPerMethodMatchTheCommittedTable) {
  const std::map<std::string, size_t> got = measure();
  if (const char* u = std::getenv("PDEANIM_UPDATE_SIZES"); u && std::string(u) == "1") {
    std::string text = "input,method,setting,bytes\n";
    for (const auto& [key, bytes] : got) text += key + "," + std::to_string(bytes) + "\n";
    ASSERT_TRUE(io::writeFileAtomic(kSizesPath, reinterpret_cast<const uint8_t*>(text.data()), text.size()).ok());
    std::printf("rewrote %s (%zu rows)\n", kSizesPath.c_str(), got.size());
    return;
  }
  std::ifstream f(kSizesPath);
  ASSERT_TRUE(f) << "cannot read " << kSizesPath;
  std::map<std::string, size_t> want;
  std::string line;
  std::getline(f, line);  // header
  while (std::getline(f, line)) {
    const size_t comma = line.find_last_of(',');
    if (line.empty() || comma == std::string::npos) continue;
    want[line.substr(0, comma)] = std::stoull(line.substr(comma + 1));
  }
  std::ostringstream diff;
  for (const auto& [key, bytes] : want) {
    const auto it = got.find(key);
    if (it == got.end()) diff << "  missing now: " << key << " (was " << bytes << ")\n";
    else if (it->second != bytes) diff << "  " << key << ": " << bytes << " -> " << it->second << "\n";
  }
  for (const auto& [key, bytes] : got)
    if (!want.count(key)) diff << "  new: " << key << " = " << bytes << "\n";
  EXPECT_TRUE(diff.str().empty()) << "sizes differ from " << kSizesPath << ":\n" << diff.str()
                                  << "If the change is intended, rewrite the table with\n"
                                     "  PDEANIM_UPDATE_SIZES=1 build/bin/pdeanim_cli_tests --gtest_filter='SizeRegression.*'\n"
                                     "and commit tests/regression/sizes.csv.";
}

}  // namespace
}  // namespace pdeanim
