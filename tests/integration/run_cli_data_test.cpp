// `slamadapt run` end to end on real frames: outputs written and consistent, SIGINT ends a real-time
// run cleanly with every output, bad input is a one-line error. The built-in SLAM runs with a tiny
// volume and 1/8 resolution so that the test stays fast; the runtime's behaviour does not depend on it.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <thread>
#include <vector>

#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;

const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";
const std::vector<std::string> kCheapSlam = {"--set", "volume_resolution=32", "--set",
                                             "compute_size_ratio=8"};

pid_t spawn(const std::vector<std::string>& args, const fs::path& dir) {
  return slamadapt::test::spawn_program(kProgram, args, dir);
}
using slamadapt::test::wait_exit;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::size_t line_count(const fs::path& p) {
  std::ifstream in(p);
  std::size_t n = 0;
  std::string line;
  while (std::getline(in, line)) ++n;
  return n;
}

TEST(RunCli, ShippedProfilesMeasuredOnTheSameKindOfDataAreChosen) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const fs::path dir = slamadapt::test::scratch_dir("run-profiles");
  const auto profiles_file = [&](const std::string& source, const std::string& name) {
    const fs::path out = dir / name;
    std::vector<std::string> args = {"run", "--source", source, "--max-frames", "3", "--battery",
                                     "fixed:1", "--out", out.string(), "--quiet", "--no-plot"};
    EXPECT_EQ(wait_exit(spawn(args, dir)), 0) << slurp(dir / "stderr.txt");
    return nlohmann::json::parse(slurp(out / "summary.json"))["profiles_file"].get<std::string>();
  };
  // The shipped folder holds one file measured on fr1_rpy and two on synthetic scenes (alternating,
  // handheld); the first by name is a synthetic one, so a name-order choice would fail the TUM
  // case, and a scheme-only match would give the handheld scene the alternating file.
  EXPECT_NE(profiles_file("tum:" + slamadapt::test::data_path("tum_fr1_rpy").string(), "tum")
                .find("kinfu-tum-fr1_rpy.yaml"),
            std::string::npos);
  EXPECT_NE(profiles_file("synthetic:handheld?frames=3", "syn").find("kinfu-synthetic-handheld.yaml"),
            std::string::npos);
  EXPECT_NE(profiles_file("synthetic:alternating?frames=3", "alt")
                .find("kinfu-synthetic-alternating.yaml"),
            std::string::npos);
  // A playlist of the two fr1_rpy folders is matched as its first part (issue 14's stream).
  std::string playlist = "concat:tum:";
  playlist.append(slamadapt::test::data_path("tum_fr1_rpy").string()).append(",tum:");
  playlist.append(slamadapt::test::data_path("tum_fr1_rpy").string());
  EXPECT_NE(profiles_file(playlist, "concat").find("kinfu-tum-fr1_rpy.yaml"), std::string::npos);
}

