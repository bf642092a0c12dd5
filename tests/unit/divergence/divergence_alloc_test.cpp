// Proves that the divergence frame path allocates nothing in the steady state: global operator new
// and delete are replaced in this executable by counting versions; after a warm-up, computing a
// signature per frame, the divergence against the reference (every measure, with and without a
// motion hint) and swapping the reference must not count a single allocation.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>
#include <utility>
#include <vector>

#include "alloc_counter.hpp"  // first: replaces operator new/delete for this program
#include "slamadapt/runtime/divergence/divergence.hpp"

using slamadapt::test::g_allocations;

namespace slamadapt::runtime {
namespace {

/// 640x480 frames: a textured sphere moving in front of a wall, with noise and holes.
std::vector<Frame> make_frames(int count) {
  std::vector<Frame> frames;
  std::mt19937 rng(5);
  std::normal_distribution<double> grey(0.0, 20.0);
  std::normal_distribution<float> noise(0.0f, 0.003f);
  std::bernoulli_distribution hole(0.03);
  const Intrinsics k;
  for (int i = 0; i < count; ++i) {
    Frame f;
    f.t_s = i / 30.0;
    f.intensity = IntensityImage(640, 480);
    f.depth_m = DepthImage(640, 480);
    const double cx = -0.3 + 0.6 * i / count;
    for (int v = 0; v < 480; ++v) {
      for (int u = 0; u < 640; ++u) {
        const double x = (u - k.cx) / k.fx, y = (v - k.cy) / k.fy;
        // Ray (x, y, 1) against a sphere of radius 0.5 at (cx, 0, 2); wall at 3 m.
        const double a = x * x + y * y + 1.0, b = -2.0 * (x * cx + 2.0), c = cx * cx + 4.0 - 0.25;
        const double disc = b * b - 4 * a * c;
        const double z = disc >= 0 ? (-b - std::sqrt(disc)) / (2 * a) : 3.0;
        f.depth_m(u, v) = hole(rng) ? 0.0f : float(z) + noise(rng);
        f.intensity(u, v) = std::uint8_t(std::clamp(100.0 + 60.0 * z + grey(rng) + i, 0.0, 255.0));
      }
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

class SteadyState : public ::testing::TestWithParam<int> {};

TEST_P(SteadyState, AllocatesNothingPerFrame) {
  const std::vector<Frame> frames = make_frames(6);
  DivergenceOptions o;
  o.measures = {Measure::kIntensityKl,
                Measure::kDepthKl,
                Measure::kIntensityEmd,
                Measure::kIntensityWindowedKl,
                Measure::kIntensityExposureKl,
                Measure::kPhotometric,
                Measure::kGeometric,
                Measure::kFlow,
                Measure::kAlign};
  ASSERT_EQ(o.measures.bits, (1u << kMeasureCount) - 1) << "every measure is covered";
  o.normal_stride_px = GetParam();
  const DivergenceEngine engine(o);
  FrameSignature reference, current;
  ASSERT_EQ(engine.compute_signature(frames[0], reference), DivergenceStatus::kOk);
  // Warm-up: the first computation into each signature sizes its buffers.
  ASSERT_EQ(engine.compute_signature(frames[1], current), DivergenceStatus::kOk);

  // The motion measures with a predicted motion (flow; align's start) and with a gyro rate.
  MotionHint predicted;
  predicted.T_ref_cur = Eigen::Isometry3d::Identity();
  predicted.T_ref_cur->translation() = Eigen::Vector3d(0.01, 0.0, 0.0);
  MotionHint gyro;
  gyro.angular_rate_rad_s = Eigen::Vector3d(0.0, 0.3, 0.1);
  (void)engine.divergence(current, reference, predicted);

  double checksum = 0.0;
  int failures = 0;
  const long before = g_allocations.load();
  for (int i = 0; i < 24; ++i) {
    const Frame& f = frames[size_t(i) % frames.size()];
    if (engine.compute_signature(f, current) != DivergenceStatus::kOk) ++failures;
    const Divergence d = engine.divergence(current, reference, i % 2 ? predicted : gyro);
    if (!d.ok() || d.computed != o.measures) ++failures;
    const Divergence plain = engine.divergence(current, reference);
    if (!plain.ok()) ++failures;
    checksum += d.intensity + d.depth + d.intensity_emd + d.intensity_windowed +
                d.intensity_exposure + d.photometric + d.geometric + d.flow + d.align;
    if (i % 3 == 0) std::swap(current, reference);  // the frame was kept: it becomes the reference
  }
  const long allocations = g_allocations.load() - before;
  EXPECT_EQ(allocations, 0) << "heap allocations in 24 steady-state frames";
  EXPECT_EQ(failures, 0);
  EXPECT_GT(checksum, 0.0);  // the loop really computed something
}

INSTANTIATE_TEST_SUITE_P(Strides, SteadyState, ::testing::Values(1, 4));

TEST(AllocationCounter, CountsAllocations) {
  // Guards the test above against a counter that never counts.
  const long before = g_allocations.load();
  static std::vector<int>* volatile sink = nullptr;  // volatile: the compiler may not elide it
  sink = new std::vector<int>(100);
  delete sink;
  EXPECT_GE(g_allocations.load() - before, 2);
}

}  // namespace
}  // namespace slamadapt::runtime
