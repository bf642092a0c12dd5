// `slamadapt` under the faults of issue 15, with the real binary: stop signals, SIGKILL, a real-time
// gap of 1e5 s, absurd stamps, a folder whose depth is all 8-bit, and files that cannot be written.
// Frames come from the synthetic scene (recorded to a TUM folder where a case needs one), so the
// tests need no data; the built-in SLAM runs small (kCheapSlam) to stay fast.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/runtime/sources/tum_writer.hpp"
#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using slamadapt::test::wait_exit;

const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";
const std::vector<std::string> kCheapSlam = {"--set", "volume_resolution=32", "--set",
                                             "compute_size_ratio=8", "--quiet", "--no-plot"};

pid_t spawn(std::vector<std::string> args, const fs::path& dir) {
  args.insert(args.end(), kCheapSlam.begin(), kCheapSlam.end());
  return slamadapt::test::spawn_program(kProgram, args, dir);
}

using slamadapt::test::lines_of;
using slamadapt::test::slurp;
using slamadapt::test::wait_exit_within;
using slamadapt::test::wait_until;

/// Every file of a run folder parses: trajectories have 8 numbers a line, frames.csv rows have the
/// header's column count, events.jsonl lines are JSON. Returns the last frames.csv row's t_s.
double expect_every_file_parses(const fs::path& out) {
  for (const char* name : {"trajectory.txt", "groundtruth.txt"}) {
    for (const auto& line : lines_of(out / name)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream fields(line);
      int n = 0;
      for (double v; fields >> v;) ++n;
      EXPECT_EQ(n, 8) << name << ": '" << line << "'";
    }
  }
  const auto rows = lines_of(out / "frames.csv");
  EXPECT_FALSE(rows.empty());
  double last_t = -1.0;
  const auto columns = [](const std::string& s) { return std::count(s.begin(), s.end(), ',') + 1; };
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(columns(rows[i]), columns(rows[0])) << "frames.csv:" << i + 1;
    last_t = std::stod(rows[i].substr(rows[i].find(',', rows[i].find(',') + 1) + 1));
  }
  for (const auto& line : lines_of(out / "events.jsonl")) {
    EXPECT_TRUE(nlohmann::json::accept(line)) << line;
  }
  return last_t;
}

/// A TUM folder of `n` synthetic frames (30 Hz), written by the real TUM writer.
fs::path record_synthetic(const fs::path& dir, int n) {
  slamadapt::runtime::SourceOptions so;
  so.max_frames = n;
  auto source = slamadapt::runtime::open_source("synthetic:handheld", so);
  const auto r = slamadapt::runtime::record_to_tum(*source, dir, n, true);
  EXPECT_EQ(r.frames_written, n);
  return dir;
}

/// Gives data line `k` of rgb.txt and depth.txt the stamp `text` (the image files keep their names).
void set_stamp(const fs::path& dir, int k, const std::string& text) {
  for (const char* list : {"rgb.txt", "depth.txt"}) {
    auto lines = lines_of(dir / list);
    int data = 0;
    for (auto& line : lines) {
      if (line.empty() || line[0] == '#') continue;
      if (data++ == k) line = text + line.substr(line.find(' '));
    }
    std::ofstream out(dir / list);
    for (const auto& line : lines) out << line << '\n';
  }
}

std::vector<std::string> data_lines(const fs::path& list) {
  std::vector<std::string> out;
  for (const auto& l : lines_of(list)) {
    if (!l.empty() && l[0] != '#') out.push_back(l);
  }
  return out;
}

class StopSignal : public ::testing::TestWithParam<int> {};

