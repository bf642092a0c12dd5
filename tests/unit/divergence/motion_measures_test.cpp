// Motion-aware divergence measures (photometric, geometric, flow, align) on hand-made frames: a
// textured plane seen from known camera poses, where each measure has an analytic value. The fast
// engine is also checked against the brute-force oracle (divergence_exact.hpp).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include "slamadapt/runtime/divergence/divergence.hpp"
#include "slamadapt/runtime/divergence/divergence_exact.hpp"

namespace slamadapt::runtime {
namespace {

constexpr int kW = 640;
constexpr int kH = 480;
constexpr double kPlaneZ = 2.0;  // m, in the reference camera's frame

/// Grey level of the plane's texture at plane point (X, Y): smooth, so that block means and the
/// 40x30 alignment level still see it (the shortest wavelength, 0.29 m, is ~5 alignment pixels).
double texture(double X, double Y) {
  const double two_pi = 2.0 * std::numbers::pi;
  return 120.0 + 40.0 * std::sin(two_pi * X / 0.37) + 30.0 * std::cos(two_pi * Y / 0.29 + 0.5) +
         20.0 * std::sin(two_pi * (X + 0.6 * Y) / 0.53);
}

/// The plane Z = kPlaneZ (reference frame) seen by a camera at pose T_ref_cur; grey = gain *
/// texture + offset, rounded like a camera's 8-bit output.
Frame plane_view(const Eigen::Isometry3d& T_ref_cur, double gain = 1.0, double offset = 0.0) {
  Frame f;
  f.intensity = IntensityImage(kW, kH);
  f.depth_m = DepthImage(kW, kH);
  const Intrinsics& k = f.intrinsics;
  const Eigen::Matrix3d R = T_ref_cur.linear();
  const Eigen::Vector3d o = T_ref_cur.translation();
  for (int v = 0; v < kH; ++v) {
    for (int u = 0; u < kW; ++u) {
      const Eigen::Vector3d ray_cur((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const Eigen::Vector3d d = R * ray_cur;
      const double s = (kPlaneZ - o.z()) / d.z();  // ray_cur has z = 1: s is the depth
      const Eigen::Vector3d P = o + s * d;
      f.intensity(u, v) =
          std::uint8_t(std::clamp(std::lround(gain * texture(P.x(), P.y()) + offset), 0L, 255L));
      f.depth_m(u, v) = float(s);
    }
  }
  return f;
}

Eigen::Isometry3d translation(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

Eigen::Isometry3d rotation(const Eigen::Vector3d& axis, double angle_rad) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
  return T;
}

DivergenceOptions motion_options() {
  DivergenceOptions o;
  o.measures = {Measure::kPhotometric, Measure::kGeometric, Measure::kFlow, Measure::kAlign};
  return o;
}

Divergence run(const Frame& current,
               const Frame& reference,
               const MotionHint& hint = {},
               const DivergenceOptions& o = motion_options()) {
  const DivergenceEngine engine(o);
  FrameSignature c, r;
  EXPECT_EQ(engine.compute_signature(current, c), DivergenceStatus::kOk);
  EXPECT_EQ(engine.compute_signature(reference, r), DivergenceStatus::kOk);
  return engine.divergence(c, r, hint);
}

MotionHint hint_of(const Eigen::Isometry3d& T_ref_cur) {
  MotionHint h;
  h.T_ref_cur = T_ref_cur;
  return h;
}

/// Mean over the 80x60 level's pixel centres (in full-resolution pixels) of their distance from
/// the principal point: a roll by theta moves each by 2 sin(theta/2) times that.
double mean_radius_of_level_centres(const Intrinsics& k, int factor) {
  double sum = 0.0;
  const int w = kW / factor, h = kH / factor;
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      sum += std::hypot((i + 0.5) * factor - 0.5 - k.cx, (j + 0.5) * factor - 0.5 - k.cy);
    }
  }
  return sum / (w * h);
}

// ------------------------------------------------------------------------------------------------
TEST(MotionMeasures, AreZeroOnIdenticalFrames) {
  const Frame f = plane_view(rotation({0.2, 1.0, 0.1}, 0.3) * translation(0.1, 0.0, 0.2));
  const Divergence d = run(f, f, hint_of(Eigen::Isometry3d::Identity()));
  ASSERT_TRUE(d.ok());
  for (Measure m : {Measure::kPhotometric, Measure::kGeometric, Measure::kFlow}) {
    ASSERT_TRUE(d.value(m).has_value()) << to_string(m);
    EXPECT_EQ(*d.value(m), 0.0) << to_string(m);
  }
  EXPECT_EQ(d.geometric_moved_fraction, 0.0);
  EXPECT_EQ(d.photometric_gain, 1.0);
  // The alignment re-projects its points in float: 0 up to that rounding.
  ASSERT_TRUE(d.value(Measure::kAlign).has_value());
  EXPECT_LT(d.align, 1e-6);
  EXPECT_LT((d.align_T_ref_cur.matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-7);
}

TEST(MotionMeasures, LowResLevelIsTheBlockMeansOfTheFrame) {
  const Frame f = plane_view(translation(0.05, 0.0, 0.0));
  const DivergenceEngine engine(motion_options());
  FrameSignature s;
  ASSERT_EQ(engine.compute_signature(f, s), DivergenceStatus::kOk);
  const LowResLevel& fast = s.low_res();
  const LowResLevel exact = exact::low_res(f, 8);
  ASSERT_EQ(fast.width, 80);
  ASSERT_EQ(fast.height, 60);
  ASSERT_EQ(fast.grey.size(), exact.grey.size());
  for (size_t p = 0; p < fast.grey.size(); ++p) {
    ASSERT_NEAR(fast.grey[p], exact.grey[p], 1e-3) << p;
    ASSERT_NEAR(fast.depth_m[p], exact.depth_m[p], 1e-5) << p;
  }
  EXPECT_EQ(fast.depth_count, 80 * 60);
  EXPECT_NEAR(fast.grey_mean, exact.grey_mean, 1e-3);
  EXPECT_NEAR(fast.grey_std, exact.grey_std, 1e-3);
  EXPECT_NEAR(fast.intrinsics.fx, 525.0 / 8, 1e-12);
}

TEST(MotionMeasures, LowResDepthAveragesValidSamplesOnly) {
  Frame f = plane_view(Eigen::Isometry3d::Identity());  // depth 2 m everywhere
  // Block (0, 0): 24 of 64 samples invalid (0 and NaN) -> still 2 m; block (1, 0): 40 of 64
  // invalid -> no depth.
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 3; ++x) f.depth_m(x, y) = (x + y) % 2 ? 0.0f : std::nanf("");
    for (int x = 8; x < 13; ++x) f.depth_m(x, y) = 0.0f;
  }
  const DivergenceEngine engine(motion_options());
  FrameSignature s;
  ASSERT_EQ(engine.compute_signature(f, s), DivergenceStatus::kOk);
  EXPECT_FLOAT_EQ(s.low_res().depth_m[0], 2.0f);
  EXPECT_EQ(s.low_res().depth_m[1], 0.0f);
  EXPECT_EQ(s.low_res().inverse_depth[1], 0.0f);
  EXPECT_EQ(s.low_res().depth_count, 80 * 60 - 1);
}

TEST(MotionMeasures, Avx2AndBaselineLowResLevelsAreTheSameBitForBit) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (!__builtin_cpu_supports("avx2"))
    GTEST_SKIP() << "no AVX2 on this CPU: only the baseline runs";
#else
  GTEST_SKIP() << "the AVX2 kernel exists on x86-64 only";
#endif
  Frame f = plane_view(rotation({0.1, 1.0, 0.0}, 0.4));
  std::mt19937 rng(3);
  std::bernoulli_distribution hole(0.4);
  for (auto& z : f.depth_m.pixels) z = hole(rng) ? 0.0f : z;
  for (int factor : {8, 16}) {
    DivergenceOptions wide = motion_options();
    wide.lowres_factor = factor;
    DivergenceOptions baseline = wide;
    baseline.use_avx2 = false;
    FrameSignature a, b;
    ASSERT_EQ(DivergenceEngine(wide).compute_signature(f, a), DivergenceStatus::kOk);
    ASSERT_EQ(DivergenceEngine(baseline).compute_signature(f, b), DivergenceStatus::kOk);
    ASSERT_GT(a.low_res().depth_count, 0);
    EXPECT_EQ(a.low_res().depth_count, b.low_res().depth_count);
    for (size_t p = 0; p < a.low_res().depth_m.size(); ++p) {
      ASSERT_EQ(a.low_res().depth_m[p], b.low_res().depth_m[p]) << "pixel " << p;
    }
  }
}

