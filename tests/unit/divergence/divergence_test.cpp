// Divergence engine on synthetic frames: the fast engine against the brute-force oracle, the
// properties of every measure, flagged results without depth, and bad input.
#include "slamadapt/runtime/divergence/divergence.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include "slamadapt/runtime/divergence/divergence_exact.hpp"

namespace slamadapt::runtime {
namespace {

constexpr int kW = 160;
constexpr int kH = 120;

Intrinsics small_intrinsics() { return Intrinsics{}.scaled(double(kW) / 640.0); }

/// Depth of the plane {P : n.P = n.P0} along each pixel ray, 0 where the plane is behind the
/// camera.
DepthImage plane_depth(const Eigen::Vector3d& normal,
                       const Eigen::Vector3d& point,
                       const Intrinsics& k,
                       int w = kW,
                       int h = kH) {
  DepthImage d(w, h, 0.0f);
  const double offset = normal.dot(point);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const Eigen::Vector3d ray((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const double denom = normal.dot(ray);
      const double z = std::abs(denom) > 1e-9 ? offset / denom : -1.0;
      d(u, v) = z > 0.0 ? float(z) : 0.0f;
    }
  }
  return d;
}

/// Depth of a sphere (centre c, radius r) in front of a back wall at depth `wall_m`.
DepthImage sphere_depth(const Eigen::Vector3d& c, double r, double wall_m, const Intrinsics& k) {
  DepthImage d(kW, kH, float(wall_m));
  for (int v = 0; v < kH; ++v) {
    for (int u = 0; u < kW; ++u) {
      const Eigen::Vector3d ray = Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      // |t ray - c|^2 = r^2 -> nearest t; depth z = t (ray has z = 1).
      const double a = ray.squaredNorm(), b = -2.0 * ray.dot(c), cc = c.squaredNorm() - r * r;
      const double disc = b * b - 4 * a * cc;
      if (disc >= 0.0) {
        const double t = (-b - std::sqrt(disc)) / (2 * a);
        if (t > 0.0 && t < wall_m) d(u, v) = float(t);
      }
    }
  }
  return d;
}

IntensityImage random_texture(std::uint32_t seed, int w = kW, int h = kH) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> grey(110.0, 40.0);
  IntensityImage img(w, h);
  for (auto& p : img.pixels) p = std::uint8_t(std::clamp(grey(rng), 0.0, 255.0));
  return img;
}

Frame make_frame(IntensityImage intensity, DepthImage depth, double t_s = 0.0) {
  Frame f;
  f.t_s = t_s;
  f.intensity = std::move(intensity);
  f.depth_m = std::move(depth);
  f.intrinsics = small_intrinsics();
  return f;
}

DivergenceOptions all_measures(int stride = 1) {
  DivergenceOptions o;
  o.measures = {Measure::kIntensityKl,
                Measure::kDepthKl,
                Measure::kIntensityEmd,
                Measure::kIntensityWindowedKl,
                Measure::kIntensityExposureKl};
  o.normal_stride_px = stride;
  return o;
}

Divergence fast_divergence(const Frame& current,
                           const Frame& reference,
                           const DivergenceOptions& o) {
  const DivergenceEngine engine(o);
  FrameSignature sc, sr;
  (void)engine.compute_signature(current, sc);
  (void)engine.compute_signature(reference, sr);
  return engine.divergence(sc, sr);
}

void expect_close(double fast, double exact, const std::string& what) {
  const double tolerance = std::max(1e-4, 0.01 * std::abs(exact));
  EXPECT_NEAR(fast, exact, tolerance) << what;
  // Both sides use the same definitions: in practice they agree to rounding.
  EXPECT_NEAR(fast, exact, 1e-9 + 1e-7 * std::abs(exact)) << what << " (rounding level)";
}

void expect_same_divergence(const Divergence& fast, const Divergence& exact) {
  ASSERT_EQ(fast.status, exact.status);
  ASSERT_EQ(fast.computed, exact.computed);
  EXPECT_EQ(fast.depth_valid, exact.depth_valid);
  expect_close(fast.intensity, exact.intensity, "intensity KL");
  expect_close(fast.depth, exact.depth, "depth KL");
  expect_close(fast.intensity_emd, exact.intensity_emd, "EMD");
  expect_close(fast.intensity_windowed, exact.intensity_windowed, "windowed KL");
  expect_close(fast.intensity_exposure, exact.intensity_exposure, "exposure KL");
}

// ------------------------------------------------------------------------------------------------
TEST(SphereBinLayout, FollowsThePapersRingsAndBinCounts) {
  const SphereBinLayout l = SphereBinLayout::make(12);
  ASSERT_EQ(l.bins_per_ring.size(), 12u);
  int total = 0;
  for (int i = 1; i <= 12; ++i) {
    const double theta = std::numbers::pi * i / 12;
    const int expected = int(std::floor(2 * 12 * std::sin(theta) + 1e-9)) + 1;
    EXPECT_EQ(l.bins_per_ring[size_t(i - 1)], expected) << "ring " << i;
    total += expected;
  }
  EXPECT_EQ(l.size(), total);
  EXPECT_EQ(l.bins_per_ring[1], 13);  // theta = pi/6: 2N sin = 12 exactly, kept despite rounding
  EXPECT_EQ(l.bins_per_ring[5], 25);  // equator
  EXPECT_EQ(l.bins_per_ring[11], 1);  // south pole
  for (int b = 0; b < l.size(); ++b) {
    EXPECT_NEAR(l.centres[size_t(b)].norm(), 1.0, 1e-12);
    EXPECT_NEAR(std::acos(l.centres[size_t(b)].z()), l.theta[size_t(b)], 1e-9);
  }
}

TEST(SphereBinLayout, EveryDirectionFacingTheCameraReachesABinWithinAlpha) {
  const SphereBinLayout l = SphereBinLayout::make(12);
  const double cos_a = std::cos(std::numbers::pi / 12);
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  for (int k = 0; k < 2000; ++k) {
    Eigen::Vector3d n(g(rng), g(rng), -std::abs(g(rng)));
    n.normalize();
    double best = -1.0;
    for (const auto& v : l.centres) best = std::max(best, n.dot(v));
    EXPECT_GT(best, cos_a) << n.transpose();
  }
}

struct LookupCase {
  int rings;
  double alpha;
  int cells;
};

class LookupMatchesBruteForce : public ::testing::TestWithParam<LookupCase> {};

TEST_P(LookupMatchesBruteForce, ForRandomAndBoundaryDirections) {
  DivergenceOptions o;
  o.sphere_rings = GetParam().rings;
  o.influence_angle_rad = GetParam().alpha;
  o.lookup_cells_per_face = GetParam().cells;
  const DivergenceEngine engine(o);
  std::vector<Eigen::Vector3d> dirs;
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  for (int k = 0; k < 3000; ++k)
    dirs.push_back(Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized());
  // Face edges, cube corners, poles and bin centres: where a lookup bug would show first.
  for (double a : {-1.0, 0.0, 1.0}) {
    for (double b : {-1.0, 0.0, 1.0}) {
      for (double c : {-1.0, 1.0}) {
        dirs.push_back(Eigen::Vector3d(a, b, c).normalized());
        dirs.push_back(Eigen::Vector3d(c, a, b).normalized());
        dirs.push_back(Eigen::Vector3d(b, c, a).normalized());
      }
    }
  }
  for (const auto& v : engine.bins().centres) dirs.push_back(v);
  const double alpha = o.influence_angle();
  for (const auto& n : dirs) {
    std::vector<double> fast(size_t(engine.bins().size()), 0.0);
    engine.accumulate_normal(n, fast);
    const std::vector<double> exact = exact::sphere_histogram({&n, 1}, engine.bins(), alpha);
    for (size_t b = 0; b < fast.size(); ++b) {
      ASSERT_NEAR(fast[b], exact[b], 1e-12) << "bin " << b << " normal " << n.transpose();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Layouts,
                         LookupMatchesBruteForce,
                         ::testing::Values(LookupCase{12, 0.0, 64},
                                           LookupCase{12, 0.0, 8},
                                           LookupCase{6, 0.4, 16},
                                           LookupCase{24, 0.0, 64},
                                           LookupCase{12, std::numbers::pi / 2, 32}));

// ------------------------------------------------------------------------------------------------
struct SceneCase {
  std::string name;
  std::function<Frame()> current;
  std::function<Frame()> reference;
  int stride;
};

std::string scene_name(const ::testing::TestParamInfo<SceneCase>& info) { return info.param.name; }

class FastMatchesExact : public ::testing::TestWithParam<SceneCase> {};

TEST_P(FastMatchesExact, OnEveryMeasure) {
  const Frame c = GetParam().current();
  const Frame r = GetParam().reference();
  const DivergenceOptions o = all_measures(GetParam().stride);
  const Divergence fast = fast_divergence(c, r, o);
  const Divergence exact = exact::divergence(c, r, o);
  ASSERT_TRUE(exact.ok()) << describe(exact.status);
  expect_same_divergence(fast, exact);
}

const Intrinsics kK = small_intrinsics();
Frame tilted_plane(double tilt_rad, double roll_rad, std::uint32_t seed) {
  const Eigen::Vector3d n =
      Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()) *
      (Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX()) * Eigen::Vector3d(0, 0, -1));
  return make_frame(random_texture(seed), plane_depth(n, {0, 0, 2.0}, kK));
}
Frame sphere(double x, double r, std::uint32_t seed) {
  return make_frame(random_texture(seed), sphere_depth({x, 0.1, 2.0}, r, 3.5, kK));
}
Frame noisy_sphere(double x, std::uint32_t seed) {
  Frame f = sphere(x, 0.5, seed);
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.004f);
  std::bernoulli_distribution hole(0.05);
  for (auto& z : f.depth_m.pixels) z = hole(rng) ? 0.0f : z + noise(rng);
  return f;
}

