// No output is written over or into an input, and no empty or missing value silently means
// something else (docs/reliability.md, classes 2 and 4): each case runs the real program on a
// real recording and judges it by outcome — the exit status, the message, and the input files
// byte for byte afterwards.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using slamadapt::test::slurp;
const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";

struct Outcome {
  int status = -1;
  std::string err;
};

Outcome run(const std::vector<std::string>& args, const fs::path& dir) {
  fs::create_directories(dir);
  Outcome o;
  o.status = slamadapt::test::wait_exit(slamadapt::test::spawn_program(kProgram, args, dir));
  o.err = slurp(dir / "stderr.txt");
  return o;
}

/// A 5-frame TUM recording with ground truth, made once per test.
class OutputsNeverInputs : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = slamadapt::test::scratch_dir("cases");
    rec_ = dir_ / "recording";
    ASSERT_EQ(run({"record", "synthetic:handheld?frames=5", rec_.string()}, dir_ / "make").status, 0);
    gt_ = slurp(rec_ / "groundtruth.txt");
    ASSERT_FALSE(gt_.empty());
  }
  /// The case is refused with `says` in its message, and the recording is as it was.
  void expect_refused(const std::vector<std::string>& args, const std::string& says) {
    const Outcome o = run(args, dir_ / ("case" + std::to_string(++cases_)));
    EXPECT_NE(o.status, 0) << o.err;
    EXPECT_NE(o.err.find(says), std::string::npos) << o.err;
    EXPECT_EQ(slurp(rec_ / "groundtruth.txt"), gt_) << "the ground truth was overwritten";
    EXPECT_FALSE(fs::exists(rec_ / "trajectory.txt"));
    EXPECT_FALSE(fs::exists(rec_ / "summary.json"));
  }
  fs::path dir_, rec_;
  std::string gt_;
  int cases_ = 0;
};

TEST_F(OutputsNeverInputs, RunNeverWritesOverOrIntoItsSource) {
  const std::string src = "tum:" + rec_.string();
  expect_refused({"run", "--source", src, "-o", rec_.string()}, "is the input");
  expect_refused({"run", "--source", rec_.string() + "/", "-o", rec_.string()}, "is the input");
  expect_refused({"run", "--source", src, "-o", (rec_ / "out").string()}, "is inside the input");
  expect_refused({"run", "--source", src, "-o", dir_.string()}, "holds the input");
  expect_refused({"run", "--source", src, "-o", (rec_ / ".." / "recording").string()}, "is the input");
  fs::create_directory_symlink(rec_, dir_ / "link");
  expect_refused({"run", "--source", src, "-o", (dir_ / "link").string()}, "is the input");
  expect_refused({"run", "--source", src, "-o", (dir_ / "out").string(), "--map",
                  (rec_ / "groundtruth.txt").string()},
                 "is inside the input");
  const fs::path gt_copy = dir_ / "gt-copy.txt";
  fs::copy_file(rec_ / "groundtruth.txt", gt_copy);
  expect_refused({"run", "--source", src + "?groundtruth=" + gt_copy.string(), "-o",
                  (dir_ / "out").string(), "--map", gt_copy.string()},
                 "is the input");
  EXPECT_EQ(slurp(gt_copy), gt_);
  // The profile file is an input too.
  const fs::path profiles = dir_ / "profiles.yaml";
  fs::copy_file(std::string(SLAMADAPT_SOURCE_DIR) + "/profiles/shipped/kinfu-synthetic-handheld.yaml",
                profiles);
  expect_refused({"run", "--source", src, "--profiles", profiles.string(), "-o", (dir_ / "o").string(),
                  "--map", profiles.string()},
                 "is the input");
  // A concat playlist: every part is an input.
  expect_refused({"run", "--source", "concat:synthetic:handheld?frames=2," + src, "-o",
                  (rec_ / "o").string()},
                 "is inside the input");
  // Where nothing overlaps the run writes.
  const Outcome fine = run({"run", "--source", src, "--quiet", "--no-plot", "-o",
                            (dir_ / "out").string()},
                           dir_ / "fine");
  EXPECT_EQ(fine.status, 0) << fine.err;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "summary.json"));
}