TEST(MotionMeasures, PhotometricIgnoresAPureGainAndOffsetChange) {
  const Eigen::Isometry3d pose = translation(0.02, 0.01, 0.0);
  const Frame reference = plane_view(pose);
  const Frame brighter = plane_view(pose, 1.25, -18.0);  // an auto-exposure step
  const Divergence step = run(brighter, reference);
  ASSERT_TRUE(step.value(Measure::kPhotometric).has_value());
  EXPECT_LT(step.photometric, 0.1);  // grey levels: 8-bit rounding only
  EXPECT_NEAR(step.photometric_gain, 1.25, 0.01);
  EXPECT_NEAR(step.photometric_offset, -18.0, 1.0);
  // The same frame after a small motion (4 cm sideways: ~10 px) is far from that.
  const Divergence moved = run(plane_view(pose * translation(0.04, 0.0, 0.0)), reference);
  EXPECT_GT(moved.photometric, 30.0 * step.photometric);
  EXPECT_GT(moved.photometric, 2.0);
}

TEST(MotionMeasures, GeometricIsTheRelativeDepthChange) {
  const Frame reference = plane_view(Eigen::Isometry3d::Identity());
  const Divergence closer = run(plane_view(translation(0.0, 0.0, 0.2)), reference);  // 2 -> 1.8 m
  ASSERT_TRUE(closer.value(Measure::kGeometric).has_value());
  EXPECT_NEAR(closer.geometric, 0.1, 1e-4);
  EXPECT_EQ(closer.geometric_moved_fraction, 1.0);
  const Divergence slightly = run(plane_view(translation(0.0, 0.0, 0.04)), reference);  // 2%
  EXPECT_NEAR(slightly.geometric, 0.02, 1e-4);
  EXPECT_EQ(slightly.geometric_moved_fraction, 0.0);  // below the 5% threshold
}