TEST_P(StopSignal, EndsARealTimeRunLikeSigintWithEveryOutput) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  const fs::path out = dir / "out";
  const pid_t pid = spawn({"run", "--realtime", "--out", out.string()}, dir);
  ASSERT_TRUE(wait_until([&] { return lines_of(out / "frames.csv").size() > 10; }, 60s))
      << slurp(dir / "stderr.txt");
  kill(pid, GetParam());
  ASSERT_EQ(wait_exit_within(pid, 30s), 0) << slurp(dir / "stderr.txt");
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_TRUE(summary.at("interrupted").get<bool>());
  EXPECT_EQ(summary.at("stop_reason"), "requested");
  EXPECT_GT(summary.at("frames").at("processed").get<int>(), 0);
  EXPECT_FALSE(fs::exists(out / "summary.json.tmp"));
  EXPECT_GT(data_lines(out / "trajectory.txt").size(), 0u);
  EXPECT_EQ(lines_of(out / "frames.csv").size(),
            summary.at("rows_written").get<std::size_t>() + 1);
  (void)expect_every_file_parses(out);
}

TEST(ReliabilityCli, ASecondRunIntoAFolderInUseIsRefusedAndTheFirstLosesNothing) {
  const fs::path dir = slamadapt::test::scratch_dir("two_runs");
  const fs::path out = dir / "out";
  const fs::path second_dir = dir / "second";
  fs::create_directories(second_dir);
  const pid_t first = spawn({"run", "--realtime", "--out", out.string()}, dir);
  ASSERT_TRUE(wait_until([&] { return lines_of(out / "frames.csv").size() > 3; }, 60s))
      << slurp(dir / "stderr.txt");
  const pid_t second = spawn({"run", "--out", out.string()}, second_dir);
  EXPECT_EQ(wait_exit_within(second, 60s), 1);
  EXPECT_NE(slurp(second_dir / "stderr.txt").find("is writing this folder"), std::string::npos)
      << slurp(second_dir / "stderr.txt");
  kill(first, SIGINT);
  ASSERT_EQ(wait_exit_within(first, 30s), 0) << slurp(dir / "stderr.txt");
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(lines_of(out / "frames.csv").size(),
            summary.at("rows_written").get<std::size_t>() + 1)
      << "the refused run wrote nothing into the first one's files";
  (void)expect_every_file_parses(out);
}

INSTANTIATE_TEST_SUITE_P(ReliabilityCli, StopSignal, ::testing::Values(SIGINT, SIGTERM, SIGHUP),
                         [](const ::testing::TestParamInfo<int>& p) { return std::string(sigabbrev_np(p.param)); });

TEST(ReliabilityCli, SigkillLosesAtMostAboutASecondAndEveryFileParses) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  const fs::path out = dir / "out";
  // A small scene and volume, so that the run keeps up with real time even under a sanitizer (the
  // demo's 320x240 scene and kinfu under ASan + UBSan reached 0.6 s of stream in 3.6 s).
  const pid_t pid = spawn({"run", "--source", "synthetic:handheld?width=64&frames=3000", "--battery",
                           "fixed:1", "--set", "volume_resolution=32", "--set", "compute_size_ratio=2",
                           "--realtime", "--out", out.string()},
                          dir);
  ASSERT_TRUE(wait_until([&] { return lines_of(out / "frames.csv").size() > 5; }, 60s))
      << slurp(dir / "stderr.txt");
  const double t_seen = expect_every_file_parses(out);
  const auto seen_at = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(3s);
  kill(pid, SIGKILL);
  const double ran_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - seen_at).count();
  EXPECT_EQ(wait_exit(pid), 128 + SIGKILL);
  // Real-time playback: stream time runs with the wall clock, so the rows must reach at least
  // (what was seen) + (time it ran since) - (one flush period and the frames in flight, ~1 s).
  const double t_last = expect_every_file_parses(out);
  EXPECT_GE(t_last, t_seen + ran_s - 1.5) << "seen " << t_seen << ", ran " << ran_s << " s more";
  EXPECT_FALSE(fs::exists(out / "summary.json"));  // never a half summary
  EXPECT_GT(data_lines(out / "trajectory.txt").size(), 0u);
}

