#include "slamadapt/runtime/sources/opencv_frame.hpp"

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "slamadapt/base/input_file.hpp"
#include "slamadapt/base/parse_number.hpp"

namespace slamadapt::runtime {
namespace {

std::string describe(const cv::Mat& m) {
  std::string s = std::to_string(m.cols);
  s.append("x").append(std::to_string(m.rows)).append(" ").append(cv::typeToString(m.type()));
  return s;
}

}  // namespace

void frame_from_mat(const cv::Mat& image,
                    const cv::Mat& depth,
                    const Intrinsics& intrinsics,
                    double t_s,
                    const MatFrameOptions& options,
                    Frame& frame) {
  const std::string what = "frame_from_mat: ";
  if (image.empty()) throw std::invalid_argument(what + "the colour/grey image is empty");
  if (depth.empty()) throw std::invalid_argument(what + "the depth image is empty");
  const int type = image.type();
  if (type != CV_8UC3 && type != CV_8UC4 && type != CV_8UC1) {
    throw std::invalid_argument(what + "the image is " + describe(image) +
                                ", expected CV_8UC3 (BGR), CV_8UC4 (BGRA) or CV_8UC1 (grey)");
  }
  if (depth.type() != CV_16UC1 && depth.type() != CV_32FC1) {
    throw std::invalid_argument(what + "the depth image is " + describe(depth) +
                                ", expected CV_16UC1 (units of 1/depth_scale m) or CV_32FC1 (m)");
  }
  if (depth.size() != image.size()) {
    throw std::invalid_argument(what + "the depth image is " + describe(depth) +
                                " but the image is " + describe(image) +
                                " (depth must be registered to the image, same size)");
  }
  if (depth.type() == CV_16UC1 && !(options.depth_scale > 0.0 && std::isfinite(options.depth_scale))) {
    throw std::invalid_argument(what + "depth_scale " + format_number(options.depth_scale) +
                                ": expected units per metre > 0");
  }
  const int w = image.cols, h = image.rows;
  frame.t_s = t_s;
  frame.intrinsics = intrinsics;
  frame.intensity.resize(w, h);
  cv::Mat grey(h, w, CV_8UC1, frame.intensity.data());
  const bool rgb = options.rgb_order;
  if (type == CV_8UC1) {
    image.copyTo(grey);
  } else if (type == CV_8UC3) {
    cv::cvtColor(image, grey, rgb ? cv::COLOR_RGB2GRAY : cv::COLOR_BGR2GRAY);
  } else {
    cv::cvtColor(image, grey, rgb ? cv::COLOR_RGBA2GRAY : cv::COLOR_BGRA2GRAY);
  }
  if (options.keep_colour && type != CV_8UC1) {
    frame.colour.resize(w, h);
    cv::Mat colour(h, w, CV_8UC3, frame.colour.data());
    if (type == CV_8UC3) {
      if (rgb) image.copyTo(colour);
      else cv::cvtColor(image, colour, cv::COLOR_BGR2RGB);
    } else {
      cv::cvtColor(image, colour, rgb ? cv::COLOR_RGBA2RGB : cv::COLOR_BGRA2RGB);
    }
  } else {
    frame.colour.resize(0, 0);
  }
  frame.depth_m.resize(w, h);
  cv::Mat depth_m(h, w, CV_32FC1, frame.depth_m.data());
  if (depth.type() == CV_16UC1) {
    depth.convertTo(depth_m, CV_32F, 1.0 / options.depth_scale);
  } else {
    depth.copyTo(depth_m);
  }
}

std::string read_image_file(const std::filesystem::path& path,
                            int imread_flags,
                            cv::Mat& out,
                            std::vector<unsigned char>& buffer) {
  out.release();
  if (const std::string why = read_input_file(path, kMaxImageFileBytes, buffer); !why.empty()) {
    if (why == "does not exist") return path.string() + ": missing image file (it does not exist)";
    return path.string() + ": image file " + why;
  }
  if (buffer.empty()) return path.string() + ": empty image file";
  try {
    cv::imdecode(buffer, imread_flags, &out);
  } catch (const cv::Exception&) {
    out.release();
  }
  if (out.empty()) return path.string() + ": cannot decode image (corrupt or truncated PNG/JPEG)";
  return {};
}

}  // namespace slamadapt::runtime
