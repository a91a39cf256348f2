// End-to-end tests of `pdeanim compare` (tools/cmd_compare.cpp): runs the built binary on
// a small synthetic animation written here (plain OBJ + PC2, not through tools/io).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace {

constexpr int kCols = 12, kRows = 4, kFrames = 6;
constexpr int kVertices = kCols * kRows;

// Vertex (i, j) of a 12 x 4 grid on frame f. On row j = 0 every coordinate is an affine
// function (changing with f) of a fixed function of i: x uniform, y a monotone cubic
// scaled and shifted per frame, z constant; so its normalized per-axis u (Eq. 9) is the
// same on every frame.
void position(int i, int j, int f, float out[3]) {
  const double x = 0.5 * i + 0.05 * f;
  const double h = 0.01 * (0.5 * i) * (0.5 * i) * (0.5 * i) + 0.05 * i;
  out[0] = static_cast<float>(x);
  out[1] = static_cast<float>(j == 0 ? (1.0 + 0.1 * f) * h + 0.2 * f
                                     : 0.2 * f * std::sin(0.5 * x) + 0.05 * f * j);
  out[2] = static_cast<float>(0.5 * j + (j == 0 ? 0.0 : 0.03 * f * std::cos(x)));
}

struct Fixture {
  std::string dir, mesh, cache, curves;
};

const Fixture& fixture() {
  static Fixture fx = [] {
    Fixture f;
    f.dir = ::testing::TempDir() + "pdeanim_compare_test_" + std::to_string(::getpid());
    std::string cmd = "mkdir -p '" + f.dir + "'";
    EXPECT_EQ(std::system(cmd.c_str()), 0);
    f.mesh = f.dir + "/mesh.obj";
    f.cache = f.dir + "/anim.pc2";
    f.curves = f.dir + "/curves.txt";
    FILE* obj = std::fopen(f.mesh.c_str(), "w");
    for (int j = 0; j < kRows; ++j)
      for (int i = 0; i < kCols; ++i) {
        float p[3];
        position(i, j, 0, p);
        std::fprintf(obj, "v %.9g %.9g %.9g\n", p[0], p[1], p[2]);
      }
    for (int j = 0; j + 1 < kRows; ++j)
      for (int i = 0; i + 1 < kCols; ++i) {
        const int a = j * kCols + i + 1, b = a + 1, c = a + kCols, d = c + 1;  // 1-based
        std::fprintf(obj, "f %d %d %d\nf %d %d %d\n", a, b, d, a, d, c);
      }
    std::fclose(obj);
    FILE* pc2 = std::fopen(f.cache.c_str(), "wb");
    std::fwrite("POINTCACHE2", 1, 12, pc2);  // includes the terminating NUL
    const int32_t version = 1, points = kVertices, samples = kFrames;
    const float start = 0.0f, rate = 1.0f;
    std::fwrite(&version, 4, 1, pc2);
    std::fwrite(&points, 4, 1, pc2);
    std::fwrite(&start, 4, 1, pc2);
    std::fwrite(&rate, 4, 1, pc2);
    std::fwrite(&samples, 4, 1, pc2);
    for (int fr = 0; fr < kFrames; ++fr)
      for (int j = 0; j < kRows; ++j)
        for (int i = 0; i < kCols; ++i) {
          float p[3];
          position(i, j, fr, p);
          std::fwrite(p, 4, 3, pc2);
        }
    std::fclose(pc2);
    FILE* cv = std::fopen(f.curves.c_str(), "w");
    std::fprintf(cv, "# row 0 of the grid\n");
    for (int i = 0; i < kCols; ++i) std::fprintf(cv, "%d ", i);
    std::fprintf(cv, "\n");
    std::fclose(cv);
    return f;
  }();
  return fx;
}

// Removes the fixture's directory after the last test.
class CleanupEnvironment : public ::testing::Environment {
 public:
  void TearDown() override {
    const std::string cmd = "rm -rf '" + fixture().dir + "'";
    (void)std::system(cmd.c_str());
  }
};
::testing::Environment* const kCleanup = ::testing::AddGlobalTestEnvironment(new CleanupEnvironment);

