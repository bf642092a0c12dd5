// The DSE results file (append-only CSV, resume, merge) and the front written as a profile file.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "slamadapt/profiles/dse.hpp"
#include "slamadapt/profiles/dse_front.hpp"
#include "slamadapt/slam/kinfu.hpp"
#include "test_data.hpp"

namespace slamadapt::profiles {
namespace {

const std::vector<std::string> kMeasures{"intensity_kl", "depth_kl"};

SampleRecord make_record(std::int64_t id, double ate, double time_ms, bool ok = true) {
  SampleRecord r;
  r.point.id = id;
  r.point.origin = id == 0 ? "default" : "random";
  r.point.keep_every = 1 + int(id % 3);
  r.point.params = default_params(slam::kinfu_param_descriptions());
  r.point.params["mu"] = 0.01 * double(id + 1);
  r.ok = ok;
  if (ok) {
    r.ate_m = ate;
    r.time_per_frame_ms = time_ms;
    r.time_per_input_frame_ms = time_ms / r.point.keep_every;
    r.memory_mb = 100.0 + double(id);
    r.cpu_s = 1.5;
    r.energy_j_per_frame = 0.01;
    r.divergence["intensity_kl"] = summarize(std::vector<double>{0.1 * double(id), 0.2, 0.3});
    r.divergence["depth_kl"] = summarize(std::vector<double>{0.05, 0.5});
  } else {
    r.error = "pipeline threw: \"bad\", really, bad";
  }
  r.frames_in = 30;
  r.frames_processed = 30 / r.point.keep_every;
  r.wall_s = 2.0;
  return r;
}

TEST(DseResults, RowsRoundTripIncludingFailedSamples) {
  const auto dir = test::scratch_dir("results");
  const auto descriptions = slam::kinfu_param_descriptions();
  {
    ResultsFile file(dir / "samples.csv", descriptions, kMeasures);
    file.append(make_record(0, 0.02, 30.0));
    file.append(make_record(1, 0.0, 0.0, /*ok=*/false));
  }
  const std::vector<SampleRecord> back = read_results(dir / "samples.csv", descriptions);
  ASSERT_EQ(back.size(), 2u);
  const SampleRecord expected = make_record(0, 0.02, 30.0);
  EXPECT_EQ(back[0].point.params, expected.point.params);
  EXPECT_EQ(back[0].ate_m, 0.02);
  EXPECT_EQ(back[0].divergence.at("intensity_kl").p95, expected.divergence.at("intensity_kl").p95);
  EXPECT_FALSE(back[1].ok);
  EXPECT_EQ(back[1].error, "pipeline threw: \"bad\", really, bad");
  EXPECT_TRUE(std::isnan(back[1].ate_m));
}

TEST(DseResults, ReopeningResumesAndCutsAnIncompleteLastLine) {
  const auto dir = test::scratch_dir("resume");
  const auto descriptions = slam::kinfu_param_descriptions();
  const auto path = dir / "samples.csv";
  {
    ResultsFile file(path, descriptions, kMeasures);
    file.append(make_record(0, 0.02, 30.0));
    file.append(make_record(3, 0.03, 20.0));
  }
  {
    std::ofstream append(path, std::ios::app);
    append << "4,random,2,1,,0.0";  // a run killed in the middle of a row
  }
  ResultsFile reopened(path, descriptions, kMeasures);
  EXPECT_EQ(reopened.records().size(), 2u);
  EXPECT_TRUE(reopened.has(3));
  EXPECT_FALSE(reopened.has(4));
  reopened.append(make_record(4, 0.04, 10.0));
  EXPECT_EQ(read_results(path, descriptions).size(), 3u);
}

TEST(DseResults, ReopeningWithAnotherHeaderIsAnError) {
  const auto dir = test::scratch_dir("header");
  const auto descriptions = slam::kinfu_param_descriptions();
  { ResultsFile file(dir / "samples.csv", descriptions, kMeasures); }
  EXPECT_THROW(ResultsFile(dir / "samples.csv", descriptions, {"intensity_kl"}), DseError);
}

TEST(DseResults, MergeSortsByIdKeepsIdenticalDuplicatesAndRejectsConflicts) {
  const auto dir = test::scratch_dir("merge");
  const auto descriptions = slam::kinfu_param_descriptions();
  {
    ResultsFile a(dir / "a.csv", descriptions, kMeasures);
    a.append(make_record(2, 0.02, 30.0));
    a.append(make_record(0, 0.01, 40.0));
    ResultsFile b(dir / "b.csv", descriptions, kMeasures);
    b.append(make_record(1, 0.03, 20.0));
    b.append(make_record(2, 0.02, 30.0));  // same sample in both (a re-run shard)
  }
  EXPECT_EQ(merge_results({dir / "a.csv", dir / "b.csv"}, dir / "all.csv"), 3u);
  const auto merged = read_results(dir / "all.csv", descriptions);
  ASSERT_EQ(merged.size(), 3u);
  for (std::int64_t i = 0; i < 3; ++i) EXPECT_EQ(merged[i].point.id, i);
  {
    ResultsFile c(dir / "c.csv", descriptions, kMeasures);
    c.append(make_record(2, 0.5, 30.0));
  }
  EXPECT_THROW((void)merge_results({dir / "a.csv", dir / "c.csv"}, dir / "bad.csv"), DseError);
  { ResultsFile d(dir / "d.csv", descriptions, {"intensity_kl"}); }
  EXPECT_THROW((void)merge_results({dir / "a.csv", dir / "d.csv"}, dir / "bad.csv"), DseError);
}

TEST(DseFront, FrontBecomesAValidProfileFileWithBoundsAndProvenance) {
  const auto descriptions = slam::kinfu_param_descriptions();
  std::vector<SampleRecord> records{make_record(0, 0.02, 30.0), make_record(1, 0.01, 50.0),
                                    make_record(2, 0.03, 40.0) /* dominated by 0 */,
                                    make_record(3, 0.0, 0.0, false), make_record(4, 0.05, 10.0)};
  FrontOptions options;
  options.pipeline = "kinfu";
  options.statistic = "p95";
  options.provenance = {"tum:fr1_rpy", "dse random", "2026-12-12", "slamadapt dse ...", "modelled"};
  const ProfileFile file = front_profile_file(records, options);
  ASSERT_EQ(file.profiles.size(), 3u);
  EXPECT_EQ(file.profiles[0].name, "dse4-k2");  // fastest first
  EXPECT_EQ(file.profiles[2].name, "dse1-k2");
  EXPECT_DOUBLE_EQ(file.profiles[0].ms_bound.intensity,
                   records[4].divergence.at("intensity_kl").p95);
  EXPECT_EQ(file.divergence.statistic, "p95");
  const PipelineInfo info{"kinfu", descriptions};
  const LoadResult loaded = parse_profile_text(write_profile_text(file), "front.yaml", &info);
  EXPECT_TRUE(loaded.ok()) << loaded.report();
  EXPECT_EQ(loaded.warning_count(), 0u) << loaded.report();
  std::vector<SampleRecord> failed{make_record(0, 0, 0, false)};
  EXPECT_THROW((void)front_profile_file(failed, options), DseError);
}

TEST(DseFront, HypervolumeGrowsWithMoreSamplesInACommonFrame) {
  std::vector<SampleRecord> records;
  for (int i = 0; i < 20; ++i) {
    records.push_back(make_record(i, 0.01 + 0.003 * ((i * 7 + 3) % 11), 10.0 + (i * 5 + 4) % 13));
  }
  const std::vector<Objective> objectives{Objective::kAte, Objective::kTime};
  const HypervolumeFrame frame = hypervolume_frame({records}, objectives);
  double last = 0.0;
  for (int n = 1; n <= 20; ++n) {
    const double hv = normalised_hypervolume(records, objectives, frame, n);
    EXPECT_GE(hv, last - 1e-12);
    last = hv;
  }
  EXPECT_GT(last, normalised_hypervolume(records, objectives, frame, 1));
  EXPECT_LE(last, 1.1 * 1.1);
}

}  // namespace
}  // namespace slamadapt::profiles

