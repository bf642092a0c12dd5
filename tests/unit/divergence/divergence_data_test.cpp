// Divergence engine on real Kinect frames (TUM fr1_rpy, 240 frames): the fast engine against the
// brute-force oracle on every consecutive pair, divergence growing with the frame skip, and the
// exposure-robust measures on the sequence's auto-exposure steps.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numeric>
#include <vector>

#include "slamadapt/runtime/divergence/divergence.hpp"
#include "slamadapt/runtime/divergence/divergence_exact.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "test_data.hpp"

namespace slamadapt::runtime {
namespace {

DivergenceOptions all_measures() {
  DivergenceOptions o;
  o.measures = {Measure::kIntensityKl,
                Measure::kDepthKl,
                Measure::kIntensityEmd,
                Measure::kIntensityWindowedKl,
                Measure::kIntensityExposureKl};
  return o;
}

std::unique_ptr<FrameSource> open_fr1_rpy() {
  SourceOptions so;
  so.load_colour = false;
  return open_source("tum:" + test::data_path("tum_fr1_rpy").string(), so);
}

const DivergenceEngine& shared_engine() {
  static const DivergenceEngine engine(all_measures());
  return engine;
}

/// Fast signatures of every frame of the sequence (a signature is a few kB; frames are not kept),
/// computed once for the tests that share them.
const std::vector<FrameSignature>& all_signatures(const DivergenceEngine& engine) {
  static std::vector<FrameSignature> sigs;
  if (!sigs.empty()) return sigs;
  auto source = open_fr1_rpy();
  Frame frame;
  for (;;) {
    const PullResult r = source->next(frame);
    if (r.status == PullStatus::kEnd) break;
    EXPECT_EQ(r.status, PullStatus::kFrame) << r.reason;
    if (r.status != PullStatus::kFrame) continue;
    sigs.emplace_back();
    EXPECT_EQ(engine.compute_signature(frame, sigs.back()), DivergenceStatus::kOk);
  }
  return sigs;
}

double mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}
double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

TEST(DivergenceOnFr1Rpy, FastMatchesExactOnEveryConsecutivePair) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const DivergenceOptions o = all_measures();
  const DivergenceEngine engine(o);
  auto source = open_fr1_rpy();
  Frame previous, current;
  FrameSignature sig_previous, sig_current;
  ASSERT_EQ(source->next(previous).status, PullStatus::kFrame);
  ASSERT_EQ(engine.compute_signature(previous, sig_previous), DivergenceStatus::kOk);
  int pairs = 0, depth_pairs = 0;
  double worst_relative = 0.0;
  while (source->next(current).status == PullStatus::kFrame) {
    ASSERT_EQ(engine.compute_signature(current, sig_current), DivergenceStatus::kOk);
    const Divergence fast = engine.divergence(sig_current, sig_previous);
    const Divergence exact = exact::divergence(current, previous, o);
    ASSERT_TRUE(fast.ok() && exact.ok())
        << describe(fast.status) << " / " << describe(exact.status);
    ASSERT_EQ(fast.depth_valid, exact.depth_valid) << "pair ending at t = " << current.t_s;
    for (int m = 0; m < kMeasureCount; ++m) {
      const auto f = fast.value(Measure(m));
      const auto e = exact.value(Measure(m));
      ASSERT_EQ(f.has_value(), e.has_value());
      if (!f) continue;
      const double tolerance = std::max(1e-4, 0.01 * std::abs(*e));
      EXPECT_NEAR(*f, *e, tolerance) << to_string(Measure(m)) << " at t = " << current.t_s;
      if (std::abs(*e) > 1e-4) worst_relative = std::max(worst_relative, std::abs(*f - *e) / *e);
    }
    ++pairs;
    depth_pairs += fast.depth_valid ? 1 : 0;
    std::swap(previous, current);
    std::swap(sig_previous, sig_current);
  }
  EXPECT_EQ(pairs, 239);
  EXPECT_EQ(depth_pairs, pairs);  // every fr1_rpy frame has plenty of depth
  std::printf("fr1_rpy: %d consecutive pairs, worst fast/exact relative difference %.3g\n",
              pairs,
              worst_relative);
}

