// One DSE sample in this process: MS parameters of the dropped stream, then the SLAM run and its
// objectives (see dse_runner.hpp for what each figure means).
#include <malloc.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <stdexcept>
#include <string>

#include "slamadapt/runtime/lab/dse_runner.hpp"
#include "slamadapt/runtime/sources/energy_meter.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/slam/factory.hpp"
#include "slamadapt/slam/metrics.hpp"
#include "slamadapt/slam/trajectory.hpp"

namespace slamadapt::runtime {

namespace {

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + double(ts.tv_nsec) * 1e-9;
}

/// Resets the process's peak-RSS high-water mark (Linux >= 4.0). False when not possible.
bool reset_peak_memory() {
  std::ofstream clear("/proc/self/clear_refs");
  if (!clear) return false;
  clear << "5";
  clear.flush();
  return static_cast<bool>(clear);
}

}  // namespace

DivergenceOptions SampleRunOptions::all_divergence_measures() {
  DivergenceOptions options;
  options.measures = MeasureSet{Measure::kIntensityKl, Measure::kDepthKl, Measure::kIntensityEmd,
                                Measure::kIntensityWindowedKl, Measure::kIntensityExposureKl};
  return options;
}

void SampleRunOptions::validate() const {
  if (pipeline.empty()) throw std::invalid_argument("dse: pipeline: empty name");
  if (!(cpu_power_w >= 0.0) || !std::isfinite(cpu_power_w)) {
    throw std::invalid_argument("dse: cpu_power_w must be a finite number >= 0");
  }
  if (!(max_lost_fraction >= 0.0 && max_lost_fraction <= 1.0)) {
    throw std::invalid_argument("dse: max_lost_fraction must be in [0, 1]");
  }
  divergence.validate();
}

std::vector<std::string> dse_measure_names(const DivergenceOptions& options) {
  std::vector<std::string> names;
  for (int m = 0; m < kMeasureCount; ++m) {
    if (options.measures.has(Measure(m))) names.emplace_back(to_string(Measure(m)));
  }
  return names;
}

LoadedStream load_stream(const std::string& uri, std::optional<std::int64_t> max_frames) {
  SourceOptions options;
  options.load_colour = false;
  options.max_frames = max_frames;
  std::unique_ptr<FrameSource> source = open_source(uri, options);
  LoadedStream stream;
  stream.uri = uri;
  stream.info = source->info();
  if (stream.info.frame_count) stream.frames.reserve(std::size_t(*stream.info.frame_count));
  while (!max_frames || std::int64_t(stream.frames.size()) < *max_frames) {
    Frame frame;
    const PullResult pulled = source->next(frame);
    if (pulled.status == PullStatus::kEnd) break;
    if (pulled.status == PullStatus::kFailed) {
      throw std::runtime_error(uri + ": source failed after " +
                               std::to_string(stream.frames.size()) + " frames: " + pulled.reason);
    }
    if (pulled.status == PullStatus::kSkipped) {
      ++stream.skipped;
      continue;
    }
    stream.frames.push_back(std::move(frame));
  }
  if (stream.frames.size() < 2) {
    throw std::runtime_error(uri + ": the DSE needs at least 2 frames, the source gave " +
                             std::to_string(stream.frames.size()));
  }
  return stream;
}

