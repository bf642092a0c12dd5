// `slamadapt active-sim --planner both` end to end on the synthetic scene (tiny: 128x96 camera,
// 32^3 TSDF, 2 seeds, 4 steps): both planners' runs and the paired table are written; bad input is
// a one-line error naming the option.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;

const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<std::string> tiny(const fs::path& out) {
  return {"active-sim",
          "--seeds",
          "2",
          "--steps",
          "4",
          "--width",
          "128",
          "--height",
          "96",
          "--volume-resolution",
          "32",
          "--size-ratio",
          "1",
          "--no-map-metrics",
          "--out",
          out.string()};
}

TEST(ActiveSimCli, BothPlannersOverTheSameSeedsWriteThePairedTable) {
  const fs::path dir = slamadapt::test::scratch_dir("active-sim-both");
  std::vector<std::string> args = tiny(dir / "out");
  args.insert(args.end(), {"--planner", "both"});
  ASSERT_EQ(slamadapt::test::wait_exit(slamadapt::test::spawn_program(kProgram, args, dir)), 0)
      << slurp(dir / "stderr.txt");
  for (const char* planner : {"random", "active"}) {
    for (const char* seed : {"seed_1", "seed_2"}) {
      const fs::path csv = dir / "out" / planner / seed / "steps.csv";
      ASSERT_TRUE(fs::exists(csv)) << csv;
      const std::string text = slurp(csv);
      EXPECT_NE(text.find("actual_flow_px"), std::string::npos);
      EXPECT_NE(text.find("pred_flow_px"), std::string::npos);
    }
    EXPECT_TRUE(fs::exists(dir / "out" / planner / "summary.json"));
  }
  const std::string table = slurp(dir / "out" / "compare.md");
  EXPECT_NE(table.find("| active | 2 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| random | 2 |"), std::string::npos) << table;
  EXPECT_NE(table.find("Wilcoxon signed-rank"), std::string::npos) << table;
}

TEST(ActiveSimCli, BadPlannerCostOrPredictionIsAOneLineError) {
  const fs::path dir = slamadapt::test::scratch_dir("active-sim-bad");
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"--planner", "walk"}, {"--cost", "entropy"}, {"--prediction", "guess"}};
  for (const auto& [option, value] : bad) {
    std::vector<std::string> args = tiny(dir / "out");
    args.insert(args.end(), {option, value});
    EXPECT_NE(slamadapt::test::wait_exit(slamadapt::test::spawn_program(kProgram, args, dir)), 0);
    const std::string err = slurp(dir / "stderr.txt");
    EXPECT_NE(err.find(option), std::string::npos) << err;
    EXPECT_NE(err.find(value), std::string::npos) << err;
  }
}

}  // namespace