TEST(ReliabilityCli, RealTimeGapLongerThanTheLimitIsReportedAndSkipped) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  const fs::path tum = record_synthetic(dir / "tum", 12);
  set_stamp(tum, 11, "100000.000000");  // the last frame 1e5 s later
  const pid_t pid = spawn({"run", "--source", "tum:" + tum.string(), "--realtime", "--out",
                           (dir / "out").string()},
                          dir);
  ASSERT_EQ(wait_exit_within(pid, 60s), 0) << "hung in the gap? " << slurp(dir / "stderr.txt");
  const std::string events = slurp(dir / "out" / "events.jsonl");
  EXPECT_NE(events.find("\"kind\":\"stamp_jump\""), std::string::npos) << events;
  const auto summary = nlohmann::json::parse(slurp(dir / "out" / "summary.json"));
  // Real-time playback loses the frames the runtime was not ready for (source_untaken).
  EXPECT_EQ(summary.at("frames").at("in").get<int>() + summary.at("source_untaken").get<int>(), 12);
  EXPECT_EQ(summary.at("source_gaps_skipped").get<int>(), 1);
  EXPECT_GT(summary.at("energy").at("final_state_of_charge").get<double>(), 0.5);
}

TEST(ReliabilityCli, RealTimeWaitInAGapEndsAtTheFirstSigint) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  const fs::path tum = record_synthetic(dir / "tum", 12);
  set_stamp(tum, 11, "100000.000000");
  const fs::path out = dir / "out";
  const pid_t pid = spawn({"run", "--source", "tum:" + tum.string(), "--realtime",
                           "--max-stamp-step", "1e6", "--out", out.string()},  // wait the gap
                          dir);
  // The source waits in the gap once frame 10 (t = 10/30 s), the last one before it, is out: the
  // newest frame is never overwritten in the playback queue, so it reaches frames.csv however slow
  // the runtime is.
  const auto row_of_frame_10 = [&] {
    const std::string index_and_stamp = ",10,0.333333,";  // sequence,index,t_s,...
    for (const auto& line : lines_of(out / "frames.csv")) {
      const auto comma = line.find(',');
      if (comma != std::string::npos &&
          line.compare(comma, index_and_stamp.size(), index_and_stamp) == 0) {
        return true;
      }
    }
    return false;
  };
  ASSERT_TRUE(wait_until(row_of_frame_10, 120s)) << slurp(dir / "stderr.txt");
  kill(pid, SIGINT);
  ASSERT_EQ(wait_exit_within(pid, 20s), 0) << slurp(dir / "stderr.txt");
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_TRUE(summary.at("interrupted").get<bool>());
  EXPECT_EQ(summary.at("frames").at("in").get<int>() + summary.at("source_untaken").get<int>(), 11);
}

TEST(ReliabilityCli, AbsurdStampsAreDroppedAndCountedNotMergedOrDraining) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  const fs::path tum = record_synthetic(dir / "tum", 12);
  set_stamp(tum, 10, "1000000000000.0");  // 1e12 (the lists themselves must increase)
  set_stamp(tum, 11, "1e300");
  const pid_t pid = spawn({"run", "--source", "tum:" + tum.string(), "--out", (dir / "out").string()},
                          dir);
  ASSERT_EQ(wait_exit_within(pid, 120s), 0) << slurp(dir / "stderr.txt");
  const auto summary = nlohmann::json::parse(slurp(dir / "out" / "summary.json"));
  EXPECT_EQ(summary.at("frames").at("dropped").at("invalid_frame").get<int>(), 2);
  EXPECT_GT(summary.at("energy").at("final_state_of_charge").get<double>(), 0.5);
  EXPECT_LT(summary.at("time").at("stream_s").get<double>(), 10.0);
  EXPECT_NE(slurp(dir / "out" / "events.jsonl").find("\"kind\":\"bad_stamp\""), std::string::npos);
  (void)expect_every_file_parses(dir / "out");
}

