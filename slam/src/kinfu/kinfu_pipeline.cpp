#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "preprocess.hpp"
#include "slamadapt/slam/kinfu.hpp"
#include "slamadapt/slam/params.hpp"
#include "tsdf_volume.hpp"

namespace slamadapt::slam {
namespace {

using detail::Camera;
using detail::LiveLevel;
using detail::ModelLevel;
using Clock = std::chrono::steady_clock;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr int kLevels = 3;
constexpr float kNormalCosThreshold = 0.8f;  // ~37 degrees between live and model normals
constexpr float kRaycastNear_m = 0.2f;
constexpr int kMinCoarseValid = 300;
// The cube's centre sits this fraction of its size ahead of the camera when it is placed, and the
// volume shifts once the point there is more than kShiftAfter of the size off the centre.
constexpr float kViewCentreAhead = 0.375f;
constexpr float kShiftAfter = 0.125f;  // coarse ICP levels with fewer valid live pixels are skipped

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// The parameters as typed values (what the per-frame code reads).
struct Config {
  int compute_size_ratio = 2;
  int volume_resolution = 256;
  double volume_size_m = 4.0;
  double mu_m = 0.04;
  double icp_threshold = 1e-5;
  std::array<int, kLevels> icp_iterations{10, 5, 4};
  int tracking_rate = 1;
  int integration_rate = 1;
  double depth_cutoff_m = 4.0;
  bool photometric = true;
  double icp_rgb_weight = 10.0;
  bool bilateral_filter = true;
  double icp_distance_threshold_m = 0.1;
  int max_weight = 64;
  int threads = 0;
  double degraded_inlier_ratio = 0.3;
  double lost_inlier_ratio = 0.1;
  double max_pose_jump_m = 0.15;
  double max_pose_jump_deg = 20.0;
  int lost_frames_before_restart = 5;
  bool volume_shift = true;

  static Config from(const ParamSet& p) {
    Config c;
    c.compute_size_ratio = int(get_int(p, "compute_size_ratio"));
    c.volume_resolution = int(get_int(p, "volume_resolution"));
    c.volume_size_m = get_real(p, "volume_size");
    c.mu_m = get_real(p, "mu");
    c.icp_threshold = get_real(p, "icp_threshold");
    c.icp_iterations = {int(get_int(p, "icp_iterations_l0")), int(get_int(p, "icp_iterations_l1")),
                        int(get_int(p, "icp_iterations_l2"))};
    c.tracking_rate = int(get_int(p, "tracking_rate"));
    c.integration_rate = int(get_int(p, "integration_rate"));
    c.depth_cutoff_m = get_real(p, "depth_cutoff");
    c.photometric = get_bool(p, "photometric");
    c.icp_rgb_weight = get_real(p, "icp_rgb_weight");
    c.bilateral_filter = get_bool(p, "bilateral_filter");
    c.icp_distance_threshold_m = get_real(p, "icp_distance_threshold");
    c.max_weight = int(get_int(p, "max_weight"));
    c.threads = int(get_int(p, "threads"));
    c.degraded_inlier_ratio = get_real(p, "degraded_inlier_ratio");
    c.lost_inlier_ratio = get_real(p, "lost_inlier_ratio");
    c.max_pose_jump_m = get_real(p, "max_pose_jump");
    c.max_pose_jump_deg = get_real(p, "max_pose_jump_deg");
    c.lost_frames_before_restart = int(get_int(p, "lost_frames_before_restart"));
    c.volume_shift = get_bool(p, "volume_shift");
    return c;
  }
};

ParamDescription make_int(std::string name, std::int64_t def, double lo, double hi, ApplyMode mode,
                          std::string unit, std::string doc) {
  return {std::move(name), ParamType::kInt, lo, hi, {}, def, mode, std::move(unit), std::move(doc)};
}
ParamDescription make_real(std::string name, double def, double lo, double hi, ApplyMode mode,
                           std::string unit, std::string doc) {
  return {std::move(name), ParamType::kReal, lo, hi, {}, def, mode, std::move(unit), std::move(doc)};
}
ParamDescription make_bool(std::string name, bool def, ApplyMode mode, std::string doc) {
  return {std::move(name), ParamType::kBool, 0, 1, {}, def, mode, "", std::move(doc)};
}

/// Normal equations of one Gauss-Newton step, summed over pixels.
struct Accumulator {
  Matrix6d A_icp = Matrix6d::Zero();
  Vector6d b_icp = Vector6d::Zero();
  Matrix6d A_rgb = Matrix6d::Zero();
  Vector6d b_rgb = Vector6d::Zero();
  double icp_sq = 0.0;
  int icp_count = 0;
  int rgb_count = 0;
  int valid = 0;
  int projected = 0;  ///< live pixels that land on a model pixel with a surface