profiles::SampleRecord run_sample(const LoadedStream& stream, const profiles::SamplePoint& point,
                                  const SampleRunOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto sample_start = Clock::now();
  profiles::SampleRecord record;
  record.point = point;
  record.frames_in = std::int64_t(stream.frames.size());
  const auto finish = [&](std::string error) {
    record.ok = error.empty();
    record.error = std::move(error);
    record.wall_s = std::chrono::duration<double>(Clock::now() - sample_start).count();
    return record;
  };
  if (point.keep_every < 1) return finish("keep_every must be >= 1");
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < stream.frames.size(); i += std::size_t(point.keep_every)) {
    kept.push_back(i);
  }

  // MS parameters of the stream SLAM gets: divergence between consecutive kept frames.
  try {
    const DivergenceEngine engine(options.divergence);
    const std::vector<std::string> names = dse_measure_names(options.divergence);
    std::vector<Measure> measures;
    for (const std::string& n : names) measures.push_back(*parse_measure(n));
    std::vector<std::vector<double>> values(measures.size());
    FrameSignature reference, current;
    for (std::size_t k = 0; k < kept.size(); ++k) {
      (void)engine.compute_signature(stream.frames[kept[k]], current);
      if (k > 0) {
        const Divergence d = engine.divergence(current, reference);
        for (std::size_t m = 0; m < measures.size(); ++m) {
          if (const std::optional<double> v = d.value(measures[m])) values[m].push_back(*v);
        }
      }
      std::swap(reference, current);
    }
    for (std::size_t m = 0; m < measures.size(); ++m) {
      record.divergence[names[m]] = profiles::summarize(values[m]);
    }
  } catch (const std::exception& e) {
    return finish(std::string("divergence failed: ") + e.what());
  }

  // The SLAM run.
  // Hand memory freed by earlier samples of this worker back to the kernel first, so that the
  // baseline is not inflated by it and the sample's peak is not hidden in it (glibc).
  malloc_trim(0);
  const bool peak_reset = reset_peak_memory();
  const std::int64_t baseline_bytes = slam::current_memory_bytes();
  const double cpu_start = cpu_seconds();
  EnergyMeasurement energy(0.0);  // RAPL when readable; the model is applied below
  energy.start();
  double slam_ms = 0.0;
  double slam_cpu_ms = 0.0;
  slam::Trajectory gt, est;
  std::string error;
  try {
    std::unique_ptr<slam::Pipeline> pipeline = slam::make_pipeline(options.pipeline);
    const Frame& first = stream.frames[kept.front()];
    pipeline->start(point.params, first.T_world_cam_gt.value_or(Eigen::Isometry3d::Identity()));
    for (std::size_t i : kept) {
      const Frame& frame = stream.frames[i];
      const auto t0 = Clock::now();
      const double c0 = cpu_seconds();
      const slam::TrackResult result = pipeline->process(frame);
      slam_cpu_ms += (cpu_seconds() - c0) * 1e3;
      slam_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      ++record.frames_processed;
      if (result.status == slam::TrackingStatus::kLost) ++record.frames_lost;
      est.push_back(slam::StampedPose::from_isometry(frame.t_s, result.T_world_cam));
      if (frame.T_world_cam_gt) {
        gt.push_back(slam::StampedPose::from_isometry(frame.t_s, *frame.T_world_cam_gt));
      }
    }
  } catch (const slam::ParamError& e) {
    error = std::string("invalid parameters: ") + e.what();
  } catch (const std::exception& e) {
    error = "SLAM failed at frame " + std::to_string(record.frames_processed) + ": " + e.what();
  }
  record.cpu_s = cpu_seconds() - cpu_start;
  const double rapl_j = energy.joules();
  const bool rapl = std::string(energy.source()) == kEnergySourceRapl;
  if (peak_reset) {
    const std::int64_t peak = slam::peak_memory_bytes();
    record.memory_mb = double(std::max<std::int64_t>(0, peak - baseline_bytes)) / (1024.0 * 1024.0);
  }
  if (record.frames_processed > 0) {
    const double total_ms =
        options.time_clock == SampleRunOptions::Clock::kCpu ? slam_cpu_ms : slam_ms;
    record.time_per_frame_ms = total_ms / double(record.frames_processed);
    record.time_per_input_frame_ms = total_ms / double(record.frames_in);
    record.wall_per_frame_ms = slam_ms / double(record.frames_processed);
  }
  record.energy_j_per_frame =
      (rapl ? rapl_j : record.cpu_s * options.cpu_power_w) / double(record.frames_in);
  if (!error.empty()) return finish(error);

  try {
    if (gt.size() < 3) throw std::runtime_error("fewer than 3 frames with ground truth");
    record.ate_m = slam::compute_ate(gt, est).translation_m.rmse;
  } catch (const std::exception& e) {
    return finish(std::string("no ATE: ") + e.what());
  }
  if (double(record.frames_lost) > options.max_lost_fraction * double(record.frames_processed)) {
    return finish("tracking lost on " + std::to_string(record.frames_lost) + " of " +
                  std::to_string(record.frames_processed) + " frames");
  }
  return finish("");
}

}  // namespace slamadapt::runtime
