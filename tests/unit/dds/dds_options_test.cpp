// DDS options and command validation, without traffic: topic naming (rt/<ns>/slamadapt/...),
// option rules, and what the bridge accepts as a command.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "slamadapt/runtime/dds/dds.hpp"
#include "slamadapt/runtime/dds/dds_bridge.hpp"
#include "slamadapt/runtime/dds/dds_source.hpp"

namespace {

using namespace slamadapt::runtime;

TEST(DdsOptions, TopicsFollowRos2NamingWithAndWithoutNamespace) {
  DdsOptions o;
  EXPECT_EQ(o.topic(dds_topics::kState), "rt/slamadapt/state");
  o.ns = "robot1";
  EXPECT_EQ(o.topic(dds_topics::kEvents), "rt/robot1/slamadapt/events");
  o.ns = "fleet/drone_2";
  EXPECT_EQ(o.topic(dds_topics::kDecisions), "rt/fleet/drone_2/slamadapt/decisions");
  EXPECT_NO_THROW(o.validate());
}

TEST(DdsOptions, RejectsBadNamespaceAndDomainNamingTheField) {
  for (const char* bad : {"/robot", "robot/", "ro bot", "2robot", "a//b"}) {
    DdsOptions o;
    o.ns = bad;
    try {
      o.validate();
      ADD_FAILURE() << "accepted ns '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("dds.ns"), std::string::npos) << e.what();
    }
  }
  for (const int domain : {-1, 233}) {
    DdsOptions o;
    o.domain_id = domain;
    EXPECT_THROW(o.validate(), std::invalid_argument) << domain;
  }
}

TEST(DdsOptions, SecurityNeedsEveryFileOnceEnabled) {
  DdsOptions o;
  o.security.identity_ca = "/nonexistent/ca.pem";
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("identity_ca"), std::string::npos) << e.what();
  }
}

TEST(DdsBridgeOptions, BatteryTopicDefaultsPerLayout) {
  DdsBridgeOptions o;
  EXPECT_EQ(o.battery_topic_name(), "rt/battery_state");
  o.dds.ns = "robot1";
  EXPECT_EQ(o.battery_topic_name(), "rt/robot1/battery_state");
  o.battery = BatteryInput::kPx4BatteryStatus;
  EXPECT_EQ(o.battery_topic_name(), "rt/fmu/out/battery_status");
  o.battery_topic = "/not/a/dds/name";
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(DdsCommandValidation, AcceptsWellFormedCommandsAndRejectsOthersWithTheField) {
  const std::vector<std::string> profiles = {"fast", "robust"};
  Command c;
  c.kind = CommandKind::kForceProfile;
  c.profile = "robust";
  EXPECT_TRUE(validate_dds_command(c, profiles).accepted);
  c.profile = "Robust";
  EXPECT_FALSE(validate_dds_command(c, profiles).accepted) << "names are case-sensitive";
  c = {};
  c.kind = CommandKind::kSetAteTarget;
  for (const double bad : {0.0, -1.0, std::nan(""), -std::numeric_limits<double>::infinity()}) {
    c.ate_target_m = bad;
    const CommandResult r = validate_dds_command(c, profiles);
    EXPECT_FALSE(r.accepted) << bad;
    EXPECT_NE(r.reason.find("ate_target_m"), std::string::npos) << r.reason;
  }
  c.ate_target_m = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(validate_dds_command(c, profiles).accepted) << "+inf means no target";
  c.ate_target_m = 0.05;
  EXPECT_TRUE(validate_dds_command(c, profiles).accepted);
  c = {};
  c.kind = CommandKind::kPauseGating;
  c.profile = "fast";
  EXPECT_FALSE(validate_dds_command(c, profiles).accepted) << "stray field on pause_gating";
}

TEST(DdsLoopbackConfig, KeepsTrafficOnLoopback) {
  const std::string xml = dds_loopback_config_xml(40);
  EXPECT_NE(xml.find("<NetworkInterface name=\"lo\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos);
  EXPECT_NE(xml.find("<Peer address=\"127.0.0.1\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>"), std::string::npos);
}

}  // namespace

namespace {

TEST(DdsSourceOptions, DefaultDepthTopicIsTheOneRegisteredToColour) {
  const slamadapt::runtime::DdsSourceOptions o;
  EXPECT_EQ(o.colour_topic, "rt/camera/color/image_raw");
  EXPECT_EQ(o.depth_topic, "rt/camera/aligned_depth_to_color/image_raw");
}

}  // namespace