  void join(const Accumulator& o) {
    A_icp += o.A_icp;
    b_icp += o.b_icp;
    A_rgb += o.A_rgb;
    b_rgb += o.b_rgb;
    icp_sq += o.icp_sq;
    icp_count += o.icp_count;
    rgb_count += o.rgb_count;
    valid += o.valid;
    projected += o.projected;
  }
};

/// exp of a twist (v, w) as a rigid transform (rotation by angle-axis, translation v).
Eigen::Isometry3f twist_to_transform(const Vector6d& xi) {
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  const Eigen::Vector3d w = xi.tail<3>();
  const double angle = w.norm();
  if (angle > 1e-12) {
    T.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix().cast<float>();
  }
  T.translation() = xi.head<3>().cast<float>();
  return T;
}

/// The truncation distance in use: the `mu` parameter, but at least two voxels. With less, the
/// zero crossing often falls between an observed voxel and an unobserved one behind the surface
/// (fusion skips voxels more than mu behind it), and the raycast misses the surface.
float effective_mu(const Config& c) {
  return float(std::max(c.mu_m, 2.0 * c.volume_size_m / double(c.volume_resolution)));
}

double rotation_angle_deg(const Eigen::Matrix3f& R) {
  const double c = std::clamp((double(R.trace()) - 1.0) * 0.5, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

}  // namespace

std::vector<ParamDescription> kinfu_param_descriptions() {
  using enum ApplyMode;
  std::vector<ParamDescription> d;
  ParamDescription ratio = make_int("compute_size_ratio", 2, 1, 8, kLive, "",
                                    "input downsampling factor before processing (640x480 / 2 = "
                                    "320x240); the map is kept");
  ratio.choices = {"1", "2", "4", "8"};
  d.push_back(ratio);
  d.push_back(make_int("volume_resolution", 256, 32, 512, kResample, "voxels",
                       "TSDF voxels per side (memory 4 B/voxel)"));
  d.push_back(make_real("volume_size", 4.0, 0.5, 10.0, kResample, "m",
                        "side of the TSDF cube; the camera starts at its centre in x/y, 1/8 in z"));
  d.push_back(make_real("mu", 0.04, 0.005, 0.5, kResample, "m",
                        "truncation distance of the TSDF (stored distances are re-normalised)"));
  d.push_back(make_real("icp_threshold", 1e-5, 1e-9, 1e-1, kLive, "",
                        "ICP stops at a level when the norm of the pose update (rad, m) is below"));
  d.push_back(make_int("icp_iterations_l0", 10, 0, 50, kLive, "iterations",
                       "ICP iterations at the finest pyramid level"));
  d.push_back(make_int("icp_iterations_l1", 5, 0, 50, kLive, "iterations",
                       "ICP iterations at the middle pyramid level (1/2 resolution)"));
  d.push_back(make_int("icp_iterations_l2", 4, 0, 50, kLive, "iterations",
                       "ICP iterations at the coarsest pyramid level (1/4 resolution)"));
  d.push_back(make_int("tracking_rate", 1, 1, 30, kLive, "frames",
                       "track every k-th frame; the others return the last pose"));
  d.push_back(make_int("integration_rate", 1, 1, 30, kLive, "frames",
                       "fuse every k-th tracked frame into the TSDF"));
  d.push_back(make_real("depth_cutoff", 4.0, 0.3, 10.0, kLive, "m",
                        "depth beyond this is ignored (tracking and fusion)"));
  d.push_back(make_bool("photometric", true, kLive,
                        "add the photometric (intensity) term to ICP, as ElasticFusion"));
  d.push_back(make_real("icp_rgb_weight", 10.0, 0.01, 10000.0, kLive, "",
                        "relative weight of ICP vs RGB: cost = w * E_icp[m^2] + E_rgb[(I/255)^2] "
                        "(ElasticFusion's -i)"));
  d.push_back(make_bool("bilateral_filter", true, kLive, "bilateral filter of depth before ICP"));
  d.push_back(make_real("icp_distance_threshold", 0.1, 0.01, 0.5, kLive, "m",
                        "largest point distance of an ICP correspondence"));
  d.push_back(make_int("max_weight", 64, 1, 255, kLive, "",
                       "cap of the TSDF fusion weight (lower adapts faster to change)"));
  d.push_back(make_int("threads", 0, 0, 64, kLive, "threads", "worker threads (0 = all cores)"));
  d.push_back(make_real("degraded_inlier_ratio", 0.3, 0.0, 1.0, kLive, "",
                        "below this ICP inlier ratio a frame is kDegraded (still fused)"));
  d.push_back(make_real("lost_inlier_ratio", 0.1, 0.0, 1.0, kLive, "",
                        "below this ICP inlier ratio a frame is kLost (pose kept)"));
  d.push_back(make_real("max_pose_jump", 0.15, 0.01, 10.0, kLive, "m",
                        "a larger translation between two tracked frames is kLost"));
  d.push_back(make_real("max_pose_jump_deg", 20.0, 0.5, 180.0, kLive, "deg",
                        "a larger rotation between two tracked frames is kLost"));
  d.push_back(make_int("lost_frames_before_restart", 5, 1, 10000, kLive, "frames",
                       "after this many kLost frames in a row, a new map starts at the last good "
                       "pose"));
  d.push_back(make_bool("volume_shift", true, kLive,
                        "the volume follows the camera: when the point 3/8 of volume_size ahead "
                        "of the camera is more than 1/8 of it from the volume's centre, the TSDF "
                        "shifts by whole voxels to centre it (as Kintinuous); what leaves is "
                        "forgotten"));
  return d;
}

struct KinfuPipeline::Impl {
  std::vector<ParamDescription> descriptions = kinfu_param_descriptions();
  ParamSet params = default_params(descriptions);
  Config config = Config::from(params);
  std::unique_ptr<tbb::task_arena> arena;
  int arena_threads = -1;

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

  runtime::DepthImage raw_depth;  ///< downsampled, unfiltered (fused)
  std::array<LiveLevel, kLevels> live;
  std::array<ModelLevel, kLevels> model;
  detail::ModelView view;
  mutable detail::ModelView render_view;

  [[nodiscard]] float mu() const { return effective_mu(config); }

  void ensure_arena() {
    if (arena && arena_threads == config.threads) return;
    arena = config.threads > 0 ? std::make_unique<tbb::task_arena>(config.threads)
                               : std::make_unique<tbb::task_arena>();
    arena_threads = config.threads;
  }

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
  /// kShiftAfter of the cube away from the cube's centre. Returns whether it shifted (the model must then be re-raycast).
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

  /// One Gauss-Newton linearisation at level `l` around `T` (live camera in the volume frame).
  Accumulator linearise(int l, const Eigen::Isometry3f& T, bool with_rgb) const {
    const LiveLevel& lv = live[l];
    const ModelLevel& md = model[l];
    const Eigen::Isometry3f T_model_vol = T_vol_model.inverse();
    const Eigen::Matrix3f Rm_t = T_model_vol.linear();
    const Camera& mc = md.cam;
    const int w = lv.cam.width;
    const int h = lv.cam.height;
    const float dist2 = float(config.icp_distance_threshold_m * config.icp_distance_threshold_m);
    const float huber = 10.0f / 255.0f;
    return tbb::parallel_reduce(
        tbb::blocked_range<int>(0, h), Accumulator{},
        [&](const tbb::blocked_range<int>& rows, Accumulator acc) {
          for (int y = rows.begin(); y != rows.end(); ++y) {
            for (int x = 0; x < w; ++x) {
              const auto i = std::size_t(y) * std::size_t(w) + std::size_t(x);
              const Eigen::Vector3f& p = lv.vertex[i];
              const Eigen::Vector3f& n = lv.normal[i];
              if (std::isnan(p.x()) || std::isnan(n.x())) continue;
              ++acc.valid;
              const Eigen::Vector3f wp = T * p;
              const Eigen::Vector3f q = T_model_vol * wp;
              if (q.z() <= 0.0f) continue;
              const float uf = mc.fx * q.x() / q.z() + mc.cx;
              const float vf = mc.fy * q.y() / q.z() + mc.cy;
              const int u = int(std::lround(uf));
              const int v = int(std::lround(vf));
              if (u < 0 || v < 0 || u >= mc.width || v >= mc.height) continue;
              const auto j = std::size_t(v) * std::size_t(mc.width) + std::size_t(u);
              const Eigen::Vector3f& m = md.point_vol[j];
              if (std::isnan(m.x())) continue;
              ++acc.projected;
              if ((wp - m).squaredNorm() > dist2) continue;
              const Eigen::Vector3f& nm = md.normal_vol[j];
              if ((T.linear() * n).dot(nm) < kNormalCosThreshold) continue;
              const float r = nm.dot(wp - m);
              Vector6d J;
              J.head<3>() = nm.cast<double>();
              J.tail<3>() = wp.cross(nm).cast<double>();
              acc.A_icp.selfadjointView<Eigen::Upper>().rankUpdate(J);
              acc.b_icp += J * double(r);
              acc.icp_sq += double(r) * double(r);
              ++acc.icp_count;
              if (!with_rgb) continue;
              // Photometric residual against the model's fused intensity (bilinear).
              const int u0 = int(std::floor(uf));
              const int v0 = int(std::floor(vf));
              if (u0 < 0 || v0 < 0 || u0 + 1 >= mc.width || v0 + 1 >= mc.height) continue;
              const float a = uf - float(u0);
              const float b = vf - float(v0);
              const auto k00 = std::size_t(v0) * std::size_t(mc.width) + std::size_t(u0);
              const std::size_t ks[4] = {k00, k00 + 1, k00 + std::size_t(mc.width),
                                         k00 + std::size_t(mc.width) + 1};
              const float wk[4] = {(1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b};
              float im = 0.0f, gx = 0.0f, gy = 0.0f;
              bool ok = true;
              for (int c = 0; c < 4; ++c) {
                const float gxc = md.grad_x[ks[c]];
                if (std::isnan(gxc)) {
                  ok = false;
                  break;
                }
                im += wk[c] * md.intensity[ks[c]];
                gx += wk[c] * gxc;
                gy += wk[c] * md.grad_y[ks[c]];
              }
              if (!ok) continue;
              const float rr = (im - lv.intensity[i]) / 255.0f;
              const float iz = 1.0f / q.z();
              Eigen::Matrix<float, 1, 3> dI_dq;
              dI_dq << gx * mc.fx * iz, gy * mc.fy * iz,
                  -(gx * mc.fx * q.x() + gy * mc.fy * q.y()) * iz * iz;
              dI_dq /= 255.0f;
              const Eigen::Matrix<float, 1, 3> g = dI_dq * Rm_t;  // d r / d wp
              Vector6d Jr;
              Jr.head<3>() = g.transpose().cast<double>();
              Jr.tail<3>() = wp.cross(g.transpose()).cast<double>();
              const float ar = std::abs(rr);
              const double wgt = ar <= huber ? 1.0 : double(huber / ar);
              acc.A_rgb.selfadjointView<Eigen::Upper>().rankUpdate(Jr, wgt);
              acc.b_rgb += Jr * (wgt * double(rr));
              ++acc.rgb_count;
            }
          }
          return acc;
        },
        [](Accumulator a, const Accumulator& b) {
          a.join(b);
          return a;
        });
  }

  struct TrackOutcome {
    Eigen::Isometry3f T;
    double inlier_ratio = 0.0;
    double rms_m = 0.0;
    double coverage = 0.0;
    bool solved = true;
  };

  TrackOutcome track(const Eigen::Isometry3f& T_init) const {
    TrackOutcome out{T_init};
    Eigen::Isometry3f T = T_init;
    const bool with_rgb = config.photometric;
    const double w_icp = config.icp_rgb_weight;
    for (int l = kLevels - 1; l >= 0; --l) {
      for (int it = 0; it < config.icp_iterations[std::size_t(l)]; ++it) {
        const Accumulator acc = linearise(l, T, with_rgb);
        if (l == 0) {
          out.inlier_ratio = acc.valid > 0 ? double(acc.icp_count) / double(acc.valid) : 0.0;
          out.rms_m = acc.icp_count > 0 ? std::sqrt(acc.icp_sq / acc.icp_count) : 0.0;
          out.coverage = acc.valid > 0 ? double(acc.projected) / double(acc.valid) : 0.0;
        }
        // A coarse level with few valid live pixels (e.g. surfaces at grazing angles lose their
        // normals when binned) cannot constrain the pose and may pull it away: go finer instead.
        if (l > 0 && acc.valid < kMinCoarseValid) break;
        if (acc.icp_count < 6) {
          out.solved = false;
          break;
        }
        Matrix6d A = acc.A_icp.selfadjointView<Eigen::Upper>();
        Vector6d b = acc.b_icp;
        if (with_rgb && acc.rgb_count > 6) {
          A = w_icp * A + Matrix6d(acc.A_rgb.selfadjointView<Eigen::Upper>());
          b = w_icp * b + acc.b_rgb;
        }
        const Eigen::LDLT<Matrix6d> ldlt(A);
        if (ldlt.info() != Eigen::Success) {
          out.solved = false;
          break;
        }
        const Vector6d xi = -ldlt.solve(b);
        if (!xi.allFinite()) {
          out.solved = false;
          break;
        }
        T = twist_to_transform(xi) * T;
        if (xi.norm() < config.icp_threshold) break;
      }
      if (!out.solved) break;
    }
    // Inlier statistics at the final pose when level 0 ran no iteration (or stopped early).
    if (config.icp_iterations[0] == 0 && out.solved) {
      const Accumulator acc = linearise(0, T, false);
      out.inlier_ratio = acc.valid > 0 ? double(acc.icp_count) / double(acc.valid) : 0.0;
      out.rms_m = acc.icp_count > 0 ? std::sqrt(acc.icp_sq / acc.icp_count) : 0.0;
    }
    out.T = T;
    return out;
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
    if (!started) return reject("pipeline not started");
    if (frame.intensity.empty() || frame.depth_m.empty()) return reject("empty image");
    if (frame.depth_m.width != frame.intensity.width ||
        frame.depth_m.height != frame.intensity.height) {
      return reject("depth " + std::to_string(frame.depth_m.width) + "x" +
                    std::to_string(frame.depth_m.height) + " differs from intensity " +
                    std::to_string(frame.intensity.width) + "x" +
                    std::to_string(frame.intensity.height));
    }
    const int r = config.compute_size_ratio;
    if (frame.width() / r < 16 || frame.height() / r < 16) {
      return reject("image " + std::to_string(frame.width()) + "x" +
                    std::to_string(frame.height()) + " too small for compute_size_ratio " +
                    std::to_string(r));
    }
    // Tracking rate: frames in between keep the last pose and cost nothing.
    if (have_map && (frame_counter - 1) % config.tracking_rate != 0) {
      res.note = "not tracked (tracking_rate " + std::to_string(config.tracking_rate) + ")";
      res.timings.total_ms = ms_since(t_start);
      return res;
    }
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

    // Preprocess.
    const auto t_pre = Clock::now();
    const int valid = detail::downsample_frame(frame.depth_m, frame.intensity, r,
                                               float(config.depth_cutoff_m), raw_depth,
                                               live[0].intensity);
    const int total = live[0].cam.width * live[0].cam.height;
    if (valid < std::max(64, total / 100)) {
      res.timings.preprocess_ms = ms_since(t_pre);
      return reject("no valid depth (" + std::to_string(valid) + " of " + std::to_string(total) +
                    " pixels within depth_cutoff " + std::to_string(config.depth_cutoff_m) +
                    " m); pose kept");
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

    const auto finish = [&](TrackResult& out) {
      out.T_world_cam = world_pose();
      if (!note.empty()) out.note = out.note.empty() ? note : note + "; " + out.note;
      out.timings.total_ms = ms_since(t_start);
      if (out.status == TrackingStatus::kLost) ++stats.lost;
      if (out.status == TrackingStatus::kDegraded) ++stats.degraded;
      return out;
    };

    if (!have_map) {
      const auto t_int = Clock::now();
      integrate(T_vol_cam);
      res.integrated = true;
      res.timings.integrate_ms = ms_since(t_int);
      const auto t_ray = Clock::now();
      raycast_model(T_vol_cam);
      pending_model_refresh = false;
      res.timings.raycast_ms = ms_since(t_ray);
      return finish(res);
    }
    if (pending_model_refresh || !have_model) {
      const auto t_ray = Clock::now();
      raycast_model(T_vol_cam, /*live_is_at_T=*/false);
      pending_model_refresh = false;
      res.timings.raycast_ms += ms_since(t_ray);
    }

    const auto t_track = Clock::now();
    const TrackOutcome tr = track(T_vol_cam);
    ++stats.tracked;
    ++tracked_counter;
    res.timings.track_ms = ms_since(t_track);
    stats.last_inlier_ratio = tr.inlier_ratio;
    stats.last_icp_rms_m = tr.rms_m;
    stats.last_model_coverage = tr.coverage;

    const Eigen::Isometry3f delta = T_vol_cam.inverse() * tr.T;
    const double jump_m = delta.translation().norm();
    const double jump_deg = rotation_angle_deg(delta.linear());
    std::ostringstream why;
    why.precision(3);
    if (!tr.solved) {
      why << "ICP failed (too few correspondences or singular system)";
    } else if (tr.inlier_ratio < config.lost_inlier_ratio) {
      why << "ICP inlier ratio " << tr.inlier_ratio << " < lost_inlier_ratio "
          << config.lost_inlier_ratio;
    } else if (jump_m > config.max_pose_jump_m || jump_deg > config.max_pose_jump_deg) {
      why << "pose jump " << jump_m << " m / " << jump_deg << " deg exceeds max_pose_jump "
          << config.max_pose_jump_m << " m / " << config.max_pose_jump_deg << " deg";
    }
    if (!why.str().empty()) {
      res.status = TrackingStatus::kLost;
      ++lost_streak;
      if (lost_streak >= config.lost_frames_before_restart) {
        // Recovery: a new map at the last good pose, seeded with this frame.
        const Eigen::Isometry3d T_world_last = world_pose();
        place_volume(T_world_last);
        const auto t_int = Clock::now();
        integrate(T_vol_cam);
        res.integrated = true;
        res.timings.integrate_ms = ms_since(t_int);
        const auto t_ray = Clock::now();
        raycast_model(T_vol_cam);
        res.timings.raycast_ms += ms_since(t_ray);
        res.map_restarted = true;
        ++stats.map_restarts;
        why << "; " << lost_streak << " lost frames in a row: map restarted at the last good pose";
        lost_streak = 0;
      } else {
        why << "; pose kept at the last good one";
      }
      res.note = why.str();
      return finish(res);
    }
    lost_streak = 0;
    T_vol_cam = tr.T;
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
    if (fuse) {
      const auto t_int = Clock::now();
      integrate(T_vol_cam);
      res.integrated = true;
      res.timings.integrate_ms = ms_since(t_int);
    }
    const bool shifted = config.volume_shift && follow_camera();
    // Predict the model for the next frame: after fusion or a shift, or when the view moved
    // noticeably.
    const Eigen::Isometry3f since_model = T_vol_model.inverse() * T_vol_cam;
    if (fuse || shifted || since_model.translation().norm() > 0.02 ||
        rotation_angle_deg(since_model.linear()) > 2.0) {
      const auto t_ray = Clock::now();
      raycast_model(T_vol_cam);
      res.timings.raycast_ms += ms_since(t_ray);
    }
    return finish(res);
  }

  ApplyResult apply(const ParamSet& update) {
    const ParamSet merged = merge_params(descriptions, params, update, "kinfu");
    ApplyResult result;
    for (const auto& [name, value] : merged) {
      if (params.at(name) == value) continue;
      result.changed.push_back(name);
      const auto mode = find_param(descriptions, name)->apply;
      if (int(mode) > int(result.cost)) result.cost = mode;
    }
    const Config old = config;
    params = merged;
    config = Config::from(params);
    ensure_arena();
    if (!started || result.changed.empty()) return result;
    const bool resample = config.volume_resolution != old.volume_resolution ||
                          config.volume_size_m != old.volume_size_m || config.mu_m != old.mu_m;
    if (resample) {
      arena->execute([&] {
        volume.resample(config.volume_resolution, float(config.volume_size_m), effective_mu(old),
                        effective_mu(config));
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
  s.params = merged;
  s.config = Config::from(merged);
  s.ensure_arena();
  s.stats = KinfuStats{};
  s.frame_counter = 0;
  s.tracked_counter = 0;
  s.lost_streak = 0;
  s.input_width = 0;
  s.input_height = 0;
  s.live[0].cam = Camera{};
  s.arena->execute([&] { s.place_volume(T_world_cam0); });
  s.started = true;
}

TrackResult KinfuPipeline::process(const Frame& frame) {
  TrackResult res;
  impl_->arena->execute([&] { res = impl_->process(frame); });
  return res;
}

ApplyResult KinfuPipeline::apply_params(const ParamSet& params) { return impl_->apply(params); }

ParamSet KinfuPipeline::params() const { return impl_->params; }

double KinfuPipeline::render(const Eigen::Isometry3d& T_world_cam, const Intrinsics& intrinsics,
                             IntensityImage& intensity, DepthImage& depth_m) const {
  const Impl& s = *impl_;
  const int w = intensity.width > 0 ? intensity.width : depth_m.width;
  const int h = intensity.width > 0 ? intensity.height : depth_m.height;
  if (w <= 0 || h <= 0) return 0.0;
  intensity.resize(w, h);
  depth_m.resize(w, h);
  std::fill(intensity.pixels.begin(), intensity.pixels.end(), std::uint8_t{0});
  std::fill(depth_m.pixels.begin(), depth_m.pixels.end(), 0.0f);
  if (!s.started || !s.have_map) return 0.0;
  const Eigen::Isometry3f T = (s.T_world_vol.inverse() * T_world_cam).cast<float>();
  const Camera cam{float(intrinsics.fx), float(intrinsics.fy), float(intrinsics.cx),
                   float(intrinsics.cy), w, h};
  s.arena->execute([&] {
    s.volume.raycast(cam, T, s.mu(), kRaycastNear_m, float(s.config.depth_cutoff_m) + s.mu(),
                     s.render_view);
  });
  std::size_t valid = 0;
  for (std::size_t i = 0; i < s.render_view.depth_m.size(); ++i) {
    const float d = s.render_view.depth_m[i];
    if (!(d > 0.0f)) continue;
    depth_m.pixels[i] = d;
    intensity.pixels[i] =
        std::uint8_t(std::lround(std::clamp(s.render_view.intensity[i], 0.0f, 255.0f)));
    ++valid;
  }
  return double(valid) / double(std::size_t(w) * std::size_t(h));
}

void KinfuPipeline::export_map(const std::string& ply_path) const {
  const Impl& s = *impl_;
  std::vector<Eigen::Vector3f> points, normals;
  std::vector<std::uint8_t> grey;
  if (s.started) s.volume.extract_surface(points, grey, normals);
  std::ofstream out(ply_path, std::ios::binary);
  if (!out) throw std::runtime_error("export_map: cannot open '" + ply_path + "' for writing");
  out << "ply\nformat binary_little_endian 1.0\ncomment slamadapt kinfu TSDF zero crossings\n"
      << "element vertex " << points.size() << "\n"
      << "property float x\nproperty float y\nproperty float z\n"
      << "property float nx\nproperty float ny\nproperty float nz\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  const Eigen::Isometry3f T = s.T_world_vol.cast<float>();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f p = T * points[i];
    const Eigen::Vector3f n = T.linear() * normals[i];
    const float xyz[6] = {p.x(), p.y(), p.z(), n.x(), n.y(), n.z()};
    out.write(reinterpret_cast<const char*>(xyz), sizeof(xyz));
    const std::uint8_t rgb[3] = {grey[i], grey[i], grey[i]};
    out.write(reinterpret_cast<const char*>(rgb), sizeof(rgb));
  }
  if (!out) throw std::runtime_error("export_map: write to '" + ply_path + "' failed");
}

KinfuStats KinfuPipeline::stats() const {
  KinfuStats st = impl_->stats;
  if (impl_->started) {
    impl_->arena->execute([&] { st.observed_voxels = impl_->volume.observed_voxels(); });
  }
  return st;
}

std::unique_ptr<Pipeline> make_kinfu_pipeline() { return std::make_unique<KinfuPipeline>(); }

}  // namespace slamadapt::slam