namespace slamadapt::profiles {
namespace {

// Two windows: one tracked with statistic `a`, one not (a lost frame) with statistic `b`.
SampleRecord with_windows(std::int64_t id, double a, double b, double ate, double time_ms) {
  SampleRecord r = make_record(id, ate, time_ms);
  r.keep_fraction = 1.0 / r.point.keep_every;
  const std::string key = "intensity_kl/" + policies::StatisticSpec{}.name();
  const std::string depth = "depth_kl/" + policies::StatisticSpec{}.name();
  WindowRecord tracked;
  tracked.t_begin_s = 10.0;
  tracked.frames_in = 30;
  tracked.kept = 15;
  tracked.rpe_m = 0.01;
  tracked.rpe_deg = 0.5;
  tracked.statistic[key] = a;
  tracked.statistic[depth] = a / 2;
  WindowRecord lost = tracked;
  lost.t_begin_s = 11.0;
  lost.lost = 1;
  lost.rpe_m = 0.2;
  lost.statistic[key] = b;
  lost.statistic[depth] = std::numeric_limits<double>::quiet_NaN();
  r.windows = {tracked, lost};
  return r;
}

TEST(DseResults, WindowsAndKeepFractionRoundTrip) {
  const auto dir = test::scratch_dir("windows");
  const auto descriptions = slam::kinfu_param_descriptions();
  const SampleRecord written = with_windows(3, 0.4, 0.9, 0.02, 30.0);
  {
    ResultsFile file(dir / "samples.csv", descriptions, kMeasures);
    file.append(written);
  }
  const std::vector<SampleRecord> back = read_results(dir / "samples.csv", descriptions);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].keep_fraction, written.keep_fraction);
  ASSERT_EQ(back[0].windows.size(), 2u);
  for (std::size_t w = 0; w < 2; ++w) {
    const WindowRecord& a = written.windows[w];
    const WindowRecord& b = back[0].windows[w];
    EXPECT_EQ(b.t_begin_s, a.t_begin_s);
    EXPECT_EQ(b.frames_in, a.frames_in);
    EXPECT_EQ(b.kept, a.kept);
    EXPECT_EQ(b.lost, a.lost);
    EXPECT_EQ(b.rpe_m, a.rpe_m);
    // Every measure x candidate is a column; the ones not set read back as NaN.
    EXPECT_EQ(b.statistic.size(),
              window_strides().size() * kMeasures.size() * window_statistic_candidates().size());
    for (const auto& [key, value] : a.statistic) {
      if (std::isnan(value)) {
        EXPECT_TRUE(std::isnan(b.statistic.at(key))) << key;
      } else {
        EXPECT_EQ(b.statistic.at(key), value) << key;
      }
    }
  }
}