INSTANTIATE_TEST_SUITE_P(SyntheticDepth,
                         FastMatchesExact,
                         ::testing::Values(SceneCase{"FrontoParallelVsTiltedPlane",
                                                     [] { return tilted_plane(0.0, 0.0, 1); },
                                                     [] { return tilted_plane(0.5, 0.3, 2); },
                                                     1},
                                           SceneCase{"TwoTiltedPlanes",
                                                     [] { return tilted_plane(0.7, 1.0, 3); },
                                                     [] { return tilted_plane(0.6, 1.2, 4); },
                                                     1},
                                           SceneCase{"SphereVsPlane",
                                                     [] { return sphere(0.0, 0.6, 5); },
                                                     [] { return tilted_plane(0.2, 0.0, 6); },
                                                     1},
                                           SceneCase{"MovingSphere",
                                                     [] { return sphere(0.1, 0.6, 7); },
                                                     [] { return sphere(-0.1, 0.5, 8); },
                                                     1},
                                           SceneCase{"NoisySpheresWithHoles",
                                                     [] { return noisy_sphere(0.1, 9); },
                                                     [] { return noisy_sphere(-0.2, 10); },
                                                     1},
                                           SceneCase{"NoisySpheresStride3",
                                                     [] { return noisy_sphere(0.1, 11); },
                                                     [] { return noisy_sphere(-0.2, 12); },
                                                     3},
                                           SceneCase{"SpheresStride4",
                                                     [] { return sphere(0.1, 0.6, 13); },
                                                     [] { return sphere(-0.1, 0.5, 14); },
                                                     4}),
                         scene_name);

