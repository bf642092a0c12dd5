// TUM RGB-D (and ICL-NUIM in TUM layout) folder source.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>

#include "slamadapt/base/parse_number.hpp"
#include "slamadapt/runtime/sources/opencv_frame.hpp"
#include "slamadapt/runtime/sources/tum.hpp"
#include "source_factories.hpp"
#include "tum_format.hpp"

namespace slamadapt::runtime::detail {
namespace {

static_assert(sizeof(Rgb8) == 3, "Rgb8 must be tightly packed to wrap it in a cv::Mat");

struct FramePair {
  double t_rgb_s = 0.0;
  double t_depth_s = 0.0;
  std::filesystem::path rgb_path;
  std::filesystem::path depth_path;
  std::optional<Eigen::Isometry3d> T_world_cam_gt;
};

class TumSource final : public FrameSource {
 public:
  TumSource(SourceInfo info, std::vector<FramePair> pairs, const Calibration& calibration,
            const SourceOptions& options)
      : info_(std::move(info)), pairs_(std::move(pairs)), options_(options) {
    K_ = (cv::Mat_<double>(3, 3) << calibration.intrinsics.fx, 0, calibration.intrinsics.cx, 0,
          calibration.intrinsics.fy, calibration.intrinsics.cy, 0, 0, 1);
    D_ = (cv::Mat_<double>(1, 5) << calibration.k1, calibration.k2, calibration.p1, calibration.p2,
          calibration.k3);
    undistort_ = options.undistort && calibration.has_distortion();
    if (undistort_) {
      cv::initUndistortRectifyMap(K_, D_, cv::Mat(), K_, cv::Size(info_.width, info_.height),
                                  CV_16SC2, map1_, map2_);
    }
  }

  const SourceInfo& info() const override { return info_; }
  SourceCounters counters() const override { return counters_; }

