// TUM source on the real fr1_rpy frames: association agrees with associate.py's rule (computed here
// independently, the O(n^2) way associate.py does it), ground truth lands on the right frames, and
// the images decode to the documented conventions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/runtime/sources/tum.hpp"
#include "test_data.hpp"

namespace slamadapt::runtime {
namespace {

// associate.py's read_file_list: timestamp -> remaining tokens.
std::map<double, std::vector<std::string>> read_file_list(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::map<double, std::vector<std::string>> list;
  std::string line;
  while (std::getline(in, line)) {
    std::replace(line.begin(), line.end(), ',', ' ');
    std::replace(line.begin(), line.end(), '\t', ' ');
    std::istringstream tokens(line);
    std::vector<std::string> v;
    for (std::string t; tokens >> t;) v.push_back(t);
    if (v.size() > 1 && v[0][0] != '#') list[std::stod(v[0])] = {v.begin() + 1, v.end()};
  }
  return list;
}

// associate.py's associate(), literally: all candidates, sorted, greedy, then sorted by time.
std::vector<std::pair<double, double>> associate_py(const std::map<double, std::vector<std::string>>& first,
                                                    const std::map<double, std::vector<std::string>>& second,
                                                    double max_difference) {
  std::vector<std::tuple<double, double, double>> potential;
  for (const auto& [a, fa] : first) {
    for (const auto& [b, fb] : second) {
      if (std::abs(a - b) < max_difference) potential.emplace_back(std::abs(a - b), a, b);
    }
  }
  std::sort(potential.begin(), potential.end());
  std::set<double> first_keys, second_keys;
  for (const auto& [a, fa] : first) first_keys.insert(a);
  for (const auto& [b, fb] : second) second_keys.insert(b);
  std::vector<std::pair<double, double>> matches;
  for (const auto& [diff, a, b] : potential) {
    if (first_keys.count(a) && second_keys.count(b)) {
      first_keys.erase(a);
      second_keys.erase(b);
      matches.emplace_back(a, b);
    }
  }
  std::sort(matches.begin(), matches.end());
  return matches;
}

std::filesystem::path fr1_rpy() { return test::data_path("tum_fr1_rpy"); }

TEST(TumSourceData, AssociatesColourAndDepthLikeAssociatePy) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const auto rgb = read_file_list(fr1_rpy() / "rgb.txt");
  const auto depth = read_file_list(fr1_rpy() / "depth.txt");
  const auto expected = associate_py(rgb, depth, 0.02);
  ASSERT_FALSE(expected.empty());

  auto source = open_source("tum:" + fr1_rpy().string());
  ASSERT_TRUE(source->info().frame_count.has_value());
  EXPECT_EQ(*source->info().frame_count, std::int64_t(expected.size()));
  EXPECT_EQ(source->info().width, 640);
  EXPECT_EQ(source->info().height, 480);

  Frame frame;
  std::vector<double> stamps;
  for (;;) {
    const PullResult r = source->next(frame);
    if (r.status == PullStatus::kEnd) break;
    ASSERT_EQ(r.status, PullStatus::kFrame) << r.reason;
    EXPECT_EQ(frame.index, std::int64_t(stamps.size()));
    stamps.push_back(frame.t_s);
  }
  ASSERT_EQ(stamps.size(), expected.size());
  EXPECT_DOUBLE_EQ(stamps.front(), expected.front().first);
  EXPECT_DOUBLE_EQ(stamps.back(), expected.back().first);
  for (std::size_t k = 0; k < stamps.size(); ++k) EXPECT_DOUBLE_EQ(stamps[k], expected[k].first) << k;
  EXPECT_EQ(source->counters().delivered, std::int64_t(expected.size()));
  EXPECT_EQ(source->counters().skipped, 0);
}

TEST(TumSourceData, LibraryAssociationMatchesOracleOnGroundTruthStamps) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  // Ground truth at ~100 Hz gives several candidates per frame: the greedy order matters here.
  const auto rgb = read_file_list(fr1_rpy() / "rgb.txt");
  const auto gt = read_file_list(fr1_rpy() / "groundtruth.txt");
  const auto expected = associate_py(rgb, gt, 0.02);
  std::vector<double> a, b;
  for (const auto& [t, f] : rgb) a.push_back(t);
  for (const auto& [t, f] : gt) b.push_back(t);
  const auto matches = associate_timestamps(a, b, 0.02);
  ASSERT_EQ(matches.size(), expected.size());
  for (std::size_t k = 0; k < matches.size(); ++k) {
    EXPECT_EQ(a[matches[k].first], expected[k].first);
    EXPECT_EQ(b[matches[k].second], expected[k].second);
  }
}

