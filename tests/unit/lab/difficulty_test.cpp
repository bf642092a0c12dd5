// Dataset difficulty statistics against a direct pairwise computation (the oracle), on a small
// synthetic sequence.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "slamadapt/runtime/lab/difficulty.hpp"
#include "slamadapt/runtime/sources/sources.hpp"

namespace slamadapt::runtime {
namespace {

constexpr const char* kUri = "synthetic:handheld?frames=24&width=160&height=120&seed=3";

std::vector<Frame> read_all(const std::string& uri) {
  auto source = open_source(uri);
  std::vector<Frame> frames;
  Frame f;
  while (source->next(f).status == PullStatus::kFrame) frames.push_back(f);
  return frames;
}

TEST(Difficulty, StatisticsEqualThoseOfEveryPairKApart) {
  DifficultyOptions options;
  options.skips = {1, 3};
  auto source = open_source(kUri);
  const DifficultyReport report = compute_difficulty(*source, kUri, options);
  const std::vector<Frame> frames = read_all(kUri);
  ASSERT_EQ(report.frames, std::int64_t(frames.size()));
  const DivergenceEngine engine(options.divergence);
  for (const DifficultyRow& row : report.rows) {
    std::vector<double> values;
    for (std::size_t t = std::size_t(row.skip); t < frames.size(); ++t) {
      FrameSignature current, reference;
      ASSERT_EQ(engine.compute_signature(frames[t], current), DivergenceStatus::kOk);
      ASSERT_EQ(engine.compute_signature(frames[t - std::size_t(row.skip)], reference),
                DivergenceStatus::kOk);
      if (const auto v = engine.divergence(current, reference).value(row.measure)) {
        values.push_back(*v);
      }
    }
    const profiles::SeriesStats expected = profiles::summarize(values);
    EXPECT_EQ(row.stats.count, expected.count) << to_string(row.measure) << " skip " << row.skip;
    EXPECT_DOUBLE_EQ(row.stats.max, expected.max);
    EXPECT_DOUBLE_EQ(row.stats.mean, expected.mean);
    EXPECT_DOUBLE_EQ(row.stats.p95, expected.p95);
  }
  EXPECT_EQ(report.rows.size(), 5u * 2u);  // every measure x every skip
}

TEST(Difficulty, LargerSkipsLookHarder) {
  auto source = open_source(kUri);
  DifficultyOptions options;
  options.skips = {1, 4};
  const DifficultyReport report = compute_difficulty(*source, kUri, options);
  for (std::size_t i = 0; i + 1 < report.rows.size(); i += 2) {
    EXPECT_GT(report.rows[i + 1].stats.mean, report.rows[i].stats.mean)
        << to_string(report.rows[i].measure);
  }
}

TEST(Difficulty, OutputsHaveOneRowPerMeasureAndSkip) {
  auto source = open_source(kUri);
  DifficultyOptions options;
  options.skips = {1, 2};
  const DifficultyReport report = compute_difficulty(*source, kUri, options);
  const std::string csv = format_difficulty_csv(report);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 10);
  const auto json = nlohmann::json::parse(format_difficulty_json(report));
  EXPECT_EQ(json["rows"].size(), 10u);
  EXPECT_EQ(json["frames"], 24);
  EXPECT_NE(format_difficulty_table(report).find("depth_kl"), std::string::npos);
}

TEST(Difficulty, BadOptionsAreRejected) {
  DifficultyOptions options;
  options.skips = {};
  EXPECT_THROW(options.validate(), std::invalid_argument);
  options.skips = {1, 0};
  EXPECT_THROW(options.validate(), std::invalid_argument);
  options.skips = {2, 2};
  EXPECT_THROW(options.validate(), std::invalid_argument);
  options.skips = {1};
  options.max_frames = 1;
  EXPECT_THROW(options.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace slamadapt::runtime