TEST(DseFront, WindowBoundIsAQuantileOverTrackedWindowsOnly) {
  const SampleRecord r = with_windows(1, 0.4, 0.9, 0.02, 30.0);
  const WindowTarget target;
  EXPECT_TRUE(window_tracked(r.windows[0], target));
  EXPECT_FALSE(window_tracked(r.windows[1], target));  // lost, and its RPE is over the target
  // The untracked window's larger statistic does not count.
  EXPECT_EQ(window_bound(r, "intensity_kl", policies::DivergenceStride::kKept, policies::StatisticSpec{}, 1.0, target), 0.4);
  // Not recorded in that statistic: NaN.
  EXPECT_TRUE(std::isnan(window_bound(r, "intensity_kl", policies::DivergenceStride::kKept,
                                      {policies::DivergenceStatistic::kRaw, 1, 1.0},
                                      1.0, target)));
  // Nearest rank over 4 tracked windows 0.1..0.4: q 0.5 -> 2nd, q 0.9 -> 4th.
  SampleRecord many = r;
  many.windows.clear();
  for (const double v : {0.3, 0.1, 0.4, 0.2}) {
    WindowRecord w = r.windows[0];
    w.statistic["intensity_kl/" + policies::StatisticSpec{}.name()] = v;
    many.windows.push_back(w);
  }
  EXPECT_EQ(window_bound(many, "intensity_kl", policies::DivergenceStride::kKept, policies::StatisticSpec{}, 0.5, target), 0.2);
  EXPECT_EQ(window_bound(many, "intensity_kl", policies::DivergenceStride::kKept, policies::StatisticSpec{}, 0.9, target), 0.4);
}