TEST(DepthSignature, PlaneGivesTheWeightsOfItsTrueNormalAtEveryPixel) {
  const Eigen::Vector3d n =
      (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()) * Eigen::Vector3d(0, 0, -1)).normalized();
  const Frame f = make_frame(random_texture(1), plane_depth(n, {0, 0, 2.0}, kK));
  DivergenceOptions o;
  o.normal_stride_px = 1;
  const DivergenceEngine engine(o);
  FrameSignature s;
  ASSERT_EQ(engine.compute_signature(f, s), DivergenceStatus::kOk);
  EXPECT_EQ(s.normal_count(), (kW - 2) * (kH - 2));
  std::vector<double> one(size_t(engine.bins().size()), 0.0);
  engine.accumulate_normal(n, one);
  for (size_t b = 0; b < one.size(); ++b) {
    EXPECT_NEAR(s.depth_histogram()[b], one[b] * s.normal_count(), 1e-4 * s.normal_count())
        << "bin " << b;
  }
}

// ------------------------------------------------------------------------------------------------
using Impl = std::function<Divergence(const Frame&, const Frame&, const DivergenceOptions&)>;
struct ImplCase {
  std::string name;
  Impl run;
};

class DivergenceProperties : public ::testing::TestWithParam<ImplCase> {};