TEST_F(OutputsNeverInputs, EvalAndRecordNeverWriteOverTheirInputs) {
  const std::string gt = (rec_ / "groundtruth.txt").string();
  fs::create_symlink(rec_ / "groundtruth.txt", dir_ / "gt-link.txt");  // one file, two names
  expect_refused({"eval", "--gt", gt, "--est", gt, "-o", gt}, "is the input");
  expect_refused({"eval", "--gt", gt, "--est", (dir_ / "gt-link.txt").string(), "-o",
                  (dir_ / "gt-link.txt").string()},
                 "is the input");
  expect_refused({"record", "tum:" + rec_.string(), rec_.string(), "--overwrite"}, "is the input");
  expect_refused({"record", "tum:" + rec_.string(), (rec_ / "copy").string()}, "is inside the input");
}

TEST_F(OutputsNeverInputs, AMapIntoAMissingFolderIsRefusedBeforeTheRun) {
  expect_refused({"run", "--source", "tum:" + rec_.string(), "--map", "/nonexistent/dir/map.ply",
                  "-o", (dir_ / "out").string()},
                 "--map /nonexistent/dir/map.ply: no folder /nonexistent/dir");
  EXPECT_FALSE(fs::exists(dir_ / "out" / "summary.json")) << "refused before anything ran";
}

TEST_F(OutputsNeverInputs, AnEmptyValueIsRefusedNotTakenForTheDefault) {
  expect_refused({"run", "--source", ""}, "--source: empty");
  expect_refused({"run", "--source", "tum:" + rec_.string(), "-o", ""}, "--out: empty");
  expect_refused({"run", "--source", "tum:" + rec_.string(), "--profiles", ""}, "--profiles: empty");
  expect_refused({"run", "--source", "tum:" + rec_.string(), "--map", ""}, "--map: empty");
  expect_refused({"run", "--source", "tum:" + rec_.string(), "--battery", ""}, "--battery: empty");
}

TEST_F(OutputsNeverInputs, ProfileFoldersSayWhatTheyPassOverAndAMissingOneIsRefused) {
  const fs::path folder = dir_ / "profiles";
  fs::create_directories(folder);
  {
    std::ofstream(folder / "broken.yaml") << "format: slamadapt-profiles/1\npipeline: [\n";
  }
  // Only a broken file: refused, naming it.
  expect_refused({"run", "--source", "tum:" + rec_.string(), "--profiles", folder.string()},
                 "broken.yaml");
  // With a good one beside it: the good one runs, the broken one is named.
  fs::copy_file(std::string(SLAMADAPT_SOURCE_DIR) + "/profiles/shipped/kinfu-synthetic-handheld.yaml",
                folder / "good.yaml");
  const Outcome o = run({"run", "--source", "tum:" + rec_.string(), "--profiles", folder.string(),
                         "--quiet", "--no-plot"},
                        dir_ / "good");
  EXPECT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.err.find("broken.yaml: warning: not used"), std::string::npos) << o.err;
  // An empty folder: refused.
  fs::create_directories(dir_ / "empty");
  expect_refused({"run", "--source", "tum:" + rec_.string(), "--profiles", (dir_ / "empty").string()},
                 "no profile file for pipeline 'kinfu'");
  // SLAMADAPT_PROFILES_DIR naming no folder: refused, not the shipped files in its place.
  ::setenv("SLAMADAPT_PROFILES_DIR", (dir_ / "nonexistent").string().c_str(), 1);
  expect_refused({"run", "--source", "tum:" + rec_.string()}, "SLAMADAPT_PROFILES_DIR=");
  ::unsetenv("SLAMADAPT_PROFILES_DIR");
}

}  // namespace
