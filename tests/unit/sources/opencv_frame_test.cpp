// frame_from_mat: OpenCV images into a Frame, exactly (grey by BT.601 as cv::cvtColor, depth scaled),
// and every bad input refused with the rule it broke.
#include "slamadapt/runtime/sources/opencv_frame.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace {

using slamadapt::Frame;
using slamadapt::Intrinsics;
using slamadapt::runtime::frame_from_mat;
using slamadapt::runtime::MatFrameOptions;

cv::Mat test_bgr(int w, int h) {
  cv::Mat bgr(h, w, CV_8UC3);
  cv::randu(bgr, cv::Scalar::all(0), cv::Scalar::all(256));
  return bgr;
}

std::string error_of(const cv::Mat& image, const cv::Mat& depth, const MatFrameOptions& o = {}) {
  Frame f;
  try {
    frame_from_mat(image, depth, Intrinsics{}, 0.0, o, f);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

TEST(FrameFromMat, BgrAndMillimetreDepthBecomeGreyColourAndMetres) {
  const cv::Mat bgr = test_bgr(8, 6);
  cv::Mat depth_mm(6, 8, CV_16UC1);
  for (int v = 0; v < 6; ++v)
    for (int u = 0; u < 8; ++u) depth_mm.at<std::uint16_t>(v, u) = std::uint16_t(500 + 10 * u + v);
  depth_mm.at<std::uint16_t>(2, 3) = 0;
  cv::Mat expected_grey;
  cv::cvtColor(bgr, expected_grey, cv::COLOR_BGR2GRAY);

  Frame f;
  f.index = 42;
  const Intrinsics K{585.0, 585.0, 3.5, 2.5};
  frame_from_mat(bgr, depth_mm, K, 12.5, MatFrameOptions{}, f);
  EXPECT_EQ(f.t_s, 12.5);
  EXPECT_EQ(f.index, 42);  // left as it was
  EXPECT_EQ(f.intrinsics.fx, 585.0);
  ASSERT_EQ(f.width(), 8);
  ASSERT_EQ(f.height(), 6);
  ASSERT_EQ(f.colour.width, 8);
  for (int v = 0; v < 6; ++v) {
    for (int u = 0; u < 8; ++u) {
      EXPECT_EQ(f.intensity(u, v), expected_grey.at<std::uint8_t>(v, u));
      const cv::Vec3b p = bgr.at<cv::Vec3b>(v, u);
      EXPECT_EQ(f.colour(u, v).r, p[2]);
      EXPECT_EQ(f.colour(u, v).b, p[0]);
      EXPECT_FLOAT_EQ(f.depth_m(u, v), float(depth_mm.at<std::uint16_t>(v, u)) / 1000.0f);
    }
  }
  EXPECT_EQ(f.depth_m(3, 2), 0.0f);
}

TEST(FrameFromMat, TumScaleGreyImagesAndFloatMetres) {
  cv::Mat grey(4, 4, CV_8UC1, cv::Scalar(77));
  cv::Mat depth_tum(4, 4, CV_16UC1, cv::Scalar(5000));
  MatFrameOptions tum;
  tum.depth_scale = 5000.0;
  Frame f;
  frame_from_mat(grey, depth_tum, Intrinsics{}, 0.0, tum, f);
  EXPECT_EQ(f.intensity(1, 1), 77);
  EXPECT_TRUE(f.colour.empty());
  EXPECT_FLOAT_EQ(f.depth_m(2, 3), 1.0f);

  cv::Mat depth_m(4, 4, CV_32FC1, cv::Scalar(2.25f));
  depth_m.at<float>(0, 0) = std::nanf("");
  frame_from_mat(grey, depth_m, Intrinsics{}, 0.0, MatFrameOptions{}, f);
  EXPECT_FLOAT_EQ(f.depth_m(3, 3), 2.25f);
  EXPECT_TRUE(std::isnan(f.depth_m(0, 0)));
}

TEST(FrameFromMat, RgbOrderAndBgraAreHonoured) {
  const cv::Mat bgr = test_bgr(5, 5);
  cv::Mat rgb, bgra;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  cv::cvtColor(bgr, bgra, cv::COLOR_BGR2BGRA);
  const cv::Mat depth(5, 5, CV_16UC1, cv::Scalar(1000));
  Frame from_bgr, from_rgb, from_bgra;
  frame_from_mat(bgr, depth, Intrinsics{}, 0.0, MatFrameOptions{}, from_bgr);
  MatFrameOptions rgb_order;
  rgb_order.rgb_order = true;
  frame_from_mat(rgb, depth, Intrinsics{}, 0.0, rgb_order, from_rgb);
  frame_from_mat(bgra, depth, Intrinsics{}, 0.0, MatFrameOptions{}, from_bgra);
  EXPECT_EQ(from_bgr.intensity.pixels, from_rgb.intensity.pixels);
  EXPECT_EQ(from_bgr.intensity.pixels, from_bgra.intensity.pixels);
  for (int i = 0; i < 25; ++i) {
    EXPECT_EQ(from_bgr.colour.pixels[i].g, from_rgb.colour.pixels[i].g);
    EXPECT_EQ(from_bgr.colour.pixels[i].r, from_rgb.colour.pixels[i].r);
    EXPECT_EQ(from_bgr.colour.pixels[i].r, from_bgra.colour.pixels[i].r);
  }
}

TEST(FrameFromMat, BadInputsAreRefusedWithTheRule) {
  const cv::Mat bgr = test_bgr(8, 6);
  const cv::Mat depth(6, 8, CV_16UC1, cv::Scalar(1000));
  EXPECT_NE(error_of(bgr, cv::Mat(5, 8, CV_16UC1)).find("depth image is 8x5 CV_16UC1 but the image is 8x6"),
            std::string::npos);
  EXPECT_NE(error_of(cv::Mat(6, 8, CV_16UC3), depth).find("the image is 8x6 CV_16UC3, expected CV_8UC3"),
            std::string::npos);
  EXPECT_NE(error_of(cv::Mat(6, 8, CV_32FC3), depth).find("expected CV_8UC3"), std::string::npos);
  EXPECT_NE(error_of(bgr, cv::Mat(6, 8, CV_8UC1)).find("depth image is 8x6 CV_8UC1, expected CV_16UC1"),
            std::string::npos);
  EXPECT_NE(error_of(bgr, cv::Mat(6, 8, CV_64FC1)).find("expected CV_16UC1"), std::string::npos);
  EXPECT_NE(error_of(cv::Mat(), depth).find("image is empty"), std::string::npos);
  EXPECT_NE(error_of(bgr, cv::Mat()).find("depth image is empty"), std::string::npos);
  MatFrameOptions bad_scale;
  bad_scale.depth_scale = 0.0;
  EXPECT_NE(error_of(bgr, depth, bad_scale).find("depth_scale 0: expected units per metre > 0"),
            std::string::npos);
  bad_scale.depth_scale = std::nan("");
  EXPECT_NE(error_of(bgr, depth, bad_scale).find("depth_scale"), std::string::npos);
}

TEST(FrameFromMat, ReusesTheFrameBuffers) {
  const cv::Mat bgr = test_bgr(16, 12);
  const cv::Mat depth(12, 16, CV_16UC1, cv::Scalar(800));
  Frame f;
  frame_from_mat(bgr, depth, Intrinsics{}, 0.0, MatFrameOptions{}, f);
  const auto* grey = f.intensity.data();
  const auto* d = f.depth_m.data();
  frame_from_mat(bgr, depth, Intrinsics{}, 1.0, MatFrameOptions{}, f);
  EXPECT_EQ(grey, f.intensity.data());
  EXPECT_EQ(d, f.depth_m.data());
}

}  // namespace
