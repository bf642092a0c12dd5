// KinfuPipeline: the frame loop of the built-in pipeline (preprocess, track, fuse, shift, raycast),
// loss and recovery, parameter changes, rendering and map export. Tracking itself is in icp.cpp,
// the parameter table in kinfu_params.cpp, image and PLY output in map_output.cpp.
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <sstream>
#include <string>

#include "icp.hpp"
#include "kinfu_config.hpp"
#include "map_output.hpp"
#include "preprocess.hpp"
#include "slamadapt/slam/kinfu.hpp"
#include "slamadapt/slam/params.hpp"
#include "tsdf_volume.hpp"
#include "worker_cpus.hpp"

namespace slamadapt::slam {
namespace {

using detail::Camera;
using detail::KinfuConfig;
using detail::kLevels;
using detail::LiveLevel;
using detail::ModelLevel;
using Clock = std::chrono::steady_clock;

constexpr float kRaycastNear_m = 0.2f;
// The cube's centre sits this fraction of its size ahead of the camera when it is placed, and the
// volume shifts once the point there is more than kShiftAfter of the size off the centre.
constexpr float kViewCentreAhead = 0.375f;
constexpr float kShiftAfter = 0.125f;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double rotation_angle_deg(const Eigen::Matrix3f& R) {
  const double c = std::clamp((double(R.trace()) - 1.0) * 0.5, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

}  // namespace

struct KinfuPipeline::Impl {
  std::vector<ParamDescription> descriptions = kinfu_param_descriptions();
  KinfuConfig config = KinfuConfig::defaults();  ///< in effect; params() is made from it

  detail::WorkerArena arena;

  bool started = false;
  detail::TsdfVolume volume;
  Eigen::Isometry3d T_world_vol = Eigen::Isometry3d::Identity();
  Eigen::Isometry3f T_vol_cam = Eigen::Isometry3f::Identity();  ///< last good pose
  Eigen::Isometry3f T_vol_model = Eigen::Isometry3f::Identity();
  bool have_map = false;    ///< at least one frame fused since the last (re)start
  bool have_model = false;  ///< model levels hold a raycast
  int input_width = 0;
  int input_height = 0;
  std::int64_t frame_counter = 0;
  std::int64_t tracked_counter = 0;
  int lost_streak = 0;
  bool pending_model_refresh = false;  ///< a change (size, ratio, resample) invalidated the model
  KinfuStats stats;

  slamadapt::DepthImage raw_depth;  ///< downsampled, unfiltered (fused)
  std::array<LiveLevel, kLevels> live;
  std::array<ModelLevel, kLevels> model;
  detail::ModelView view;
  mutable detail::ModelView render_view;

  [[nodiscard]] float mu() const { return detail::effective_mu(config); }

  void ensure_arena() { arena.ensure(config.threads); }

  void place_volume(const Eigen::Isometry3d& T_world_cam) {
    const double s = config.volume_size_m;
    Eigen::Isometry3d T_cam_vol = Eigen::Isometry3d::Identity();
    T_cam_vol.translation() = Eigen::Vector3d(-0.5 * s, -0.5 * s, (kViewCentreAhead - 0.5) * s);
    T_world_vol = T_world_cam * T_cam_vol;
    T_vol_cam = T_cam_vol.inverse().cast<float>();
    volume.reset(config.volume_resolution, float(s));
    have_map = false;
    have_model = false;
  }

  /// Shifts the volume by whole voxels when the camera's view centre (kViewCentreAhead of the cube
  /// ahead of the camera, where place_volume puts the cube's centre) has moved more than
  /// kShiftAfter of the cube away from the cube's centre. Returns whether it shifted (the model
  /// must then be re-raycast).
  bool follow_camera() {
    const float s = volume.size_m();
    const Eigen::Vector3f focus = T_vol_cam * Eigen::Vector3f(0.0f, 0.0f, kViewCentreAhead * s);
    const Eigen::Vector3f off = focus - Eigen::Vector3f::Constant(0.5f * s);
    if (off.cwiseAbs().maxCoeff() <= kShiftAfter * s) return false;
    const Eigen::Vector3i by = (off / volume.voxel_m()).array().round().cast<int>();
    volume.shift(by);
    const Eigen::Vector3f d = by.cast<float>() * volume.voxel_m();
    T_world_vol.translation() += T_world_vol.linear() * d.cast<double>();
    T_vol_cam.translation() -= d;
    T_vol_model.translation() -= d;
    ++stats.volume_shifts;
    return true;
  }

  [[nodiscard]] Eigen::Isometry3d world_pose() const {
    return T_world_vol * T_vol_cam.cast<double>();
  }

  Camera camera_for(const Intrinsics& k, int w, int h) const {
    return {float(k.fx), float(k.fy), float(k.cx), float(k.cy), w, h};
  }

  /// Raycasts the model at T into the model pyramid. `live_is_at_T`: the live frame was taken at
  /// T (after tracking it), so its depth can start the ray march near the surface.
  void raycast_model(const Eigen::Isometry3f& T, bool live_is_at_T = true) {
    const Camera& cam = live[0].cam;
    volume.raycast(cam, T, mu(), kRaycastNear_m, float(config.depth_cutoff_m) + mu(), view,
                   live_is_at_T ? &live[0].depth_m : nullptr);
    detail::model_from_view(view, cam, model[0]);
    detail::compute_gradients(model[0]);
    for (int l = 1; l < kLevels; ++l) {
      detail::model_pyr_down(model[l - 1], model[l]);
      detail::compute_gradients(model[l]);
    }
    T_vol_model = T;
    have_model = true;
  }

  void integrate(const Eigen::Isometry3f& T) {
    volume.integrate(raw_depth, live[0].intensity, live[0].cam, T, mu(),
                     float(config.depth_cutoff_m), config.max_weight);
    have_map = true;
    ++stats.integrated;
  }

  /// Sets the frame geometry (buffers) for an input of w x h; returns true when it changed.
  bool configure_size(const Frame& frame) {
    const int r = config.compute_size_ratio;
    const Intrinsics k = frame.intrinsics.scaled(1.0 / r);
    const Camera cam = camera_for(k, frame.width() / r, frame.height() / r);
    const bool changed = cam.width != live[0].cam.width || cam.height != live[0].cam.height ||
                         cam.fx != live[0].cam.fx || cam.fy != live[0].cam.fy ||
                         cam.cx != live[0].cam.cx || cam.cy != live[0].cam.cy;
    live[0].cam = cam;
    input_width = frame.width();
    input_height = frame.height();
    return changed;
  }

  /// Why `frame` cannot be processed at all, or "" when it can.
  [[nodiscard]] std::string input_problem(const Frame& frame) const {
    if (!started) return "pipeline not started";
    if (frame.intensity.empty() || frame.depth_m.empty()) return "empty image";
    if (frame.depth_m.width != frame.intensity.width ||
        frame.depth_m.height != frame.intensity.height) {
      return "depth " + std::to_string(frame.depth_m.width) + "x" +
             std::to_string(frame.depth_m.height) + " differs from intensity " +
             std::to_string(frame.intensity.width) + "x" + std::to_string(frame.intensity.height);
    }
    const int r = config.compute_size_ratio;
    if (frame.width() / r < 16 || frame.height() / r < 16) {
      return "image " + std::to_string(frame.width()) + "x" + std::to_string(frame.height()) +
             " too small for compute_size_ratio " + std::to_string(r);
    }
    return {};
  }

  /// configure_size for `frame`; returns the note for an input resolution that changed under an
  /// existing map, else "".
  std::string update_geometry(const Frame& frame) {
    std::string note;
    const int old_w = input_width, old_h = input_height;
    if (configure_size(frame)) {
      if (have_map && old_w != 0 &&
          (old_w != frame.width() || old_h != frame.height())) {
        note = "input resolution changed from " + std::to_string(old_w) + "x" +
               std::to_string(old_h) + " to " + std::to_string(frame.width()) + "x" +
               std::to_string(frame.height()) + "; buffers re-allocated, map kept";
      }
      pending_model_refresh = true;
    }
    return note;
  }

  /// Builds the live pyramid (filtered depth, vertices, normals) from `frame`, timed into `res`;
  /// returns the reason to reject the frame when too little of its depth is valid, else "".
  std::string preprocess(const Frame& frame, TrackResult& res) {
    const auto t_pre = Clock::now();
    const int r = config.compute_size_ratio;
    const int valid = detail::downsample_frame(frame.depth_m, frame.intensity, r,
                                               float(config.depth_cutoff_m), raw_depth,
                                               live[0].intensity);
    const int total = live[0].cam.width * live[0].cam.height;
    res.quality.valid_depth_fraction = double(valid) / double(total);
    if (valid < std::max(64, total / 100)) {
      res.timings.preprocess_ms = ms_since(t_pre);
      return "no valid depth (" + std::to_string(valid) + " of " + std::to_string(total) +
             " pixels within depth_cutoff " + std::to_string(config.depth_cutoff_m) +
             " m); pose kept";
    }
    if (config.bilateral_filter) {
      detail::bilateral_filter(raw_depth, live[0].depth_m);
    } else {
      live[0].depth_m = raw_depth;
    }
    detail::compute_vertex_normal(live[0]);
    for (int l = 1; l < kLevels; ++l) {
      detail::pyr_down(live[l - 1], live[l]);
      detail::compute_vertex_normal(live[l]);
    }
    res.timings.preprocess_ms = ms_since(t_pre);
    return {};
  }

  void timed_integrate(TrackResult& res) {
    const auto t_int = Clock::now();
    integrate(T_vol_cam);
    res.integrated = true;
    res.timings.integrate_ms = ms_since(t_int);
  }

  void timed_raycast(TrackResult& res, bool live_is_at_T = true) {
    const auto t_ray = Clock::now();
    raycast_model(T_vol_cam, live_is_at_T);
    res.timings.raycast_ms += ms_since(t_ray);
  }

  /// The ICP outcome and the pose change from the last good pose it implies.
  struct Tracked {
    detail::TrackOutcome tr;
    double jump_m, jump_deg;
  };

  /// Tracks the live pyramid against the model, timed into `res`; records the ICP figures in the
  /// stats and the quality fields of `res`.
  Tracked track(TrackResult& res) {
    const auto t_track = Clock::now();
    const detail::TrackOutcome tr =
        detail::track_frame_to_model(live, model, T_vol_model, config, T_vol_cam);
    ++stats.tracked;
    ++tracked_counter;
    res.timings.track_ms = ms_since(t_track);
    stats.last_inlier_ratio = tr.inlier_ratio;
    stats.last_icp_rms_m = tr.rms_m;
    stats.last_model_coverage = tr.coverage;

    const Eigen::Isometry3f delta = T_vol_cam.inverse() * tr.T_vol_cam;
    const double jump_m = delta.translation().norm();
    const double jump_deg = rotation_angle_deg(delta.linear());
    constexpr double kUnknown = TrackingQuality::kUnknown;
    res.quality.inlier_fraction = tr.measured ? tr.inlier_ratio : 0.0;  // !measured: ICP gave up
    res.quality.residual_m = tr.inliers > 0 ? tr.rms_m : kUnknown;
    res.quality.model_coverage = tr.measured ? tr.coverage : kUnknown;
    res.quality.pose_change_m = tr.solved ? jump_m : kUnknown;
    res.quality.pose_change_deg = tr.solved ? jump_deg : kUnknown;
    return {tr, jump_m, jump_deg};
  }

  /// Writes to `why` why the tracked pose is refused; writes nothing when it is accepted.
  void explain_loss(const Tracked& t, std::ostringstream& why) const {
    const detail::TrackOutcome& tr = t.tr;
    if (!tr.solved) {
      why << "ICP failed (too few correspondences or singular system)";
    } else if (tr.inlier_ratio < config.lost_inlier_ratio) {
      why << "ICP inlier ratio " << tr.inlier_ratio << " < lost_inlier_ratio "
          << config.lost_inlier_ratio;
    } else if (t.jump_m > config.max_pose_jump_m || t.jump_deg > config.max_pose_jump_deg) {
      why << "pose jump " << t.jump_m << " m / " << t.jump_deg << " deg exceeds max_pose_jump "
          << config.max_pose_jump_m << " m / " << config.max_pose_jump_deg << " deg";
    }
  }

  /// A refused pose: the last good one is kept, and after lost_frames_before_restart refusals in a
  /// row the map restarts there. `why` holds the refusal; the note is completed from it.
  void on_lost(std::ostringstream& why, TrackResult& res) {
    res.status = TrackingStatus::kLost;
    ++lost_streak;
    if (lost_streak >= config.lost_frames_before_restart) {
      // Recovery: a new map at the last good pose, seeded with this frame.
      const Eigen::Isometry3d T_world_last = world_pose();
      place_volume(T_world_last);
      timed_integrate(res);
      timed_raycast(res);
      res.map_restarted = true;
      ++stats.map_restarts;
      why << "; " << lost_streak << " lost frames in a row: map restarted at the last good pose";
      lost_streak = 0;
    } else {
      why << "; pose kept at the last good one";
    }
    res.note = why.str();
  }

  /// An accepted pose becomes the last good one; it is fused every integration_rate-th tracked
  /// frame, the volume follows the camera, and the model is predicted for the next frame.
  void on_tracked(const detail::TrackOutcome& tr, TrackResult& res) {
    lost_streak = 0;
    T_vol_cam = tr.T_vol_cam;
    if (tr.inlier_ratio < config.degraded_inlier_ratio) {
      res.status = TrackingStatus::kDegraded;
      std::ostringstream d;
      d.precision(3);
      d << "ICP inlier ratio " << tr.inlier_ratio << " < degraded_inlier_ratio "
        << config.degraded_inlier_ratio << " (rms " << tr.rms_m << " m, model coverage "
        << tr.coverage << ")";
      res.note = d.str();
    }
    const bool fuse = (tracked_counter % config.integration_rate) == 0;
    if (fuse) timed_integrate(res);
    const bool shifted = config.volume_shift && follow_camera();
    // Predict the model for the next frame: after fusion or a shift, or when the view moved
    // noticeably.
    const Eigen::Isometry3f since_model = T_vol_model.inverse() * T_vol_cam;
    if (fuse || shifted || since_model.translation().norm() > 0.02 ||
        rotation_angle_deg(since_model.linear()) > 2.0) {
      timed_raycast(res);
    }
  }

  TrackResult process(const Frame& frame) {
    const auto t_start = Clock::now();
    TrackResult res;
    ++stats.frames;
    ++frame_counter;
    res.T_world_cam = world_pose();
    const auto reject = [&](std::string note) {
      res.status = TrackingStatus::kLost;
      res.note = std::move(note);
      ++stats.rejected;
      ++stats.lost;
      res.timings.total_ms = ms_since(t_start);
      return res;
    };
    if (std::string bad = input_problem(frame); !bad.empty()) return reject(std::move(bad));
    // Tracking rate: frames in between keep the last pose and cost nothing.
    if (have_map && (frame_counter - 1) % config.tracking_rate != 0) {
      res.note = "not tracked (tracking_rate " + std::to_string(config.tracking_rate) + ")";
      res.timings.total_ms = ms_since(t_start);
      return res;
    }
    const std::string note = update_geometry(frame);
    if (std::string bad = preprocess(frame, res); !bad.empty()) return reject(std::move(bad));

    const auto finish = [&](TrackResult& out) {
      out.T_world_cam = world_pose();
      if (!note.empty()) out.note = out.note.empty() ? note : note + "; " + out.note;
      out.timings.total_ms = ms_since(t_start);
      if (out.status == TrackingStatus::kLost) ++stats.lost;
      if (out.status == TrackingStatus::kDegraded) ++stats.degraded;
      return out;
    };

    if (!have_map) {
      timed_integrate(res);
      timed_raycast(res);
      pending_model_refresh = false;
      return finish(res);
    }
    if (pending_model_refresh || !have_model) {
      timed_raycast(res, /*live_is_at_T=*/false);
      pending_model_refresh = false;
    }

    const Tracked tracked = track(res);
    std::ostringstream why;
    why.precision(3);
    explain_loss(tracked, why);
    if (!why.str().empty()) {
      on_lost(why, res);
      return finish(res);
    }
    on_tracked(tracked.tr, res);
    return finish(res);
  }

  ApplyResult apply(const ParamSet& update) {
    const ParamSet current = config.to_params();
    const ParamSet merged = merge_params(descriptions, current, update, "kinfu");
    ApplyResult result;
    for (const auto& [name, value] : merged) {
      if (current.at(name) == value) continue;
      result.changed.push_back(name);
      const auto mode = find_param(descriptions, name)->apply;
      if (int(mode) > int(result.cost)) result.cost = mode;
    }
    const KinfuConfig old = config;
    config = KinfuConfig::from(merged);
    ensure_arena();
    if (!started || result.changed.empty()) return result;
    const bool resample = config.volume_resolution != old.volume_resolution ||
                          config.volume_size_m != old.volume_size_m || config.mu_m != old.mu_m;
    if (resample) {
      arena.execute([&] {
        volume.resample(config.volume_resolution, float(config.volume_size_m),
                        detail::effective_mu(old), detail::effective_mu(config));
      });
      // Same centre: the new corner sits half the size difference further in.
      const double shift = 0.5 * (old.volume_size_m - config.volume_size_m);
      Eigen::Isometry3d T_old_new = Eigen::Isometry3d::Identity();
      T_old_new.translation() = Eigen::Vector3d::Constant(shift);
      T_world_vol = T_world_vol * T_old_new;
      T_vol_cam = T_old_new.inverse().cast<float>() * T_vol_cam;
      T_vol_model = T_old_new.inverse().cast<float>() * T_vol_model;
      ++stats.resamples;
      pending_model_refresh = true;
    }
    if (config.compute_size_ratio != old.compute_size_ratio ||
        config.depth_cutoff_m != old.depth_cutoff_m) {
      pending_model_refresh = true;
      input_width = 0;
      input_height = 0;
      live[0].cam = Camera{};
    }
    return result;
  }
};

KinfuPipeline::KinfuPipeline() : impl_(std::make_unique<Impl>()) { impl_->ensure_arena(); }
KinfuPipeline::~KinfuPipeline() = default;

std::vector<ParamDescription> KinfuPipeline::describe_params() const {
  return impl_->descriptions;
}

void KinfuPipeline::start(const ParamSet& params, const Eigen::Isometry3d& T_world_cam0) {
  Impl& s = *impl_;
  const ParamSet merged = merge_params(s.descriptions, default_params(s.descriptions), params,
                                       "kinfu");
  s.config = KinfuConfig::from(merged);
  s.ensure_arena();
  s.stats = KinfuStats{};
  s.frame_counter = 0;
  s.tracked_counter = 0;
  s.lost_streak = 0;
  s.input_width = 0;
  s.input_height = 0;
  s.live[0].cam = Camera{};
  s.arena.execute([&] { s.place_volume(T_world_cam0); });
  s.started = true;
}

TrackResult KinfuPipeline::process(const Frame& frame) {
  TrackResult res;
  impl_->arena.follow_caller();
  impl_->arena.execute([&] { res = impl_->process(frame); });
  return res;
}

ApplyResult KinfuPipeline::apply_params(const ParamSet& params) { return impl_->apply(params); }

ParamSet KinfuPipeline::params() const { return impl_->config.to_params(); }

double KinfuPipeline::render(const Eigen::Isometry3d& T_world_cam, const Intrinsics& intrinsics,
                             IntensityImage& intensity, DepthImage& depth_m) const {
  const Impl& s = *impl_;
  const int w = intensity.width > 0 ? intensity.width : depth_m.width;
  const int h = intensity.width > 0 ? intensity.height : depth_m.height;
  if (w <= 0 || h <= 0) return 0.0;
  detail::clear_images(w, h, intensity, depth_m);
  if (!s.started || !s.have_map) return 0.0;
  const Eigen::Isometry3f T = (s.T_world_vol.inverse() * T_world_cam).cast<float>();
  const Camera cam{float(intrinsics.fx), float(intrinsics.fy), float(intrinsics.cx),
                   float(intrinsics.cy), w, h};
  s.arena.execute([&] {
    s.volume.raycast(cam, T, s.mu(), kRaycastNear_m, float(s.config.depth_cutoff_m) + s.mu(),
                     s.render_view);
  });
  const std::size_t valid = detail::copy_view(s.render_view, intensity, depth_m);
  return double(valid) / double(std::size_t(w) * std::size_t(h));
}

void KinfuPipeline::export_map(const std::string& ply_path) const {
  const Impl& s = *impl_;
  detail::write_map_ply(ply_path, s.started ? &s.volume : nullptr, s.T_world_vol);
}

KinfuStats KinfuPipeline::stats() const {
  KinfuStats st = impl_->stats;
  if (impl_->started) {
    impl_->arena.execute([&] { st.observed_voxels = impl_->volume.observed_voxels(); });
  }
  return st;
}

std::unique_ptr<Pipeline> make_kinfu_pipeline() { return std::make_unique<KinfuPipeline>(); }

}  // namespace slamadapt::slam
