// A cv::Mat path into the library: OpenCV colour or grey image + 16-bit or float depth -> Frame.
//
//   slamadapt::runtime::MatFrameOptions o;  // depth_scale 1000: a RealSense's millimetres
//   slamadapt::runtime::frame_from_mat(bgr, depth, intrinsics, t_s, o, frame);
//   runtime.push(std::move(frame));
//
// This is the one public header that includes OpenCV (its core module only): include it where your
// code already uses OpenCV, and link opencv_core. Nothing else in slamadapt's headers needs OpenCV.
#pragma once

#include <opencv2/core/mat.hpp>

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

}  // namespace slamadapt::runtime
