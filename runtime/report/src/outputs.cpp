// RunRecorder (streams a run's files), accuracy evaluation and the summary JSON.
#include "slamadapt/runtime/report/outputs.hpp"
#include "slamadapt/runtime/report/json_forms.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "slamadapt/slam/metrics.hpp"
#include "slamadapt/slam/trajectory.hpp"

namespace slamadapt::runtime {

namespace {

/// A number for CSV: empty for NaN (a reader then sees "missing", not a fake zero).
void put_number(std::string& out, double v) {
  if (std::isnan(v)) return;
  append_format(out, "%.6g", v);
}

void put_pose_line(OutputFile& out, double t_s, const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.rotation());
  const Eigen::Vector3d t = T.translation();
  append_format(out.buffer(), "%.6f %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n", t_s, t.x(), t.y(), t.z(),
                q.x(), q.y(), q.z(), q.w());
}

std::int64_t steady_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

nlohmann::json number_or_null(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

nlohmann::json stats_json(const LatencyStats& s) {
  return {{"count", s.count},          {"mean", number_or_null(s.mean_ms)},
          {"p50", number_or_null(s.p50_ms)}, {"p99", number_or_null(s.p99_ms)},
          {"max", number_or_null(s.max_ms)}, {"total", number_or_null(s.total_ms)}};
}

}  // namespace

RunOutputPaths RunOutputPaths::in(const std::string& dir) {
  const std::filesystem::path d(dir);
  RunOutputPaths p;
  p.dir = dir;
  p.trajectory = (d / "trajectory.txt").string();
  p.groundtruth = (d / "groundtruth.txt").string();
  p.frames_csv = (d / "frames.csv").string();
  p.events_jsonl = (d / "events.jsonl").string();
  p.summary_json = (d / "summary.json").string();
  p.plot_png = (d / "plot.png").string();
  return p;
}

RunRecorder::RunRecorder(RunOutputPaths paths) : paths_(std::move(paths)) {
  lock_ = std::make_unique<FolderLock>(paths_.dir, "this run");
  // An earlier run's summary and plot would stand beside this run's frames until this one writes
  // its own (and for ever when it is killed first or runs with --no-plot).
  for (const std::string& stale : {paths_.summary_json, paths_.plot_png}) {
    if (stale.empty()) continue;
    std::error_code ec;
    std::filesystem::remove(stale, ec);
    if (ec) throw std::runtime_error(stale + ": cannot remove the earlier run's file: " + ec.message());
  }
  trajectory_ = std::make_unique<OutputFile>(paths_.trajectory);
  groundtruth_ = std::make_unique<OutputFile>(paths_.groundtruth);
  frames_ = std::make_unique<OutputFile>(paths_.frames_csv);
  events_ = std::make_unique<OutputFile>(paths_.events_jsonl);
  trajectory_->append("# slamadapt run: estimated T_world_cam of processed frames (TUM format)\n");
  groundtruth_->append("# slamadapt run: ground truth of the processed frames (TUM format)\n");
  frames_->append(kFramesCsvHeader);
  frames_->append("\n");
  for (OutputFile* f : {trajectory_.get(), groundtruth_.get(), frames_.get()}) (void)f->flush();
  last_flush_ns_ = steady_now_ns();
}

RunRecorder::~RunRecorder() { finish(); }

void RunRecorder::on_decision(const FrameDecision& d) {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  if (d.reason == DecisionReason::kSlamQueueFull || d.reason == DecisionReason::kRuntimeStopped) {
    for (auto& row : pending_) {
      if (row.decision.sequence == d.sequence) {
        row.decision.kept = false;
        row.decision.reason = d.reason;
        row.complete = true;
        flush_complete_rows();
        return;
      }
    }
  }
  Row row;
  row.decision = d;
  row.gate_reason = d.reason;
  row.complete = !d.kept;
  pending_.push_back(row);
  peak_pending_ = std::max(peak_pending_, pending_.size());
  flush_complete_rows();
}

void RunRecorder::on_pose(const FramePose& p) {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  if (p.status != PoseStatus::kFailed) {
    put_pose_line(*trajectory_, p.t_s, p.T_world_cam);
    ++poses_;
    if (p.has_ground_truth) {
      put_pose_line(*groundtruth_, p.t_s, p.T_world_cam_gt);
      ++gt_;
    }
  }
  Row* row = nullptr;
  for (auto& r : pending_) {
    if (r.decision.sequence == p.sequence) {
      row = &r;
      break;
    }
  }
  if (row == nullptr) {  // its decision notice was dropped (slow observer): keep what we know
    Row r;
    r.decision.sequence = p.sequence;
    r.decision.index = p.index;
    r.decision.t_s = p.t_s;
    r.decision.kept = true;
    r.decision.active_profile = p.profile;
    r.gate_reason = DecisionReason::kFirstFrame;
    pending_.push_back(r);
    row = &pending_.back();
  }
  row->has_pose = true;
  row->pose_status = p.status;
  row->slam_ms = p.slam_ms;
  row->pose_latency_ms = p.pose_latency_ms;
  row->energy_j = p.energy_j;
  row->inlier_fraction = p.inlier_fraction;
  row->residual_m = p.residual_m;
  row->complete = true;
  flush_complete_rows();
}

void RunRecorder::on_event(const AdaptationEvent& e) {
  const std::string line = event_json(e);
  std::lock_guard lock(mutex_);
  if (finished_) return;
  events_->append(line);
  events_->append("\n");
  (void)events_->flush();  // events are rare; a crash should still leave them on disk
}

void RunRecorder::on_state(const RuntimeState& s) {
  std::lock_guard lock(mutex_);
  last_state_ = s;
  // States come at least every RuntimeOptions::state_period_s even when no frame does (a source
  // waiting in a gap): what is buffered still reaches the disk.
  if (!finished_) flush_files_if_due();
}

void RunRecorder::flush_complete_rows() {
  // Rows leave in arrival order; a kept frame waits for its pose. A bound on the wait protects
  // memory if a pose never comes (it would only be missing its SLAM columns).
  while (!pending_.empty() && (pending_.front().complete || pending_.size() > 4096)) {
    write_row(pending_.front());
    pending_.pop_front();
  }
  flush_files_if_due();
}

void RunRecorder::flush_files_if_due() {
  const std::int64_t now = steady_now_ns();
  if (double(now - last_flush_ns_) < kRecorderFlushPeriodS * 1e9) return;
  last_flush_ns_ = now;
  // The trajectories first: a row of frames.csv never names a pose that is not on disk yet.
  for (OutputFile* f : {trajectory_.get(), groundtruth_.get(), frames_.get()}) (void)f->flush();
}

void RunRecorder::write_row(const Row& r) {
  const FrameDecision& d = r.decision;
  std::string& o = frames_->buffer();
  if (!frames_->ok()) return;
  append_format(o, "%llu,%lld,%.6f,", static_cast<unsigned long long>(d.sequence),
                static_cast<long long>(d.index), d.t_s);
  put_number(o, d.delta_I);
  o += ',';
  put_number(o, d.delta_D);
  o += ',';
  put_number(o, d.delta_I_consecutive);
  o += ',';
  put_number(o, d.delta_D_consecutive);
  o += ',';
  put_number(o, d.tau_I);
  o += ',';
  put_number(o, d.tau_D);
  o += ',';
  put_number(o, d.battery_soc);
  o.append(",").append(d.kept ? "kept" : "dropped").append(",").append(to_string(d.reason));
  o.append(",").append(to_string(r.gate_reason)).append(",").append(d.active_profile.view());
  o += ',';
  put_number(o, d.decision_latency_ms);
  o += ',';
  put_number(o, d.gate_work_ms);
  o += ',';
  if (r.has_pose) o.append(to_string(r.pose_status));
  o += ',';
  put_number(o, r.slam_ms);
  o += ',';
  put_number(o, r.pose_latency_ms);
  o += ',';
  put_number(o, r.energy_j);
  o += ',';
  put_number(o, d.gate_measure);
  o += ',';
  put_number(o, d.gate_tau);
  o += ',';
  put_number(o, d.keep_fraction);
  o += ',';
  put_number(o, r.inlier_fraction);
  o += ',';
  put_number(o, r.residual_m);
  o += ',';
  put_number(o, d.switch_stat_I);
  o += ',';
  put_number(o, d.switch_stat_D);
  // An unbounded profile (no ms_bound) leaves the bound cells empty.
  o += ',';
  if (std::isfinite(d.bound_I)) put_number(o, d.bound_I);
  o += ',';
  if (std::isfinite(d.bound_D)) put_number(o, d.bound_D);
  o += '\n';
  ++rows_;
}

void RunRecorder::finish() {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  while (!pending_.empty()) {
    write_row(pending_.front());
    pending_.pop_front();
  }
  finished_ = true;
  for (OutputFile* f : {trajectory_.get(), groundtruth_.get(), frames_.get(), events_.get()}) {
    (void)f->close();
  }
}

std::vector<std::string> RunRecorder::write_errors() const {
  std::lock_guard lock(mutex_);
  std::vector<std::string> errors;
  for (const OutputFile* f : {trajectory_.get(), groundtruth_.get(), frames_.get(), events_.get()}) {
    if (!f->ok()) errors.push_back(f->error());
  }
  return errors;
}

std::uint64_t RunRecorder::rows_written() const {
  std::lock_guard lock(mutex_);
  return rows_;
}
std::uint64_t RunRecorder::poses_written() const {
  std::lock_guard lock(mutex_);
  return poses_;
}
std::uint64_t RunRecorder::ground_truth_written() const {
  std::lock_guard lock(mutex_);
  return gt_;
}
std::size_t RunRecorder::peak_pending_rows() const {
  std::lock_guard lock(mutex_);
  return peak_pending_;
}
RuntimeState RunRecorder::last_state() const {
  std::lock_guard lock(mutex_);
  return last_state_;
}

AccuracyResult evaluate_accuracy(const RunOutputPaths& paths) {
  AccuracyResult r;
  try {
    const slam::Trajectory gt = slam::read_tum_trajectory(paths.groundtruth);
    const slam::Trajectory est = slam::read_tum_trajectory(paths.trajectory);
    if (gt.empty()) {
      r.why_not = "the source has no ground truth";
      return r;
    }
    const slam::AteResult ate = slam::compute_ate(gt, est);
    r.available = true;
    r.ate_pairs = ate.translation_m.count;
    r.ate_rmse_m = ate.translation_m.rmse;
    r.ate_mean_m = ate.translation_m.mean;
    r.ate_max_m = ate.translation_m.max;
    try {
      const slam::RpeResult rpe = slam::compute_rpe(gt, est);
      r.rpe_pairs = rpe.translation_m.count;
      r.rpe_rmse_m = rpe.translation_m.rmse;
      r.rpe_rot_rmse_deg = rpe.rotation_deg.rmse;
    } catch (const std::exception&) {
      r.rpe_pairs = 0;  // too few poses for RPE; ATE stands
    }
  } catch (const std::exception& e) {
    r.available = false;
    r.why_not = e.what();
  }
  return r;
}

std::string summary_json_text(const RunSummary& s, const AccuracyResult& a,
                              const std::vector<profiles::Profile>& profiles,
                              const std::string& extra) {
  const FrameCounters& c = s.counters;
  nlohmann::json j;
  j["stop_reason"] = std::string(to_string(s.stop_reason));
  j["stop_detail"] = s.stop_detail;
  j["frames"] = {{"in", c.frames_in},
                 {"kept", c.kept_by_gate},
                 {"processed", c.processed},
                 {"dropped",
                  {{"below_threshold", c.dropped_below_threshold},
                   {"input_queue_full", c.dropped_input_queue_full},
                   {"slam_queue_full", c.dropped_slam_queue_full},
                   {"invalid_frame", c.dropped_invalid},
                   {"fixed_rate", c.dropped_fixed_rate},
                   {"runtime_stopped", c.dropped_runtime_stopped}}},
                 {"source_skipped", c.source_skipped},
                 {"slam_failures", c.slam_failures},
                 {"tracking_lost", c.tracking_lost}};
  j["switches"] = c.profile_switches;
  j["pipeline_restarts"] = s.pipeline_restarts;
  j["final_profile"] = s.final_profile;
  nlohmann::json ps = nlohmann::json::array();
  for (std::size_t i = 0; i < profiles.size(); ++i) {
    const auto& p = profiles[i];
    ps.push_back({{"name", p.name},
                  {"frames", i < s.frames_per_profile.size() ? s.frames_per_profile[i] : 0},
                  {"ms_bound",
                   {{"intensity", number_or_null(p.ms_bound.intensity)},
                    {"depth", number_or_null(p.ms_bound.depth)}}},
                  {"metrics",
                   {{"ate_m", p.metrics.ate_m},
                    {"time_per_frame_ms", p.metrics.time_per_frame_ms}}}});
  }
  j["profiles"] = ps;
  j["time"] = {{"stream_s", s.stream_duration_s},
               {"wall_s", s.wall_duration_s},
               {"slam_ms_per_frame", stats_json(s.slam_ms)},
               {"slam_cpu_ms_per_frame", stats_json(s.slam_cpu_ms)},
               {"gate_work_ms", stats_json(s.gate_work_ms)},
               {"gate_cpu_ms", stats_json(s.gate_cpu_ms)},
               {"decision_latency_ms", stats_json(s.decision_latency_ms)},
               {"pose_latency_ms", stats_json(s.pose_latency_ms)}};
  const double used = std::isfinite(s.energy_used_j) ? s.energy_used_j : s.frame_energy_j;
  j["energy"] = {{"battery", s.battery},
                 {"used_j", number_or_null(s.energy_used_j)},
                 {"frame_energy_j", s.frame_energy_j},
                 {"power_w", s.stream_duration_s > 0 ? number_or_null(used / s.stream_duration_s)
                                                     : nlohmann::json(nullptr)},
                 {"final_state_of_charge", number_or_null(s.final_state_of_charge)}};
  if (a.available) {
    j["accuracy"] = {{"ate_pairs", a.ate_pairs},
                     {"ate_rmse_m", a.ate_rmse_m},
                     {"ate_mean_m", a.ate_mean_m},
                     {"ate_max_m", a.ate_max_m},
                     {"rpe_pairs", a.rpe_pairs},
                     {"rpe_rmse_m", a.rpe_pairs ? nlohmann::json(a.rpe_rmse_m) : nullptr},
                     {"rpe_rot_rmse_deg",
                      a.rpe_pairs ? nlohmann::json(a.rpe_rot_rmse_deg) : nullptr}};
  } else {
    j["accuracy"] = nullptr;
    j["accuracy_unavailable"] = a.why_not;
  }
  j["notices_dropped"] = s.notices_dropped;
  j["format_version"] = kSummaryFormatVersion;
  if (!extra.empty()) {
    const nlohmann::json e = nlohmann::json::parse(extra);
    for (auto it = e.begin(); it != e.end(); ++it) j[it.key()] = it.value();
  }
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
}

void write_summary_json(const std::string& path, const RunSummary& s, const AccuracyResult& a,
                        const std::vector<profiles::Profile>& profiles, const std::string& extra) {
  std::string text = summary_json_text(s, a, profiles, extra);
  text += '\n';
  write_file_atomically(path, text);
}

}  // namespace slamadapt::runtime
