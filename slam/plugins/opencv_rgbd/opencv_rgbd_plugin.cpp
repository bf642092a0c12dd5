// slamadapt plugin wrapping OpenCV's frame-to-frame RGB-D odometry (opencv_contrib rgbd module:
// cv::rgbd::RgbdICPOdometry, ICPOdometry, RgbdOdometry). It exists to exercise the plugin ABI with a
// real third-party tracker and to give the built-in pipeline a baseline measured in the same run.
#include <opencv2/core.hpp>
#include <opencv2/rgbd.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>

#include "slamadapt/slam/plugin_abi.h"

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void set_error(char* error, std::size_t size, const std::string& text) {
  if (error == nullptr || size == 0) return;
  std::snprintf(error, size, "%s", text.c_str());
}

const slamadapt_param_desc kParams[] = {
    {"method", SLAMADAPT_PARAM_CHOICE, 0, 0, "rgbd_icp|icp|rgbd", "rgbd_icp", SLAMADAPT_APPLY_REINIT,
     "", "OpenCV odometry: rgbd_icp (RgbdICPOdometry), icp (ICPOdometry), rgbd (RgbdOdometry)"},
    {"min_depth_m", SLAMADAPT_PARAM_REAL, 0.0, 5.0, nullptr, "0", SLAMADAPT_APPLY_LIVE, "m",
     "pixels nearer than this are ignored"},
    {"max_depth_m", SLAMADAPT_PARAM_REAL, 0.3, 20.0, nullptr, "4", SLAMADAPT_APPLY_LIVE, "m",
     "pixels farther than this are ignored"},
    {"max_depth_diff_m", SLAMADAPT_PARAM_REAL, 0.001, 1.0, nullptr, "0.07", SLAMADAPT_APPLY_LIVE, "m",
     "correspondences whose depths differ more are rejected"},
    {"max_points_part", SLAMADAPT_PARAM_REAL, 0.01, 1.0, nullptr, "0.07", SLAMADAPT_APPLY_LIVE, "",
     "fraction of pixels sampled for the photometric/ICP terms"},
    {"pyramid_levels", SLAMADAPT_PARAM_INT, 1, 4, nullptr, "4", SLAMADAPT_APPLY_LIVE, "levels",
     "image pyramid levels"},
    {"iterations", SLAMADAPT_PARAM_INT, 1, 50, nullptr, "7", SLAMADAPT_APPLY_LIVE, "iterations",
     "Gauss-Newton iterations per level (the coarsest level gets 3 more, as OpenCV's default)"},
    {"min_gradient_magnitude", SLAMADAPT_PARAM_REAL, 0.0, 200.0, nullptr, "10",
     SLAMADAPT_APPLY_LIVE, "grey/pixel", "pixels with a weaker gradient are not used (rgbd terms)"},
    {"max_translation_m", SLAMADAPT_PARAM_REAL, 0.01, 10.0, nullptr, "0.15", SLAMADAPT_APPLY_LIVE,
     "m", "a frame-to-frame step longer than this is a tracking failure"},
    {"max_rotation_deg", SLAMADAPT_PARAM_REAL, 1.0, 180.0, nullptr, "15", SLAMADAPT_APPLY_LIVE, "deg",
     "a frame-to-frame rotation larger than this is a tracking failure"},
};
constexpr std::size_t kParamCount = sizeof(kParams) / sizeof(kParams[0]);

struct Settings {
  std::string method = "rgbd_icp";
  double min_depth_m = 0.0;
  double max_depth_m = 4.0;
  double max_depth_diff_m = 0.07;
  double max_points_part = 0.07;
  int pyramid_levels = 4;
  int iterations = 7;
  double min_gradient_magnitude = 10.0;
  double max_translation_m = 0.15;
  double max_rotation_deg = 15.0;
};

/// Sets one field from text; false (and a message) for an unknown name or a bad value. The host
/// has validated values already; this guards against a host that did not.
bool set_field(Settings& s, const char* name, const char* value, std::string& why) {
  const std::string n = name;
  char* end = nullptr;
  const double x = std::strtod(value, &end);
  const bool numeric = end != value && *end == '\0' && std::isfinite(x);
  if (n == "method") {
    const std::string v = value;
    if (v != "rgbd_icp" && v != "icp" && v != "rgbd") {
      why = "method must be one of rgbd_icp|icp|rgbd, got '" + v + "'";
      return false;
    }
    s.method = v;
    return true;
  }
  if (!numeric) {
    why = "parameter '" + n + "': '" + value + "' is not a number";
    return false;
  }
  if (n == "min_depth_m") s.min_depth_m = x;
  else if (n == "max_depth_m") s.max_depth_m = x;
  else if (n == "max_depth_diff_m") s.max_depth_diff_m = x;
  else if (n == "max_points_part") s.max_points_part = x;
  else if (n == "pyramid_levels") s.pyramid_levels = int(x);
  else if (n == "iterations") s.iterations = int(x);
  else if (n == "min_gradient_magnitude") s.min_gradient_magnitude = x;
  else if (n == "max_translation_m") s.max_translation_m = x;
  else if (n == "max_rotation_deg") s.max_rotation_deg = x;
  else {
    why = "unknown parameter '" + n + "'";
    return false;
  }
  return true;
}

