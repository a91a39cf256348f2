// `pdeanim plan`, `encode --plan P --frames A:B`, `join` and `encode --stream` as a user
// runs them: the joined file holds the bound, errors are one line and write nothing.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/cli_fixture.h"
#include "tools/io/animation_io.h"

namespace pdeanim::testing_cli {
namespace {

class PlanCli : public CliFixture {
 protected:
  // The source's frames and the largest distance of `file` decoded from them, relative to
  // the first frame's bbox diagonal.
  double decodedError(const std::string& file) {
    EXPECT_EQ(run("decode " + file + " -o " + dir_ + "/dec.pc2").code, 0);
    io::PointCache src, dec;
    EXPECT_TRUE(io::readPc2(dir_ + "/anim.pc2", &src).ok());
    EXPECT_TRUE(io::readPc2(dir_ + "/dec.pc2", &dec).ok());
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (uint32_t v = 0; v < src.point_count; ++v)
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], src.positions[3 * v + a]);
        hi[a] = std::max(hi[a], src.positions[3 * v + a]);
      }
    const double diag = std::sqrt(std::pow(hi[0] - lo[0], 2.0) + std::pow(hi[1] - lo[1], 2.0) + std::pow(hi[2] - lo[2], 2.0));
    return maxDistance(src.positions, dec.positions) / diag;
  }
  std::string in(const std::string& name) { return dir_ + "/" + name; }
};

TEST_F(PlanCli, FourRangesJoinWithinTheBound) {
  ASSERT_EQ(run("plan " + src() + " --max-segment 10 -o " + in("plan.pdeanim") + " --quiet").code, 0);
  const char* ranges[] = {"0:10", "10:20", "20:30", "30:39"};
  std::string parts;
  for (int i = 3; i >= 0; --i) {  // any order
    const std::string part = in("part" + std::to_string(i) + ".pdeanim");
    const CmdResult r = run("encode --plan " + in("plan.pdeanim") + " " + src() + " --frames " + ranges[i] + " -o " +
                            part + " --quiet");
    ASSERT_EQ(r.code, 0) << r.err;
    parts += " " + part;
  }
  const CmdResult j = run("join" + parts + " -o " + in("joined.pdeanim") + " --json -");
  ASSERT_EQ(j.code, 0) << j.err;
  EXPECT_NE(j.out.find("\"segments\": 4"), std::string::npos) << j.out;
  EXPECT_LE(decodedError(in("joined.pdeanim")), 1e-3);
  // The join is an ordinary file: no "plan" in its metadata, so it is not a partial.
  const CmdResult again = run("join " + in("joined.pdeanim") + " -o " + in("x.pdeanim"));
  EXPECT_EQ(again.code, 2);
  EXPECT_NE(again.err.find("not a plan or a partial"), std::string::npos) << again.err;
  EXPECT_FALSE(exists(in("x.pdeanim")));
}

TEST_F(PlanCli, StreamingEncodeIsTheEncodeOnEverySource) {
  ASSERT_EQ(run("encode " + src() + " -o " + in("one.pdeanim") + " --quiet").code, 0);
  ASSERT_EQ(run("encode --stream --sample-step 1 " + src() + " -o " + in("stream.pdeanim") + " --quiet").code, 0);
  EXPECT_EQ(slurp(in("one.pdeanim")), slurp(in("stream.pdeanim")));
  // MDD and OBJ sequences are read a frame at a time too.
  ASSERT_EQ(run("decode " + in("one.pdeanim") + " -o " + in("d.mdd")).code, 0);
  ASSERT_EQ(run("encode --mesh " + in("mesh.obj") + " --mdd " + in("d.mdd") + " -o " + in("m1.pdeanim") + " --quiet").code, 0);
  ASSERT_EQ(run("encode --stream --sample-step 1 --mesh " + in("mesh.obj") + " --mdd " + in("d.mdd") + " -o " + in("m2.pdeanim") + " --quiet").code, 0);
  EXPECT_EQ(slurp(in("m1.pdeanim")), slurp(in("m2.pdeanim")));
  ASSERT_EQ(run("decode " + in("one.pdeanim") + " -o " + in("f_%04d.obj")).code, 0);
  const std::string seq = " --obj-sequence '" + in("f_%04d.obj") + "' --fps 60";
  ASSERT_EQ(run("encode" + seq + " -o " + in("o1.pdeanim") + " --quiet").code, 0);
  ASSERT_EQ(run("encode --stream --sample-step 1" + seq + " -o " + in("o2.pdeanim") + " --quiet").code, 0);
  EXPECT_EQ(slurp(in("o1.pdeanim")), slurp(in("o2.pdeanim")));
}

TEST_F(PlanCli, BadRangesAndPartialsAreOneLineAndWriteNothing) {
  ASSERT_EQ(run("plan " + src() + " --max-segment 10 -o " + in("plan.pdeanim") + " --quiet").code, 0);
  CmdResult r = run("encode --plan " + in("plan.pdeanim") + " " + src() + " --frames 5:20 -o " + in("bad.pdeanim"));
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_NE(r.err.find("not whole segments"), std::string::npos) << r.err;
  r = run("encode " + src() + " --frames 0:10 -o " + in("bad.pdeanim"));
  EXPECT_EQ(r.code, 2);
  r = run("encode --plan " + in("plan.pdeanim") + " " + src() + " --frames 10:0 -o " + in("bad.pdeanim"));
  EXPECT_EQ(r.code, 2);
  // Another source than the plan's.
  ASSERT_EQ(run("simulate --motion wave --rings 21 --sides 8 --frames 30 --out-dir " + in("other")).code, 0);
  r = run("encode --plan " + in("plan.pdeanim") + " --mesh " + in("other/mesh.obj") + " --cache " +
          in("other/anim.pc2") + " -o " + in("bad.pdeanim"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("is not the plan's"), std::string::npos) << r.err;
  // A plan without a partial, and a missing segment.
  ASSERT_EQ(run("encode --plan " + in("plan.pdeanim") + " " + src() + " --frames 0:20 -o " + in("p0.pdeanim") +
                " --quiet").code, 0);
  r = run("join " + in("p0.pdeanim") + " -o " + in("bad.pdeanim"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("in no partial"), std::string::npos) << r.err;
  r = run("join " + in("p0.pdeanim") + " " + in("plan.pdeanim") + " -o " + in("bad.pdeanim"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("encodes no segment"), std::string::npos) << r.err;
  // The plan is an input: a range may not overwrite it.
  const std::string plan_bytes = slurp(in("plan.pdeanim"));
  r = run("encode --plan " + in("plan.pdeanim") + " " + src() + " --frames 0:20 -o " + in("plan.pdeanim"));
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.lines(), 1u) << r.err;
  EXPECT_EQ(slurp(in("plan.pdeanim")), plan_bytes);
  r = run("encode --plan " + in("plan.pdeanim") + " --stream " + src() + " -o " + in("bad.pdeanim"));
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(exists(in("bad.pdeanim")));
}

}  // namespace
}  // namespace pdeanim::testing_cli