  PullResult next(Frame& frame) override {
    if (next_ >= pairs_.size()) return {PullStatus::kEnd, {}};
    const std::size_t k = next_++;
    const FramePair& pair = pairs_[k];
    std::string reason;
    if (!load_colour(pair.rgb_path, reason) || !load_depth(pair.depth_path, reason)) {
      ++counters_.skipped;
      return {PullStatus::kSkipped, "frame " + std::to_string(k) + " (t=" + stamp(pair.t_rgb_s) +
                                        "): " + reason};
    }
    if (depth16_.cols != bgr_.cols || depth16_.rows != bgr_.rows) {
      ++counters_.skipped;
      return {PullStatus::kSkipped,
              "frame " + std::to_string(k) + ": " + pair.depth_path.string() + " is " +
                  std::to_string(depth16_.cols) + "x" + std::to_string(depth16_.rows) +
                  " but the colour image " + pair.rgb_path.string() + " is " +
                  std::to_string(bgr_.cols) + "x" + std::to_string(bgr_.rows)};
    }
    if (bgr_.cols != info_.width || bgr_.rows != info_.height) {
      ++counters_.skipped;
      return {PullStatus::kSkipped, "frame " + std::to_string(k) + ": " + pair.rgb_path.string() +
                                        " is " + std::to_string(bgr_.cols) + "x" +
                                        std::to_string(bgr_.rows) + ", the sequence is " +
                                        std::to_string(info_.width) + "x" +
                                        std::to_string(info_.height)};
    }
    const cv::Mat* bgr = &bgr_;
    const cv::Mat* depth16 = &depth16_;
    if (undistort_) {
      cv::remap(bgr_, bgr_undistorted_, map1_, map2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      bgr = &bgr_undistorted_;
      if (options_.undistort_depth) {
        cv::remap(depth16_, depth16_undistorted_, map1_, map2_, cv::INTER_NEAREST,
                  cv::BORDER_CONSTANT);
        depth16 = &depth16_undistorted_;
      }
    }
    const int w = bgr->cols, h = bgr->rows;
    frame.t_s = pair.t_rgb_s;
    frame.index = std::int64_t(k);
    frame.intrinsics = info_.intrinsics;
    frame.T_world_cam_gt = pair.T_world_cam_gt;
    frame.intensity.resize(w, h);
    cv::Mat grey(h, w, CV_8UC1, frame.intensity.data());
    cv::cvtColor(*bgr, grey, cv::COLOR_BGR2GRAY);  // == RGB2GRAY on RGB: BT.601 weights
    if (options_.load_colour) {
      frame.colour.resize(w, h);
      cv::Mat rgb(h, w, CV_8UC3, frame.colour.data());
      cv::cvtColor(*bgr, rgb, cv::COLOR_BGR2RGB);
    } else {
      frame.colour.resize(0, 0);
    }
    frame.depth_m.resize(w, h);
    cv::Mat depth(h, w, CV_32FC1, frame.depth_m.data());
    depth16->convertTo(depth, CV_32F, 1.0 / options_.depth_scale);
    ++counters_.delivered;
    return {PullStatus::kFrame, {}};
  }

 private:
  static std::string stamp(double t) { return detail::tum_stamp(t); }

  bool decode(const std::filesystem::path& path, cv::Mat& out, std::string& reason) {
    reason = read_image_file(path, cv::IMREAD_UNCHANGED, out, file_buffer_);
    return reason.empty();
  }

  bool load_colour(const std::filesystem::path& path, std::string& reason) {
    if (!decode(path, bgr_, reason)) return false;
    if (bgr_.depth() != CV_8U) {
      reason = path.string() + ": colour image has " + std::to_string(8 * bgr_.elemSize1()) +
               "-bit channels, expected 8-bit";
      return false;
    }
    if (bgr_.channels() == 1) {
      cv::cvtColor(bgr_, bgr_converted_, cv::COLOR_GRAY2BGR);
      std::swap(bgr_, bgr_converted_);
    } else if (bgr_.channels() == 4) {
      cv::cvtColor(bgr_, bgr_converted_, cv::COLOR_BGRA2BGR);
      std::swap(bgr_, bgr_converted_);
    } else if (bgr_.channels() != 3) {
      reason = path.string() + ": colour image has " + std::to_string(bgr_.channels()) +
               " channels, expected 3";
      return false;
    }
    return true;
  }

  bool load_depth(const std::filesystem::path& path, std::string& reason) {
    if (!decode(path, depth16_, reason)) return false;
    if (depth16_.type() != CV_16UC1) {
      reason = path.string() + ": depth image is " + std::to_string(8 * depth16_.elemSize1()) +
               "-bit with " + std::to_string(depth16_.channels()) +
               " channel(s), expected 16-bit single channel (value / " +
               format_number(options_.depth_scale) + " = metres; key depth_scale)";
      return false;
    }
    return true;
  }

  SourceInfo info_;
  std::vector<FramePair> pairs_;
  SourceOptions options_;
  SourceCounters counters_;
  std::size_t next_ = 0;
  bool undistort_ = false;
  cv::Mat K_, D_, map1_, map2_;
  std::vector<uchar> file_buffer_;
  cv::Mat bgr_, bgr_converted_, bgr_undistorted_, depth16_, depth16_undistorted_;
};

// Image size of the first decodable colour image (640x480 when none decodes: frames are then
// skipped one by one with their own reasons).
cv::Size probe_size(const std::vector<FramePair>& pairs) {
  std::vector<unsigned char> buffer;
  cv::Mat img;
  for (std::size_t k = 0; k < pairs.size() && k < 8; ++k) {
    if (read_image_file(pairs[k].rgb_path, cv::IMREAD_UNCHANGED, img, buffer).empty()) {
      return img.size();
    }
  }
  return {640, 480};
}

void check_tum_folder(const std::string& what, const std::filesystem::path& folder,
                      const std::filesystem::path& rgb_list,
                      const std::filesystem::path& depth_list) {
  std::error_code ec;
  if (folder.empty()) throw SourceError(what + "no folder given (expected e.g. tum:/data/fr1_rpy)");
  if (!std::filesystem::exists(folder, ec)) throw SourceError(what + "folder " + folder.string() + " does not exist");
  if (!std::filesystem::is_directory(folder, ec)) throw SourceError(what + folder.string() + " is not a folder");
  if (!std::filesystem::exists(rgb_list) || !std::filesystem::exists(depth_list)) {
    throw SourceError(what + "folder " + folder.string() +
                      " is not a TUM RGB-D sequence: it needs rgb.txt and depth.txt" +
                      (std::filesystem::is_empty(folder, ec) ? " (the folder is empty)" : ""));
  }
}

// Colour and depth images paired by their stamps, at most options.max_frames of them.
std::vector<FramePair> pair_frames(const std::string& what, const std::filesystem::path& folder,
                                   const std::vector<TumListEntry>& rgb,
                                   const std::vector<TumListEntry>& depth,
                                   const std::filesystem::path& rgb_list,
                                   const std::filesystem::path& depth_list,
                                   const SourceOptions& options) {
  std::vector<double> t_rgb, t_depth;
  for (const auto& e : rgb) t_rgb.push_back(e.t_s);
  for (const auto& e : depth) t_depth.push_back(e.t_s);
  const auto matches = associate_timestamps(t_rgb, t_depth, options.max_difference_s);
  if (matches.empty()) {
    throw SourceError(what + "no colour image in " + rgb_list.string() +
                      " has a depth image in " + depth_list.string() + " within " +
                      std::to_string(options.max_difference_s) + " s");
  }
  std::vector<FramePair> pairs;
  pairs.reserve(matches.size());
  for (const auto& [i, j] : matches) {
    pairs.push_back({rgb[i].t_s, depth[j].t_s, folder / rgb[i].fields[0], folder / depth[j].fields[0], {}});
  }
  if (options.max_frames && std::int64_t(pairs.size()) > *options.max_frames) {
    pairs.resize(std::size_t(*options.max_frames));
  }
  return pairs;
}

// The pose of one groundtruth.txt line (`tx ty tz qx qy qz qw`), each number by the strict parser
// (no hex, no spaces); nullopt for a quaternion of norm 0, which TUM's tools read as "no
// orientation" (never as the identity).
std::optional<Eigen::Isometry3d> gt_pose(const std::string& what, const std::filesystem::path& gt_list,
                          const TumListEntry& entry) {
  static constexpr const char* kNames[7] = {"tx", "ty", "tz", "qx", "qy", "qz", "qw"};
  const std::string where = what + gt_list.string() + ":" + std::to_string(entry.line) + ":";
  double v[7];
  for (int f = 0; f < 7; ++f) {
    const std::string& field = entry.fields[std::size_t(f)];
    const std::optional<double> value = to_number(field);
    if (!value) {
      throw SourceError(where + " malformed line: field " + std::to_string(f + 2) + " (" +
                        kNames[f] + ") '" + field + "' is not a number");
    }
    v[f] = *value;
  }
  if (v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6] < 1e-12) return std::nullopt;
  return tum_pose(v[0], v[1], v[2], v[3], v[4], v[5], v[6]);
}

// Ground truth, associated to the colour stamps by the same rule (no interpolation). Returns the
// number of frames that got a pose.
std::int64_t attach_ground_truth(const std::string& what, const std::filesystem::path& folder,
                                 const SourceOptions& options, std::vector<FramePair>& pairs,
                                 std::vector<std::string>& warnings) {
  std::int64_t with_gt = 0;
  const auto gt_list = options.groundtruth_file.empty()
                           ? folder / "groundtruth.txt"
                           : std::filesystem::path(options.groundtruth_file);
  if (!std::filesystem::exists(gt_list)) {
    if (options.groundtruth_file.empty()) return with_gt;
    throw SourceError(what + ": groundtruth=" + options.groundtruth_file + ": no such file");
  }
  TumListReadOptions gt_options;
  gt_options.expected_fields = 7;
  gt_options.skip_bad_lines = options.skip_bad_list_lines;
  const auto gt = read_tum_list(gt_list, gt_options, &warnings);
  std::vector<double> t_frames, t_gt;
  for (const auto& p : pairs) t_frames.push_back(p.t_rgb_s);
  for (const auto& e : gt) t_gt.push_back(e.t_s);
  std::int64_t no_orientation = 0;
  int first_line = 0;
  for (const auto& [i, j] : associate_timestamps(t_frames, t_gt, options.max_difference_s)) {
    pairs[i].T_world_cam_gt = gt_pose(what, gt_list, gt[j]);
    if (pairs[i].T_world_cam_gt) {
      ++with_gt;
    } else if (no_orientation++ == 0) {
      first_line = gt[j].line;
    }
  }
  if (no_orientation > 0) {
    warnings.push_back(gt_list.string() + ":" + std::to_string(first_line) + ": " +
                       std::to_string(no_orientation) +
                       " ground-truth pose(s) with quaternion 0 0 0 0 (no orientation, as TUM's "
                       "tools read them): those frames have no ground truth");
  }
  return with_gt;
}

// The preset (or the given pinhole) for images of `size`.
Calibration tum_calibration(const SourceOptions& options, DatasetKind kind, cv::Size size) {
  IntrinsicsPreset preset = options.intrinsics;
  if (preset == IntrinsicsPreset::kAuto) {
    preset = kind == DatasetKind::kIclNuim ? IntrinsicsPreset::kIclNuim
                                           : IntrinsicsPreset::kTumRecommended;
  }
  Calibration calibration = calibration_of(preset);
  if (options.pinhole) {
    calibration = Calibration{*options.pinhole};  // the camera's own, at the images' size
  } else if (size.width != 640) {
    // The presets are for 640x480; a downscaled recording keeps the same field of view.
    calibration.intrinsics = calibration.intrinsics.scaled(size.width / 640.0);
  }
  return calibration;
}

}  // namespace

std::unique_ptr<FrameSource> open_tum_folder(const std::string& uri,
                                             const std::filesystem::path& folder, DatasetKind kind,
                                             const SourceOptions& options) {
  const std::string what = uri + ": ";
  const auto rgb_list = folder / "rgb.txt";
  const auto depth_list = folder / "depth.txt";
  check_tum_folder(what, folder, rgb_list, depth_list);
  SourceInfo info;
  info.uri = uri;
  TumListReadOptions list_options;
  list_options.expected_fields = 1;
  list_options.skip_bad_lines = options.skip_bad_list_lines;
  const auto rgb = read_tum_list(rgb_list, list_options, &info.warnings);
  const auto depth = read_tum_list(depth_list, list_options, &info.warnings);
  if (rgb.empty()) throw SourceError(what + rgb_list.string() + " lists no images");
  if (depth.empty()) throw SourceError(what + depth_list.string() + " lists no images");
  std::vector<FramePair> pairs =
      pair_frames(what, folder, rgb, depth, rgb_list, depth_list, options);
  const std::int64_t with_gt = attach_ground_truth(what, folder, options, pairs, info.warnings);

  const cv::Size size = probe_size(pairs);
  const Calibration calibration = tum_calibration(options, kind, size);
  if (!options.pinhole && size.width * 3 != size.height * 4) {
    info.warnings.push_back(
        what + "images are " + std::to_string(size.width) + "x" + std::to_string(size.height) +
        ", not 4:3: the 640x480 preset's intrinsics (scaled by width: cx " +
        format_number(calibration.intrinsics.cx) + ", cy " +
        format_number(calibration.intrinsics.cy) +
        ") do not fit them; give fx=&fy=&cx=&cy= or calibration=FILE");
  }
  info.width = size.width;
  info.height = size.height;
  info.intrinsics = calibration.intrinsics;
  info.frame_count = std::int64_t(pairs.size());
  info.has_ground_truth = with_gt > 0;
  info.inputs.push_back(folder.string());
  if (!options.groundtruth_file.empty()) info.inputs.push_back(options.groundtruth_file);
  if (!options.calibration_file.empty()) info.inputs.push_back(options.calibration_file);
  if (pairs.size() >= 2) {
    info.nominal_rate_hz = double(pairs.size() - 1) / (pairs.back().t_rgb_s - pairs.front().t_rgb_s);
  }
  std::ostringstream description;
  description << (kind == DatasetKind::kIclNuim ? "ICL-NUIM" : "TUM RGB-D") << " folder "
              << folder.string() << ", " << pairs.size() << " frames (" << rgb.size()
              << " colour, " << depth.size() << " depth listed), " << size.width << "x"
              << size.height << ", ground truth for " << with_gt;
  info.description = description.str();
  return std::make_unique<TumSource>(std::move(info), std::move(pairs), calibration, options);
}

}  // namespace slamadapt::runtime::detail