TEST_P(DivergenceProperties, FrameAgainstItselfIsZeroForEveryMeasure) {
  const Frame f = noisy_sphere(0.05, 21);
  const Divergence d = GetParam().run(f, f, all_measures(2));
  ASSERT_TRUE(d.ok());
  ASSERT_TRUE(d.depth_valid);
  EXPECT_EQ(d.intensity, 0.0);
  EXPECT_EQ(d.depth, 0.0);
  EXPECT_EQ(d.intensity_emd, 0.0);
  EXPECT_EQ(d.intensity_windowed, 0.0);
  EXPECT_EQ(d.intensity_exposure, 0.0);
}

TEST_P(DivergenceProperties, IsNonNegativeAndFiniteOnRandomPairs) {
  const auto o_measures_has = [](int m) { return all_measures(2).measures.has(Measure(m)); };
  std::mt19937 rng(33);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int k = 0; k < 6; ++k) {
    const Frame a = noisy_sphere(u(rng), 40 + k);
    const Frame b = k % 2 ? tilted_plane(u(rng), u(rng), 50 + k) : noisy_sphere(u(rng), 60 + k);
    const Divergence d = GetParam().run(a, b, all_measures(2));
    ASSERT_TRUE(d.ok());
    for (int m = 0; m < kMeasureCount; ++m) {
      if (!o_measures_has(m)) continue;
      const auto v = d.value(Measure(m));
      ASSERT_TRUE(v.has_value()) << to_string(Measure(m));
      EXPECT_TRUE(std::isfinite(*v)) << to_string(Measure(m));
      EXPECT_GE(*v, 0.0) << to_string(Measure(m));
    }
    EXPECT_GT(d.depth, 0.0);
    EXPECT_GT(d.intensity, 0.0);
  }
}

TEST_P(DivergenceProperties, InPlaneRotationKeepsIntensityButNotDepthOfATiltedPlane) {
  // A texture on a disc about the image centre (grey level a function of radius and angle) seen on
  // a plane tilted by 35 degrees; the second frame is the camera rolled by 40 degrees about its
  // optical axis: the image rotates about its centre, so the intensity histogram stays (up to pixel
  // sampling), while the plane's normal in the camera frame turns about z.
  auto frame = [](double roll) {
    const double tilt = 35.0 * std::numbers::pi / 180.0;
    const Eigen::Vector3d n =
        Eigen::AngleAxisd(-roll, Eigen::Vector3d::UnitZ()) *
        (Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()) * Eigen::Vector3d(0, 0, -1));
    const Intrinsics k = Intrinsics{}.scaled(0.5);  // 320x240
    IntensityImage img(320, 240);
    for (int v = 0; v < 240; ++v) {
      for (int u = 0; u < 320; ++u) {
        const double r = std::hypot(u - k.cx, v - k.cy);
        const double angle = std::atan2(v - k.cy, u - k.cx) - roll;
        img(u, v) =
            r < 115.0
                ? std::uint8_t(128.0 + 60.0 * std::sin(r * 0.21) + 50.0 * std::cos(3.0 * angle))
                : 40;
      }
    }
    Frame f;
    f.intensity = std::move(img);
    f.depth_m = plane_depth(n, {0, 0, 2.0}, k, 320, 240);
    f.intrinsics = k;
    return f;
  };
  const Frame a = frame(0.0);
  const Frame b = frame(40.0 * std::numbers::pi / 180.0);
  const Divergence d = GetParam().run(b, a, all_measures(2));
  ASSERT_TRUE(d.ok());
  ASSERT_TRUE(d.depth_valid);
  EXPECT_GT(d.intensity, 0.0);   // the pixels did change...
  EXPECT_LT(d.intensity, 0.01);  // ...but not their histogram
  EXPECT_GT(d.depth, 1.0);       // the normal moved to other bins: a large divergence
  EXPECT_GT(d.depth, 100.0 * d.intensity);
}