TEST(MotionMeasures, FlowOfASidewaysTranslationOnAFrontoParallelPlaneIsFxTOverZ) {
  const Frame f = plane_view(Eigen::Isometry3d::Identity());
  for (double t : {0.01, 0.05, -0.2}) {
    const Divergence d = run(f, f, hint_of(translation(t, 0.0, 0.0)));
    ASSERT_TRUE(d.value(Measure::kFlow).has_value());
    EXPECT_NEAR(d.flow, 525.0 * std::abs(t) / kPlaneZ, 1e-3 * 525.0 * std::abs(t)) << "t = " << t;
  }
}

TEST(MotionMeasures, FlowOfARollIsTwoSinHalfTheAngleTimesTheRadius) {
  const Frame f = plane_view(Eigen::Isometry3d::Identity());
  const double radius = mean_radius_of_level_centres(f.intrinsics, 8);
  for (double deg : {1.0, 5.0, 30.0}) {
    const double theta = deg * std::numbers::pi / 180.0;
    const Divergence d = run(f, f, hint_of(rotation(Eigen::Vector3d::UnitZ(), theta)));
    EXPECT_NEAR(d.flow, 2.0 * std::sin(theta / 2) * radius, 1e-4 * radius) << deg << " deg";
  }
}

TEST(MotionMeasures, AGyroRateGivesTheFlowOfItsRotation) {
  Frame reference = plane_view(Eigen::Isometry3d::Identity());
  Frame current = reference;
  reference.t_s = 10.0;
  current.t_s = 10.05;
  const Eigen::Vector3d rate(0.3, -1.2, 0.5);  // rad/s
  const Divergence by_pose = run(current, reference, hint_of(rotation(rate, rate.norm() * 0.05)));
  MotionHint gyro;
  gyro.angular_rate_rad_s = rate;  // dt_s = 0: the frames' time difference, 0.05 s
  const Divergence by_rate = run(current, reference, gyro);
  ASSERT_TRUE(by_rate.value(Measure::kFlow).has_value());
  EXPECT_NEAR(by_rate.flow, by_pose.flow, 1e-6 * by_pose.flow);
  EXPECT_GT(by_rate.flow, 10.0);
  gyro.dt_s = 0.1;
  EXPECT_NEAR(run(current, reference, gyro).flow,
              run(current, reference, hint_of(rotation(rate, rate.norm() * 0.1))).flow,
              1e-4);
  // A rotation's flow does not depend on depth: the same without any depth.
  current.depth_m = DepthImage{};
  reference.depth_m = DepthImage{};
  EXPECT_NEAR(run(current, reference, gyro).flow, run(current, current, gyro).flow, 1e-9);
}

