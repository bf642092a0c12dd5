// gate-eval's runs: the plan of comparisons, one offline Runtime run per row, and the index-range
// source that cuts a stream into segments.
#include "slamadapt/runtime/lab/gate_eval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "slamadapt/runtime/core/gate_spec.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/slam/metrics.hpp"
#include "slamadapt/slam/params.hpp"
#include "slamadapt/slam/trajectory.hpp"

namespace slamadapt::runtime {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string number_text(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return buffer;
}

/// K of the throttle at keep fraction F.
int throttle_every(double keep_fraction) {
  return std::max(1, int(std::lround(1.0 / keep_fraction)));  // validate(): fraction >= 1e-6
}

// --- the index-range source -------------------------------------------------------------------

class IndexRangeSource final : public FrameSource {
 public:
  IndexRangeSource(std::unique_ptr<FrameSource> inner, std::int64_t begin, std::int64_t end)
      : inner_(std::move(inner)), begin_(begin), end_(end), info_(inner_->info()) {
    if (info_.frame_count) {
      const std::int64_t stop = end_ < 0 ? *info_.frame_count : std::min(end_, *info_.frame_count);
      info_.frame_count = std::max<std::int64_t>(0, stop - begin_);
    }
    info_.description += ", frames [" + std::to_string(begin_) + ", " +
                         (end_ < 0 ? std::string("end") : std::to_string(end_)) + ")";
  }

  const SourceInfo& info() const override { return info_; }

  PullResult next(Frame& frame) override {
    if (ended_) return {PullStatus::kEnd, {}};
    for (;;) {
      PullResult r = inner_->next(frame);
      if (r.status == PullStatus::kEnd || r.status == PullStatus::kFailed) return r;
      if (r.status == PullStatus::kSkipped) {
        if (reached_begin_) {
          ++counters_.skipped;
          return r;
        }
        continue;  // a bad frame before the range is not part of this stream
      }
      const std::int64_t index = frame.index >= 0 ? frame.index : position_;
      ++position_;
      if (index < begin_) continue;
      reached_begin_ = true;
      if (end_ >= 0 && index >= end_) {
        ended_ = true;  // stop here: the frames after the range are never decoded
        return {PullStatus::kEnd, {}};
      }
      ++counters_.delivered;
      return r;
    }
  }

  SourceCounters counters() const override { return counters_; }

