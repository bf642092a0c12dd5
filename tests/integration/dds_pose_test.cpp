// Pose out, as a ROS 2 node would see it: a bridge in a second process publishes the poses of a
// camera moving at a known body velocity; this process reads rt/<ns>/slamadapt/pose, .../odom and
// rt/tf with the ROS 2 types (geometry_msgs, nav_msgs, tf2_msgs) and the QoS a ROS 2 subscriber
// uses, and checks frame ids, stamps, poses, the odometry twist, and the type names announced in
// discovery. Domain 150, namespace pose_test. And end to end: `slamadapt run --domain N` with
// --map-frame/--camera-frame publishes the SLAM poses of a real run (domain 159).
#include <dds/dds.h>
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <string>
#include <thread>

#include "dds_test_util.hpp"
#include "spawn_program.hpp"
#include "test_data.hpp"
#include "geometry_msgs.h"
#include "nav_msgs.h"
#include "slamadapt/runtime/dds/dds_bridge.hpp"
#include "tf2_msgs.h"

namespace {

using namespace slamadapt::runtime;
using namespace std::chrono_literals;

constexpr int kDomain = 150;
constexpr const char* kNs = "pose_test";
constexpr double kT0 = 100.0;   // first stamp, s
constexpr double kDt = 0.1;     // between frames, s
constexpr double kSpeed = 0.5;  // along the camera's x axis, m/s
constexpr double kYawRate = 0.2;  // about the camera's z axis, rad/s

/// Frame i of the moving camera: constant body velocity, so T_{i+1} = T_i * D.
Eigen::Isometry3d camera_pose(int i) {
  Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
  step.translate(Eigen::Vector3d(kSpeed * kDt, 0.0, 0.0));
  step.rotate(Eigen::AngleAxisd(kYawRate * kDt, Eigen::Vector3d::UnitZ()));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(1.0, 2.0, 0.5);
  for (int k = 0; k < i; ++k) T = T * step;
  return T;
}

/// Every tenth frame (i % 10 == 9) is lost: the bridge must not publish it.
bool is_lost(int i) { return i % 10 == 9; }

/// Posts poses 0, 1, 2, ... every 20 ms for DDS_HOLD_S seconds (best-effort: repeated until read).
int pose_bridge_role() {
  DdsBridgeOptions bo;
  bo.dds = slamadapt::test::loopback_options(kDomain, kNs);
  bo.battery = BatteryInput::kNone;
  bo.map_frame = "world";
  bo.camera_frame = "cam0";
  DdsBridge bridge(bo);
  std::printf("{\"ready\": true}\n");
  std::fflush(stdout);
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::seconds(slamadapt::test::env_int("DDS_HOLD_S", 20));
  for (int i = 0; std::chrono::steady_clock::now() < until; ++i) {
    FramePose p;
    p.index = i;
    p.t_s = kT0 + i * kDt;
    p.T_world_cam = camera_pose(i);
    p.status = is_lost(i) ? PoseStatus::kLost : PoseStatus::kOk;
    bridge.post_pose(p);
    std::this_thread::sleep_for(20ms);
  }
  return 0;
}

SLAMADAPT_DDS_CHILD_ROLES({{"pose_bridge", &pose_bridge_role}});

struct Reader {
  dds_entity_t topic = 0;
  dds_entity_t reader = 0;
};

Reader open_reader(dds_entity_t participant, const dds_topic_descriptor_t* desc,
                   const std::string& name, bool reliable, int depth) {
  Reader r;
  r.topic = dds_create_topic(participant, desc, name.c_str(), nullptr, nullptr);
  EXPECT_GT(r.topic, 0) << name << ": " << dds_strretcode(r.topic);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                       DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  r.reader = dds_create_reader(participant, r.topic, q, nullptr);
  dds_delete_qos(q);
  EXPECT_GT(r.reader, 0) << name << ": " << dds_strretcode(r.reader);
  return r;
}

/// Frame number of a stamp (kT0 + i * kDt), -1 when it is not one.
int frame_of(const builtin_interfaces_msg_dds__Time_& stamp) {
  const double t = stamp.sec + stamp.nanosec * 1e-9;
  const double i = (t - kT0) / kDt;
  return std::abs(i - std::round(i)) < 1e-6 ? int(std::lround(i)) : -1;
}

void expect_pose_of_frame(int i, const geometry_msgs_msg_dds__Point_& p,
                          const geometry_msgs_msg_dds__Quaternion_& q) {
  const Eigen::Isometry3d T = camera_pose(i);
  EXPECT_NEAR(p.x, T.translation().x(), 1e-9) << "frame " << i;
  EXPECT_NEAR(p.y, T.translation().y(), 1e-9) << "frame " << i;
  EXPECT_NEAR(p.z, T.translation().z(), 1e-9) << "frame " << i;
  const Eigen::Quaterniond expected(T.rotation());
  const Eigen::Quaterniond got(q.w, q.x, q.y, q.z);
  EXPECT_NEAR(got.norm(), 1.0, 1e-9);
  EXPECT_NEAR(std::abs(got.dot(expected)), 1.0, 1e-9) << "frame " << i;
}

TEST(DdsPose, ReaderGetsPoseOdomAndTfWithRos2TypesAndPlausibleContents) {
  EXPECT_STREQ(geometry_msgs_msg_dds__PoseStamped__desc.m_typename,
               "geometry_msgs::msg::dds_::PoseStamped_");
  EXPECT_STREQ(nav_msgs_msg_dds__Odometry__desc.m_typename, "nav_msgs::msg::dds_::Odometry_");
  EXPECT_STREQ(tf2_msgs_msg_dds__TFMessage__desc.m_typename, "tf2_msgs::msg::dds_::TFMessage_");
  EXPECT_EQ(geometry_msgs_msg_dds__PoseStamped__desc.m_nkeys, 0u);
  EXPECT_EQ(nav_msgs_msg_dds__Odometry__desc.m_nkeys, 0u);
  EXPECT_EQ(tf2_msgs_msg_dds__TFMessage__desc.m_nkeys, 0u);

  slamadapt::test::ChildProcess child("pose_bridge", {});
  ASSERT_NE(child.next_line(15s).find("ready"), std::string::npos);

  const std::string config = "file://" + slamadapt::test::dds_loopback_file();
  const dds_entity_t domain = dds_create_domain(kDomain, config.c_str());
  ASSERT_GT(domain, 0) << dds_strretcode(domain);
  const dds_entity_t participant = dds_create_participant(kDomain, nullptr, nullptr);
  ASSERT_GT(participant, 0) << dds_strretcode(participant);
  // The QoS a ROS 2 node asks for: sensor data for pose/odom, tf2_ros's listener QoS for tf.
  const Reader pose = open_reader(participant, &geometry_msgs_msg_dds__PoseStamped__desc,
                                  "rt/pose_test/slamadapt/pose", false, 5);
  const Reader odom = open_reader(participant, &nav_msgs_msg_dds__Odometry__desc,
                                  "rt/pose_test/slamadapt/odom", false, 5);
  const Reader tf = open_reader(participant, &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf", true, 100);
  const dds_entity_t publications =
      dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  ASSERT_GT(publications, 0);

  std::set<int> pose_frames, odom_frames, tf_frames;
  std::map<std::string, std::string> announced;
  int odom_with_twist = 0;
  const auto deadline = std::chrono::steady_clock::now() + 15s;
  while (std::chrono::steady_clock::now() < deadline &&
         (pose_frames.size() < 20 || odom_with_twist < 20 || tf_frames.size() < 20 ||
          announced.size() < 3)) {
    void* samples[8] = {};
    dds_sample_info_t infos[8];
    dds_return_t n = dds_take(pose.reader, samples, infos, 8, 8);
    for (int k = 0; k < n; ++k) {
      if (!infos[k].valid_data) continue;
      const auto* m = static_cast<const geometry_msgs_msg_dds__PoseStamped_*>(samples[k]);
      EXPECT_STREQ(m->header.frame_id, "world");
      const int i = frame_of(m->header.stamp);
      ASSERT_GE(i, 0) << "stamp is no frame's";
      expect_pose_of_frame(i, m->pose.position, m->pose.orientation);
      pose_frames.insert(i);
    }
    if (n > 0) dds_return_loan(pose.reader, samples, n);

    n = dds_take(odom.reader, samples, infos, 8, 8);
    for (int k = 0; k < n; ++k) {
      if (!infos[k].valid_data) continue;
      const auto* m = static_cast<const nav_msgs_msg_dds__Odometry_*>(samples[k]);
      EXPECT_STREQ(m->header.frame_id, "world");
      EXPECT_STREQ(m->child_frame_id, "cam0");
      const int i = frame_of(m->header.stamp);
      ASSERT_GE(i, 0);
      expect_pose_of_frame(i, m->pose.pose.position, m->pose.pose.orientation);
      EXPECT_EQ(m->pose.covariance[0], -1.0) << "covariance unknown: element 0 is -1";
      EXPECT_EQ(m->twist.covariance[0], -1.0);
      odom_frames.insert(i);
      if (i > 0) {  // frame 0 has no previous pose: zero twist
        // Body velocity in the camera frame (child_frame_id); across a lost frame the step is
        // two frames long, which bends the chord by half a step's yaw (< 1 %).
        EXPECT_NEAR(m->twist.twist.linear.x, kSpeed, 0.01 * kSpeed) << "frame " << i;
        EXPECT_NEAR(m->twist.twist.linear.y, 0.0, 0.01 * kSpeed) << "frame " << i;
        EXPECT_NEAR(m->twist.twist.linear.z, 0.0, 1e-9);
        EXPECT_NEAR(m->twist.twist.angular.x, 0.0, 1e-9);
        EXPECT_NEAR(m->twist.twist.angular.y, 0.0, 1e-9);
        EXPECT_NEAR(m->twist.twist.angular.z, kYawRate, 1e-6) << "frame " << i;
        ++odom_with_twist;
      }
    }
    if (n > 0) dds_return_loan(odom.reader, samples, n);

    n = dds_take(tf.reader, samples, infos, 8, 8);
    for (int k = 0; k < n; ++k) {
      if (!infos[k].valid_data) continue;
      const auto* m = static_cast<const tf2_msgs_msg_dds__TFMessage_*>(samples[k]);
      ASSERT_EQ(m->transforms._length, 1u);
      const auto& t = m->transforms._buffer[0];
      EXPECT_STREQ(t.header.frame_id, "world");
      EXPECT_STREQ(t.child_frame_id, "cam0");
      const int i = frame_of(t.header.stamp);
      ASSERT_GE(i, 0);
      const geometry_msgs_msg_dds__Point_ p{t.transform.translation.x, t.transform.translation.y,
                                            t.transform.translation.z};
      expect_pose_of_frame(i, p, t.transform.rotation);
      tf_frames.insert(i);
    }
    if (n > 0) dds_return_loan(tf.reader, samples, n);

    n = dds_take(publications, samples, infos, 8, 8);
    for (int k = 0; k < n; ++k) {
      if (!infos[k].valid_data) continue;
      const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(samples[k]);
      const std::string topic = ep->topic_name;
      if (topic == "rt/pose_test/slamadapt/pose" || topic == "rt/pose_test/slamadapt/odom" ||
          topic == "rt/tf") {
        announced[topic] = ep->type_name;
      }
    }
    if (n > 0) dds_return_loan(publications, samples, n);
    std::this_thread::sleep_for(10ms);
  }
  dds_delete(domain);

  EXPECT_GE(pose_frames.size(), 20u);
  EXPECT_GE(odom_with_twist, 20);
  EXPECT_GE(tf_frames.size(), 20u);
  for (const auto* frames : {&pose_frames, &odom_frames, &tf_frames}) {
    for (const int i : *frames) EXPECT_FALSE(is_lost(i)) << "lost frame " << i << " was published";
  }
  const std::map<std::string, std::string> expected = {
      {"rt/pose_test/slamadapt/pose", "geometry_msgs::msg::dds_::PoseStamped_"},
      {"rt/pose_test/slamadapt/odom", "nav_msgs::msg::dds_::Odometry_"},
      {"rt/tf", "tf2_msgs::msg::dds_::TFMessage_"}};
  EXPECT_EQ(announced, expected);
}

TEST(DdsPose, ARunPublishesItsSlamPosesWithTheFramesItWasGiven) {
  constexpr int kRunDomain = 159;
  const auto dir = slamadapt::test::scratch_dir("run");
  const std::string config = "file://" + slamadapt::test::dds_loopback_file();
  const dds_entity_t domain = dds_create_domain(kRunDomain, config.c_str());
  ASSERT_GT(domain, 0) << dds_strretcode(domain);
  const dds_entity_t participant = dds_create_participant(kRunDomain, nullptr, nullptr);
  ASSERT_GT(participant, 0);
  const Reader pose = open_reader(participant, &geometry_msgs_msg_dds__PoseStamped__desc,
                                  "rt/pose_run/slamadapt/pose", false, 5);
  const Reader tf = open_reader(participant, &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf", true, 100);
  const pid_t run = slamadapt::test::spawn_program(
      std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt",
      {"run", "--source", "synthetic:handheld?frames=300&width=160&height=120", "--profiles",
       "none", "--realtime", "--quiet", "--set", "volume_resolution=32", "--set",
       "compute_size_ratio=4", "--domain", std::to_string(kRunDomain), "--ns", "pose_run",
       "--map-frame", "odom0", "--camera-frame", "cam_run", "--dds-config",
       slamadapt::test::dds_loopback_file()},
      dir);
  ASSERT_GT(run, 0);
  int poses = 0, transforms = 0;
  double first_x = 0.0, last_x = 0.0, first_y = 0.0, last_y = 0.0;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (std::chrono::steady_clock::now() < deadline && (poses < 20 || transforms < 20)) {
    void* samples[8] = {};
    dds_sample_info_t infos[8];
    dds_return_t n = dds_take(pose.reader, samples, infos, 8, 8);
    for (int k = 0; k < n; ++k) {
      if (!infos[k].valid_data) continue;
      const auto* m = static_cast<const geometry_msgs_msg_dds__PoseStamped_*>(samples[k]);
      EXPECT_STREQ(m->header.frame_id, "odom0");
      if (poses == 0) {
        first_x = m->pose.position.x;
        first_y = m->pose.position.y;
      }
      last_x = m->pose.position.x;
      last_y = m->pose.position.y;
      ++poses;
    }
    if (n > 0) dds_return_loan(pose.reader, samples, n);
    n = dds_take(tf.reader, samples, infos, 8, 8);
    for (int k = 0; k < n; ++k) {
      if (!infos[k].valid_data) continue;
      const auto* m = static_cast<const tf2_msgs_msg_dds__TFMessage_*>(samples[k]);
      ASSERT_EQ(m->transforms._length, 1u);
      EXPECT_STREQ(m->transforms._buffer[0].header.frame_id, "odom0");
      EXPECT_STREQ(m->transforms._buffer[0].child_frame_id, "cam_run");
      ++transforms;
    }
    if (n > 0) dds_return_loan(tf.reader, samples, n);
    std::this_thread::sleep_for(20ms);
  }
  kill(run, SIGINT);
  EXPECT_EQ(slamadapt::test::wait_exit(run), 0);
  dds_delete(domain);
  EXPECT_GE(poses, 20) << "poses of the run on rt/pose_run/slamadapt/pose";
  EXPECT_GE(transforms, 20);
  // The handheld camera moves: SLAM's poses on DDS move with it.
  EXPECT_GT(std::hypot(last_x - first_x, last_y - first_y), 0.01);
}

}  // namespace
