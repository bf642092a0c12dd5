// Value types of events.hpp: fixed-size names, reason/kind names, command validation.
#include "slamadapt/runtime/core/events.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <type_traits>
#include <vector>

namespace slamadapt::runtime {
namespace {

TEST(FixedString, TruncatesLongNamesAndKeepsTerminator) {
  const std::string long_name(200, 'x');
  const Name n(long_name);
  EXPECT_EQ(n.size(), Name::capacity());
  EXPECT_EQ(n.c_str()[n.size()], '\0');
  EXPECT_EQ(n.view(), std::string(Name::capacity(), 'x'));
}

TEST(FixedString, ComparesByContent) {
  Name a("fast");
  Name b;
  b = std::string_view("fast");
  EXPECT_EQ(a, b);
  EXPECT_TRUE(a == std::string_view("fast"));
  b = std::string_view("robust");
  EXPECT_FALSE(a == b);
}

TEST(Events, PerFrameTypesHoldNoHeapMemory) {
  // Trivially copyable = no owning pointers inside: copying them never allocates.
  EXPECT_TRUE(std::is_trivially_copyable_v<Name>);
  EXPECT_TRUE(std::is_trivially_copyable_v<FrameDecision>);
  EXPECT_TRUE(std::is_trivially_copyable_v<RuntimeState>);
}

TEST(Events, KeptReasonsAreExactlyTheKeepRules) {
  EXPECT_TRUE(is_kept(DecisionReason::kFirstFrame));
  EXPECT_TRUE(is_kept(DecisionReason::kMaxGap));
  EXPECT_TRUE(is_kept(DecisionReason::kIntensityDivergence));
  EXPECT_TRUE(is_kept(DecisionReason::kDepthDivergence));
  EXPECT_TRUE(is_kept(DecisionReason::kGatingPaused));
  EXPECT_TRUE(is_kept(DecisionReason::kEveryFrame));
  EXPECT_TRUE(is_kept(DecisionReason::kFixedRateKeep));
  EXPECT_FALSE(is_kept(DecisionReason::kBelowThreshold));
  EXPECT_FALSE(is_kept(DecisionReason::kInputQueueFull));
  EXPECT_FALSE(is_kept(DecisionReason::kSlamQueueFull));
  EXPECT_FALSE(is_kept(DecisionReason::kInvalidFrame));
  EXPECT_FALSE(is_kept(DecisionReason::kFixedRate));
  EXPECT_FALSE(is_kept(DecisionReason::kRuntimeStopped));
}

TEST(Events, CommandKindNamesRoundTrip) {
  for (const CommandKind k :
       {CommandKind::kForceProfile, CommandKind::kReleaseProfile, CommandKind::kSetAteTarget,
        CommandKind::kPauseGating, CommandKind::kResumeGating}) {
    CommandKind parsed = CommandKind::kReleaseProfile;
    ASSERT_TRUE(parse_command_kind(to_string(k), parsed)) << to_string(k);
    EXPECT_EQ(parsed, k);
  }
  CommandKind unused{};
  EXPECT_FALSE(parse_command_kind("force", unused));
}

TEST(Command, ForceProfileRejectsUnknownNameAndListsKnownOnes) {
  const std::vector<std::string> names{"fast", "robust"};
  Command c;
  c.kind = CommandKind::kForceProfile;
  c.profile = "turbo";
  const CommandResult r = validate(c, names);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reason.find("turbo"), std::string::npos);
  EXPECT_NE(r.reason.find("fast, robust"), std::string::npos);
  c.profile = "robust";
  EXPECT_TRUE(validate(c, names).accepted);
  c.profile.clear();
  EXPECT_FALSE(validate(c, names).accepted);
}

TEST(Command, AteTargetMustBePositive) {
  Command c;
  c.kind = CommandKind::kSetAteTarget;
  for (const double bad : {0.0, -0.1, std::numeric_limits<double>::quiet_NaN()}) {
    c.ate_target_m = bad;
    const CommandResult r = validate(c, {});
    EXPECT_FALSE(r.accepted) << bad;
    EXPECT_NE(r.reason.find("ate_target_m"), std::string::npos);
  }
  c.ate_target_m = 0.05;
  EXPECT_TRUE(validate(c, {}).accepted);
  c.ate_target_m = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(validate(c, {}).accepted);
}

}  // namespace
}  // namespace slamadapt::runtime