TEST(RunCli, WritesConsistentOutputsOnRealFrames) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const fs::path dir = slamadapt::test::scratch_dir("run");
  std::vector<std::string> args = {"run", "--source",
                                   "tum:" + slamadapt::test::data_path("tum_fr1_rpy").string(),
                                   "--max-frames", "40", "--battery", "fixed:1", "--profiles",
                                   "none", "--out",
                                   (dir / "out").string(), "--quiet"};
  args.insert(args.end(), kCheapSlam.begin(), kCheapSlam.end());
  ASSERT_EQ(wait_exit(spawn(args, dir)), 0) << slurp(dir / "stderr.txt");
  const fs::path out = dir / "out";
  for (const char* f : {"trajectory.txt", "groundtruth.txt", "frames.csv", "events.jsonl",
                        "summary.json", "plot.png"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  const auto& frames = summary["frames"];
  EXPECT_EQ(frames["in"].get<int>(), 40);
  int dropped = 0;
  for (const auto& [k, v] : frames["dropped"].items()) dropped += v.get<int>();
  EXPECT_EQ(frames["kept"].get<int>() + dropped - frames["dropped"]["slam_queue_full"].get<int>() -
                frames["dropped"]["runtime_stopped"].get<int>(),
            40);
  EXPECT_EQ(line_count(out / "frames.csv"), 41u);  // header + one row per frame
  const int processed = frames["processed"].get<int>();
  EXPECT_GT(processed, 2);
  EXPECT_EQ(line_count(out / "trajectory.txt"), std::size_t(processed) + 1);  // + comment line
  ASSERT_FALSE(summary["accuracy"].is_null()) << summary.dump(2);
  EXPECT_GT(summary["accuracy"]["ate_rmse_m"].get<double>(), 0.0);
  EXPECT_TRUE(summary["default_profile"].get<bool>());
  const cv::Mat plot = cv::imread((out / "plot.png").string());
  EXPECT_EQ(plot.cols, 1400);
  EXPECT_NE(slurp(dir / "stdout.txt").find("kept"), std::string::npos);
}

TEST(RunCli, SigintEndsARealTimeRunWithAllOutputs) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const fs::path dir = slamadapt::test::scratch_dir("sigint");
  std::vector<std::string> args = {"run", "--source",
                                   "tum:" + slamadapt::test::data_path("tum_fr1_rpy").string(),
                                   "--realtime", "--out", (dir / "out").string(), "--quiet"};
  args.insert(args.end(), kCheapSlam.begin(), kCheapSlam.end());
  const pid_t pid = spawn(args, dir);
  // Running (rows on disk, so its signal handlers are in place), and well before the 8 s stream ends.
  ASSERT_TRUE(slamadapt::test::wait_until([&] { return line_count(dir / "out" / "frames.csv") > 3; },
                                          std::chrono::seconds(60)))
      << slurp(dir / "stderr.txt");
  kill(pid, SIGINT);
  ASSERT_EQ(wait_exit(pid), 0) << slurp(dir / "stderr.txt");
  const auto summary = nlohmann::json::parse(slurp(dir / "out" / "summary.json"));
  EXPECT_TRUE(summary["interrupted"].get<bool>());
  EXPECT_EQ(summary["stop_reason"].get<std::string>(), "requested");
  EXPECT_LT(summary["frames"]["in"].get<int>(), 240);
  EXPECT_GT(summary["frames"]["in"].get<int>(), 0);
  const std::string events = slurp(dir / "out" / "events.jsonl");
  EXPECT_NE(events.find("\"kind\":\"stopped\""), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "out" / "plot.png"));
}

TEST(RunCli, BadSourceIsAOneLineError) {
  const fs::path dir = slamadapt::test::scratch_dir("bad");
  const int code = wait_exit(spawn({"run", "--source", "tum:/nonexistent/folder"}, dir));
  EXPECT_NE(code, 0);
  const std::string err = slurp(dir / "stderr.txt");
  EXPECT_NE(err.find("slamadapt:"), std::string::npos) << err;
  EXPECT_NE(err.find("/nonexistent/folder"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

TEST(RunCli, BadGateOptionNamesTheOption) {
  const fs::path dir = slamadapt::test::scratch_dir("badgate");
  EXPECT_NE(wait_exit(spawn({"run", "--gate", "sometimes"}, dir)), 0);
  EXPECT_NE(slurp(dir / "stderr.txt").find("--gate"), std::string::npos);
}

TEST(RunCli, DdsBatteryWithoutADomainNamesTheMissingOption) {
  const fs::path dir = slamadapt::test::scratch_dir("baddds");
  EXPECT_NE(wait_exit(spawn({"run", "--battery", "dds", "--max-frames", "2", "--quiet"}, dir)), 0);
  const std::string err = slurp(dir / "stderr.txt");
  EXPECT_NE(err.find("--dds-domain"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

}  // namespace