TEST(MotionMeasures, AMeasureSubsetComputesOnlyItsMeasuresWithTheSameValues) {
  DivergenceOptions o = motion_options();
  o.measures.add(Measure::kIntensityKl).add(Measure::kDepthKl);
  const DivergenceEngine engine(o);
  FrameSignature c, r;
  ASSERT_EQ(engine.compute_signature(plane_view(translation(0.05, 0.0, 0.0)), c), DivergenceStatus::kOk);
  ASSERT_EQ(engine.compute_signature(plane_view(Eigen::Isometry3d::Identity()), r), DivergenceStatus::kOk);
  const MotionHint hint = hint_of(translation(0.04, 0.0, 0.0));
  const Divergence all = engine.divergence(c, r, hint);
  ASSERT_TRUE(all.ok());
  // What the gate logs against the reference it does not judge by: one histogram measure and depth.
  const Divergence some = engine.divergence(c, r, hint, {Measure::kIntensityKl, Measure::kDepthKl});
  ASSERT_TRUE(some.ok());
  EXPECT_EQ(some.computed, (MeasureSet{Measure::kIntensityKl, Measure::kDepthKl}));
  EXPECT_EQ(some.intensity, all.intensity);
  EXPECT_EQ(some.depth, all.depth);
  for (Measure m : {Measure::kPhotometric, Measure::kGeometric, Measure::kFlow, Measure::kAlign}) {
    EXPECT_FALSE(some.value(m).has_value()) << to_string(m);
  }
  // A subset of motion measures gives the values of the whole set; measures the engine was not
  // built with are not computed even when asked for.
  const Divergence align = engine.divergence(c, r, hint, {Measure::kAlign, Measure::kIntensityEmd});
  EXPECT_EQ(align.computed, MeasureSet{Measure::kAlign});
  EXPECT_EQ(align.align, all.align);
  EXPECT_EQ(engine.divergence(c, r, hint, MeasureSet{}).computed, MeasureSet{});
}

TEST(MotionMeasures, WithoutAHintFlowIsNotComputed) {
  const Frame f = plane_view(Eigen::Isometry3d::Identity());
  const Divergence d = run(f, f);
  ASSERT_TRUE(d.ok());
  EXPECT_FALSE(d.computed.has(Measure::kFlow));
  EXPECT_FALSE(d.value(Measure::kFlow).has_value());
  EXPECT_TRUE(d.computed.has(Measure::kAlign));  // align starts at the identity instead
  MotionHint broken;
  broken.angular_rate_rad_s = Eigen::Vector3d(std::nan(""), 0.0, 0.0);
  EXPECT_FALSE(run(f, f, broken).computed.has(Measure::kFlow));
}

TEST(MotionMeasures, WithoutDepthGeometricAndAlignAreNotComputed) {
  Frame a = plane_view(Eigen::Isometry3d::Identity());
  Frame b = plane_view(translation(0.02, 0.0, 0.0));
  a.depth_m = DepthImage{};
  const Divergence d = run(b, a, hint_of(translation(0.02, 0.0, 0.0)));
  ASSERT_TRUE(d.ok());
  EXPECT_FALSE(d.computed.has(Measure::kGeometric));
  EXPECT_FALSE(d.computed.has(Measure::kAlign));
  EXPECT_TRUE(d.computed.has(Measure::kPhotometric));
  EXPECT_TRUE(d.computed.has(Measure::kFlow));  // at infinity: the rotation's flow, here 0
  EXPECT_EQ(d.flow, 0.0);
}

