// A profile file knows the camera it was made for: a run whose source has another camera warns by
// name on the console and in events.jsonl (profiles_warning), and --profiles-strict refuses it;
// picking a shipped file itself, the run takes one made for the source's camera.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";
const std::string kFr1File = std::string(SLAMADAPT_SOURCE_DIR) + "/profiles/shipped/kinfu-tum-fr1_rpy.yaml";

int run(const std::vector<std::string>& extra, const fs::path& dir) {
  std::vector<std::string> args = {"run", "--source", "synthetic:handheld?frames=8", "--quiet",
                                   "--no-plot", "-o", (dir / "out").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  return slamadapt::test::wait_exit(slamadapt::test::spawn_program(kProgram, args, dir));
}

TEST(RunCamera, AFileForAnotherCameraIsWarnedAboutByName) {
  const fs::path dir = slamadapt::test::scratch_dir("warn");
  ASSERT_EQ(run({"--profiles", kFr1File}, dir), 0) << slamadapt::test::slurp(dir / "stderr.txt");
  const std::string err = slamadapt::test::slurp(dir / "stderr.txt");
  EXPECT_NE(err.find("kinfu-tum-fr1_rpy.yaml: its profiles were measured with camera 640x480"),
            std::string::npos) << err;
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

}  // namespace
