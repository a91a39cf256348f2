// Positions between source frames from the CLI (spec §12.13): `eval`, which loads only the
// segments the four frames around t lie in, and `decode --times` agree bit for bit, also
// where those frames straddle a segment boundary; at source frames both are the decoded
// frames.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/cli_fixture.h"
#include "tools/io/animation_io.h"

namespace pdeanim {
namespace {

using testing_cli::CmdResult;
using Cli = testing_cli::CliFixture;

TEST_F(Cli, EvalAndDecodeAgreeBetweenFramesAcrossSegments) {
  // 40 frames at 60 fps in segments of 8: the boundaries fall on frames 8, 16, ...
  CmdResult r = run("encode " + src() + " -o " + dir_ + "/a.pdeanim --max-error 1e-3 --max-segment 8 --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  r = run("info " + dir_ + "/a.pdeanim --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json info = nlohmann::json::parse(r.out);
  EXPECT_EQ(info["version"].get<std::string>(), "2.4");  // 'SEGQ' segments, frame interpolation
  EXPECT_TRUE(info["frame_interpolation"].get<bool>());
  ASSERT_GE(info["header"]["segment_count"].get<int>(), 4);
  const double fps = info["header"]["fps"].get<double>();
  // Between frames 7 and 8 (taps 6..9: two segments), 15.5 (taps 14..17), inside a
  // segment (3.25), a source frame (12) and the last interval (38.5: one-sided).
  const double frames[] = {7.5, 15.5, 3.25, 12.0, 38.5};
  std::string times;
  for (double f : frames) times += (times.empty() ? "" : ",") + std::to_string(f / fps);
  r = run("decode " + dir_ + "/a.pdeanim --times " + times + " -o " + dir_ + "/t.pc2");
  ASSERT_EQ(r.code, 0) << r.err;
  io::PointCache decoded;
  ASSERT_TRUE(io::readPc2(dir_ + "/t.pc2", &decoded).ok());
  ASSERT_EQ(decoded.sample_count, 5u);
  r = run("decode " + dir_ + "/a.pdeanim -o " + dir_ + "/all.pc2");
  ASSERT_EQ(r.code, 0) << r.err;
  io::PointCache all;
  ASSERT_TRUE(io::readPc2(dir_ + "/all.pc2", &all).ok());
  const size_t n = 3u * decoded.point_count;
  size_t k = 0;
  for (const std::string& t : {std::to_string(frames[0] / fps), std::to_string(frames[1] / fps),
                               std::to_string(frames[2] / fps), std::to_string(frames[3] / fps),
                               std::to_string(frames[4] / fps)}) {
    r = run("eval " + dir_ + "/a.pdeanim --t " + t + " -o " + dir_ + "/p.obj");
    ASSERT_EQ(r.code, 0) << r.err;
    io::ObjMesh pose;
    ASSERT_TRUE(io::readObj(dir_ + "/p.obj", &pose).ok());
    ASSERT_EQ(pose.positions.size(), n);
    for (size_t i = 0; i < n; ++i) ASSERT_EQ(pose.positions[i], decoded.positions[k * n + i]) << "t " << t << " value " << i;
    ++k;
  }
  // Between frames 7 and 8 the pose is neither frame, and lies near their midpoint.
  double off7 = 0, off_mid = 0;
  for (size_t i = 0; i < n; ++i) {
    const double a = all.positions[7 * n + i], b = all.positions[8 * n + i], x = decoded.positions[i];
    off7 = std::max(off7, std::fabs(x - a));
    off_mid = std::max(off_mid, std::fabs(x - 0.5 * (a + b)));
  }
  EXPECT_GT(off7, 0.0);
  EXPECT_LT(off_mid, off7);
}

}  // namespace
}  // namespace pdeanim
