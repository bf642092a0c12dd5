// A cv::Mat path into the library: OpenCV colour or grey image + 16-bit or float depth -> Frame.
//
//   slamadapt::runtime::MatFrameOptions o;  // depth_scale 1000: a RealSense's millimetres
//   slamadapt::runtime::frame_from_mat(bgr, depth, intrinsics, t_s, o, frame);
//   runtime.push(std::move(frame));
//
// This is the one public header that includes OpenCV (its core module only): include it where your
// code already uses OpenCV, and link opencv_core. Nothing else in slamadapt's headers needs OpenCV.
#pragma once

#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "slamadapt/base/frame.hpp"

namespace slamadapt::runtime {

struct MatFrameOptions {
  /// CV_16UC1 depth: units per metre (TUM 5000; RealSense, Kinect v2, 7-Scenes 1000), > 0.
  /// Ignored for CV_32FC1 depth, which is metres already.
  double depth_scale = 1000.0;
  /// Fill Frame::colour from a colour image (grey images never have colour).
  bool keep_colour = true;
  /// The colour image's channel order: OpenCV's BGR (default, as cv::imread and VideoCapture
  /// deliver) or RGB (as many camera SDKs do). Grey is BT.601 either way.
  bool rgb_order = false;
};

/// Fills `frame` (reusing its buffers: no allocation once they have the size) from `image`
/// (CV_8UC3, CV_8UC4 or CV_8UC1) and `depth` (CV_16UC1 in units of 1 / depth_scale metres, 0 = no
/// measurement; or CV_32FC1 metres, 0 or NaN = none). Sets t_s, intensity, colour, depth_m and
/// intrinsics; leaves index and ground truth as they were. Throws std::invalid_argument naming the
/// image and the rule when an image is empty, of another type, or the sizes differ.
void frame_from_mat(const cv::Mat& image,
                    const cv::Mat& depth,
                    const Intrinsics& intrinsics,
                    double t_s,
                    const MatFrameOptions& options,
                    Frame& frame);

/// Decodes the image file `path` (PNG, JPEG, ... as cv::imdecode, `imread_flags` as cv::imread)
/// into `out`, reading it through base/input_file.hpp (a regular file of at most
/// kMaxImageFileBytes: a FIFO or a device is refused, never waited on) into `buffer`, which is
/// reused. "" on success; else the reason, naming the path ("missing image file", "is a FIFO, not
/// a regular file", "cannot decode image (corrupt or truncated PNG/JPEG)"), and `out` is empty, so
/// a bad file can never come back as an earlier image.
std::string read_image_file(const std::filesystem::path& path,
                            int imread_flags,
                            cv::Mat& out,
                            std::vector<unsigned char>& buffer);

}  // namespace slamadapt::runtime