/// Tracking: each frame is registered against the previous one (src = current, dst = previous, so
/// OpenCV's Rt is T_prev_cur) and the pose is chained, T_world_cur = T_world_prev * T_prev_cur.
/// When OpenCV rejects a step (too few correspondences, or motion above max_translation_m /
/// max_rotation_deg), the frame is reported LOST, the pose stays at the last good one and the frame
/// becomes the new reference, so tracking resumes from there. All parameters except `method` are
/// applied live (the next frame uses them; the previous frame's cached pyramids are rebuilt when
/// they depend on the change); `method` re-creates the odometry object and keeps pose and
/// reference.
///
/// "Map": this odometry keeps none; export_map writes the reference frame's points in world
/// coordinates as a PLY point cloud. render is not provided.
class OdometryPlugin {
 public:
  int start(const slamadapt_param* params, std::size_t count, const double T0[16],
            std::string& why) {
    Settings s;
    for (std::size_t k = 0; k < count; ++k) {
      if (!set_field(s, params[k].name, params[k].value, why)) return 1;
    }
    settings_ = s;
    odometry_ = make_odometry(settings_.method);
    configure();
    T_world_cam_ = cv::Matx44d(T0);
    has_reference_ = false;
    return 0;
  }

  int apply(const slamadapt_param* params, std::size_t count, std::string& why) {
    Settings s = settings_;
    for (std::size_t k = 0; k < count; ++k) {
      if (!set_field(s, params[k].name, params[k].value, why)) return 1;
    }
    const bool new_method = s.method != settings_.method;
    settings_ = s;
    if (new_method) odometry_ = make_odometry(settings_.method);
    configure();
    // Cached pyramids of the reference depend on levels, depth limits and gradients: rebuild.
    if (has_reference_) reference_->releasePyramids();
    return 0;
  }

  void process(const slamadapt_frame& f, slamadapt_track_result& r) {
    const auto t0 = Clock::now();
    r.status = SLAMADAPT_TRACKING_OK;
    const bool resized = has_reference_ && (f.width != reference_image_.cols ||
                                            f.height != reference_image_.rows);
    const bool new_camera = f.fx != fx_ || f.fy != fy_ || f.cx != cx_ || f.cy != cy_;
    if (new_camera) {
      fx_ = f.fx, fy_ = f.fy, cx_ = f.cx, cy_ = f.cy;
      const cv::Matx33f K(float(fx_), 0.f, float(cx_), 0.f, float(fy_), float(cy_), 0.f, 0.f, 1.f);
      camera_matrix_ = cv::Mat(K);
      odometry_->setCameraMatrix(camera_matrix_);
      if (has_reference_) reference_->releasePyramids();
    }

    const std::size_t valid = load_current(f);
    r.preprocess_ms = ms_since(t0);

    const auto t_track = Clock::now();
    if (valid < std::size_t(f.width) * std::size_t(f.height) / 100) {
      r.status = SLAMADAPT_TRACKING_LOST;
      std::snprintf(r.note, sizeof(r.note), "frame has almost no valid depth (%zu pixels); skipped",
                    valid);
      finish(r, t0);  // the reference is kept: the next frame is tracked against it
      return;
    }
    if (!has_reference_ || resized) {
      if (resized) {
        r.status = SLAMADAPT_TRACKING_LOST;
        r.map_restarted = 1;
        std::snprintf(r.note, sizeof(r.note),
                      "resolution changed to %dx%d; tracking restarted at the last pose", f.width,
                      f.height);
      }
      make_reference();
      r.integrated = 1;
      finish(r, t0);
      return;
    }
    cv::Mat Rt;
    bool ok = false;
    try {
      ok = odometry_->compute(current_, reference_, Rt);
    } catch (const cv::Exception& e) {
      std::snprintf(r.note, sizeof(r.note), "OpenCV odometry threw: %s", e.what());
      ok = false;
    }
    r.track_ms = ms_since(t_track);
    if (ok && Rt.rows == 4 && Rt.cols == 4 && cv::checkRange(Rt)) {
      T_world_cam_ = T_world_cam_ * cv::Matx44d(Rt);  // Rt = T_prev_cur
    } else {
      r.status = SLAMADAPT_TRACKING_LOST;
      r.map_restarted = 1;
      if (r.note[0] == '\0') {
        std::snprintf(r.note, sizeof(r.note),
                      "OpenCV odometry rejected the step (too few correspondences or motion above "
                      "limits); restarted from this frame at the last good pose");
      }
    }
    make_reference();
    r.integrated = 1;
    finish(r, t0);
  }