// Runs pdeanim with args; returns the exit code, stdout into *out (stderr discarded or kept).
int run(const std::string& args, std::string* out, bool keep_stderr = false) {
  const std::string cmd = std::string(PDEANIM_BINARY) + " " + args + (keep_stderr ? " 2>&1" : " 2>/dev/null");
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  out->clear();
  size_t got;
  while ((got = std::fread(buf, 1, sizeof buf, p)) > 0) out->append(buf, got);
  const int status = pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string base() { return "compare --mesh '" + fixture().mesh + "' --cache '" + fixture().cache + "'"; }

TEST(CompareCli, JsonRowsAndInbetweenAgainstDirectComputation) {
  std::string out;
  ASSERT_EQ(run(base() + " --frames 1,5 --curve-length 12 --json", &out), 0) << out;
  const nlohmann::json j = nlohmann::json::parse(out);
  for (const char* method : {"PDE", "Bezier", "B-spline"}) {
    ASSERT_TRUE(j.contains(method)) << method;
    const auto& row = j[method];
    EXPECT_EQ(row["PM"].get<int>(), kVertices);  // extraction covers every vertex once
    EXPECT_EQ(row["PBB"].get<int>(), 8 * j["curves"].get<int>());
    for (const char* key : {"EA1", "EA2", "EA12", "Em1", "Em2", "Em12", "RMS12", "CPU_ms"}) {
      const double v = row[key].get<double>();
      EXPECT_TRUE(std::isfinite(v) && v >= 0.0) << method << " " << key;
    }
    EXPECT_LE(row["EA1"].get<double>(), row["Em1"].get<double>());
    EXPECT_NEAR(row["EA12"].get<double>(), 0.5 * (row["EA1"].get<double>() + row["EA2"].get<double>()), 1e-12);
  }
  // The paper's observation holds through the whole pipeline.
  for (const char* key : {"EA1", "EA2", "Em12"})
    EXPECT_NEAR(j["Bezier"][key].get<double>(), j["B-spline"][key].get<double>(),
                1e-9 * (1.0 + j["Bezier"][key].get<double>()));
  const auto& ib = j["inbetween"];
  ASSERT_EQ(ib["frame"].size(), 3u);
  EXPECT_EQ(ib["frame"][0].get<int>(), 2);
  EXPECT_EQ(ib["frame"][2].get<int>(), 4);
  EXPECT_DOUBLE_EQ(ib["tau"][1].get<double>(), 0.5);
  // Linear interpolation of the keyframes, computed here from the generator.
  for (int q = 0; q < 3; ++q) {
    const int f = 2 + q;
    const double tau = (f - 1) / 4.0;
    double sum = 0.0, worst = 0.0;
    for (int r = 0; r < kRows; ++r)
      for (int i = 0; i < kCols; ++i) {
        float a[3], b[3], t[3];
        position(i, r, 1, a);
        position(i, r, 5, b);
        position(i, r, f, t);
        double d2 = 0.0;
        for (int c = 0; c < 3; ++c) {
          const double e = (1.0 - tau) * a[c] + tau * b[c] - t[c];
          d2 += e * e;
        }
        sum += std::sqrt(d2);
        worst = std::max(worst, std::sqrt(d2));
      }
    EXPECT_NEAR(ib["linear_mean"][q].get<double>(), sum / kVertices, 1e-9) << f;
    EXPECT_NEAR(ib["linear_max"][q].get<double>(), worst, 1e-9) << f;
    EXPECT_GT(ib["PDE_max"][q].get<double>(), 0.0);
  }
}

TEST(CompareCli, CurvesFileWithAnExactCurve) {
  // Row 0 is linear in its own per-axis u on both keyframes (see position()), so with
  // --param paper every method must reproduce it to float precision.
  std::string out;
  ASSERT_EQ(run(base() + " --frames 0,3 --curves '" + fixture().curves + "' --json --per-curve", &out), 0) << out;
  const nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_EQ(j["curves"].get<int>(), 1);
  for (const char* method : {"PDE", "Bezier", "B-spline"}) {
    EXPECT_EQ(j[method]["PM"].get<int>(), kCols);
    EXPECT_EQ(j[method]["PBB"].get<int>(), 8);
    EXPECT_LT(j[method]["Em12"].get<double>(), 1e-5) << method;
  }
  ASSERT_EQ(j["per_curve"].size(), 1u);
  EXPECT_EQ(j["per_curve"][0]["forms"].size(), 3u);
  // With chord u the cubic y(x) is no longer linear in u: errors appear.
  ASSERT_EQ(run(base() + " --frames 0,3 --curves '" + fixture().curves + "' --json --param chord", &out), 0);
  const nlohmann::json c = nlohmann::json::parse(out);
  EXPECT_GT(c["Bezier"]["Em12"].get<double>(), 0.0);
  EXPECT_EQ(c["param"].get<std::string>(), "chord");
}

TEST(CompareCli, TextTable) {
  std::string out;
  ASSERT_EQ(run(base() + " --frames 0,2 --curve-length 6 --per-curve", &out), 0);
  for (const char* s : {"PM", "PBB", "EA1", "EA2", "EA12", "Em1", "Em2", "Em12", "CPU_ms", "\nPDE ", "\nBezier ",
                        "\nB-spline ", "per curve", "in-between"})
    EXPECT_NE(out.find(s), std::string::npos) << s;
}

TEST(CompareCli, ExitCodes) {
  std::string out;
  EXPECT_EQ(run(base() + " --frames 1,99", &out, true), 1) << out;  // out of range
  EXPECT_NE(out.find("out of range"), std::string::npos) << out;
  EXPECT_EQ(run("compare --mesh /nonexistent.obj --cache '" + fixture().cache + "' --frames 0,1", &out), 1);
  EXPECT_EQ(run(base() + " --frames 0,1 --curves /nonexistent.txt", &out), 1);
  EXPECT_EQ(run(base() + " --frames 5", &out), 2);
  EXPECT_EQ(run(base() + " --frames 3,1", &out), 2);
  EXPECT_EQ(run(base() + " --frames a,b", &out), 2);
  EXPECT_EQ(run(base() + " --frames 0,1 --param nope", &out), 2);
  EXPECT_EQ(run("compare --cache '" + fixture().cache + "' --frames 0,1", &out), 2);  // no --mesh
  EXPECT_EQ(run(base() + " --frames 0,1 --fps 0", &out), 2);
}

}  // namespace
