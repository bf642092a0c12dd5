// Synthetic renderer: frames are exact (depth back-projects onto the scene's surfaces, checked with
// the scene's closed-form distance functions and by sphere tracing), deterministic by seed, and the
// noise model does what it says.
#include <gtest/gtest.h>

#include <cmath>

#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/runtime/sources/synthetic.hpp"

namespace slamadapt::runtime {
namespace {

class SyntheticPresets : public ::testing::TestWithParam<SyntheticPreset> {};

Eigen::Vector3d back_project(const Frame& f, int x, int y) {
  const double z = f.depth_m(x, y);
  const Eigen::Vector3d p_cam((x - f.intrinsics.cx) * z / f.intrinsics.fx,
                              (y - f.intrinsics.cy) * z / f.intrinsics.fy, z);
  return *f.T_world_cam_gt * p_cam;
}

TEST_P(SyntheticPresets, NoiseFreeDepthBackProjectsOntoSceneSurfaces) {
  const SyntheticPreset preset = GetParam();
  const SyntheticScene scene = SyntheticScene::generate(preset, 7);
  const SyntheticTrajectory trajectory(preset, 7);
  RenderOptions options;
  options.width = 160;
  options.height = 120;
  const Intrinsics K = Intrinsics{}.scaled(0.25);
  Frame frame;
  for (double t : {0.0, 1.7, 5.3, 11.1}) {
    scene.render(trajectory.T_world_cam(t), K, frame, options);
    double worst = 0.0;
    int valid = 0;
    for (int y = 0; y < frame.height(); ++y) {
      for (int x = 0; x < frame.width(); ++x) {
        if (!valid_depth(frame.depth_m(x, y))) continue;
        ++valid;
        worst = std::max(worst, std::abs(scene.signed_distance(back_project(frame, x, y))));
      }
    }
    EXPECT_EQ(valid, frame.width() * frame.height()) << "inside a closed room every ray hits";
    EXPECT_LT(worst, 2e-5) << "t=" << t;  // float depth: ~1e-7 relative
  }
}

TEST_P(SyntheticPresets, DepthIsTheFirstSurfaceAlongTheRay) {
  // Sphere tracing with the distance functions finds the first surface independently of the ray
  // caster; both must agree.
  const SyntheticPreset preset = GetParam();
  const SyntheticScene scene = SyntheticScene::generate(preset, 3);
  const SyntheticTrajectory trajectory(preset, 3);
  RenderOptions options;
  options.width = 80;
  options.height = 60;
  const Intrinsics K = Intrinsics{}.scaled(0.125);
  Frame frame;
  const Eigen::Isometry3d T = trajectory.T_world_cam(2.5);
  scene.render(T, K, frame, options);
  int compared = 0;
  for (int y = 0; y < 60; y += 3) {
    for (int x = 0; x < 80; x += 3) {
      const Eigen::Vector3d d = T.linear() * Eigen::Vector3d((x - K.cx) / K.fx, (y - K.cy) / K.fy, 1.0);
      const Eigen::Vector3d u = d.normalized();
      double s = 0.0;
      bool converged = false;
      for (int it = 0; it < 2000 && s < 50.0; ++it) {
        const double dist = scene.signed_distance(T.translation() + s * u);
        if (dist < 1e-7) {
          converged = true;
          break;
        }
        s += dist;
      }
      if (!converged) continue;  // grazing rays converge slowly; skip them
      ++compared;
      EXPECT_NEAR(s / d.norm(), frame.depth_m(x, y), 1e-5) << x << "," << y;
    }
  }
  EXPECT_GT(compared, 400);
}

TEST_P(SyntheticPresets, TrajectoryStaysInsideTheRoomAndClearOfObjects) {
  const SyntheticPreset preset = GetParam();
  const SyntheticScene scene = SyntheticScene::generate(preset, 11);
  const SyntheticTrajectory trajectory(preset, 11);
  for (double t = 0.0; t < trajectory.period_s(); t += 0.1) {
    // The vacuum robot's camera rides 0.1 m above the floor; everything else keeps 0.3 m.
    const double clearance = preset == SyntheticPreset::kVacuum ? 0.09 : 0.3;
    ASSERT_GT(scene.signed_distance(trajectory.T_world_cam(t).translation()), clearance) << "t=" << t;
  }
  EXPECT_GE(scene.object_count(), 5);
}

TEST_P(SyntheticPresets, SameSeedGivesSameFramesAndAnotherSeedDoesNot) {
  const std::string name(to_string(GetParam()));
  auto a = open_source("synthetic:" + name + "?seed=5&width=96&frames=3");
  auto b = open_source("synthetic:" + name + "?seed=5&width=96&frames=3");
  auto c = open_source("synthetic:" + name + "?seed=6&width=96&frames=3");
  Frame fa, fb, fc;
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(a->next(fa).status, PullStatus::kFrame);
    ASSERT_EQ(b->next(fb).status, PullStatus::kFrame);
    ASSERT_EQ(c->next(fc).status, PullStatus::kFrame);
    EXPECT_EQ(fa.intensity.pixels, fb.intensity.pixels);
    EXPECT_EQ(fa.depth_m.pixels, fb.depth_m.pixels);
    EXPECT_TRUE(fa.T_world_cam_gt->isApprox(*fb.T_world_cam_gt));
    EXPECT_NE(fa.intensity.pixels, fc.intensity.pixels);
  }
  EXPECT_EQ(a->next(fa).status, PullStatus::kEnd);
}

INSTANTIATE_TEST_SUITE_P(AllPresets, SyntheticPresets,
                         ::testing::Values(SyntheticPreset::kHandheld, SyntheticPreset::kDrone,
                                           SyntheticPreset::kVacuum, SyntheticPreset::kAlternating),
                         [](const auto& param_info) { return std::string(to_string(param_info.param)); });

TEST(Synthetic, RenderingDoesNotDependOnThreadCount) {
  const SyntheticScene scene = SyntheticScene::generate(SyntheticPreset::kDrone, 2);
  const SyntheticTrajectory trajectory(SyntheticPreset::kDrone, 2);
  RenderOptions options;
  options.noise = true;
  options.noise_seed = 99;
  Frame serial, parallel;
  options.parallel = false;
  scene.render(trajectory.T_world_cam(3.0), Intrinsics{}.scaled(0.5), serial, options);
  options.parallel = true;
  scene.render(trajectory.T_world_cam(3.0), Intrinsics{}.scaled(0.5), parallel, options);
  EXPECT_EQ(serial.depth_m.pixels, parallel.depth_m.pixels);
  EXPECT_EQ(serial.intensity.pixels, parallel.intensity.pixels);
}

TEST(Synthetic, IntensityHasTextureDetail) {
  // Real texture: many grey levels and strong local gradients, not flat shading.
  auto source = open_source("synthetic:handheld?noise=0&frames=1");
  Frame f;
  ASSERT_EQ(source->next(f).status, PullStatus::kFrame);
  std::vector<int> histogram(256, 0);
  double gradient = 0.0;
  for (int y = 0; y < f.height(); ++y) {
    for (int x = 1; x < f.width(); ++x) {
      ++histogram[f.intensity(x, y)];
      gradient += std::abs(int(f.intensity(x, y)) - int(f.intensity(x - 1, y)));
    }
  }
  int levels = 0;
  for (int c : histogram) levels += c > 20;
  EXPECT_GT(levels, 60);
  EXPECT_GT(gradient / (f.width() * f.height()), 1.5);
}

TEST(Synthetic, NoiseGrowsWithDistanceAndDropsGrazingAndEdgePixels) {
  const SyntheticScene scene = SyntheticScene::generate(SyntheticPreset::kHandheld, 4);
  const SyntheticTrajectory trajectory(SyntheticPreset::kHandheld, 4);
  RenderOptions exact_options, noisy_options;
  noisy_options.noise = true;
  noisy_options.noise_model.inverse_depth_step_per_m = 0.0;  // measure the Gaussian part alone
  Frame exact, noisy;
  const Intrinsics K = Intrinsics{}.scaled(0.5);
  double err2[2] = {0, 0};
  int n[2] = {0, 0}, missing = 0;
  for (int k = 0; k < 4; ++k) {
    noisy_options.noise_seed = std::uint64_t(k);
    const auto T = trajectory.T_world_cam(2.0 * k);
    scene.render(T, K, exact, exact_options);
    scene.render(T, K, noisy, noisy_options);
    for (std::size_t i = 0; i < exact.depth_m.size(); ++i) {
      const float z = exact.depth_m.pixels[i];
      if (!valid_depth(noisy.depth_m.pixels[i])) {
        ++missing;
        continue;
      }
      const int bin = z < 1.5f ? 0 : (z > 3.0f ? 1 : -1);
      if (bin < 0) continue;
      err2[bin] += double(noisy.depth_m.pixels[i] - z) * double(noisy.depth_m.pixels[i] - z);
      ++n[bin];
    }
  }
  ASSERT_GT(n[0], 100);
  ASSERT_GT(n[1], 100);
  const double rms_near = std::sqrt(err2[0] / n[0]), rms_far = std::sqrt(err2[1] / n[1]);
  EXPECT_GT(rms_far, 2.0 * rms_near);
  EXPECT_LT(rms_near, 0.005);
  EXPECT_GT(missing, 0);
  EXPECT_NE(exact.intensity.pixels, noisy.intensity.pixels);
}

TEST(Synthetic, QuantisesInInverseDepth) {
  const SyntheticScene scene = SyntheticScene::generate(SyntheticPreset::kHandheld, 4);
  RenderOptions options;
  options.noise = true;
  Frame f;
  scene.render(SyntheticTrajectory(SyntheticPreset::kHandheld, 4).T_world_cam(0.0), Intrinsics{}.scaled(0.5), f, options);
  const double q = options.noise_model.inverse_depth_step_per_m;
  int checked = 0;
  for (float z : f.depth_m.pixels) {
    if (!valid_depth(z)) continue;
    const double steps = (1.0 / z) / q;
    EXPECT_NEAR(steps, std::round(steps), 1e-3);
    ++checked;
  }
  EXPECT_GT(checked, 1000);
}

TEST(Synthetic, AlternatingPresetIsFastInItsFastPhases) {
  const SyntheticTrajectory t(SyntheticPreset::kAlternating, 1);
  const auto motion = [&](double a, double b) {
    const Eigen::Isometry3d d = t.T_world_cam(a).inverse() * t.T_world_cam(b);
    return Eigen::AngleAxisd(d.linear()).angle() + d.translation().norm();
  };
  for (int cycle = 0; cycle < 3; ++cycle) {
    const double c = 6.0 * cycle;
    EXPECT_GT(motion(c + 4.5, c + 4.6), 3.0 * motion(c + 1.5, c + 1.6)) << cycle;
  }
}

TEST(Synthetic, RejectsBadSourceStrings) {
  EXPECT_THROW((void)open_source("synthetic:spaceship"), SourceError);
  EXPECT_THROW((void)open_source("synthetic:drone?seed=abc"), SourceError);
  EXPECT_THROW((void)open_source("synthetic:drone?width=2"), SourceError);
  EXPECT_THROW((void)open_source("synthetic:drone?colour=maybe"), SourceError);
  EXPECT_THROW((void)open_source("synthetic:drone?fps=30"), SourceError);
  try {
    (void)open_source("synthetic:spaceship");
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("spaceship"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("handheld"), std::string::npos);
  }
}

TEST(Synthetic, AKeyGivenTwiceIsRefusedNotLastWins) {
  try {
    (void)open_source("synthetic:handheld?frames=10&frames=2");
    ADD_FAILURE() << "a key given twice was taken";
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'frames' given twice ('10' and '2')"),
              std::string::npos)
        << e.what();
  }
}

TEST(Synthetic, SourceHasGroundTruthOnEveryFrameAndTheRequestedSize) {
  auto source = open_source("synthetic:vacuum?width=640&height=480&frames=2&noise=0");
  EXPECT_EQ(source->info().width, 640);
  EXPECT_EQ(source->info().height, 480);
  EXPECT_DOUBLE_EQ(source->info().intrinsics.fx, 525.0);
  Frame f;
  ASSERT_EQ(source->next(f).status, PullStatus::kFrame);
  EXPECT_EQ(f.width(), 640);
  EXPECT_TRUE(f.T_world_cam_gt.has_value());
  EXPECT_EQ(f.colour.width, 640);
  ASSERT_EQ(source->next(f).status, PullStatus::kFrame);
  EXPECT_NEAR(f.t_s, 1.0 / 30.0, 1e-12);
}

}  // namespace
}  // namespace slamadapt::runtime
