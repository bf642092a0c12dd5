// Type and topic names are what rmw_cyclonedds uses for the equivalent ROS 2 messages: read back
// from the idlc-generated descriptors and from discovery data (the builtin DCPSPublication topic
// as another process's bridge announces its writers). Domains 50..51.
#include <dds/dds.h>
#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>

#include "dds_test_util.hpp"
#include "px4_msgs.h"
#include "sensor_msgs.h"
#include "slamadapt/runtime/dds/dds_bridge.hpp"
#include "slamadapt_msgs.h"
#include "std_msgs.h"

namespace {

using namespace slamadapt::runtime;
using namespace std::chrono_literals;

/// Runs a bridge with namespace DDS_NS until killed.
int bridge_role() {
  DdsBridgeOptions bo;
  bo.dds = slamadapt::test::loopback_options(slamadapt::test::env_int("DDS_DOMAIN", 0),
                                             slamadapt::test::env_or("DDS_NS", ""));
  DdsBridge bridge(bo);
  RuntimeState s;
  s.active_profile = "fast";
  bridge.post_state(s);
  std::printf("{\"ready\": true}\n");
  std::fflush(stdout);
  std::this_thread::sleep_for(std::chrono::seconds(slamadapt::test::env_int("DDS_HOLD_S", 10)));
  return 0;
}

SLAMADAPT_DDS_CHILD_ROLES({{"bridge", &bridge_role}});

TEST(DdsNames, GeneratedTypeNamesAreTheRos2Ones) {
  // rmw_cyclonedds: <package>::msg::dds_::<Message>_
  EXPECT_STREQ(slamadapt_msgs_msg_dds__State__desc.m_typename, "slamadapt_msgs::msg::dds_::State_");
  EXPECT_STREQ(slamadapt_msgs_msg_dds__AdaptationEvent__desc.m_typename,
               "slamadapt_msgs::msg::dds_::AdaptationEvent_");
  EXPECT_STREQ(slamadapt_msgs_msg_dds__FrameDecision__desc.m_typename,
               "slamadapt_msgs::msg::dds_::FrameDecision_");
  EXPECT_STREQ(slamadapt_msgs_msg_dds__Command__desc.m_typename,
               "slamadapt_msgs::msg::dds_::Command_");
  EXPECT_STREQ(sensor_msgs_msg_dds__BatteryState__desc.m_typename,
               "sensor_msgs::msg::dds_::BatteryState_");
  EXPECT_STREQ(sensor_msgs_msg_dds__Image__desc.m_typename, "sensor_msgs::msg::dds_::Image_");
  EXPECT_STREQ(px4_msgs_msg_dds__BatteryStatus__desc.m_typename,
               "px4_msgs::msg::dds_::BatteryStatus_");
  EXPECT_STREQ(std_msgs_msg_dds__Header__desc.m_typename, "std_msgs::msg::dds_::Header_");
  // Keyless: ROS 2 readers do not match keyed writers.
  EXPECT_EQ(slamadapt_msgs_msg_dds__State__desc.m_nkeys, 0u);
  EXPECT_EQ(slamadapt_msgs_msg_dds__AdaptationEvent__desc.m_nkeys, 0u);
  EXPECT_EQ(slamadapt_msgs_msg_dds__FrameDecision__desc.m_nkeys, 0u);
  EXPECT_EQ(slamadapt_msgs_msg_dds__Command__desc.m_nkeys, 0u);
  EXPECT_EQ(sensor_msgs_msg_dds__BatteryState__desc.m_nkeys, 0u);
  EXPECT_EQ(sensor_msgs_msg_dds__Image__desc.m_nkeys, 0u);
}

TEST(DdsNames, TopicNamesFollowRos2InDiscoveryData) {
  constexpr int kDomain = 50;
  slamadapt::test::ChildProcess child("bridge",
                                      {{"DDS_DOMAIN", std::to_string(kDomain)}, {"DDS_NS", "robot1"}});
  ASSERT_NE(child.next_line(10s).find("ready"), std::string::npos);

  const std::string config = "file://" + slamadapt::test::dds_loopback_file();
  const dds_entity_t domain = dds_create_domain(kDomain, config.c_str());
  ASSERT_GT(domain, 0) << dds_strretcode(domain);
  const dds_entity_t participant = dds_create_participant(kDomain, nullptr, nullptr);
  ASSERT_GT(participant, 0) << dds_strretcode(participant);
  const dds_entity_t reader =
      dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  ASSERT_GT(reader, 0) << dds_strretcode(reader);

  const std::map<std::string, std::string> expected = {
      {"rt/robot1/slamadapt/state", "slamadapt_msgs::msg::dds_::State_"},
      {"rt/robot1/slamadapt/events", "slamadapt_msgs::msg::dds_::AdaptationEvent_"},
      {"rt/robot1/slamadapt/decisions", "slamadapt_msgs::msg::dds_::FrameDecision_"},
  };
  std::map<std::string, std::string> seen;
  std::set<std::string> reliability;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (seen.size() < expected.size() && std::chrono::steady_clock::now() < deadline) {
    void* samples[16] = {};
    dds_sample_info_t infos[16];
    const dds_return_t n = dds_take(reader, samples, infos, 16, 16);
    for (int i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
      const std::string topic = ep->topic_name;
      if (expected.count(topic) != 0) {
        seen[topic] = ep->type_name;
        dds_durability_kind_t durability;
        if (topic.find("/state") != std::string::npos &&
            dds_qget_durability(ep->qos, &durability)) {
          EXPECT_EQ(durability, DDS_DURABILITY_TRANSIENT_LOCAL) << "state must be transient-local";
        }
      }
    }
    if (n > 0) dds_return_loan(reader, samples, n);
    std::this_thread::sleep_for(20ms);
  }
  dds_delete(domain);
  EXPECT_EQ(seen, expected);
}

}  // namespace
