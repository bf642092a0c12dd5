// A profile file knows the camera it was made for: a run whose source has another camera warns by
// name on the console and in events.jsonl (profiles_warning), and --profiles-strict refuses it;
// picking a shipped file itself, the run takes one made for the source's camera. A file knows the
// difficulty of its recording too: a stream that leaves it is warned about, the recording itself
// is not.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";
const std::string kFr1File =
    std::string(SLAMADAPT_SOURCE_DIR) + "/profiles/shipped/kinfu-tum-fr1_rpy.yaml";

int run(const std::vector<std::string>& extra, const fs::path& dir) {
  std::vector<std::string> args = {"run",
                                   "--source",
                                   "synthetic:handheld?frames=8",
                                   "--quiet",
                                   "--no-plot",
                                   "-o",
                                   (dir / "out").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  return slamadapt::test::wait_exit(slamadapt::test::spawn_program(kProgram, args, dir));
}

TEST(RunCamera, AFileForAnotherCameraIsWarnedAboutByName) {
  const fs::path dir = slamadapt::test::scratch_dir("warn");
  ASSERT_EQ(run({"--profiles", kFr1File}, dir), 0) << slamadapt::test::slurp(dir / "stderr.txt");
  const std::string err = slamadapt::test::slurp(dir / "stderr.txt");
  EXPECT_NE(err.find("kinfu-tum-fr1_rpy.yaml: its profiles were measured with camera 640x480"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("this source is 320x240"), std::string::npos) << err;
  const std::string events = slamadapt::test::slurp(dir / "out" / "events.jsonl");
  EXPECT_NE(events.find("\"kind\":\"profiles_warning\""), std::string::npos) << events;
}

TEST(RunCamera, ProfilesStrictRefusesIt) {
  const fs::path dir = slamadapt::test::scratch_dir("strict");
  EXPECT_NE(run({"--profiles", kFr1File, "--profiles-strict"}, dir), 0);
  const std::string err = slamadapt::test::slurp(dir / "stderr.txt");
  EXPECT_NE(err.find("kinfu-tum-fr1_rpy.yaml"), std::string::npos) << err;
  EXPECT_NE(err.find("refused"), std::string::npos) << err;
}

TEST(RunCamera, TheShippedFileTakenFitsTheSourcesCamera) {
  const fs::path dir = slamadapt::test::scratch_dir("pick");
  ASSERT_EQ(run({"--profiles-strict"}, dir), 0) << slamadapt::test::slurp(dir / "stderr.txt");
  const auto summary = nlohmann::json::parse(slamadapt::test::slurp(dir / "out" / "summary.json"));
  EXPECT_NE(summary.at("profiles_file").get<std::string>().find("synthetic"), std::string::npos)
      << summary.at("profiles_file");
}

/// The shipped synthetic-handheld file (320x240, as the synthetic streams) with the difficulty of
/// `recording` (measured by
/// `slamadapt difficulty`, consecutive frames, the file's measures), written into `dir`.
fs::path file_with_difficulty_of(const std::string& recording, const fs::path& dir) {
  const fs::path json = dir / "difficulty.json";
  EXPECT_EQ(slamadapt::test::wait_exit(slamadapt::test::spawn_program(
                kProgram, {"difficulty", recording, "--skips", "1", "--json", json.string()}, dir)),
            0)
      << slamadapt::test::slurp(dir / "stderr.txt");
  const auto j = nlohmann::json::parse(slamadapt::test::slurp(json));
  std::string section = "difficulty: {frames: " + std::to_string(j.at("frames").get<int>());
  for (const auto& [measure, name] :
       {std::pair{"intensity_kl", "intensity"}, std::pair{"depth_kl", "depth"}}) {
    for (const auto& row : j.at("rows")) {
      if (row.at("measure") != measure) continue;
      section += std::string(", ") + name + ": {p50: " + row.at("p50").dump() +
                 ", p95: " + row.at("p95").dump() + ", max: " + row.at("max").dump() + "}";
    }
  }
  section += "}\n";
  std::string text = slamadapt::test::slurp(std::string(SLAMADAPT_SOURCE_DIR) +
                                            "/profiles/shipped/kinfu-synthetic-handheld.yaml");
  text.replace(text.find("divergence:"), 0, section);
  const fs::path file = dir / "made-on-a-slow-stretch.yaml";
  std::ofstream(file) << text;
  return file;
}

std::vector<nlohmann::json> difficulty_warnings(const fs::path& out) {
  std::vector<nlohmann::json> found;
  std::ifstream in(out / "events.jsonl");
  for (std::string line; std::getline(in, line);) {
    const auto e = nlohmann::json::parse(line);
    if (e.at("kind") == "profiles_warning" &&
        e.at("reason").get<std::string>().find("left the difficulty range") != std::string::npos) {
      found.push_back(e);
    }
  }
  return found;
}

/// `slamadapt run --source SOURCE --profiles FILE --gate every` into `dir`/out (its stdout and
/// stderr in `dir`); the exit code.
int run_every_frame(const std::string& source, const fs::path& file, const fs::path& dir) {
  fs::create_directories(dir);
  return slamadapt::test::wait_exit(slamadapt::test::spawn_program(
      kProgram,
      {"run", "--source", source, "--profiles", file.string(), "--gate", "every", "--quiet",
       "--no-plot", "-o", (dir / "out").string()},
      dir));
}

TEST(RunDifficulty, AStreamHarderThanTheRecordingIsWarnedAboutAndItsOwnRecordingIsNot) {
  const fs::path dir = slamadapt::test::scratch_dir("difficulty");
  // Made on the first slow stretch of the alternating stream ([0, 4) s); the stream goes on 5x
  // faster on [4, 6) s, and that stretch leaves the slow range.
  const std::string recording = "synthetic:alternating?frames=120";
  const fs::path file = file_with_difficulty_of(recording, dir);
  const fs::path fast = dir / "fast";
  ASSERT_EQ(run_every_frame("synthetic:alternating?frames=200", file, fast), 0)
      << slamadapt::test::slurp(fast / "stderr.txt");
  const auto warnings = difficulty_warnings(fast / "out");
  ASSERT_FALSE(warnings.empty()) << slamadapt::test::slurp(fast / "out" / "events.jsonl");
  for (const auto& w : warnings) {
    const double t = w.at("t_s").get<double>();
    EXPECT_GE(std::fmod(t, 6.0), 4.0) << "warned at " << t << " s, in a slow stretch: " << w.dump();
    EXPECT_NE(w.at("reason").get<std::string>().find("made-on-a-slow-stretch.yaml"),
              std::string::npos);
  }
  EXPECT_NE(slamadapt::test::slurp(fast / "stderr.txt").find("left the difficulty range"),
            std::string::npos)
      << "and on the console";
  // The recording the file was made on never leaves its own range.
  const fs::path same = dir / "same";
  ASSERT_EQ(run_every_frame(recording, file, same), 0) << slamadapt::test::slurp(same / "stderr.txt");
  EXPECT_TRUE(difficulty_warnings(same / "out").empty())
      << slamadapt::test::slurp(same / "out" / "events.jsonl");
}

}  // namespace