  int export_cloud(const char* path, std::string& why) const {
    if (!has_reference_) {
      why = "no frame processed yet";
      return 1;
    }
    std::ofstream out(path);
    if (!out) {
      why = std::string("cannot open '") + path + "' for writing";
      return 1;
    }
    std::size_t n = 0;
    const cv::Mat& depth = reference_depth_;
    for (int y = 0; y < depth.rows; ++y) {
      for (int x = 0; x < depth.cols; ++x) n += std::isfinite(depth.at<float>(y, x)) ? 1 : 0;
    }
    out << "ply\nformat ascii 1.0\nelement vertex " << n
        << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    for (int y = 0; y < depth.rows; ++y) {
      for (int x = 0; x < depth.cols; ++x) {
        const double z = depth.at<float>(y, x);
        if (!std::isfinite(z)) continue;
        const cv::Vec4d p_cam((x - cx_) * z / fx_, (y - cy_) * z / fy_, z, 1.0);
        const cv::Vec4d p = reference_pose_ * p_cam;
        out << float(p[0]) << ' ' << float(p[1]) << ' ' << float(p[2]) << '\n';
      }
    }
    if (!out) {
      why = std::string("write to '") + path + "' failed";
      return 1;
    }
    return 0;
  }

 private:
  static cv::Ptr<cv::rgbd::Odometry> make_odometry(const std::string& method) {
    if (method == "icp") return cv::rgbd::ICPOdometry::create();
    if (method == "rgbd") return cv::rgbd::RgbdOdometry::create();
    return cv::rgbd::RgbdICPOdometry::create();
  }

  template <typename T>
  void configure_common(T& o) const {
    o.setMinDepth(settings_.min_depth_m);
    o.setMaxDepth(settings_.max_depth_m);
    o.setMaxDepthDiff(settings_.max_depth_diff_m);
    o.setMaxPointsPart(settings_.max_points_part);
    o.setMaxTranslation(settings_.max_translation_m);
    o.setMaxRotation(settings_.max_rotation_deg);
    cv::Mat iterations(settings_.pyramid_levels, 1, CV_32SC1, cv::Scalar(settings_.iterations));
    iterations.at<int>(settings_.pyramid_levels - 1) += 3;
    o.setIterationCounts(iterations);
  }

  void configure() {
    if (!camera_matrix_.empty()) odometry_->setCameraMatrix(camera_matrix_);
    const cv::Mat gradients(settings_.pyramid_levels, 1, CV_32FC1,
                            cv::Scalar(settings_.min_gradient_magnitude));
    if (auto* a = dynamic_cast<cv::rgbd::RgbdICPOdometry*>(odometry_.get())) {
      configure_common(*a);
      a->setMinGradientMagnitudes(gradients);
    } else if (auto* b = dynamic_cast<cv::rgbd::RgbdOdometry*>(odometry_.get())) {
      configure_common(*b);
      b->setMinGradientMagnitudes(gradients);
    } else if (auto* c = dynamic_cast<cv::rgbd::ICPOdometry*>(odometry_.get())) {
      configure_common(*c);
    }
  }