TEST_P(DivergenceProperties, NoValidDepthGivesAFlaggedZeroNotNan) {
  const Frame with_depth = sphere(0.0, 0.5, 70);
  Frame no_depth = make_frame(random_texture(71), DepthImage(kW, kH, 0.0f));
  Frame nan_depth = make_frame(random_texture(72), DepthImage(kW, kH, std::nanf("")));
  Frame empty_depth = make_frame(random_texture(73), DepthImage{});
  for (const Frame* f : {&no_depth, &nan_depth, &empty_depth}) {
    for (const auto& [c, r] : {std::pair{f, &with_depth}, {&with_depth, f}, {f, f}}) {
      const Divergence d = GetParam().run(*c, *r, all_measures(2));
      ASSERT_TRUE(d.ok()) << describe(d.status);
      EXPECT_FALSE(d.depth_valid);
      EXPECT_EQ(d.depth, 0.0);
      EXPECT_FALSE(d.value(Measure::kDepthKl).has_value());
      EXPECT_TRUE(std::isfinite(d.intensity));
      EXPECT_TRUE(d.value(Measure::kIntensityKl).has_value());
    }
  }
}

TEST_P(DivergenceProperties, ExposureNormalisationRemovesAGlobalBrightnessStep) {
  Frame a = tilted_plane(0.2, 0.0, 80);
  Frame b = a;
  for (auto& p : b.intensity.pixels) p = std::uint8_t(std::min(255, int(p) + 12));
  const Divergence d = GetParam().run(b, a, all_measures(2));
  ASSERT_TRUE(d.ok());
  EXPECT_GT(d.intensity, 0.05);
  EXPECT_LT(d.intensity_exposure, 0.1 * d.intensity);
  EXPECT_NEAR(d.intensity_emd, 12.0, 0.5);  // EMD is in grey levels: the size of the step
}

TEST_P(DivergenceProperties, BadInputIsAStatusNeverACrash) {
  const Frame good = sphere(0.0, 0.5, 90);
  Frame empty;
  Frame mismatched_depth = good;
  mismatched_depth.depth_m = DepthImage(kW / 2, kH, 1.0f);
  Frame other_size = make_frame(random_texture(91, kW / 2, kH / 2), DepthImage{});
  const DivergenceOptions o = all_measures(2);
  EXPECT_EQ(GetParam().run(empty, good, o).status, DivergenceStatus::kEmptyImage);
  EXPECT_EQ(GetParam().run(good, empty, o).status, DivergenceStatus::kEmptyImage);
  EXPECT_EQ(GetParam().run(mismatched_depth, good, o).status, DivergenceStatus::kDepthSizeMismatch);
  const Divergence d = GetParam().run(other_size, good, o);
  EXPECT_EQ(d.status, DivergenceStatus::kFrameSizeMismatch);
  EXPECT_FALSE(d.value(Measure::kIntensityKl).has_value());
  EXPECT_FALSE(describe(d.status).empty());
}

INSTANTIATE_TEST_SUITE_P(
    Implementations,
    DivergenceProperties,
    ::testing::Values(ImplCase{"Fast", fast_divergence},
                      ImplCase{"Exact",
                               [](const Frame& c, const Frame& r, const DivergenceOptions& o) {
                                 return exact::divergence(c, r, o);
                               }}),
    [](const auto& param_info) { return param_info.param.name; });