struct AlignCase {
  std::string name;
  Eigen::Isometry3d T_ref_cur;
};

class AlignRecovers : public ::testing::TestWithParam<AlignCase> {};

TEST_P(AlignRecovers, AKnownSmallMotionOfATexturedPlane) {
  const Eigen::Isometry3d truth = GetParam().T_ref_cur;
  const Frame reference = plane_view(Eigen::Isometry3d::Identity());
  const Frame current = plane_view(truth, 1.1, 5.0);  // with an exposure change on top
  const Divergence d = run(current, reference);       // no hint: starts at the identity
  ASSERT_TRUE(d.value(Measure::kAlign).has_value());
  const Divergence gt = run(current, reference, hint_of(truth));
  ASSERT_GT(gt.flow, 2.0);
  // The estimate's flow is the true flow to a few percent, and so is the motion itself: the
  // remaining motion (estimate^-1 * truth) moves the image by well under a pixel.
  EXPECT_NEAR(d.align, gt.flow, 0.05 * gt.flow + 0.3);
  const Divergence residual = run(current, reference, hint_of(d.align_T_ref_cur.inverse() * truth));
  EXPECT_LT(residual.flow, 0.1 * gt.flow + 0.5)
      << "estimated t = " << d.align_T_ref_cur.translation().transpose()
      << ", true t = " << truth.translation().transpose();
  EXPECT_GE(d.align_iterations, 1);
}

INSTANTIATE_TEST_SUITE_P(
    Motions,
    AlignRecovers,
    ::testing::Values(AlignCase{"SidewaysX3cm", translation(0.03, 0.0, 0.0)},
                      AlignCase{"DiagonalAndForward", translation(-0.02, 0.015, 0.05)},
                      AlignCase{"Roll3deg", rotation(Eigen::Vector3d::UnitZ(), 0.05)},
                      AlignCase{"Pan2deg", rotation(Eigen::Vector3d::UnitY(), 0.035)},
                      AlignCase{"Mixed",
                                rotation({0.3, 1.0, 0.5}, 0.03) * translation(0.01, -0.01, 0.03)}),
    [](const auto& param_info) { return param_info.param.name; });

TEST(MotionMeasures, AlignStartsFromTheHint) {
  // A motion too large for the alignment's basin from the identity (~60 px), easy from a close
  // prediction: the hint is where the gate's own estimate starts.
  const Eigen::Isometry3d truth = translation(0.22, 0.0, 0.0);
  const Frame reference = plane_view(Eigen::Isometry3d::Identity());
  const Frame current = plane_view(truth);
  const Divergence d = run(current, reference, hint_of(translation(0.2, 0.01, 0.0)));
  ASSERT_TRUE(d.value(Measure::kAlign).has_value());
  EXPECT_NEAR(d.align, 525.0 * 0.22 / kPlaneZ, 0.03 * 525.0 * 0.22 / kPlaneZ);
}

TEST(MotionMeasures, FastMatchesExactOnNoisyFramesWithHoles) {
  std::mt19937 rng(7);
  std::normal_distribution<double> grey_noise(0.0, 6.0);
  std::normal_distribution<float> depth_noise(0.0f, 0.01f);
  std::bernoulli_distribution hole(0.3);
  DivergenceOptions o = motion_options();
  for (int factor : {8, 5}) {
    o.lowres_factor = factor;
    for (int k = 0; k < 3; ++k) {
      Frame a = plane_view(rotation({0.0, 1.0, 0.2}, 0.05 * k));
      Frame b = plane_view(translation(0.03 * k, 0.01, -0.1));
      for (Frame* f : {&a, &b}) {
        for (auto& p : f->intensity.pixels) {
          p = std::uint8_t(std::clamp(double(p) + grey_noise(rng), 0.0, 255.0));
        }
        for (auto& z : f->depth_m.pixels) z = hole(rng) ? 0.0f : z + depth_noise(rng);
      }
      // Saturate a corner so that the fit has pixels to leave out.
      for (int y = 0; y < 100; ++y) {
        for (int x = 0; x < 100; ++x) b.intensity(x, y) = 255;
      }
      const MotionHint hint = hint_of(rotation({1.0, 0.2, 0.0}, 0.04) * translation(0.05, 0, 0));
      const Divergence fast = run(b, a, hint, o);
      const Divergence oracle = exact::divergence(b, a, o, hint);
      ASSERT_TRUE(fast.ok() && oracle.ok());
      for (Measure m : {Measure::kPhotometric, Measure::kGeometric, Measure::kFlow}) {
        ASSERT_TRUE(fast.value(m) && oracle.value(m)) << to_string(m);
        EXPECT_NEAR(*fast.value(m), *oracle.value(m), 1e-4 * (1.0 + *oracle.value(m)))
            << to_string(m) << " factor " << factor << " case " << k;
      }
      EXPECT_NEAR(fast.geometric_moved_fraction, oracle.geometric_moved_fraction, 1e-9);
      EXPECT_NEAR(fast.photometric_gain, oracle.photometric_gain, 1e-5);
      EXPECT_FALSE(oracle.computed.has(Measure::kAlign));
    }
  }
}

