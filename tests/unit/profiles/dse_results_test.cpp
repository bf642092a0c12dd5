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