 private:
  std::unique_ptr<FrameSource> inner_;
  std::int64_t begin_;
  std::int64_t end_;
  SourceInfo info_;
  SourceCounters counters_;
  std::int64_t position_ = 0;
  bool reached_begin_ = false;
  bool ended_ = false;
};

// --- the plan ---------------------------------------------------------------------------------

struct Stream {
  int segment = 0;
  std::int64_t begin = 0;
  std::int64_t end = -1;
};

/// The rows to run, measurements empty, in the documented order.
std::vector<GateEvalRow> plan_rows(const GateEvalOptions& o, const std::vector<Stream>& streams) {
  std::vector<GateEvalRow> rows;
  for (const Stream& s : streams) {
    GateEvalRow base;
    base.segment = s.segment;
    base.begin = s.begin;
    base.end = s.end;
    GateEvalRow every = base;
    every.policy = "every";
    rows.push_back(every);
    for (const double f : o.keep_fractions) {
      const int k = throttle_every(f);
      // One row per phase: a throttle longer than the stream would be K rows that keep 0 or 1
      // frame each (1e-9: a billion rows), so it is refused, naming the smallest fraction; in a
      // segment shorter than K only the phases that fall in it are run.
      const std::int64_t length = s.end > s.begin ? s.end - s.begin : -1;
      if (s.segment == 0 && length > 0 && k > length) {
        throw std::invalid_argument(
            "GateEvalOptions.keep_fractions: " + number_text(f) + " is 1 frame in " +
            std::to_string(k) + ", more than the " + std::to_string(length) +
            " frames of the stream (the smallest keep fraction there is 1/" +
            std::to_string(length) + ")");
      }
      const int phases = length > 0 ? int(std::min<std::int64_t>(k, length)) : k;
      for (int p = 0; p < phases; ++p) {
        GateEvalRow r = base;
        r.policy = "throttle";
        r.keep_fraction = f;
        r.keep_every = k;
        r.phase = p;
        rows.push_back(r);
      }
      for (const std::string& gate : o.gates) {
        std::vector<double> factors{1.0};
        factors.insert(factors.end(), o.nearby_factors.begin(), o.nearby_factors.end());
        for (const double factor : factors) {
          GateEvalRow r = base;
          r.policy = gate;
          r.keep_fraction = f;
          r.budget_factor = factor;
          r.budget_keep_fraction = std::min(1.0, f * factor);
          rows.push_back(r);
        }
      }
    }
  }
  return rows;
}

/// The streams: the whole source, then the N segments [floor(i L / N), floor((i + 1) L / N)).
std::vector<Stream> plan_streams(const GateEvalOptions& o, const SourceInfo& info) {
  std::vector<Stream> streams;
  const std::optional<std::int64_t> length = info.frame_count;
  streams.push_back({0, 0, length ? *length : -1});
  if (o.segments <= 1) return streams;
  if (!length) {
    throw std::invalid_argument("GateEvalOptions.segments = " + std::to_string(o.segments) +
                                ": the source '" + o.source +
                                "' does not know its length; set max_frames or use segments = 1");
  }
  const std::int64_t n = o.segments;
  if (*length / n < 3) {
    throw std::invalid_argument("GateEvalOptions.segments = " + std::to_string(o.segments) + ": " +
                                std::to_string(*length) +
                                " frames leave fewer than 3 frames per segment");
  }
  for (std::int64_t i = 0; i < n; ++i) {
    streams.push_back({int(i + 1), i * *length / n, (i + 1) * *length / n});
  }
  return streams;
}

// --- one run ----------------------------------------------------------------------------------

RuntimeOptions options_for(const GateEvalOptions& o, const GateEvalRow& row) {
  RuntimeOptions r = o.runtime;
  r.block_when_full = true;  // offline: every frame gated, every kept frame processed
  r.switching = false;
  if (row.is_every()) {
    r.gate.mode = policies::GateMode::kEveryFrame;
  } else if (row.is_throttle()) {
    r.gate.mode = policies::GateMode::kFixedRate;
    r.gate.keep_every = row.keep_every;
    r.gate.keep_phase = row.phase;
  } else {
    apply_gate_spec(row.policy, r);  // a budget spec (validate() checked it)
    r.gate.budget.keep_fraction = row.budget_keep_fraction;
  }
  r.validate();
  return r;
}

/// ATE of the processed frames' poses against their ground truth, `slamadapt run`'s rule: a failed
/// frame has no pose (RunRecorder writes none), a lost one keeps the pipeline's last good pose.
void measure_ate(const std::vector<FramePose>& poses, GateEvalRow& row) {
  slam::Trajectory gt, est;
  gt.reserve(poses.size());
  est.reserve(poses.size());
  for (const FramePose& p : poses) {
    if (p.status == PoseStatus::kFailed) continue;
    est.push_back(slam::StampedPose::from_isometry(p.t_s, p.T_world_cam));
    if (p.has_ground_truth) gt.push_back(slam::StampedPose::from_isometry(p.t_s, p.T_world_cam_gt));
  }
  if (gt.empty()) {
    row.ate_note = est.empty() ? "no frame was processed" : "the source has no ground truth";
    return;
  }
  try {
    const slam::AteResult ate = slam::compute_ate(gt, est);
    row.ate_rmse_m = ate.translation_m.rmse;
    row.ate_pairs = ate.translation_m.count;
  } catch (const slam::MetricsError& e) {
    row.ate_note = e.what();
  }
}

void run_row(const GateEvalOptions& o, GateEvalRow& row) {
  const auto t0 = std::chrono::steady_clock::now();
  const RuntimeOptions ro = options_for(o, row);

  SourceOptions so;
  so.load_colour = false;  // the runtime and the built-in SLAM use intensity and depth only
  so.max_frames = o.max_frames;
  std::unique_ptr<FrameSource> source = open_source(o.source, so);
  if (row.segment > 0) source = make_index_range_source(std::move(source), row.begin, row.end);

  std::vector<profiles::Profile> profile_list;
  if (!o.params.empty()) {
    profiles::Profile p;
    p.name = "default";
    p.ms_bound = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
    p.params = o.params;  // the runtime merges them over the pipeline's defaults
    profile_list.push_back(std::move(p));
  }
  Runtime rt(ro, slam::make_pipeline(o.pipeline), std::move(profile_list), make_fixed_battery(1.0));

  // Written on the notifier thread only; read after run_source's stop() joined it.
  std::vector<FramePose> poses;
  if (const auto n = source->info().frame_count)
    poses.reserve(std::size_t(std::max<std::int64_t>(0, *n)));
  auto collector = std::make_shared<CallbackObserver>();
  collector->pose = [&poses](const FramePose& p) { poses.push_back(p); };
  rt.add_observer(collector);

  const RunSummary summary = rt.run_source(*source);
  if (summary.stop_reason == StopReason::kSourceFailed) {
    throw std::runtime_error("gate-eval: source '" + o.source + "' failed during the run '" +
                             describe(row, o.segments) + "': " + summary.stop_detail);
  }
  const FrameCounters& c = summary.counters;
  row.frames_in = c.frames_in;
  row.kept = c.kept_by_gate;
  row.processed = c.processed;
  row.lost = c.tracking_lost;
  row.slam_s = summary.slam_ms.total_ms * 1e-3;
  if (summary.stop_reason == StopReason::kSlamFault) {
    // Poses of part of the stream would flatter the run: no ATE.
    row.ate_note = "the run stopped on a SLAM fault: " + summary.stop_detail;
  } else if (summary.notices_dropped > 0) {
    row.ate_note = std::to_string(summary.notices_dropped) + " frame notices were dropped";
  } else {
    measure_ate(poses, row);
  }
  row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

// --- public -----------------------------------------------------------------------------------

void check_budget_gate_spec(std::string_view spec) {
  RuntimeOptions o;
  apply_gate_spec(spec, o);
  if (o.gate.mode != policies::GateMode::kBudget) {
    throw std::invalid_argument("gate '" + std::string(spec) +
                                "': gate-eval compares gates held at a keep budget; expected "
                                "budget[:M1+M2...], e.g. budget:photometric");
  }
}

double GateEvalRow::kept_fraction() const {
  return frames_in > 0 ? double(kept) / double(frames_in) : kNaN;
}

std::string format_keep_fraction(double f) {
  if (f > 0.0 && std::isfinite(f)) {
    const double k = 1.0 / f;
    if (std::abs(k - std::round(k)) < 1e-9) return "1/" + std::to_string(std::lround(k));
  }
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", f);
  return buffer;
}

std::string describe(const GateEvalRow& row, int segments) {
  std::string s;
  if (row.segment > 0) {
    s = "segment " + std::to_string(row.segment) + "/" + std::to_string(segments) + " ";
  }
  if (row.is_every()) return s + "every";
  if (row.is_throttle()) {
    return s + "throttle K=" + std::to_string(row.keep_every) + " P=" + std::to_string(row.phase);
  }
  s += row.policy + " F=" + format_keep_fraction(row.keep_fraction);
  if (row.budget_factor != 1.0) s += "x" + number_text(row.budget_factor);
  return s;
}

RuntimeOptions gate_eval_runtime_options() {
  RuntimeOptions o;
  o.gate.backlog_weight = 0.0;
  o.gate.budget.backlog_weight = 0.0;
  o.slam_watchdog_timeout_s = kGateEvalWatchdogS;
  return o;
}

void GateEvalOptions::validate() const {
  std::vector<std::string> problems;
  if (source.empty())
    problems.push_back("GateEvalOptions.source: empty (a source string is required)");
  if (keep_fractions.empty()) problems.push_back("GateEvalOptions.keep_fractions: empty");
  for (const double f : keep_fractions) {
    if (!(f > 0.0 && f <= 1.0)) {
      problems.push_back("GateEvalOptions.keep_fractions: " + number_text(f) +
                         " is outside (0, 1]");
    } else if (f < 1e-6) {
      problems.push_back("GateEvalOptions.keep_fractions: " + number_text(f) +
                         " is below 1e-6 (a throttle of more than a million phases)");
    }
  }
  for (const double f : nearby_factors) {
    if (!(f > 0.0) || !std::isfinite(f)) {
      problems.push_back("GateEvalOptions.nearby_factors: " + number_text(f) +
                         " must be finite and > 0");
    } else if (f == 1.0) {
      problems.push_back("GateEvalOptions.nearby_factors: 1 is the budget itself (always run)");
    }
  }
  for (const std::string& g : gates) {
    try {
      check_budget_gate_spec(g);
    } catch (const std::invalid_argument& e) {
      problems.push_back(std::string("GateEvalOptions.gates: ") + e.what());
    }
  }
  if (segments < 1) {
    problems.push_back("GateEvalOptions.segments = " + std::to_string(segments) + ": must be >= 1");
  }
  if (max_frames && *max_frames < 1) {
    problems.push_back("GateEvalOptions.max_frames = " + std::to_string(*max_frames) +
                       ": must be >= 1 (unset for all frames)");
  }
  if (pipeline.empty()) problems.push_back("GateEvalOptions.pipeline: empty");
  try {
    runtime.validate();
  } catch (const std::invalid_argument& e) {
    problems.push_back(std::string("GateEvalOptions.runtime: ") + e.what());
  }
  if (problems.empty()) return;
  std::string message;
  for (const auto& p : problems) message += (message.empty() ? "" : "\n") + p;
  throw std::invalid_argument(message);
}

std::vector<GateEvalRow> run_gate_eval(const GateEvalOptions& options) {
  options.validate();
  {
    // Bad parameters are an error before the first run, not in the middle of the evaluation.
    const std::unique_ptr<slam::Pipeline> probe = slam::make_pipeline(options.pipeline);
    slam::validate_params(probe->describe_params(), options.params, options.pipeline);
  }
  SourceOptions so;
  so.load_colour = false;
  so.max_frames = options.max_frames;
  const SourceInfo info = open_source(options.source, so)->info();

  std::vector<GateEvalRow> rows = plan_rows(options, plan_streams(options, info));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    run_row(options, rows[i]);
    if (options.progress) options.progress(i + 1, rows.size(), rows[i]);
  }
  return rows;
}

std::unique_ptr<FrameSource> make_index_range_source(std::unique_ptr<FrameSource> inner,
                                                     std::int64_t begin,
                                                     std::int64_t end) {
  if (!inner) throw std::invalid_argument("make_index_range_source: no source");
  if (begin < 0 || (end >= 0 && end <= begin)) {
    throw std::invalid_argument("make_index_range_source: range [" + std::to_string(begin) + ", " +
                                std::to_string(end) +
                                ") is empty or negative (need 0 <= begin < end, or end < 0)");
  }
  return std::make_unique<IndexRangeSource>(std::move(inner), begin, end);
}

}  // namespace slamadapt::runtime