TEST(MotionMeasures, ImageSizesThatAreNoMultipleOfTheFactorUseTheWholeBlocks) {
  DivergenceOptions o = motion_options();
  o.lowres_factor = 7;  // 640x480 -> 91x68, the last 3 columns and 4 rows unused
  const Frame f = plane_view(Eigen::Isometry3d::Identity());
  const DivergenceEngine engine(o);
  FrameSignature s;
  ASSERT_EQ(engine.compute_signature(f, s), DivergenceStatus::kOk);
  EXPECT_EQ(s.low_res().width, 91);
  EXPECT_EQ(s.low_res().height, 68);
  const Divergence d = run(f, f, hint_of(translation(0.04, 0.0, 0.0)), o);
  EXPECT_NEAR(d.flow, 525.0 * 0.04 / kPlaneZ, 1e-3);
}

TEST(MotionMeasures, AnImageSmallerThanOneBlockGivesNoMotionMeasureAndNoCrash) {
  Frame tiny;
  tiny.intensity = IntensityImage(6, 5, 100);
  tiny.depth_m = DepthImage(6, 5, 1.0f);
  const Divergence d = run(tiny, tiny, hint_of(translation(0.1, 0.0, 0.0)));
  ASSERT_TRUE(d.ok());
  for (Measure m : {Measure::kPhotometric, Measure::kGeometric, Measure::kAlign}) {
    EXPECT_FALSE(d.computed.has(m)) << to_string(m);
  }
  EXPECT_EQ(d.flow, 0.0);  // no pixel to move
}

TEST(MotionMeasures, SignaturesOfAnotherLowResFactorAreRefused) {
  const Frame f = plane_view(Eigen::Isometry3d::Identity());
  DivergenceOptions o4 = motion_options();
  o4.lowres_factor = 4;
  FrameSignature a, b;
  ASSERT_EQ(DivergenceEngine(motion_options()).compute_signature(f, a), DivergenceStatus::kOk);
  ASSERT_EQ(DivergenceEngine(o4).compute_signature(f, b), DivergenceStatus::kOk);
  EXPECT_EQ(DivergenceEngine(motion_options()).divergence(a, b).status,
            DivergenceStatus::kOptionsMismatch);
}

TEST(MotionMeasures, OptionsNameEveryBrokenField) {
  DivergenceOptions o = motion_options();
  o.lowres_factor = 0;
  o.align_iterations = 0;
  o.geometric_moved_threshold = -1.0;
  o.photometric_max_gain = 0.5;
  try {
    o.validate();
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    for (const char* field : {"lowres_factor",
                              "align_iterations",
                              "geometric_moved_threshold",
                              "photometric_max_gain"}) {
      EXPECT_NE(what.find(std::string("DivergenceOptions.") + field), std::string::npos)
          << field << " in: " << what;
    }
  }
  for (Measure m : {Measure::kPhotometric, Measure::kGeometric, Measure::kFlow, Measure::kAlign}) {
    EXPECT_EQ(parse_measure(to_string(m)), m);
  }
  EXPECT_EQ(to_string(Measure::kAlign), "align");
}

}  // namespace
}  // namespace slamadapt::runtime
