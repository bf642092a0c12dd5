// Targets that are not met are said, not swallowed: a --target-ate that no profile meets gives a
// no_eligible_profile event at the start, a "targets: MISSED" line and summary.json targets.met =
// false; one that the profiles and the run meet says "targets: met".
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";

nlohmann::json run_with_target(const std::string& target, const fs::path& dir, std::string& out) {
  const int code = slamadapt::test::wait_exit(slamadapt::test::spawn_program(
      kProgram,
      {"run", "--source", "synthetic:handheld?frames=30", "--target-ate", target, "--quiet",
       "--no-plot", "-o", (dir / "out").string()},
      dir));
  EXPECT_EQ(code, 0) << slamadapt::test::slurp(dir / "stderr.txt");
  out = slamadapt::test::slurp(dir / "stdout.txt");
  return nlohmann::json::parse(slamadapt::test::slurp(dir / "out" / "summary.json"));
}

TEST(RunTargets, ATargetNothingMeetsIsReportedEverywhere) {
  const fs::path dir = slamadapt::test::scratch_dir("missed");
  std::string out;
  const auto summary = run_with_target("0.00001", dir, out);
  EXPECT_FALSE(summary.at("targets").at("met").get<bool>()) << summary.at("targets");
  EXPECT_FALSE(summary.at("targets").at("profiles_meet").get<bool>());
  EXPECT_NE(out.find("targets: MISSED: no profile meets the targets (ATE <= 1e-05 m)"),
            std::string::npos) << out;
  const std::string events = slamadapt::test::slurp(dir / "out" / "events.jsonl");
  EXPECT_NE(events.find("\"kind\":\"no_eligible_profile\""), std::string::npos) << events;
}

TEST(RunTargets, AMetTargetSaysSo) {
  const fs::path dir = slamadapt::test::scratch_dir("met");
  std::string out;
  const auto summary = run_with_target("10", dir, out);
  EXPECT_TRUE(summary.at("targets").at("met").get<bool>()) << summary.at("targets");
  EXPECT_NE(out.find("targets: met"), std::string::npos) << out;
}

}  // namespace