TEST(DseFront, WindowFrontRecordsMeasureStrideStatisticAndKeepFractions) {
  const auto descriptions = slam::kinfu_param_descriptions();
  std::vector<SampleRecord> records{with_windows(0, 0.4, 0.9, 0.02, 30.0),
                                    with_windows(1, 0.6, 0.9, 0.01, 50.0)};
  FrontOptions options;
  options.pipeline = "kinfu";
  options.statistic = "window";
  options.provenance = {"tum:fr1_rpy", "dse", "2026-12-17", "slamadapt dse ...", "modelled"};
  const ProfileFile file = front_profile_file(records, options);
  ASSERT_EQ(file.profiles.size(), 2u);
  EXPECT_EQ(file.profiles[0].ms_bound.intensity, 0.4);
  EXPECT_EQ(file.profiles[0].ms_bound.depth, 0.2);
  EXPECT_EQ(file.profiles[0].keep_fraction, records[0].keep_fraction);
  EXPECT_EQ(file.divergence.stride, "kept");
  EXPECT_EQ(file.divergence.statistic, "window_quantile");
  EXPECT_EQ(file.divergence.bound_quantile, 0.9);
  const PipelineInfo info{"kinfu", descriptions};
  const LoadResult loaded = parse_profile_text(write_profile_text(file), "front.yaml", &info);
  ASSERT_TRUE(loaded.ok()) << loaded.report();
  // A run with the switcher's defaults uses exactly these bounds.
  const RunDivergence run{"intensity_kl", "depth_kl", policies::DivergenceStride::kKept, {}};
  EXPECT_EQ(divergence_mismatch(loaded.file->divergence, run, "front.yaml"), "");
  options.window_statistic = {policies::DivergenceStatistic::kWindowQuantile, 7, 0.75};
  EXPECT_THROW((void)front_profile_file(records, options), DseError);  // not a recorded candidate
}

TEST(DseFront, WindowCorrelationRanksAStatisticThatOrdersTheErrors) {
  SampleRecord r = make_record(0, 0.02, 30.0);
  const std::string key = "intensity_kl/raw";
  for (int i = 0; i < 10; ++i) {
    WindowRecord w;
    w.t_begin_s = i;
    w.kept = 10;
    w.rpe_m = 0.01 * i;
    w.rpe_deg = 1.0 * (10 - i);
    w.statistic[key] = 0.1 * i * i;  // monotone in rpe_m, reversed in rpe_deg
    r.windows.push_back(w);
  }
  const auto rows = window_rank_correlations(std::vector<SampleRecord>{r}, {"intensity_kl"}, {});
  ASSERT_EQ(rows.size(), window_strides().size() * window_statistic_candidates().size());
  EXPECT_EQ(rows[0].statistic, "raw");
  EXPECT_EQ(rows[0].windows, 10u);
  EXPECT_NEAR(rows[0].rho_rpe_m, 1.0, 1e-12);
  EXPECT_NEAR(rows[0].rho_rpe_deg, -1.0, 1e-12);
  EXPECT_EQ(rows[1].windows, 0u);  // not recorded
}

}  // namespace
}  // namespace slamadapt::profiles
