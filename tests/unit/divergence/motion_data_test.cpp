// Motion-aware measures on real Kinect frames (TUM fr1_rpy, 240 frames, ground-truth poses): the
// values on two consecutive frames and on frames 0 vs 10, growth with the frame skip, the coarse
// alignment against the ground-truth flow, and the auto-exposure steps (where raw KL spikes).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numeric>
#include <optional>
#include <vector>

#include "slamadapt/runtime/divergence/divergence.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "test_data.hpp"

namespace slamadapt::runtime {
namespace {

DivergenceOptions motion_and_kl() {
  DivergenceOptions o;
  o.measures = {Measure::kIntensityKl,
                Measure::kPhotometric,
                Measure::kGeometric,
                Measure::kFlow,
                Measure::kAlign};
  return o;
}

const DivergenceEngine& engine() {
  static const DivergenceEngine e(motion_and_kl());
  return e;
}

struct Sequence {
  std::vector<FrameSignature> signatures;
  std::vector<std::optional<Eigen::Isometry3d>> T_world_cam;
};

/// Signatures and ground-truth poses of every frame, computed once for all tests.
const Sequence& fr1_rpy() {
  static Sequence seq;
  if (!seq.signatures.empty()) return seq;
  SourceOptions so;
  so.load_colour = false;
  auto source = open_source("tum:" + test::data_path("tum_fr1_rpy").string(), so);
  Frame frame;
  for (;;) {
    const PullResult r = source->next(frame);
    if (r.status == PullStatus::kEnd) break;
    EXPECT_EQ(r.status, PullStatus::kFrame) << r.reason;
    if (r.status != PullStatus::kFrame) continue;
    seq.signatures.emplace_back();
    EXPECT_EQ(engine().compute_signature(frame, seq.signatures.back()), DivergenceStatus::kOk);
    seq.T_world_cam.push_back(frame.T_world_cam_gt);
  }
  return seq;
}

/// The ground-truth motion as a hint (what a perfect constant-velocity prediction would give).
std::optional<MotionHint> truth(const Sequence& s, size_t cur, size_t ref) {
  if (!s.T_world_cam[cur] || !s.T_world_cam[ref]) return std::nullopt;
  MotionHint h;
  h.T_ref_cur = s.T_world_cam[ref]->inverse() * *s.T_world_cam[cur];
  return h;
}

double mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}
double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}
double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double ma = mean(a), mb = mean(b);
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

void print_pair(const char* what, const Divergence& d) {
  std::printf(
      "%s: intensity_kl %.4f, photometric %.3f grey levels (gain %.3f, offset %.2f), geometric "
      "%.4f (moved %.3f), flow %.2f px (ground truth), align from it %.2f px in %d iterations "
      "(t = %.3f %.3f %.3f m)\n",
      what,
      d.intensity,
      d.photometric,
      d.photometric_gain,
      d.photometric_offset,
      d.geometric,
      d.geometric_moved_fraction,
      d.flow,
      d.align,
      d.align_iterations,
      d.align_T_ref_cur.translation().x(),
      d.align_T_ref_cur.translation().y(),
      d.align_T_ref_cur.translation().z());
}

TEST(MotionMeasuresOnFr1Rpy, ConsecutiveFramesAndFramesTenApart) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const Sequence& s = fr1_rpy();
  ASSERT_EQ(s.signatures.size(), 240u);
  const auto h01 = truth(s, 1, 0), h010 = truth(s, 10, 0);
  ASSERT_TRUE(h01 && h010);
  const Divergence d01 = engine().divergence(s.signatures[1], s.signatures[0], *h01);
  const Divergence d010 = engine().divergence(s.signatures[10], s.signatures[0], *h010);
  print_pair("frames 0 -> 1 ", d01);
  print_pair("frames 0 -> 10", d010);
  // The gate's own estimate, without a prediction to start from.
  const Divergence a01 = engine().divergence(s.signatures[1], s.signatures[0]);
  const Divergence a010 = engine().divergence(s.signatures[10], s.signatures[0]);
  std::printf("align without a hint: frames 0 -> 1 %.2f px (%d iterations), 0 -> 10 %.2f px (%d)\n",
              a01.align,
              a01.align_iterations,
              a010.align,
              a010.align_iterations);
  EXPECT_NEAR(a01.align, d01.flow, 0.25 * d01.flow);
  ASSERT_EQ(d01.computed, motion_and_kl().measures);
  ASSERT_EQ(d010.computed, motion_and_kl().measures);
  for (Measure m : {Measure::kPhotometric, Measure::kGeometric, Measure::kFlow, Measure::kAlign}) {
    EXPECT_GT(*d010.value(m), *d01.value(m)) << to_string(m);
  }
}