TEST(ReliabilityCli, AllDepth8BitIsAnErrorNamingTheFirstFile) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  const fs::path tum = record_synthetic(dir / "tum", 4);
  std::string first;
  for (const auto& line : data_lines(tum / "depth.txt")) {
    const fs::path png = tum / line.substr(line.find(' ') + 1);
    if (first.empty()) first = png.string();
    const cv::Mat depth16 = cv::imread(png.string(), cv::IMREAD_UNCHANGED);
    ASSERT_TRUE(cv::imwrite(png.string(), cv::Mat(depth16.rows, depth16.cols, CV_8UC1, cv::Scalar(40))));
  }
  const pid_t pid = spawn({"run", "--source", "tum:" + tum.string(), "--out", (dir / "out").string()},
                          dir);
  EXPECT_EQ(wait_exit_within(pid, 60s), 1);
  const std::string err = slurp(dir / "stderr.txt");
  EXPECT_NE(err.find("no usable frame"), std::string::npos) << err;
  EXPECT_NE(err.find(first), std::string::npos) << err;
  EXPECT_NE(err.find("8-bit"), std::string::npos) << err;
}

TEST(ReliabilityCli, RunNamesEveryOutputFileThatCannotBeWritten) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  const fs::path out = dir / "out";
  fs::create_directories(out);
  const std::vector<std::string> full = {"trajectory.txt", "groundtruth.txt", "frames.csv",
                                         "events.jsonl", "summary.json.tmp"};
  for (const auto& name : full) fs::create_symlink("/dev/full", out / name);  // ENOSPC on write
  const pid_t pid = spawn({"run", "--max-frames", "10", "--out", out.string()}, dir);
  EXPECT_EQ(wait_exit_within(pid, 120s), 1);
  const std::string err = slurp(dir / "stderr.txt");
  for (const auto& name : full) {
    EXPECT_NE(err.find((out / name).string() + ": write failed"), std::string::npos) << name << "\n" << err;
  }
}

TEST(ReliabilityCli, EvalAndDivergenceFailWhenTheirOutputCannotBeWritten) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  {
    std::ofstream t(dir / "traj.txt");
    for (int i = 0; i < 10; ++i) t << i * 0.1 << ' ' << i * 0.01 << " 0 0 0 0 0 1\n";
  }
  const std::string traj = (dir / "traj.txt").string();
  EXPECT_EQ(wait_exit(slamadapt::test::spawn_program(
                kProgram, {"eval", "--gt", traj, "--est", traj, "-o", "/dev/full"}, dir)),
            1);
  EXPECT_NE(slurp(dir / "stderr.txt").find("/dev/full: write failed"), std::string::npos)
      << slurp(dir / "stderr.txt");

  const fs::path tum = record_synthetic(dir / "tum", 2);
  const auto rgb = data_lines(tum / "rgb.txt");
  const auto depth = data_lines(tum / "depth.txt");
  const auto file = [&](const std::string& l) { return (tum / l.substr(l.find(' ') + 1)).string(); };
  EXPECT_EQ(wait_exit(slamadapt::test::spawn_program(
                kProgram,
                {"divergence", "--pair", file(rgb[0]), file(depth[0]), file(rgb[1]), file(depth[1]),
                 "-o", "/dev/full"},
                dir)),
            1);
  EXPECT_NE(slurp(dir / "stderr.txt").find("/dev/full: write failed"), std::string::npos)
      << slurp(dir / "stderr.txt");
}