// ------------------------------------------------------------------------------------------------
TEST(DivergenceEngine, SignaturesFromDifferentOptionsAreRefused) {
  const Frame f = sphere(0.0, 0.5, 100);
  DivergenceOptions o12;
  DivergenceOptions o8;
  o8.sphere_rings = 8;
  const DivergenceEngine e12(o12), e8(o8);
  FrameSignature a, b;
  ASSERT_EQ(e12.compute_signature(f, a), DivergenceStatus::kOk);
  ASSERT_EQ(e8.compute_signature(f, b), DivergenceStatus::kOk);
  EXPECT_EQ(e12.divergence(a, b).status, DivergenceStatus::kOptionsMismatch);
  FrameSignature never;
  EXPECT_EQ(e12.divergence(a, never).status, DivergenceStatus::kNoSignature);
}

TEST(DivergenceEngine, AFailedSignatureStaysInvalidUntilRecomputed) {
  const DivergenceEngine engine;
  FrameSignature s;
  ASSERT_EQ(engine.compute_signature(sphere(0.0, 0.5, 101), s), DivergenceStatus::kOk);
  EXPECT_EQ(engine.compute_signature(Frame{}, s), DivergenceStatus::kEmptyImage);
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(engine.divergence(s, s).status, DivergenceStatus::kEmptyImage);
}

TEST(DivergenceEngine, Avx2AndBaselineDepthKernelsGiveTheSameHistogramBitForBit) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (!__builtin_cpu_supports("avx2"))
    GTEST_SKIP() << "no AVX2 on this CPU: only the baseline runs";
#else
  GTEST_SKIP() << "the AVX2 kernel exists on x86-64 only";
#endif
  for (const Frame& f :
       {noisy_sphere(0.1, 20), tilted_plane(0.7, 1.0, 21), sphere(-0.1, 0.5, 22)}) {
    for (int stride : {1, 3, 4}) {
      for (int step : {1, 2}) {
        DivergenceOptions wide;
        wide.normal_stride_px = stride;
        wide.difference_step_px = step;
        DivergenceOptions baseline = wide;
        baseline.use_avx2 = false;
        FrameSignature a, b;
        ASSERT_EQ(DivergenceEngine(wide).compute_signature(f, a), DivergenceStatus::kOk);
        ASSERT_EQ(DivergenceEngine(baseline).compute_signature(f, b), DivergenceStatus::kOk);
        ASSERT_GT(a.normal_count(), 0);
        EXPECT_EQ(a.normal_count(), b.normal_count()) << "stride " << stride << " step " << step;
        for (size_t i = 0; i < a.depth_histogram().size(); ++i) {
          ASSERT_EQ(a.depth_histogram()[i], b.depth_histogram()[i])
              << "bin " << i << " stride " << stride << " step " << step;
        }
      }
    }
  }
}

TEST(DivergenceOptions, ValidateNamesTheFieldThatIsWrong) {
  auto message = [](auto mutate) {
    DivergenceOptions o;
    mutate(o);
    try {
      o.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([](auto& o) { o.intensity_smoothing = 0.0; }).find("intensity_smoothing"),
            std::string::npos);
  EXPECT_NE(message([](auto& o) { o.sphere_rings = 1; }).find("sphere_rings"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.influence_angle_rad = 3.0; }).find("influence_angle_rad"),
            std::string::npos);
  EXPECT_NE(message([](auto& o) { o.normal_stride_px = 0; }).find("normal_stride_px"),
            std::string::npos);
  EXPECT_NE(message([](auto& o) { o.measures = MeasureSet{}; }).find("measures"),
            std::string::npos);
  EXPECT_NE(message([](auto& o) { o.depth_smoothing = -1.0; }).find("depth_smoothing"),
            std::string::npos);
  EXPECT_EQ(message([](auto&) {}), "no error");
  DivergenceOptions bad;
  bad.window_cols = 0;
  EXPECT_THROW(DivergenceEngine{bad}, std::invalid_argument);
}

TEST(Measure, NamesRoundTrip) {
  for (int m = 0; m < kMeasureCount; ++m) {
    EXPECT_EQ(parse_measure(to_string(Measure(m))), Measure(m));
  }
  EXPECT_FALSE(parse_measure("kl").has_value());
}

}  // namespace
}  // namespace slamadapt::runtime