TEST(DivergenceOnFr1Rpy, MeanDivergenceGrowsWithFrameSkip) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const DivergenceEngine& engine = shared_engine();
  const std::vector<FrameSignature>& sigs = all_signatures(engine);
  ASSERT_EQ(sigs.size(), 240u);
  std::array<std::vector<double>, kMeasureCount> means;
  for (int skip : {1, 2, 4, 8}) {
    std::array<std::vector<double>, kMeasureCount> values;
    for (size_t i = size_t(skip); i < sigs.size(); ++i) {
      const Divergence d = engine.divergence(sigs[i], sigs[i - size_t(skip)]);
      ASSERT_TRUE(d.ok());
      for (int m = 0; m < kMeasureCount; ++m) {
        if (const auto v = d.value(Measure(m))) values[size_t(m)].push_back(*v);
      }
    }
    std::printf("skip %d:", skip);
    for (int m = 0; m < kMeasureCount; ++m) {
      if (!all_measures().measures.has(Measure(m))) continue;
      means[size_t(m)].push_back(mean(values[size_t(m)]));
      std::printf(" %s mean %.4f median %.4f;",
                  std::string(to_string(Measure(m))).c_str(),
                  mean(values[size_t(m)]),
                  median(values[size_t(m)]));
    }
    std::printf("\n");
  }
  for (int m = 0; m < kMeasureCount; ++m) {
    if (!all_measures().measures.has(Measure(m))) continue;  // motion: motion_data_test.cpp
    const auto& v = means[size_t(m)];
    for (size_t k = 1; k < v.size(); ++k) {
      EXPECT_GT(v[k], v[k - 1]) << to_string(Measure(m)) << ": mean at skip " << (1 << k)
                                << " not above skip " << (1 << (k - 1));
    }
  }
}

TEST(DivergenceOnFr1Rpy, ExposureNormalisationRemovesTheAutoExposureSpikes) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const DivergenceEngine& engine = shared_engine();
  const std::vector<FrameSignature>& sigs = all_signatures(engine);
  ASSERT_EQ(sigs.size(), 240u);
  std::vector<double> raw, exposure, windowed, emd;
  for (size_t i = 1; i < sigs.size(); ++i) {
    const Divergence d = engine.divergence(sigs[i], sigs[i - 1]);
    raw.push_back(d.intensity);
    exposure.push_back(d.intensity_exposure);
    windowed.push_back(d.intensity_windowed);
    emd.push_back(d.intensity_emd);
  }
  auto report = [](const char* name, const std::vector<double>& v) {
    const double med = median(v);
    const double mx = *std::max_element(v.begin(), v.end());
    std::printf(
        "%-9s median %.4f mean %.4f max %.4f max/median %.1f\n", name, med, mean(v), mx, mx / med);
    return mx / med;
  };
  const double raw_ratio = report("raw KL", raw);
  const double exposure_ratio = report("exposure", exposure);
  report("windowed", windowed);
  report("EMD", emd);
  // Pairs where raw KL spikes (the auto-exposure steps): how large is the normalised measure there?
  const double raw_median = median(raw), exposure_median = median(exposure);
  int spikes = 0;
  double spike_ratio_sum = 0.0;
  for (size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] > 20.0 * raw_median) {
      ++spikes;
      spike_ratio_sum += exposure[i] / exposure_median;
      std::printf("spike at pair %zu: raw %.4f (%.0fx median), exposure %.4f (%.1fx median)\n",
                  i + 1,
                  raw[i],
                  raw[i] / raw_median,
                  exposure[i],
                  exposure[i] / exposure_median);
      EXPECT_LT(exposure[i], 5.0 * exposure_median)
          << "exposure-normalised KL still spikes at pair " << i + 1;
    }
  }
  EXPECT_GT(spikes, 0) << "the sequence should show auto-exposure steps in raw KL";
  EXPECT_LT(spike_ratio_sum / spikes, 3.0)
      << "mean exposure-normalised KL / its median at the steps";
  // The normalised measure has outliers of its own (scene-driven mean shifts, docs/divergence.md),
  // but its largest value is no longer ~100x its median as raw KL's is.
  EXPECT_LT(exposure_ratio, 0.5 * raw_ratio);
}

}  // namespace
}  // namespace slamadapt::runtime
