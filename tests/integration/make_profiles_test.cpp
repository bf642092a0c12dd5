// make-profiles from a plain recording with no motion capture (its groundtruth.txt removed): a
// reference run, a few DSE samples over the shipped joint space, a front with run:, difficulty and
// camera sections, which `run --profiles-strict` then loads for that recording and runs as measured.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";

int run(const std::vector<std::string>& args, const fs::path& dir) {
  fs::create_directories(dir);
  return slamadapt::test::wait_exit(slamadapt::test::spawn_program(kProgram, args, dir));
}

TEST(MakeProfiles, APlainRecordingGivesAFileThatRunLoadsAndRunsAsMeasured) {
  const fs::path dir = slamadapt::test::scratch_dir("plain");
  const fs::path rec = dir / "recording";
  ASSERT_EQ(run({"record", "synthetic:handheld?frames=40", "-o", rec.string()}, dir / "record"), 0)
      << slamadapt::test::slurp(dir / "record" / "stderr.txt");
  fs::remove(rec / "groundtruth.txt");  // no motion capture
  const fs::path out = dir / "profiles";
  ASSERT_EQ(run({"make-profiles", rec.string(), "-o", out.string(), "--budget", "3", "--seed", "2",
                 "--in-process", "--no-progress"},
                dir / "make"),
            0)
      << slamadapt::test::slurp(dir / "make" / "stderr.txt");
  EXPECT_TRUE(fs::exists(out / "reference" / "trajectory.txt"));
  const std::string front = slamadapt::test::slurp(out / "front.yaml");
  EXPECT_NE(front.find("camera: {width: 320, height: 240"), std::string::npos) << front;
  EXPECT_NE(front.find("run: {gate: \"budget\""), std::string::npos) << front;
  // The recording's difficulty: 40 frames, in the bounds' measures.
  EXPECT_NE(front.find("difficulty: {frames: 40, intensity: {p50: "), std::string::npos) << front;
  const std::string machine = std::string(SLAMADAPT_BINARY_DIR);  // the recording is under it
  EXPECT_EQ(front.find(machine), std::string::npos) << "a machine path in the front:\n" << front;
  EXPECT_NE(front.find(".../recording"), std::string::npos) << front;
  EXPECT_NE(front.find("errors against the pipeline's defaults at every frame"), std::string::npos)
      << front;

  ASSERT_EQ(run({"run", "--source", rec.string(), "--profiles", (out / "front.yaml").string(),
                 "--profiles-strict", "--quiet", "--no-plot", "-o", (dir / "run").string()},
                dir / "runlog"),
            0)
      << slamadapt::test::slurp(dir / "runlog" / "stderr.txt");
  const auto summary = nlohmann::json::parse(slamadapt::test::slurp(dir / "run" / "summary.json"));
  EXPECT_EQ(summary.at("gate").get<std::string>().rfind("budget", 0), 0u) << summary.at("gate");
  EXPECT_FALSE(summary.at("profiles_file_decided").empty());
}

TEST(MakeProfiles, ATimeBudgetStopsAndARunAgainResumes) {
  const fs::path dir = slamadapt::test::scratch_dir("budget");
  const fs::path rec = dir / "recording";
  ASSERT_EQ(run({"record", "synthetic:handheld?frames=30", "-o", rec.string()}, dir / "record"), 0)
      << slamadapt::test::slurp(dir / "record" / "stderr.txt");
  const fs::path out = dir / "profiles";
  const std::vector<std::string> args = {"make-profiles", rec.string(), "-o", out.string(),
                                         "--budget", "3", "--reference", "none", "--in-process",
                                         "--no-progress"};
  std::vector<std::string> short_run = args;
  short_run.insert(short_run.end(), {"--time-budget", "0.001s"});
  ASSERT_EQ(run(short_run, dir / "first"), 0) << slamadapt::test::slurp(dir / "first" / "stderr.txt");
  const std::string first = slamadapt::test::slurp(dir / "first" / "stderr.txt");
  EXPECT_NE(first.find("the time budget ran out"), std::string::npos) << first;
  ASSERT_EQ(run(args, dir / "second"), 0) << slamadapt::test::slurp(dir / "second" / "stderr.txt");
  EXPECT_TRUE(fs::exists(out / "front.yaml"));
  EXPECT_EQ(slamadapt::test::lines_of(out / "samples.csv").size(), 4u);  // header + 3 samples
}

TEST(MakeProfiles, ABadTimeBudgetIsRefusedNamingTheOption) {
  const fs::path dir = slamadapt::test::scratch_dir("badbudget");
  EXPECT_NE(run({"make-profiles", "x", "-o", (dir / "o").string(), "--time-budget", "3x"}, dir), 0);
  EXPECT_NE(slamadapt::test::slurp(dir / "stderr.txt").find("--time-budget '3x'"), std::string::npos)
      << slamadapt::test::slurp(dir / "stderr.txt");
}

TEST(MakeProfiles, ABadReferenceIsRefusedBeforeAnySampleRuns) {
  const fs::path dir = slamadapt::test::scratch_dir("badref");
  const fs::path rec = dir / "recording";
  ASSERT_EQ(run({"record", "synthetic:handheld?frames=5", "-o", rec.string()}, dir / "record"), 0);
  EXPECT_NE(run({"make-profiles", rec.string(), "-o", (dir / "a").string(), "--reference",
                 (dir / "missing.txt").string()},
                dir / "missing"),
            0);
  EXPECT_NE(slamadapt::test::slurp(dir / "missing" / "stderr.txt").find("no such file"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "a" / "samples.csv"));
  EXPECT_NE(run({"make-profiles", "synthetic:handheld?frames=5", "-o", (dir / "b").string()},
                dir / "synthetic"),
            0);
  EXPECT_NE(slamadapt::test::slurp(dir / "synthetic" / "stderr.txt").find("needs a dataset folder"),
            std::string::npos);
  // The source key behind --reference: a groundtruth file that is not there is named.
  EXPECT_NE(run({"run", "--source", "tum:" + rec.string() + "?groundtruth=/nonexistent/gt.txt",
                 "--quiet"},
                dir / "key"),
            0);
  EXPECT_NE(slamadapt::test::slurp(dir / "key" / "stderr.txt").find("/nonexistent/gt.txt"),
            std::string::npos)
      << slamadapt::test::slurp(dir / "key" / "stderr.txt");
}

}  // namespace
