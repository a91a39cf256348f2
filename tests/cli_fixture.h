// The CLI test fixture shared by tests/cli/test_cli.cpp and tests/cli/test_reliability.cpp: a
// fresh temporary directory holding a small simulated scene (mesh.obj + anim.pc2), and
// run(), which calls the built `pdeanim` binary and captures its exit code and output.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace pdeanim::testing_cli {

struct CmdResult {
  int code = -1;
  std::string out, err;
  size_t lines() const { return static_cast<size_t>(std::count(err.begin(), err.end(), '\n')); }
};

// Largest per-vertex distance between two frame-major position arrays.
inline double maxDistance(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0;
  for (size_t i = 0; i + 2 < std::min(a.size(), b.size()); i += 3) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) d2 += std::pow(double(a[i + k]) - b[i + k], 2);
    worst = std::max(worst, std::sqrt(d2));
  }
  return worst;
}

inline std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

class CliFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/pdeanim_cli_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    ASSERT_EQ(run("simulate --motion wave --rings 21 --sides 8 --frames 40 --out-dir " + dir_).code, 0);
  }
  void TearDown() override { std::system(("rm -rf " + dir_).c_str()); }

  // Runs `pdeanim ARGS` (after an optional shell prefix such as "ulimit -v N;"); its
  // stdout and stderr go to dot files in dir_, which listings of dir_ can tell apart.
  CmdResult run(const std::string& args, const std::string& shell_prefix = "") {
    CmdResult r;
    const std::string out = dir_ + "/.stdout", err = dir_ + "/.stderr";
    const int status =
        std::system((shell_prefix + std::string(PDEANIM_BINARY) + " " + args + " >" + out + " 2>" + err).c_str());
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }
  // The path exists (a dangling symlink counts: lstat).
  bool exists(const std::string& p) {
    struct stat st;
    return ::lstat(p.c_str(), &st) == 0;
  }
  std::string src() { return "--mesh " + dir_ + "/mesh.obj --cache " + dir_ + "/anim.pc2"; }

  std::string dir_;
};

}  // namespace pdeanim::testing_cli
