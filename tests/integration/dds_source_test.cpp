// The DDS frame source against a second process publishing ROS 2 sensor_msgs/Image colour and
// depth the way a camera driver does (rgb8 / bgr8 + 16UC1 mm), paired by stamp; and kept frames
// republished (rgb8 + 32FC1) read back through the same source; the start and idle timeouts.
// Domains 56..59.
#include "slamadapt/runtime/dds/dds_source.hpp"

#include <dds/dds.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <thread>
#include <vector>

#include "dds_test_util.hpp"
#include "sensor_msgs.h"
#include "slamadapt/runtime/sources/sources.hpp"
#include "test_data.hpp"

namespace {

using namespace slamadapt;  // frame types
using namespace slamadapt::runtime;
using namespace std::chrono_literals;

constexpr int kW = 4, kH = 3;

std::uint8_t pixel(int frame, int x, int y, int channel) {
  return std::uint8_t(10 * frame + 20 * x + 7 * y + 50 * channel);
}

/// Publishes frames 0..2 as colour (DDS_ENCODING) + 16UC1 depth with equal stamps, plus a colour
/// image at t = 0.5 whose depth never comes (it must be dropped, not paired).
int camera_role() {
  const int domain = slamadapt::test::env_int("DDS_DOMAIN", 0);
  const std::string encoding = slamadapt::test::env_or("DDS_ENCODING", "rgb8");
  const std::string config = "file://" + slamadapt::test::dds_loopback_file();
  const dds_entity_t d = dds_create_domain(domain, config.c_str());
  const dds_entity_t p = dds_create_participant(domain, nullptr, nullptr);
  if (d < 0 || p < 0) return 1;
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
  const dds_entity_t ct = dds_create_topic(p, &sensor_msgs_msg_dds__Image__desc, "rt/cam/color", nullptr, nullptr);
  const dds_entity_t dt = dds_create_topic(p, &sensor_msgs_msg_dds__Image__desc, "rt/cam/depth", nullptr, nullptr);
  const dds_entity_t cw = dds_create_writer(p, ct, q, nullptr);
  const dds_entity_t dw = dds_create_writer(p, dt, q, nullptr);
  dds_delete_qos(q);
  for (int i = 0; i < 12000; ++i) {  // the writers see the source's readers (they send to them)
    dds_publication_matched_status_t a{}, b{};
    dds_get_publication_matched_status(cw, &a);
    dds_get_publication_matched_status(dw, &b);
    if (a.current_count > 0 && b.current_count > 0) break;
    std::this_thread::sleep_for(10ms);
  }
  if (!slamadapt::test::wait_for_go_file()) return 2;  // and the readers see the writers
  std::vector<std::uint8_t> colour(kW * kH * 3), depth(kW * kH * 2);
  const auto send = [&](dds_entity_t w, double t, const char* enc, std::vector<std::uint8_t>& data,
                        std::uint32_t step) {
    sensor_msgs_msg_dds__Image_ img{};
    img.header.stamp.sec = std::int32_t(t);
    img.header.stamp.nanosec = std::uint32_t(std::lround((t - std::floor(t)) * 1e9));
    img.header.frame_id = const_cast<char*>("cam");
    img.width = kW;
    img.height = kH;
    img.encoding = const_cast<char*>(enc);
    img.step = step;
    img.data._buffer = data.data();
    img.data._length = std::uint32_t(data.size());
    img.data._maximum = img.data._length;
    dds_write(w, &img);
  };
  for (int f = 0; f < 3; ++f) {
    const double t = 1000.0 + f / 30.0;
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        for (int c = 0; c < 3; ++c) colour[(y * kW + x) * 3 + c] = pixel(f, x, y, c);
        const std::uint16_t mm = std::uint16_t(x == 0 && y == 0 ? 0 : 1000 + 100 * f + x + 10 * y);
        depth[(y * kW + x) * 2] = std::uint8_t(mm & 0xff);
        depth[(y * kW + x) * 2 + 1] = std::uint8_t(mm >> 8);
      }
    }
    if (f == 1) send(cw, 1000.01, encoding.c_str(), colour, kW * 3);  // a colour without depth
    send(cw, t, encoding.c_str(), colour, kW * 3);
    send(dw, t, "16UC1", depth, kW * 2);
    std::this_thread::sleep_for(30ms);
  }
  std::this_thread::sleep_for(500ms);
  dds_delete(d);
  return 0;
}

SLAMADAPT_DDS_CHILD_ROLES({{"camera", &camera_role}});

