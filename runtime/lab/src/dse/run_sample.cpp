// One DSE sample in this process: MS parameters of the dropped stream, then the SLAM run and its
// objectives (see dse_runner.hpp for what each figure means).
#include <malloc.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "slamadapt/policies/divergence_statistic.hpp"
#include "slamadapt/runtime/core/gate_spec.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/lab/dse_runner.hpp"
#include "slamadapt/runtime/sources/energy_meter.hpp"
#include "slamadapt/runtime/lab/gate_eval.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/slam/factory.hpp"
#include "slamadapt/slam/metrics.hpp"
#include "slamadapt/slam/trajectory.hpp"

namespace slamadapt::runtime {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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

// What SLAM did with one frame it got.
struct KeptFrame {
  std::size_t position = 0;  ///< in LoadedStream::frames
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
  bool lost = false;
};

// The sample's SLAM run through the runtime: its budget gate at keep fraction 1 / keep_every picks
// the frames (offline: nothing dropped for lack of room, switching off, one profile = the
// sample's parameters, a full battery). Fills `kept`, the SLAM times and returns "" or an error.
std::string run_through_gate(const LoadedStream& stream, const profiles::SamplePoint& point,
                             const SampleRunOptions& options, std::vector<KeptFrame>& kept,
                             double& slam_ms, double& slam_cpu_ms) {
  RuntimeOptions ro = gate_eval_runtime_options();
  apply_gate_spec(options.gate, ro);
  ro.gate.budget.keep_fraction = 1.0 / double(point.keep_every);
  ro.block_when_full = true;
  ro.switching = false;
  ro.profile_keep_fractions = false;
  profiles::Profile profile;
  profile.name = "sample";
  profile.ms_bound = {std::numeric_limits<double>::infinity(),
                      std::numeric_limits<double>::infinity()};
  profile.params = point.params;
  Runtime rt(ro, slam::make_pipeline(options.pipeline), {profile}, make_fixed_battery(1.0));
  // Written on the notifier thread; read after stop() joined it.
  std::vector<FramePose> poses;
  poses.reserve(stream.frames.size());
  auto collector = std::make_shared<CallbackObserver>();
  collector->pose = [&poses](const FramePose& p) { poses.push_back(p); };
  rt.add_observer(collector);
  rt.start();
  for (const Frame& f : stream.frames) {
    Frame copy = f;
    if (rt.push(std::move(copy)) == PushResult::kRefused) break;  // stopped itself (fault)
  }
  const RunSummary summary = rt.stop(StopReason::kSourceEnded);
  if (summary.notices_dropped > 0) {
    return std::to_string(summary.notices_dropped) + " frame notices were dropped";
  }
  std::vector<std::size_t> position_of;  // frame index -> position (indices rise)
  for (const FramePose& p : poses) {
    const auto it = std::lower_bound(stream.frames.begin(), stream.frames.end(), p.index,
                                     [](const Frame& f, std::int64_t i) { return f.index < i; });
    if (it == stream.frames.end() || it->index != p.index) {
      return "pose of frame " + std::to_string(p.index) + " not in the stream";
    }
    KeptFrame k;
    k.position = std::size_t(it - stream.frames.begin());
    k.T_world_cam = p.T_world_cam;
    k.lost = p.status == PoseStatus::kLost || p.status == PoseStatus::kFailed;
    kept.push_back(k);
    if (std::isfinite(p.slam_ms)) slam_ms += p.slam_ms;
    if (std::isfinite(p.slam_cpu_ms)) slam_cpu_ms += p.slam_cpu_ms;
  }
  if (summary.stop_reason == StopReason::kSlamFault) {
    return "SLAM fault: " + summary.stop_detail;
  }
  return "";
}

// Relative pose error of the motion a -> b: translation (m) and rotation (deg).
std::pair<double, double> relative_error(const Eigen::Isometry3d& gt_a, const Eigen::Isometry3d& gt_b,
                                         const Eigen::Isometry3d& est_a,
                                         const Eigen::Isometry3d& est_b) {
  const Eigen::Isometry3d e = (gt_a.inverse() * gt_b).inverse() * (est_a.inverse() * est_b);
  const double cos_angle = std::clamp((e.rotation().trace() - 1.0) / 2.0, -1.0, 1.0);
  return {e.translation().norm(), std::acos(cos_angle) * 180.0 / M_PI};
}

// The run cut into windows of window_s of stream time (see dse_runner.hpp).
std::vector<profiles::WindowRecord> measure_windows(
    const LoadedStream& stream, const std::vector<KeptFrame>& kept,
    const std::vector<std::string>& measures,
    const std::vector<std::vector<double>>& kept_divergence,
    const std::vector<std::vector<double>>& consecutive_divergence, double window_s) {
  std::vector<profiles::WindowRecord> windows;
  if (stream.frames.empty() || kept.empty()) return windows;
  const double t0 = stream.frames.front().t_s;
  const double t_end = stream.frames.back().t_s;
  const auto window_of = [&](double t) { return std::int64_t(std::floor((t - t0) / window_s)); };
  const std::int64_t count = window_of(t_end) + 1;
  windows.resize(std::size_t(count));
  for (std::int64_t w = 0; w < count; ++w) windows[std::size_t(w)].t_begin_s = t0 + double(w) * window_s;
  for (const Frame& f : stream.frames) windows[std::size_t(window_of(f.t_s))].frames_in += 1;
  // The run-time statistic of every candidate, fed with each kept frame's divergence in order.
  const auto& candidates = profiles::window_statistic_candidates();
  const auto& strides = profiles::window_strides();
  std::vector<policies::RunningStatistic> running;
  for (std::size_t i = 0; i < strides.size() * measures.size(); ++i) {
    for (const auto& spec : candidates) running.emplace_back(spec);
  }
  std::vector<std::int64_t> first(std::size_t(count), -1), last(std::size_t(count), -1);
  for (std::size_t k = 0; k < kept.size(); ++k) {
    const Frame& frame = stream.frames[kept[k].position];
    profiles::WindowRecord& win = windows[std::size_t(window_of(frame.t_s))];
    const std::size_t w = std::size_t(window_of(frame.t_s));
    win.kept += 1;
    if (kept[k].lost) win.lost += 1;
    if (frame.T_world_cam_gt) {
      if (first[w] < 0) first[w] = std::int64_t(k);
      last[w] = std::int64_t(k);
    }
    if (k == 0) continue;  // the first kept frame has nothing to be compared with
    std::size_t r = 0;
    for (const auto stride : strides) {
      const auto& series =
          stride == policies::DivergenceStride::kKept ? kept_divergence : consecutive_divergence;
      for (std::size_t m = 0; m < measures.size(); ++m) {
        for (const auto& spec : candidates) {
          const double s = running[r++].push(series[m][k - 1]);
          if (std::isnan(s)) continue;
          const auto [slot, inserted] =
              win.statistic.try_emplace(profiles::window_statistic_key(measures[m], stride, spec), s);
          if (!inserted) slot->second = std::isnan(slot->second) ? s : std::max(slot->second, s);
        }
      }
    }
  }
  for (std::size_t w = 0; w < windows.size(); ++w) {
    profiles::WindowRecord& win = windows[w];
    // Every key present, NaN where the statistic took no value.
    for (const auto stride : strides) {
      for (const std::string& m : measures) {
        for (const auto& spec : candidates) {
          win.statistic.try_emplace(profiles::window_statistic_key(m, stride, spec), kNaN);
        }
      }
    }
    if (first[w] < 0 || first[w] == last[w]) continue;
    const KeptFrame& a = kept[std::size_t(first[w])];
    const KeptFrame& b = kept[std::size_t(last[w])];
    const auto [rpe_m, rpe_deg] = relative_error(*stream.frames[a.position].T_world_cam_gt,
                                                 *stream.frames[b.position].T_world_cam_gt,
                                                 a.T_world_cam, b.T_world_cam);
    win.rpe_m = rpe_m;
    win.rpe_deg = rpe_deg;
  }
  // A last window shorter than half the length is not a window of that length.
  if (windows.size() > 1 && t_end - windows.back().t_begin_s < 0.5 * window_s) windows.pop_back();
  return windows;
}

// Fixed-rate dropping: SLAM gets frames 0, k, 2k, ... of the stream (k = point.keep_every).
void run_fixed_rate(const LoadedStream& stream, const profiles::SamplePoint& point,
                    const SampleRunOptions& options, std::vector<KeptFrame>& kept,
                    double& slam_ms, double& slam_cpu_ms) {
  using Clock = std::chrono::steady_clock;
  std::unique_ptr<slam::Pipeline> pipeline = slam::make_pipeline(options.pipeline);
  const Frame& first = stream.frames.front();
  pipeline->start(point.params, first.T_world_cam_gt.value_or(Eigen::Isometry3d::Identity()));
  for (std::size_t i = 0; i < stream.frames.size(); i += std::size_t(point.keep_every)) {
    const Frame& frame = stream.frames[i];
    const auto t0 = Clock::now();
    const double c0 = cpu_seconds();
    const slam::TrackResult result = pipeline->process(frame);
    slam_cpu_ms += (cpu_seconds() - c0) * 1e3;
    slam_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    kept.push_back({i, result.T_world_cam, result.status == slam::TrackingStatus::kLost});
  }
}

// The sample's SLAM run, gated or at a fixed rate; "" or what went wrong.
std::string run_slam(const LoadedStream& stream, const profiles::SamplePoint& point,
                     const SampleRunOptions& options, bool gated, std::vector<KeptFrame>& kept,
                     double& slam_ms, double& slam_cpu_ms) {
  std::string error;
  try {
    if (gated) {
      error = run_through_gate(stream, point, options, kept, slam_ms, slam_cpu_ms);
    } else {
      run_fixed_rate(stream, point, options, kept, slam_ms, slam_cpu_ms);
    }
  } catch (const slam::ParamError& e) {
    error = std::string("invalid parameters: ") + e.what();
  } catch (const std::exception& e) {
    error = "SLAM failed at frame " + std::to_string(kept.size()) + ": " + e.what();
  }
  return error;
}

// Counts the kept and lost frames into `record` and builds the trajectories ATE compares.
void collect_trajectories(const LoadedStream& stream, const std::vector<KeptFrame>& kept,
                          profiles::SampleRecord& record, slam::Trajectory& gt,
                          slam::Trajectory& est) {
  for (const KeptFrame& k : kept) {
    const Frame& frame = stream.frames[k.position];
    ++record.frames_processed;
    if (k.lost) ++record.frames_lost;
    est.push_back(slam::StampedPose::from_isometry(frame.t_s, k.T_world_cam));
    if (frame.T_world_cam_gt) {
      gt.push_back(slam::StampedPose::from_isometry(frame.t_s, *frame.T_world_cam_gt));
    }
  }
}

// MS parameters of the stream SLAM got: divergence between consecutive kept frames (the
// switcher's input, stride kept), then the windows. "" or what went wrong.
std::string measure_divergence(const LoadedStream& stream, const std::vector<KeptFrame>& kept,
                               const SampleRunOptions& options, profiles::SampleRecord& record) {
  try {
    const DivergenceEngine engine(options.divergence);
    const std::vector<std::string> names = dse_measure_names(options.divergence);
    std::vector<Measure> measures;
    for (const std::string& n : names) measures.push_back(*parse_measure(n));
    std::vector<std::vector<double>> values(measures.size());     // finite values only
    // One per kept frame after the first: against the previous kept frame (stride kept) and
    // against the input frame before it (stride consecutive).
    std::vector<std::vector<double>> per_kept(measures.size());
    std::vector<std::vector<double>> per_consecutive(measures.size());
    FrameSignature reference, current, previous_input;
    for (std::size_t k = 0; k < kept.size(); ++k) {
      const std::size_t position = kept[k].position;
      (void)engine.compute_signature(stream.frames[position], current);
      if (k > 0) {
        const Divergence d = engine.divergence(current, reference);
        (void)engine.compute_signature(stream.frames[position - 1], previous_input);
        const Divergence c = engine.divergence(current, previous_input);
        for (std::size_t m = 0; m < measures.size(); ++m) {
          const std::optional<double> v = d.value(measures[m]);
          per_kept[m].push_back(v.value_or(kNaN));
          if (v) values[m].push_back(*v);
          per_consecutive[m].push_back(c.value(measures[m]).value_or(kNaN));
        }
      }
      std::swap(reference, current);
    }
    for (std::size_t m = 0; m < measures.size(); ++m) {
      record.divergence[names[m]] = profiles::summarize(values[m]);
    }
    record.windows =
        measure_windows(stream, kept, names, per_kept, per_consecutive, options.window_s);
  } catch (const std::exception& e) {
    return std::string("divergence failed: ") + e.what();
  }
  return "";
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
  if (!(window_s > 0.0) || !std::isfinite(window_s)) {
    throw std::invalid_argument("dse: window_s must be a finite number > 0");
  }
  if (!gate.empty()) check_budget_gate_spec(gate);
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
  const bool gated = !options.gate.empty();
  if (gated) record.keep_fraction = 1.0 / double(point.keep_every);

  // The SLAM run: fixed-rate dropping (frames 0, k, 2k, ...) or the runtime's budget gate.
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
  std::vector<KeptFrame> kept;
  kept.reserve(stream.frames.size());
  std::string error = run_slam(stream, point, options, gated, kept, slam_ms, slam_cpu_ms);
  slam::Trajectory gt, est;
  collect_trajectories(stream, kept, record, gt, est);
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

  const std::string divergence_error = measure_divergence(stream, kept, options, record);
  if (error.empty()) error = divergence_error;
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