TEST(ReliabilityCli, WhatACommandPrintsThatIsLostIsAFailure) {
  const fs::path dir = slamadapt::test::scratch_dir("stdout");
  // Standard output on /dev/full: the table (difficulty), the report (eval without -o), the help.
  const fs::path traj = dir / "traj.txt";
  {
    std::ofstream t(traj);
    for (int i = 0; i < 10; ++i) t << i * 0.1 << ' ' << i * 0.01 << " 0 0 0 0 0 1\n";
  }
  for (const std::string& args :
       {std::string("difficulty 'synthetic:handheld?frames=6&width=64&height=48'"),
        "eval --gt " + traj.string() + " --est " + traj.string(),
        std::string("--help")}) {
    const pid_t pid = slamadapt::test::spawn_program(
        "/bin/sh", {"-c", "exec " + std::string(kProgram) + " " + args + " > /dev/full"}, dir);
    EXPECT_EQ(wait_exit(pid), 1) << args << "\n" << slurp(dir / "stderr.txt");
    EXPECT_NE(slurp(dir / "stderr.txt").find("standard output: write failed: No space left"),
              std::string::npos)
        << args << "\n"
        << slurp(dir / "stderr.txt");
  }
}

TEST(ReliabilityCli, RecordAndDivergenceStoppedBySigtermLeaveWholeFiles) {
  const fs::path dir = slamadapt::test::scratch_dir("stopped");
  const std::string endless = "synthetic:handheld?frames=100000&width=64&height=48";
  // record: a whole TUM sequence of what was written, that reads back.
  const pid_t record = slamadapt::test::spawn_program(
      kProgram, {"record", endless, "-o", (dir / "tum").string()}, dir);
  EXPECT_TRUE(wait_until([&] { return data_lines(dir / "tum" / "rgb.txt").size() >= 5; }, 60s));
  kill(record, SIGTERM);
  EXPECT_EQ(wait_exit_within(record, 30s), 0) << slurp(dir / "stderr.txt");
  EXPECT_NE(slurp(dir / "stdout.txt").find("(stopped by a signal)"), std::string::npos);
  const std::size_t listed = data_lines(dir / "tum" / "rgb.txt").size();
  EXPECT_EQ(data_lines(dir / "tum" / "depth.txt").size(), listed);
  EXPECT_GE(std::size_t(std::distance(fs::directory_iterator(dir / "tum" / "rgb"),
                                      fs::directory_iterator())),
            listed);
  const auto back = slamadapt::runtime::open_source("tum:" + (dir / "tum").string());
  EXPECT_EQ(back->info().frame_count.value_or(-1), std::int64_t(listed));

  // divergence -o: whole rows, each with the header's columns.
  const fs::path csv = dir / "div.csv";
  const pid_t div =
      slamadapt::test::spawn_program(kProgram, {"divergence", endless, "-o", csv.string()}, dir);
  EXPECT_TRUE(wait_until([&] { return lines_of(csv).size() >= 5; }, 60s));
  kill(div, SIGTERM);
  EXPECT_EQ(wait_exit_within(div, 30s), 0) << slurp(dir / "stderr.txt");
  const std::string text = slurp(csv);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n') << "the last row was cut";
  const auto rows = lines_of(csv);
  const auto columns = [](const std::string& r) { return std::count(r.begin(), r.end(), ','); };
  for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_EQ(columns(rows[i]), columns(rows[0])) << i;
}

TEST(ReliabilityCli, RecordOfASourceWhoseEveryFrameIsBadIsAnError) {
  const fs::path dir = slamadapt::test::scratch_dir("record_bad");
  const fs::path tum = record_synthetic(dir / "tum", 3);
  for (const auto& line : data_lines(tum / "depth.txt")) {
    std::ofstream(tum / line.substr(line.find(' ') + 1), std::ios::trunc) << "not a png";
  }
  const pid_t pid = slamadapt::test::spawn_program(
      kProgram, {"record", "tum:" + tum.string(), "-o", (dir / "copy").string()}, dir);
  EXPECT_EQ(wait_exit_within(pid, 60s), 1);
  const std::string err = slurp(dir / "stderr.txt");
  EXPECT_NE(err.find("no usable frame: all 3 frames of the source were skipped"), std::string::npos)
      << err;
}

}  // namespace