void expect_frames_from_camera(int domain, const std::string& encoding) {
  DdsSourceOptions o;
  o.dds = slamadapt::test::loopback_options(domain);
  o.colour_topic = "rt/cam/color";
  o.depth_topic = "rt/cam/depth";
  o.idle_timeout_s = 3.0;  // the camera's start is waited for by start_timeout_s (30 s)
  o.max_difference_s = 0.001;
  o.use_camera_info = false;  // intrinsics given (camera_info: dds_camera_info_test)
  const auto source = make_dds_source(o);
  const std::filesystem::path go = slamadapt::test::scratch_dir("camera") / "go";
  slamadapt::test::ChildProcess camera("camera", {{"DDS_DOMAIN", std::to_string(domain)},
                                                  {"DDS_ENCODING", encoding},
                                                  {"DDS_GO_FILE", go.string()}});
  ASSERT_TRUE(slamadapt::test::go_when_matched(*source, go)) << "the camera's writers never matched";
  Frame frame;
  for (int f = 0; f < 3; ++f) {
    const PullResult r = source->next(frame);
    ASSERT_EQ(r.status, PullStatus::kFrame) << "frame " << f << ": " << r.reason;
    EXPECT_NEAR(frame.t_s, 1000.0 + f / 30.0, 1e-6);
    ASSERT_EQ(frame.width(), kW);
    ASSERT_EQ(frame.height(), kH);
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        const bool bgr = encoding == "bgr8";
        const int r8 = pixel(f, x, y, bgr ? 2 : 0), g8 = pixel(f, x, y, 1), b8 = pixel(f, x, y, bgr ? 0 : 2);
        const double grey = 0.299 * r8 + 0.587 * g8 + 0.114 * b8;
        EXPECT_NEAR(frame.intensity(x, y), grey, 1.0) << x << "," << y;
        EXPECT_EQ(frame.colour(x, y).r, r8);
        EXPECT_EQ(frame.colour(x, y).b, b8);
        const float expected_m = (x == 0 && y == 0) ? 0.0f : (1000 + 100 * f + x + 10 * y) * 0.001f;
        EXPECT_FLOAT_EQ(frame.depth_m(x, y), expected_m);
      }
    }
  }
  EXPECT_EQ(camera.wait(10s), 0);
  const DdsSourceCounters* c = dds_source_counters(*source);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->frames, 3u);
  EXPECT_EQ(c->colour_images, 4u);
  EXPECT_GE(c->unpaired_dropped, 1u) << "the lone colour image must not be paired";
}

TEST(DdsSource, PairsRgb8AndMillimetreDepthByStamp) { expect_frames_from_camera(56, "rgb8"); }

TEST(DdsSource, PairsBgr8AndMillimetreDepthByStamp) { expect_frames_from_camera(57, "bgr8"); }

TEST(DdsSource, RepublishedKeptFramesReadBackThroughTheSource) {
  DdsFramePublisherOptions po;
  po.dds = slamadapt::test::loopback_options(58, "robot1");
  DdsFramePublisher publisher(po);
  DdsSourceOptions so;
  so.dds = po.dds;
  so.colour_topic = po.dds.topic(dds_topics::kKeptColour);
  so.depth_topic = po.dds.topic(dds_topics::kKeptDepth);
  so.idle_timeout_s = 0.2;
  so.start_timeout_s = 0.2;  // each attempt publishes again
  so.use_camera_info = false;
  const auto source = make_dds_source(so);
  Frame f;
  f.t_s = 12.25;
  f.intensity = IntensityImage(kW, kH, 0);
  f.colour = ColourImage(kW, kH, Rgb8{30, 60, 90});
  f.depth_m = DepthImage(kW, kH, 1.5f);
  f.depth_m(1, 1) = std::nanf("");
  Frame got;
  PullResult r;
  for (int attempt = 0; attempt < 20; ++attempt) {  // best-effort: publish until matched and seen
    ASSERT_TRUE(publisher.publish(f));
    r = source->next(got);
    if (r.status == PullStatus::kFrame) break;
  }
  ASSERT_EQ(r.status, PullStatus::kFrame) << r.reason;
  EXPECT_NEAR(got.t_s, 12.25, 1e-6);
  EXPECT_EQ(got.colour(2, 2).g, 60);
  EXPECT_FLOAT_EQ(got.depth_m(0, 0), 1.5f);
  EXPECT_TRUE(std::isnan(got.depth_m(1, 1)));
}

/// A source on domain 59 whose topics no camera publishes.
DdsSourceOptions no_camera_options() {
  DdsSourceOptions o;
  o.dds = slamadapt::test::loopback_options(59);
  o.colour_topic = "rt/nobody/color";
  o.depth_topic = "rt/nobody/depth";
  o.use_camera_info = false;
  return o;
}

TEST(DdsSource, BeforeTheFirstImageTheStartTimeoutIsWaitedNotTheIdleOne) {
  DdsSourceOptions o = no_camera_options();
  o.idle_timeout_s = 0.1;
  o.start_timeout_s = 1.0;
  const auto source = make_dds_source(o);
  Frame frame;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(source->next(frame).status, PullStatus::kEnd);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 1s) << "ended at the idle timeout";
}

TEST(DdsSource, AStopEndsAWaitForACameraWhateverTheTimeouts) {
  DdsSourceOptions o = no_camera_options();
  o.idle_timeout_s = std::numeric_limits<double>::infinity();
  o.start_timeout_s = 0.0;  // no start timeout either: without a stop it would wait for ever
  const auto source = make_dds_source(o);
  std::thread stopper([&] {
    std::this_thread::sleep_for(300ms);
    source->interrupt();
  });
  Frame frame;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(source->next(frame).status, PullStatus::kEnd);
  const auto waited = std::chrono::steady_clock::now() - t0;
  stopper.join();
  EXPECT_LT(waited, 10s) << "the stop was not obeyed";
  EXPECT_EQ(source->next(frame).status, PullStatus::kEnd) << "a stopped source stays ended";
}

TEST(DdsSource, UriWithUnknownKeyIsRefusedWithItsName) {
  std::map<std::string, std::string> params{{"colour", "rt/c"}, {"bogus", "1"}};
  try {
    (void)open_dds_source("dds:59?colour=rt/c&bogus=1", "59", params);
    FAIL() << "accepted an unknown key";
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("bogus"), std::string::npos) << e.what();
  }
}

TEST(DdsSource, OpenSourceKnowsTheDdsScheme) {
  // Refused on its unknown key before any participant exists: proves open_source dispatches dds:.
  try {
    (void)slamadapt::runtime::open_source("dds:59?bogus=1");
    FAIL() << "accepted an unknown key";
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("for dds"), std::string::npos) << e.what();
  }
}

}  // namespace
