// gate-eval: which runs it makes, what they measure, the files it writes, and the index-range
// source that cuts a stream into segments. Real Runtime runs on a small synthetic stream with a
// fast pipeline setting (160x120 compute size, a 128^3 volume).
#include "slamadapt/runtime/lab/gate_eval.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "slamadapt/runtime/sources/sources.hpp"

namespace slamadapt::runtime {
namespace {

namespace fs = std::filesystem;

constexpr const char* kUri = "synthetic:handheld?frames=40";
constexpr std::uint64_t kFrames = 40;

GateEvalOptions fast_options() {
  GateEvalOptions o;
  o.source = kUri;
  o.keep_fractions = {0.5};
  o.params["compute_size_ratio"] = std::int64_t{4};  // 640x480 -> 160x120
  o.params["volume_resolution"] = std::int64_t{128};
  return o;
}

struct Progress {
  std::size_t run = 0;
  std::size_t runs = 0;
  std::string policy;
};

/// One evaluation and what its progress callback saw.
struct Evaluation {
  std::vector<Progress> progress;
  std::vector<GateEvalRow> rows;
};

Evaluation evaluate(GateEvalOptions o) {
  Evaluation out;
  o.progress = [&out](std::size_t run, std::size_t runs, const GateEvalRow& row) {
    out.progress.push_back({run, runs, row.policy});
  };
  out.rows = run_gate_eval(o);
  return out;
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("gate_eval_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void runs_every_frame_each_throttle_phase_and_each_gate_at_and_near_the_budget(
    const Evaluation& e) {
  const GateEvalOptions o = fast_options();
  // every + K = 2 phases + gates x (budget + nearby budgets)
  const std::size_t expected = 1 + 2 + o.gates.size() * (1 + o.nearby_factors.size());
  ASSERT_EQ(e.rows.size(), expected);
  EXPECT_EQ(e.rows[0].policy, "every");
  for (int p = 0; p < 2; ++p) {
    const GateEvalRow& r = e.rows[std::size_t(1 + p)];
    EXPECT_EQ(r.policy, "throttle");
    EXPECT_EQ(r.keep_every, 2);
    EXPECT_EQ(r.phase, p);
  }
  std::size_t i = 3;
  for (const std::string& gate : o.gates) {
    std::vector<double> factors{1.0};
    factors.insert(factors.end(), o.nearby_factors.begin(), o.nearby_factors.end());
    for (const double factor : factors) {
      const GateEvalRow& r = e.rows[i++];
      EXPECT_EQ(r.policy, gate);
      EXPECT_EQ(r.budget_factor, factor);
      EXPECT_DOUBLE_EQ(r.budget_keep_fraction, 0.5 * factor);
      EXPECT_EQ(r.segment, 0);
    }
  }
  ASSERT_EQ(e.progress.size(), e.rows.size());
  for (std::size_t k = 0; k < e.progress.size(); ++k) {
    EXPECT_EQ(e.progress[k].run, k + 1);
    EXPECT_EQ(e.progress[k].runs, e.rows.size());
    EXPECT_EQ(e.progress[k].policy, e.rows[k].policy);
  }
}

void throttle_phases_keep_their_share_and_every_frame_keeps_all(const Evaluation& e) {
  for (const GateEvalRow& r : e.rows) {
    EXPECT_EQ(r.frames_in, kFrames) << describe(r);
    EXPECT_EQ(r.processed, r.kept) << describe(r) << ": offline, every kept frame is processed";
    if (r.is_every()) {
      EXPECT_EQ(r.kept, kFrames);
    }
    if (r.is_throttle()) {
      // Phase P keeps frames P, P + K, ...: ceil((N - P) / K) of them, so ceil(N/K) or floor(N/K).
      const std::uint64_t k = std::uint64_t(r.keep_every), p = std::uint64_t(r.phase);
      EXPECT_EQ(r.kept, (kFrames - p + k - 1) / k) << describe(r);
      EXPECT_TRUE(r.kept == (kFrames + 1) / 2 || r.kept == kFrames / 2);
    }
    if (r.is_gate()) {
      EXPECT_GT(r.kept, 1u) << describe(r);
      EXPECT_LE(r.kept, kFrames) << describe(r);
    }
  }
}

void every_run_has_a_finite_ate(const Evaluation& e) {
  for (const GateEvalRow& r : e.rows) {
    EXPECT_TRUE(std::isfinite(r.ate_rmse_m)) << describe(r) << ": " << r.ate_note;
    EXPECT_TRUE(r.ate_note.empty()) << describe(r) << ": " << r.ate_note;
    EXPECT_GE(r.ate_pairs, 3u) << describe(r);
    EXPECT_LE(r.ate_pairs, r.processed) << describe(r);
    EXPECT_GT(r.slam_s, 0.0) << describe(r);
    EXPECT_GE(r.wall_s, r.slam_s) << describe(r);
  }
}

void summary_has_the_throttle_spread_and_each_gates_ratio_to_its_median(const Evaluation& e) {
  const std::vector<GateEvalComparison> cs = summarise_gate_eval(e.rows);
  ASSERT_EQ(cs.size(), 1u);
  const GateEvalComparison& c = cs[0];
  EXPECT_EQ(c.keep_every, 2);
  EXPECT_EQ(c.frames_in, kFrames);
  EXPECT_EQ(c.throttle_phases, 2u);
  EXPECT_EQ(c.throttle_missing, 0u);
  EXPECT_DOUBLE_EQ(c.every_ate_m, e.rows[0].ate_rmse_m);
  const double a = e.rows[1].ate_rmse_m, b = e.rows[2].ate_rmse_m;
  EXPECT_DOUBLE_EQ(c.throttle_median_m, 0.5 * (a + b));  // two phases: the mean of both
  EXPECT_DOUBLE_EQ(c.throttle_min_m, std::min(a, b));
  EXPECT_DOUBLE_EQ(c.throttle_max_m, std::max(a, b));
  ASSERT_EQ(c.gates.size(), fast_options().gates.size());
  for (const GateEvalGateResult& g : c.gates) {
    EXPECT_DOUBLE_EQ(g.ratio_to_throttle_median, g.ate_m / c.throttle_median_m) << g.gate;
    EXPECT_EQ(g.nearby_runs, 2u);
    EXPECT_LE(g.nearby_min_m, g.nearby_max_m);
    EXPECT_EQ(g.verdict, g.ate_m <= c.throttle_median_m ? "yes" : "no");
  }
}

void writes_results_table_and_plot_that_parse(const Evaluation& e) {
  const GateEvalPaths paths = GateEvalPaths::in(fresh_dir("files").string());
  write_gate_eval_csv(paths.results_csv, e.rows);
  write_gate_eval_table(paths.table_md, e.rows, kUri);
  write_gate_eval_plot(paths.plot_png, e.rows, kUri);

  std::ifstream csv(paths.results_csv);
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line, kGateEvalCsvHeader);
  const std::size_t columns = split_csv_line(kGateEvalCsvHeader).size();
  std::size_t n = 0;
  while (std::getline(csv, line)) {
    ASSERT_LT(n, e.rows.size());
    const std::vector<std::string> cells = split_csv_line(line);
    ASSERT_EQ(cells.size(), columns) << line;
    const GateEvalRow& r = e.rows[n++];
    EXPECT_EQ(cells[3], r.policy);
    EXPECT_EQ(std::stoull(cells[10]), r.kept);
    const double ate = std::strtod(cells[13].c_str(), nullptr);
    EXPECT_NEAR(ate, r.ate_rmse_m, 1e-8 * r.ate_rmse_m) << line;
  }
  EXPECT_EQ(n, e.rows.size());

  std::ifstream md_in(paths.table_md);
  std::stringstream md;
  md << md_in.rdbuf();
  const std::string table = md.str();
  EXPECT_EQ(table, gate_eval_table_markdown(e.rows, kUri));
  EXPECT_NE(table.find("# Gate evaluation: synthetic:handheld?frames=40"), std::string::npos);
  EXPECT_NE(table.find("## Whole stream: frames 0–39 (40 frames)"), std::string::npos);
  EXPECT_NE(table.find("≤ throttle median?"), std::string::npos);
  std::size_t gate_rows = 0;
  std::istringstream lines(table);
  while (std::getline(lines, line)) {
    if (line.rfind("| 1/2 |", 0) != 0) continue;
    ++gate_rows;
    const bool verdict =
        line.find("| yes |") != std::string::npos || line.find("| no |") != std::string::npos;
    EXPECT_TRUE(verdict) << line;
  }
  EXPECT_EQ(gate_rows, fast_options().gates.size());

  const cv::Mat plot = cv::imread(paths.plot_png);
  EXPECT_FALSE(plot.empty());
  EXPECT_GT(plot.cols, 400);
}

// One evaluation, checked for several behaviours: every run is a real SLAM run, and CTest runs
// each TEST in a process of its own, so one TEST keeps the suite within its time.
TEST(GateEval, OneEvaluationRunsMeasuresAndWritesEveryComparison) {
  const Evaluation e = evaluate(fast_options());
  ASSERT_FALSE(e.rows.empty());
  {
    SCOPED_TRACE("the plan of runs");
    runs_every_frame_each_throttle_phase_and_each_gate_at_and_near_the_budget(e);
  }
  {
    SCOPED_TRACE("kept counts");
    throttle_phases_keep_their_share_and_every_frame_keeps_all(e);
  }
  {
    SCOPED_TRACE("ATE");
    every_run_has_a_finite_ate(e);
  }
  {
    SCOPED_TRACE("summary");
    summary_has_the_throttle_spread_and_each_gates_ratio_to_its_median(e);
  }
  {
    SCOPED_TRACE("files");
    writes_results_table_and_plot_that_parse(e);
  }
}

TEST(GateEval, AFailedWriteNamesTheFile) {
  std::vector<GateEvalRow> rows(1);
  rows[0].policy = "every";
  const std::string missing = (fresh_dir("fail") / "no_such_dir" / "results.csv").string();
  try {
    write_gate_eval_csv(missing, rows);
    FAIL() << "no error";
  } catch (const std::runtime_error& err) {
    EXPECT_NE(std::string(err.what()).find(missing), std::string::npos) << err.what();
  }
  EXPECT_THROW(write_gate_eval_table(missing, rows, "t"), std::runtime_error);
  EXPECT_THROW(write_gate_eval_plot(missing + ".png", rows, "t"), std::runtime_error);
}

void expect_refused(GateEvalOptions o, const std::string& field) {
  try {
    (void)run_gate_eval(o);
    ADD_FAILURE() << "accepted; expected an error naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(GateEval, RefusesBadOptionsNamingTheFieldBeforeAnyRun) {
  GateEvalOptions o = fast_options();
  o.keep_fractions = {0.5, 1.5};
  expect_refused(o, "keep_fractions: 1.5 is outside (0, 1]");
  o.keep_fractions = {0.0};
  expect_refused(o, "keep_fractions: 0 is outside (0, 1]");
  o.keep_fractions = {};
  expect_refused(o, "keep_fractions: empty");
  o.keep_fractions = {1e-9};  // a billion throttle phases: refused, not planned
  expect_refused(o, "keep_fractions: 1e-09 is below 1e-6");
  o.keep_fractions = {1.0 / 50};
  expect_refused(o,
                 "is 1 frame in 50, more than the 40 frames of the stream (the smallest keep "
                 "fraction there is 1/40)");
  o = fast_options();
  o.gates = {"budget:no_such_measure"};
  expect_refused(o, "no_such_measure");
  o.gates = {"fixed:3"};
  expect_refused(o, "keep budget");
  o = fast_options();
  o.nearby_factors = {1.0};
  expect_refused(o, "nearby_factors");
  o = fast_options();
  o.segments = 0;
  expect_refused(o, "segments");
  o.segments = 20;  // 40 frames: 2 per segment
  expect_refused(o, "fewer than 3 frames per segment");
  o = fast_options();
  o.params["compute_size_ratio"] = std::int64_t{3};  // not one of 1, 2, 4, 8
  expect_refused(o, "compute_size_ratio");
  o = fast_options();
  o.source = "";
  expect_refused(o, "source");
}

TEST(GateEval, SegmentsAreStreamsOfTheirOwn) {
  GateEvalOptions o;
  o.source = "synthetic:handheld?frames=24&width=160&height=120";
  o.keep_fractions = {0.5};
  o.gates = {};
  o.nearby_factors = {};
  o.segments = 2;
  o.params["compute_size_ratio"] = std::int64_t{1};
  o.params["volume_resolution"] = std::int64_t{64};
  const std::vector<GateEvalRow> rows = run_gate_eval(o);
  ASSERT_EQ(rows.size(), 3u * (1 + 2));  // (whole + 2 segments) x (every + 2 phases)
  const std::int64_t begins[] = {0, 0, 12}, ends[] = {24, 12, 24};
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const GateEvalRow& r = rows[i];
    const std::size_t s = i / 3;
    EXPECT_EQ(r.segment, int(s));
    EXPECT_EQ(r.begin, begins[s]);
    EXPECT_EQ(r.end, ends[s]);
    EXPECT_EQ(r.frames_in, std::uint64_t(ends[s] - begins[s])) << describe(r, 2);
    if (r.is_throttle()) {
      EXPECT_EQ(r.kept, r.frames_in / 2) << describe(r, 2);
    }
    EXPECT_TRUE(std::isfinite(r.ate_rmse_m)) << describe(r, 2) << ": " << r.ate_note;
  }
  EXPECT_EQ(describe(rows[4], 2), "segment 1/2 throttle K=2 P=0");
  EXPECT_EQ(summarise_gate_eval(rows).size(), 3u);
  const std::string table = gate_eval_table_markdown(rows, o.source);
  EXPECT_NE(table.find("## Segment 2/2: frames 12–23 (12 frames)"), std::string::npos) << table;
}

TEST(IndexRangeSource, DeliversTheRangeWithTheSourcesIndicesAndTimestamps) {
  const std::string uri = "synthetic:handheld?frames=12&width=64&height=48";
  std::vector<double> t_s;
  {
    auto all = open_source(uri);
    Frame f;
    while (all->next(f).status == PullStatus::kFrame) t_s.push_back(f.t_s);
  }
  ASSERT_EQ(t_s.size(), 12u);
  struct Case {
    std::int64_t begin, end, first, last;
  };
  for (const Case c : {Case{4, 8, 4, 7}, Case{9, -1, 9, 11}, Case{0, 30, 0, 11}}) {
    auto range = make_index_range_source(open_source(uri), c.begin, c.end);
    ASSERT_TRUE(range->info().frame_count.has_value());
    EXPECT_EQ(*range->info().frame_count, c.last - c.first + 1);
    Frame f;
    std::int64_t expected = c.first;
    while (range->next(f).status == PullStatus::kFrame) {
      EXPECT_EQ(f.index, expected);
      EXPECT_EQ(f.t_s, t_s[std::size_t(expected)]);
      ++expected;
    }
    EXPECT_EQ(expected, c.last + 1) << "[" << c.begin << ", " << c.end << ")";
    EXPECT_EQ(range->counters().delivered, c.last - c.first + 1);
    EXPECT_EQ(range->next(f).status, PullStatus::kEnd);
  }
  EXPECT_THROW((void)make_index_range_source(open_source(uri), 5, 5), std::invalid_argument);
  EXPECT_THROW((void)make_index_range_source(open_source(uri), -1, 5), std::invalid_argument);
}

TEST(GateEval, RunsWithoutTheBacklogTermsAndWithAnOfflineWatchdog) {
  // Offline runs judge accuracy: the backlog terms would halve every budget, and the live 5 s SLAM
  // watchdog stopped every-frame runs as "stalled" on a loaded machine.
  const RuntimeOptions o = gate_eval_runtime_options();
  EXPECT_EQ(o.gate.backlog_weight, 0.0);
  EXPECT_EQ(o.gate.budget.backlog_weight, 0.0);
  EXPECT_EQ(o.slam_watchdog_timeout_s, kGateEvalWatchdogS);
  const RuntimeOptions live;
  EXPECT_GT(o.slam_watchdog_timeout_s, live.slam_watchdog_timeout_s);
  EXPECT_NO_THROW(o.validate());
}

TEST(GateEval, DescribesRowsAndFractionsForProgressLines) {
  EXPECT_EQ(format_keep_fraction(0.5), "1/2");
  EXPECT_EQ(format_keep_fraction(1.0 / 3), "1/3");
  EXPECT_EQ(format_keep_fraction(0.425), "0.425");
  EXPECT_EQ(format_ate_m(0.0421), "0.0421");
  EXPECT_EQ(format_ate_m(0.17), "0.1700");
  EXPECT_EQ(format_ate_m(0.000871), "0.000871");
  EXPECT_EQ(format_ate_m(std::nan("")), "–");
  GateEvalRow r;
  r.policy = "throttle";
  r.keep_every = 3;
  r.phase = 1;
  EXPECT_EQ(describe(r), "throttle K=3 P=1");
  r.policy = "budget:photometric";
  r.keep_fraction = 0.5;
  r.budget_factor = 0.85;
  EXPECT_EQ(describe(r), "budget:photometric F=1/2x0.85");
  r.segment = 2;
  r.budget_factor = 1.0;
  EXPECT_EQ(describe(r, 3), "segment 2/3 budget:photometric F=1/2");
  EXPECT_NO_THROW(check_budget_gate_spec("budget:photometric+intensity_kl"));
  EXPECT_THROW(check_budget_gate_spec("every"), std::invalid_argument);
}

}  // namespace
}  // namespace slamadapt::runtime