  /// Copies `f` into the current frame's owned buffers (the reference must outlive the caller's
  /// frame); depth 0 -> NaN, which is how OpenCV's odometry marks missing depth. Returns how many
  /// pixels have valid depth.
  std::size_t load_current(const slamadapt_frame& f) {
    cv::Mat& image = current_image_;
    cv::Mat& depth = current_depth_;
    image.create(f.height, f.width, CV_8UC1);
    depth.create(f.height, f.width, CV_32FC1);
    std::memcpy(image.data, f.intensity, std::size_t(f.width) * std::size_t(f.height));
    std::size_t valid = 0;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int y = 0; y < f.height; ++y) {
      const float* src = f.depth_m + std::size_t(y) * std::size_t(f.width);
      float* dst = depth.ptr<float>(y);
      for (int x = 0; x < f.width; ++x) {
        const float d = src[x];
        const bool ok = d > 0.0f && std::isfinite(d);
        dst[x] = ok ? d : nan;
        valid += ok ? 1 : 0;
      }
    }
    current_->release();
    current_->image = image;
    current_->depth = depth;
    return valid;
  }

  /// The current frame becomes the reference (buffers swapped, no copy).
  void make_reference() {
    std::swap(current_, reference_);
    std::swap(current_image_, reference_image_);
    std::swap(current_depth_, reference_depth_);
    reference_pose_ = T_world_cam_;
    has_reference_ = true;
  }

  void finish(slamadapt_track_result& r, Clock::time_point t0) const {
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) r.T_world_cam[i * 4 + j] = T_world_cam_(i, j);
    }
    r.total_ms = ms_since(t0);
  }

  Settings settings_;
  cv::Ptr<cv::rgbd::Odometry> odometry_ = cv::rgbd::RgbdICPOdometry::create();
  cv::Mat camera_matrix_;
  double fx_ = 0, fy_ = 0, cx_ = 0, cy_ = 0;
  cv::Ptr<cv::rgbd::OdometryFrame> current_ = cv::rgbd::OdometryFrame::create();
  cv::Ptr<cv::rgbd::OdometryFrame> reference_ = cv::rgbd::OdometryFrame::create();
  cv::Mat current_image_, current_depth_, reference_image_, reference_depth_;
  cv::Matx44d T_world_cam_ = cv::Matx44d::eye();
  cv::Matx44d reference_pose_ = cv::Matx44d::eye();
  bool has_reference_ = false;
};

OdometryPlugin* self(void* instance) { return static_cast<OdometryPlugin*>(instance); }

// --- C ABI: every entry catches everything (no exception may cross the boundary). ---

void* plugin_create(char* error, size_t error_size) {
  try {
    return new OdometryPlugin();
  } catch (const std::exception& e) {
    set_error(error, error_size, e.what());
    return nullptr;
  }
}

void plugin_destroy(void* instance) { delete self(instance); }

const slamadapt_param_desc* plugin_describe(void*, size_t* count) {
  *count = kParamCount;
  return kParams;
}

int plugin_start(void* instance, const slamadapt_param* params, size_t count, const double T0[16],
                 char* error, size_t error_size) {
  try {
    std::string why;
    const int rc = self(instance)->start(params, count, T0, why);
    if (rc != 0) set_error(error, error_size, why);
    return rc;
  } catch (const std::exception& e) {
    set_error(error, error_size, e.what());
    return 1;
  }
}

int plugin_process(void* instance, const slamadapt_frame* frame, slamadapt_track_result* result) {
  try {
    self(instance)->process(*frame, *result);
    return 0;
  } catch (const std::exception& e) {
    std::snprintf(result->note, sizeof(result->note), "%s", e.what());
    return 1;
  }
}

int plugin_apply(void* instance, const slamadapt_param* params, size_t count, char* error,
                 size_t error_size) {
  try {
    std::string why;
    const int rc = self(instance)->apply(params, count, why);
    if (rc != 0) set_error(error, error_size, why);
    return rc;
  } catch (const std::exception& e) {
    set_error(error, error_size, e.what());
    return 1;
  }
}

int plugin_export(void* instance, const char* path, char* error, size_t error_size) {
  try {
    std::string why;
    const int rc = self(instance)->export_cloud(path, why);
    if (rc != 0) set_error(error, error_size, why);
    return rc;
  } catch (const std::exception& e) {
    set_error(error, error_size, e.what());
    return 1;
  }
}

const slamadapt_plugin_api kApi = {
    SLAMADAPT_PLUGIN_ABI_VERSION,
    sizeof(slamadapt_plugin_api),
    "opencv-rgbd-odometry",
    "OpenCV contrib rgbd frame-to-frame odometry (RgbdICPOdometry / ICPOdometry / RgbdOdometry)",
    plugin_create,
    plugin_destroy,
    plugin_describe,
    plugin_start,
    plugin_process,
    plugin_apply,
    nullptr,  // render: no map to render from
    plugin_export,
};

}  // namespace

extern "C" SLAMADAPT_PLUGIN_EXPORT const slamadapt_plugin_api* slamadapt_plugin_entry(
    uint32_t host_abi_version) {
  return host_abi_version == SLAMADAPT_PLUGIN_ABI_VERSION ? &kApi : nullptr;
}
