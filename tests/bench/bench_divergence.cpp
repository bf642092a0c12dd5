// Divergence benchmarks on real 640x480 TUM fr1_rpy frames (see docs/BENCHMARKS.md, "Divergence").
//
// Each iteration is one frame on the frame path: compute the current frame's signature and its
// divergence against a reference signature computed beforehand (the reference is kept while it is
// the reference, so its cost is not per frame). The exact reference works from both images, as the
// oracle does. The naive pipeline is what one would write with PCL: an organised cloud, PCL's
// integral-image normals at every pixel, and brute-force soft binning over all sphere bins.
//
//   bench_divergence --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Data folder: $SLAMADAPT_DATA_DIR/tum_fr1_rpy (default ../shared/data beside the checkout).
// The motion measures (BM_LowResLevel .. BM_EveryMeasureFast) are split into the shared level,
// the signature, and divergence() alone, so that each measure's own cost can be read off; the
// motion hint is the ground-truth motion relative to the reference frame.
#include <benchmark/benchmark.h>
#include <pcl/features/integral_image_normal.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "slamadapt/runtime/divergence/divergence.hpp"
#include "slamadapt/runtime/divergence/divergence_exact.hpp"
#include "slamadapt/runtime/sources/sources.hpp"

namespace {

using namespace slamadapt;
using namespace slamadapt::runtime;

constexpr int kFrames = 16;

std::filesystem::path data_dir() {
  if (const char* env = std::getenv("SLAMADAPT_DATA_DIR"); env != nullptr && *env != '\0')
    return env;
  return std::filesystem::path(SLAMADAPT_DEFAULT_DATA_DIR);
}

/// Frames 100.. of fr1_rpy (fast rotation), loaded once.
const std::vector<Frame>& frames() {
  static const std::vector<Frame> loaded = [] {
    SourceOptions so;
    so.load_colour = false;
    auto source = open_source("tum:" + (data_dir() / "tum_fr1_rpy").string(), so);
    std::vector<Frame> out;
    Frame f;
    int index = 0;
    while (int(out.size()) < kFrames + 1 && source->next(f).status == PullStatus::kFrame) {
      if (index++ >= 100) out.push_back(f);
    }
    if (int(out.size()) < kFrames + 1) throw std::runtime_error("fr1_rpy: not enough frames");
    return out;
  }();
  return loaded;
}

DivergenceOptions options_for(MeasureSet measures, int stride = 4) {
  DivergenceOptions o;
  o.measures = measures;
  o.normal_stride_px = stride;
  return o;
}

/// The ground-truth motion of frame i relative to frame 0 as a hint (what SLAM's prediction gives).
const std::vector<MotionHint>& hints() {
  static const std::vector<MotionHint> made = [] {
    const auto& fs = frames();
    std::vector<MotionHint> out(fs.size());
    for (size_t i = 0; i < fs.size(); ++i) {
      if (fs[i].T_world_cam_gt && fs[0].T_world_cam_gt) {
        out[i].T_ref_cur = fs[0].T_world_cam_gt->inverse() * *fs[i].T_world_cam_gt;
      }
    }
    return out;
  }();
  return made;
}

/// Fast path: signature of frame i + divergence against the reference (frame 0), with the
/// ground-truth motion as the hint when `with_hint`.
void run_fast(benchmark::State& state, const DivergenceOptions& o, bool with_hint = false) {
  const auto& fs = frames();
  const auto& hs = hints();
  const DivergenceEngine engine(o);
  FrameSignature reference, current;
  if (engine.compute_signature(fs[0], reference) != DivergenceStatus::kOk) {
    state.SkipWithError("reference signature failed");
    return;
  }
  size_t i = 1;
  for (auto _ : state) {
    (void)engine.compute_signature(fs[i], current);
    const Divergence d = engine.divergence(current, reference, with_hint ? hs[i] : MotionHint{});
    benchmark::DoNotOptimize(d);
    i = i % kFrames + 1;
  }
  state.counters["normals"] = current.normal_count();
}

/// Only the per-frame signature (for the motion measures: the shared low-res level and what the
/// measure adds to it).
void run_signature(benchmark::State& state, const DivergenceOptions& o) {
  const auto& fs = frames();
  const DivergenceEngine engine(o);
  FrameSignature current;
  size_t i = 1;
  for (auto _ : state) {
    (void)engine.compute_signature(fs[i], current);
    benchmark::DoNotOptimize(current.low_res().grey.data());
    i = i % kFrames + 1;
  }
}

/// Only divergence() on signatures computed beforehand: what a measure costs once the level exists.
void run_divergence(benchmark::State& state, const DivergenceOptions& o, bool with_hint) {
  const auto& fs = frames();
  const auto& hs = hints();
  const DivergenceEngine engine(o);
  std::vector<FrameSignature> sigs(fs.size());
  for (size_t k = 0; k < fs.size(); ++k) (void)engine.compute_signature(fs[k], sigs[k]);
  size_t i = 1;
  double iterations = 0.0;
  for (auto _ : state) {
    const Divergence d = engine.divergence(sigs[i], sigs[0], with_hint ? hs[i] : MotionHint{});
    benchmark::DoNotOptimize(d);
    iterations += d.align_iterations;
    i = i % kFrames + 1;
  }
  state.counters["align_iterations"] =
      benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}

void BM_IntensityFast(benchmark::State& state) {
  run_fast(state, options_for({Measure::kIntensityKl}));
}
void BM_DepthFast(benchmark::State& state) {
  run_fast(state, options_for({Measure::kDepthKl}, int(state.range(0))));
}
/// The same with the baseline depth kernel (2 doubles at a time) even where AVX2 is available: what
/// a CPU without AVX2 (or a non-x86 one) runs.
void BM_DepthFastBaseline(benchmark::State& state) {
  DivergenceOptions o = options_for({Measure::kDepthKl}, int(state.range(0)));
  o.use_avx2 = false;
  run_fast(state, o);
}
void BM_BothFast(benchmark::State& state) {
  run_fast(state, options_for({Measure::kIntensityKl, Measure::kDepthKl}));
}
void BM_AllMeasuresFast(benchmark::State& state) {
  run_fast(state,
           options_for({Measure::kIntensityKl,
                        Measure::kDepthKl,
                        Measure::kIntensityEmd,
                        Measure::kIntensityWindowedKl,
                        Measure::kIntensityExposureKl}));
}

// --- motion measures (docs/divergence.md, "Cost") ---
void BM_LowResLevel(benchmark::State& state) {
  // Photometric adds nothing to the signature: this is the shared level alone.
  run_signature(state, options_for({Measure::kPhotometric}));
}
void BM_AlignSignature(benchmark::State& state) {
  run_signature(state, options_for({Measure::kAlign}));
}
void BM_PhotometricFast(benchmark::State& state) {
  run_fast(state, options_for({Measure::kPhotometric}));
}
void BM_GeometricFast(benchmark::State& state) {
  run_fast(state, options_for({Measure::kGeometric}));
}
void BM_FlowFast(benchmark::State& state) { run_fast(state, options_for({Measure::kFlow}), true); }
void BM_AlignFast(benchmark::State& state) { run_fast(state, options_for({Measure::kAlign})); }
void BM_PhotometricDivergence(benchmark::State& state) {
  run_divergence(state, options_for({Measure::kPhotometric}), false);
}
void BM_GeometricDivergence(benchmark::State& state) {
  run_divergence(state, options_for({Measure::kGeometric}), false);
}
void BM_FlowDivergence(benchmark::State& state) {
  run_divergence(state, options_for({Measure::kFlow}), true);
}
/// Align from the identity (no hint) and from the ground-truth motion (a perfect prediction).
void BM_AlignDivergence(benchmark::State& state) {
  run_divergence(state, options_for({Measure::kAlign}), state.range(0) != 0);
}
void BM_AlignFullLevelDivergence(benchmark::State& state) {
  DivergenceOptions o = options_for({Measure::kAlign});
  o.align_half_resolution = false;
  run_divergence(state, o, false);
}
void BM_MotionMeasuresFast(benchmark::State& state) {
  run_fast(
      state,
      options_for({Measure::kPhotometric, Measure::kGeometric, Measure::kFlow, Measure::kAlign}),
      true);
}
void BM_EveryMeasureFast(benchmark::State& state) {
  run_fast(state,
           options_for({Measure::kIntensityKl,
                        Measure::kDepthKl,
                        Measure::kIntensityEmd,
                        Measure::kIntensityWindowedKl,
                        Measure::kIntensityExposureKl,
                        Measure::kPhotometric,
                        Measure::kGeometric,
                        Measure::kFlow,
                        Measure::kAlign}),
           true);
}

void run_exact(benchmark::State& state, const DivergenceOptions& o) {
  const auto& fs = frames();
  size_t i = 1;
  for (auto _ : state) {
    const Divergence d = exact::divergence(fs[i], fs[0], o);
    benchmark::DoNotOptimize(d);
    i = i % kFrames + 1;
  }
}
void BM_IntensityExact(benchmark::State& state) {
  run_exact(state, options_for({Measure::kIntensityKl}));
}
void BM_DepthExact(benchmark::State& state) {
  run_exact(state, options_for({Measure::kDepthKl}, int(state.range(0))));
}

/// Naive: PCL integral-image normals at every pixel + brute-force binning of the current frame; the
/// reference histogram is computed once beforehand, like the fast path's reference signature.
std::vector<double> naive_histogram(const Frame& f,
                                    const SphereBinLayout& layout,
                                    double alpha,
                                    pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud,
                                    pcl::PointCloud<pcl::Normal>& normals) {
  const Intrinsics& k = f.intrinsics;
  cloud->width = std::uint32_t(f.depth_m.width);
  cloud->height = std::uint32_t(f.depth_m.height);
  cloud->is_dense = false;
  cloud->points.resize(f.depth_m.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < f.depth_m.height; ++v) {
    for (int u = 0; u < f.depth_m.width; ++u) {
      const float z = f.depth_m(u, v);
      pcl::PointXYZ& p = cloud->points[size_t(v) * size_t(f.depth_m.width) + size_t(u)];
      if (valid_depth(z)) {
        p.x = float((u - k.cx) / k.fx) * z;
        p.y = float((v - k.cy) / k.fy) * z;
        p.z = z;
      } else {
        p.x = p.y = p.z = nan;
      }
    }
  }
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setNormalEstimationMethod(ne.AVERAGE_3D_GRADIENT);
  ne.setMaxDepthChangeFactor(0.02f);
  ne.setNormalSmoothingSize(10.0f);
  ne.setInputCloud(cloud);
  ne.compute(normals);
  std::vector<Eigen::Vector3d> ns;
  ns.reserve(normals.size());
  for (size_t idx = 0; idx < normals.size(); ++idx) {
    const pcl::Normal& n = normals[idx];
    if (!std::isfinite(n.normal_x)) continue;
    Eigen::Vector3d d(n.normal_x, n.normal_y, n.normal_z);
    const pcl::PointXYZ& p = cloud->points[idx];
    if (d.dot(Eigen::Vector3d(p.x, p.y, p.z)) > 0) d = -d;  // towards the camera
    ns.push_back(d.normalized());
  }
  return exact::sphere_histogram(ns, layout, alpha);
}

void BM_DepthNaivePcl(benchmark::State& state) {
  const auto& fs = frames();
  const DivergenceOptions o;
  const SphereBinLayout layout = SphereBinLayout::make(o.sphere_rings);
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::Normal> normals;
  const std::vector<double> reference =
      naive_histogram(fs[0], layout, o.influence_angle(), cloud, normals);
  size_t i = 1;
  for (auto _ : state) {
    const std::vector<double> h =
        naive_histogram(fs[i], layout, o.influence_angle(), cloud, normals);
    const double kl = exact::smoothed_kl(h, reference, o.depth_smoothing);
    benchmark::DoNotOptimize(kl);
    i = i % kFrames + 1;
  }
}

BENCHMARK(BM_IntensityFast)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IntensityExact)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DepthFast)->Arg(4)->Arg(2)->Arg(1)->ArgName("stride")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DepthFastBaseline)->Arg(4)->ArgName("stride")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DepthExact)->Arg(4)->Arg(1)->ArgName("stride")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DepthNaivePcl)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BothFast)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AllMeasuresFast)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LowResLevel)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AlignSignature)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhotometricFast)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GeometricFast)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FlowFast)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AlignFast)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhotometricDivergence)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GeometricDivergence)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FlowDivergence)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AlignDivergence)->Arg(0)->Arg(1)->ArgName("hint")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AlignFullLevelDivergence)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MotionMeasuresFast)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EveryMeasureFast)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