TEST(TumSourceData, AttachesTheAssociatedGroundTruthPoseToEachFrame) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const auto rgb = read_file_list(fr1_rpy() / "rgb.txt");
  const auto depth = read_file_list(fr1_rpy() / "depth.txt");
  const auto gt = read_file_list(fr1_rpy() / "groundtruth.txt");
  const auto pairs = associate_py(rgb, depth, 0.02);
  std::map<double, std::vector<std::string>> frame_stamps;
  for (const auto& [a, b] : pairs) frame_stamps[a] = {};
  std::map<double, double> gt_of;
  for (const auto& [a, b] : associate_py(frame_stamps, gt, 0.02)) gt_of[a] = b;

  auto source = open_source("tum:" + fr1_rpy().string());
  EXPECT_TRUE(source->info().has_ground_truth);
  Frame frame;
  int with_gt = 0;
  while (source->next(frame).status == PullStatus::kFrame) {
    const auto it = gt_of.find(frame.t_s);
    if (it == gt_of.end()) {
      EXPECT_FALSE(frame.T_world_cam_gt.has_value()) << frame.t_s;
      continue;
    }
    ASSERT_TRUE(frame.T_world_cam_gt.has_value()) << frame.t_s;
    ++with_gt;
    const auto& v = gt.at(it->second);
    const Eigen::Vector3d t(std::stod(v[0]), std::stod(v[1]), std::stod(v[2]));
    const Eigen::Quaterniond q(std::stod(v[6]), std::stod(v[3]), std::stod(v[4]), std::stod(v[5]));
    EXPECT_LT((frame.T_world_cam_gt->translation() - t).norm(), 1e-12);
    EXPECT_LT(Eigen::Quaterniond(frame.T_world_cam_gt->linear()).angularDistance(q.normalized()), 1e-9);
  }
  EXPECT_EQ(with_gt, int(gt_of.size()));
  EXPECT_GT(with_gt, 0);
}

TEST(TumSourceData, DecodesDepthAtScale5000AndIntensityWithBt601Weights) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  auto source = open_source("tum:" + fr1_rpy().string());
  Frame frame;
  ASSERT_EQ(source->next(frame).status, PullStatus::kFrame);
  const auto rgb = read_file_list(fr1_rpy() / "rgb.txt");
  const auto depth = read_file_list(fr1_rpy() / "depth.txt");
  const auto first = associate_py(rgb, depth, 0.02).front();
  const cv::Mat bgr = cv::imread((fr1_rpy() / rgb.at(first.first)[0]).string(), cv::IMREAD_COLOR);
  const cv::Mat d16 = cv::imread((fr1_rpy() / depth.at(first.second)[0]).string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(d16.type(), CV_16UC1);
  int max_grey_error = 0;
  double max_depth_error = 0.0;
  for (int y = 0; y < 480; y += 7) {
    for (int x = 0; x < 640; x += 5) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      const double grey = 0.299 * p[2] + 0.587 * p[1] + 0.114 * p[0];
      max_grey_error = std::max(max_grey_error, int(std::lround(std::abs(grey - frame.intensity(x, y)))));
      EXPECT_EQ(frame.colour(x, y).r, p[2]);
      EXPECT_EQ(frame.colour(x, y).b, p[0]);
      max_depth_error = std::max(max_depth_error,
                                 std::abs(d16.at<std::uint16_t>(y, x) / 5000.0 - frame.depth_m(x, y)));
    }
  }
  EXPECT_LE(max_grey_error, 1);
  EXPECT_LT(max_depth_error, 1e-6);
  EXPECT_DOUBLE_EQ(frame.intrinsics.fx, 525.0);
  EXPECT_DOUBLE_EQ(frame.intrinsics.cy, 239.5);
}

TEST(TumSourceData, Freiburg1PresetAndUndistortionChangeOnlyWhatTheyShould) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  auto plain = open_source("tum:" + fr1_rpy().string() + "?intrinsics=freiburg1");
  auto undistorted = open_source("tum:" + fr1_rpy().string() + "?intrinsics=fr1&undistort=1");
  EXPECT_DOUBLE_EQ(plain->info().intrinsics.fx, 517.3);
  EXPECT_DOUBLE_EQ(undistorted->info().intrinsics.cy, 255.3);
  Frame a, b;
  ASSERT_EQ(plain->next(a).status, PullStatus::kFrame);
  ASSERT_EQ(undistorted->next(b).status, PullStatus::kFrame);
  // The undistorted intensity is OpenCV's undistort of the recorded colour, made grey.
  const auto rgb = read_file_list(fr1_rpy() / "rgb.txt");
  const cv::Mat bgr = cv::imread((fr1_rpy() / rgb.begin()->second[0]).string(), cv::IMREAD_COLOR);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << 517.3, 0, 318.6, 0, 516.5, 255.3, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << 0.2624, -0.9531, -0.0054, 0.0026, 1.1633);
  cv::Mat expected_bgr, expected_grey;
  cv::undistort(bgr, expected_bgr, K, D);
  cv::cvtColor(expected_bgr, expected_grey, cv::COLOR_BGR2GRAY);
  double diff_to_expected = 0.0, diff_to_raw = 0.0;
  for (int y = 20; y < 460; ++y) {
    for (int x = 20; x < 620; ++x) {
      diff_to_expected += std::abs(expected_grey.at<std::uint8_t>(y, x) - b.intensity(x, y));
      diff_to_raw += std::abs(a.intensity(x, y) - b.intensity(x, y));
    }
  }
  const double n = 440.0 * 600.0;
  EXPECT_LT(diff_to_expected / n, 1.0);
  EXPECT_GT(diff_to_raw / n, 4.0 * (diff_to_expected / n + 0.5));
  EXPECT_EQ(a.depth_m.pixels, b.depth_m.pixels);  // depth is left as recorded by default
}

}  // namespace
}  // namespace slamadapt::runtime
