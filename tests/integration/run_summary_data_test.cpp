// What `slamadapt run` reports on real frames: summary.json's format version, tracking loss and the
// battery / budget traces, the printed tracking line, and the plain-folder source choosing the
// profiles measured on the same kind of data as tum:FOLDER does; --map writes the fused map.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "slamadapt/slam/map_metrics.hpp"
#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;

const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(RunSummary, ReportsTrackingBatteryAndBudgetTracesWithAFormatVersion) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const fs::path dir = slamadapt::test::scratch_dir("summary");
  const fs::path out = dir / "out";
  // A plain folder (no tum: scheme), the budget gate, a small simulated battery.
  const std::vector<std::string> args = {
      "run", "--source", slamadapt::test::data_path("tum_fr1_rpy").string(), "--max-frames", "20",
      "--keep-fraction", "0.5", "--battery", "sim:capacity_j=100", "--quiet", "--set",
      "volume_resolution=64", "--set", "compute_size_ratio=4", "-o", out.string(), "--map",
      (dir / "map.ply").string()};
  ASSERT_EQ(slamadapt::test::wait_exit(slamadapt::test::spawn_program(kProgram, args, dir)), 0)
      << slurp(dir / "stderr.txt");
  const auto j = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(j["format_version"], 1);
  // The plain folder is matched to the profiles measured on fr1_rpy, as tum:FOLDER is.
  EXPECT_NE(j["profiles_file"].get<std::string>().find("kinfu-tum-fr1_rpy.yaml"), std::string::npos)
      << j["profiles_file"];
  const auto& tracking = j["tracking"];
  EXPECT_EQ(tracking["processed_frames"], j["frames"]["processed"]);
  EXPECT_EQ(tracking["lost_frames"], j["frames"]["tracking_lost"]);
  std::size_t in_spans = 0;
  for (const auto& span : tracking["loss_spans"]) in_spans += span["frames"].get<std::size_t>();
  EXPECT_EQ(in_spans, tracking["lost_frames"].get<std::size_t>());
  const auto& soc = j["traces"]["battery_soc"]["value"];
  ASSERT_EQ(soc.size(), 20u);
  EXPECT_LT(soc.back().get<double>(), soc.front().get<double>()) << "the battery never drained";
  ASSERT_EQ(j["traces"]["keep_fraction"]["value"].size(), 20u);
  EXPECT_EQ(j["traces"]["keep_fraction"]["value"][0], 0.5);
  EXPECT_NE(slurp(dir / "stdout.txt").find("  tracking: "), std::string::npos) << slurp(dir / "stdout.txt");
  EXPECT_TRUE(fs::exists(out / "plot.png"));
  // --map: the fused map, readable by PCL's PLY reader, points inside the room around the camera.
  const slamadapt::slam::PointCloud map = slamadapt::slam::read_ply_points((dir / "map.ply").string());
  EXPECT_GT(map.size(), 1000u);
  std::size_t near = 0;
  for (const auto& p : map) near += p.allFinite() && p.norm() < 10.0f;
  EXPECT_EQ(near, map.size());
  EXPECT_NE(slurp(dir / "stdout.txt").find("  map: "), std::string::npos);
}

}  // namespace