TEST(MotionMeasuresOnFr1Rpy, MeanGrowsWithFrameSkip) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const Sequence& s = fr1_rpy();
  ASSERT_EQ(s.signatures.size(), 240u);
  const std::vector<Measure> measures = {
      Measure::kPhotometric, Measure::kGeometric, Measure::kFlow, Measure::kAlign};
  std::vector<std::vector<double>> means(measures.size());
  for (int skip : {1, 2, 4, 8}) {
    std::vector<std::vector<double>> values(measures.size());
    for (size_t i = size_t(skip); i < s.signatures.size(); ++i) {
      const auto hint = truth(s, i, i - size_t(skip));
      if (!hint) continue;
      const Divergence d =
          engine().divergence(s.signatures[i], s.signatures[i - size_t(skip)], *hint);
      ASSERT_TRUE(d.ok());
      for (size_t m = 0; m < measures.size(); ++m) {
        if (const auto v = d.value(measures[m])) values[m].push_back(*v);
      }
    }
    std::printf("skip %d:", skip);
    for (size_t m = 0; m < measures.size(); ++m) {
      means[m].push_back(mean(values[m]));
      std::printf(" %s mean %.3f median %.3f (%zu pairs);",
                  std::string(to_string(measures[m])).c_str(),
                  mean(values[m]),
                  median(values[m]),
                  values[m].size());
    }
    std::printf("\n");
  }
  for (size_t m = 0; m < measures.size(); ++m) {
    for (size_t k = 1; k < means[m].size(); ++k) {
      EXPECT_GT(means[m][k], means[m][k - 1]) << to_string(measures[m]) << ": mean at skip "
                                              << (1 << k) << " not above skip " << (1 << (k - 1));
    }
  }
}

TEST(MotionMeasuresOnFr1Rpy, AlignmentFollowsTheGroundTruthFlow) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const Sequence& s = fr1_rpy();
  ASSERT_EQ(s.signatures.size(), 240u);
  for (int skip : {1, 4}) {
    std::vector<double> gt, est, relative_error;
    int not_computed = 0;
    for (size_t i = size_t(skip); i < s.signatures.size(); ++i) {
      const auto hint = truth(s, i, i - size_t(skip));
      if (!hint) continue;
      // The gate's own estimate: no hint for align (a hint would start it at the answer).
      const Divergence a = engine().divergence(s.signatures[i], s.signatures[i - size_t(skip)]);
      const Divergence g =
          engine().divergence(s.signatures[i], s.signatures[i - size_t(skip)], *hint);
      if (!a.value(Measure::kAlign)) {
        ++not_computed;
        continue;
      }
      gt.push_back(g.flow);
      est.push_back(a.align);
      relative_error.push_back(std::abs(a.align - g.flow) / std::max(g.flow, 1.0));
    }
    const double r = pearson(gt, est);
    std::printf(
        "skip %d: %zu pairs (%d without align): ground-truth flow mean %.2f px, align mean %.2f "
        "px, Pearson r %.3f, median |align - gt| / gt %.3f\n",
        skip,
        gt.size(),
        not_computed,
        mean(gt),
        mean(est),
        r,
        median(relative_error));
    EXPECT_EQ(not_computed, 0);
    // Consecutive frames: the estimate follows the true flow. Four frames apart (~80 px, 5 px at
    // 40x30) most pairs still converge (the median), a few do not (hence no bound on r there).
    if (skip == 1) {
      EXPECT_GT(r, 0.85);
    }
    EXPECT_LT(median(relative_error), 0.25) << "skip " << skip;
  }
}

TEST(MotionMeasuresOnFr1Rpy, PhotometricResidualDoesNotSpikeAtTheAutoExposureSteps) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const Sequence& s = fr1_rpy();
  ASSERT_EQ(s.signatures.size(), 240u);
  std::vector<double> kl, photometric;
  for (size_t i = 1; i < s.signatures.size(); ++i) {
    const Divergence d = engine().divergence(s.signatures[i], s.signatures[i - 1]);
    kl.push_back(d.intensity);
    photometric.push_back(d.photometric);
  }
  const double kl_median = median(kl), ph_median = median(photometric);
  int steps = 0;
  double ratio_sum = 0.0;
  for (size_t i = 0; i < kl.size(); ++i) {
    if (kl[i] <= 20.0 * kl_median) continue;
    ++steps;
    ratio_sum += photometric[i] / ph_median;
    std::printf("step at pair %zu: raw KL %.0fx its median, photometric %.2fx its median\n",
                i + 1,
                kl[i] / kl_median,
                photometric[i] / ph_median);
  }
  ASSERT_GT(steps, 0) << "the sequence should show auto-exposure steps in raw KL";
  EXPECT_LT(ratio_sum / steps, 3.0) << "mean photometric / its median at the steps";
}

}  // namespace
}  // namespace slamadapt::runtime
