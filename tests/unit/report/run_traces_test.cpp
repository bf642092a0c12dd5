// frames.csv read back for the summary and the plot: counts of kept vs processed frames, tracking
// loss spans, thinned battery and budget traces, and bad files named.
#include "slamadapt/runtime/report/run_traces.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "test_data.hpp"

namespace slamadapt::runtime {
namespace {

namespace fs = std::filesystem;

const char* kHeader =
    "sequence,index,t_s,delta_i,delta_d,delta_i_consecutive,delta_d_consecutive,tau_i,tau_d,"
    "battery_soc,decision,reason,gate_reason,profile,decision_latency_ms,gate_work_ms,pose_status,"
    "slam_ms,pose_latency_ms,energy_j,gate_measure,gate_tau,keep_fraction,inlier_fraction,"
    "residual_m\n";

/// One frames.csv row: fate, pose status and keep fraction vary, the rest is plausible filler.
std::string row(int k, const std::string& decision, const std::string& reason,
                const std::string& pose, const std::string& keep_fraction = "") {
  return std::to_string(k) + "," + std::to_string(k) + "," + std::to_string(10.0 + 0.1 * k) +
         ",0.01,0.02,,,0.02,0.02," + std::to_string(1.0 - 0.01 * k) + "," + decision + "," + reason +
         ",intensity_divergence,p0,0.1,0.1," + pose + ",5,6,0.1,,," + keep_fraction + ",,\n";
}

fs::path write_csv(const std::string& body) {
  const fs::path dir = test::scratch_dir("traces");
  std::ofstream(dir / "frames.csv") << kHeader << body;
  return dir / "frames.csv";
}

TEST(RunTraces, ReadsTheSwitchStatisticAndBoundColumnsWhenPresent) {
  // This file's header predates the four columns: they read as NaN.
  const auto old_rows = read_frame_rows(write_csv(row(0, "kept", "first_frame", "ok")).string());
  ASSERT_EQ(old_rows.size(), 1u);
  EXPECT_TRUE(std::isnan(old_rows[0].switch_stat_i));
  EXPECT_TRUE(std::isnan(old_rows[0].bound_d));

  const fs::path dir = test::scratch_dir("traces_switch");
  std::string header = kHeader;
  header.pop_back();
  header.append(",switch_stat_i,switch_stat_d,bound_i,bound_d\n");
  std::string body = row(0, "kept", "first_frame", "ok");
  body.pop_back();
  body.append(",0.25,0.125,0.5,\n");  // an unbounded depth bound is written empty
  std::ofstream(dir / "frames.csv") << header << body;
  const auto rows = read_frame_rows((dir / "frames.csv").string());
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_DOUBLE_EQ(rows[0].switch_stat_i, 0.25);
  EXPECT_DOUBLE_EQ(rows[0].switch_stat_d, 0.125);
  EXPECT_DOUBLE_EQ(rows[0].bound_i, 0.5);
  EXPECT_TRUE(std::isnan(rows[0].bound_d));
}

TEST(RunTraces, CountsKeptProcessedAndLossSpans) {
  std::string body;
  body += row(0, "kept", "first_frame", "ok", "0.5");
  body += row(1, "dropped", "below_threshold", "", "0.5");
  body += row(2, "kept", "intensity_divergence", "lost", "0.5");
  body += row(3, "dropped", "below_threshold", "", "0.5");  // dropped frames do not end a loss
  body += row(4, "kept", "intensity_divergence", "lost", "0.5");
  body += row(5, "dropped", "slam_queue_full", "", "0.5");  // kept by the gate, not processed
  body += row(6, "kept", "intensity_divergence", "ok", "0.4");
  body += row(7, "kept", "intensity_divergence", "lost", "0.4");
  body += row(8, "kept", "intensity_divergence", "failed", "0.4");  // a fault, not a loss
  const RunTraces t = summarise_rows(read_frame_rows(write_csv(body).string()));
  EXPECT_EQ(t.frames, 9u);
  EXPECT_EQ(t.kept_by_gate, 7u);
  EXPECT_EQ(t.processed, 6u);
  EXPECT_EQ(t.lost, 3u);
  ASSERT_EQ(t.loss_spans.size(), 2u);
  EXPECT_NEAR(t.loss_spans[0].t_start_s, 0.2, 1e-9);
  EXPECT_NEAR(t.loss_spans[0].t_end_s, 0.4, 1e-9);
  EXPECT_EQ(t.loss_spans[0].frames, 2u);
  EXPECT_NEAR(t.loss_spans[1].t_start_s, 0.7, 1e-9);
  ASSERT_EQ(t.battery_soc.value.size(), 9u);
  EXPECT_NEAR(t.battery_soc.value.back(), 0.92, 1e-9);
  EXPECT_EQ(t.keep_fraction.value.back(), 0.4);
  EXPECT_EQ(tracking_line(t),
            "tracking: lost 3 of 6 processed frames in 2 spans (first at 0.20 s, longest 2 frames "
            "from 0.20 s)");

  const auto j = nlohmann::json::parse(run_traces_json(t));
  EXPECT_EQ(j["tracking"]["lost_frames"], 3);
  EXPECT_EQ(j["tracking"]["loss_spans"].size(), 2u);
  EXPECT_EQ(j["traces"]["battery_soc"]["value"].size(), 9u);
}

TEST(RunTraces, TracesAreThinnedAndEmptyWithoutABudget) {
  std::string body;
  for (int k = 0; k < 1000; ++k) body += row(k, "kept", "every_frame", "ok");
  const RunTraces t = summarise_rows(read_frame_rows(write_csv(body).string()), 50);
  EXPECT_EQ(t.battery_soc.t_s.size(), 50u);
  EXPECT_EQ(t.battery_soc.t_s.front(), 0.0);
  EXPECT_NEAR(t.battery_soc.t_s.back(), 99.9, 1e-9);  // the last point is kept
  EXPECT_TRUE(t.keep_fraction.t_s.empty());
  EXPECT_EQ(tracking_line(t), "tracking: never lost (1000 processed frames)");
}

TEST(RunTraces, BadFilesAreNamed) {
  const fs::path dir = test::scratch_dir("bad");
  std::ofstream(dir / "short.csv") << kHeader << "0,0,1.0,0.1\n";
  std::ofstream(dir / "nocol.csv") << "t_s,delta_i\n1,2\n";
  const auto error_of = [](const fs::path& p) {
    try {
      (void)read_frame_rows(p.string());
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(error_of(dir / "short.csv").find("short.csv:2: 4 fields"), std::string::npos);
  EXPECT_NE(error_of(dir / "nocol.csv").find("nocol.csv:1: no column 'delta_d'"), std::string::npos);
  EXPECT_NE(error_of(dir / "missing.csv").find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace slamadapt::runtime
