// Tracking loss in plain sight: the runtime reports one tracking_lost event when SLAM loses
// tracking and one tracking_recovered when it tracks again (with how many frames were lost), and
// the state carries SLAM's tracking quality. The pipeline is the edge here: it loses the frames a
// test names (a real pipeline cannot be made to lose exactly those); frames come from the
// synthetic scene.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <mutex>
#include <set>
#include <vector>

#include "slamadapt/runtime/core/gate_spec.hpp"
#include "slamadapt/runtime/core/runtime.hpp"
#include "slamadapt/runtime/sources/battery_reader.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "recording_observer.hpp"

namespace slamadapt::runtime {
namespace {

/// Loses the frames whose index is in `lost`; inlier fraction 0.2 when lost, 0.9 otherwise.
class LosesNamedFrames final : public slam::Pipeline {
 public:
  explicit LosesNamedFrames(std::set<std::int64_t> lost) : lost_(std::move(lost)) {}
  std::string name() const override { return "loses_named_frames"; }
  std::vector<slam::ParamDescription> describe_params() const override { return {}; }
  void start(const slam::ParamSet&, const Eigen::Isometry3d& T) override { pose_ = T; }
  slam::TrackResult process(const Frame& frame) override {
    slam::TrackResult r;
    r.T_world_cam = frame.T_world_cam_gt ? *frame.T_world_cam_gt : pose_;
    const bool lose = lost_.count(frame.index) != 0;
    r.status = lose ? slam::TrackingStatus::kLost : slam::TrackingStatus::kOk;
    r.quality.inlier_fraction = lose ? 0.2 : 0.9;
    r.quality.residual_m = 0.004;
    return r;
  }
  slam::ApplyResult apply_params(const slam::ParamSet&) override { return {}; }
  slam::ParamSet params() const override { return {}; }
  double render(const Eigen::Isometry3d&, const Intrinsics&, IntensityImage&,
                DepthImage&) const override {
    return 0.0;
  }
  void export_map(const std::string&) const override {}

 private:
  std::set<std::int64_t> lost_;
  Eigen::Isometry3d pose_ = Eigen::Isometry3d::Identity();
};

using Seen = test::RecordingObserver;

TEST(RuntimeTracking, LossAndRecoveryAreEventsAndQualityIsInTheState) {
  RuntimeOptions o;
  o.block_when_full = true;
  o.switching = false;
  o.state_period_s = 1e-6;  // a state after every frame
  apply_gate_spec("every", o);
  const std::set<std::int64_t> lost = {10, 11, 12, 13, 14, 30, 31};
  Runtime rt(o, std::make_unique<LosesNamedFrames>(lost), {});
  auto seen = std::make_shared<Seen>();
  rt.add_observer(seen);
  auto source = open_source("synthetic:handheld?frames=40&width=160&height=120");
  const RunSummary s = rt.run_source(*source);
  EXPECT_EQ(s.counters.tracking_lost, lost.size());

  std::lock_guard l(seen->mutex);
  std::vector<const AdaptationEvent*> changes;
  for (const auto& e : seen->events) {
    if (e.kind == EventKind::kTrackingLost || e.kind == EventKind::kTrackingRecovered) {
      changes.push_back(&e);
    }
  }
  ASSERT_EQ(changes.size(), 4u) << "one event per change, not one per lost frame";
  EXPECT_EQ(changes[0]->kind, EventKind::kTrackingLost);
  EXPECT_EQ(changes[0]->frame_index, 10);
  EXPECT_NE(changes[0]->reason.find("inlier fraction 0.2"), std::string::npos) << changes[0]->reason;
  EXPECT_EQ(changes[1]->kind, EventKind::kTrackingRecovered);
  EXPECT_EQ(changes[1]->frame_index, 15);
  EXPECT_NE(changes[1]->reason.find("after 5 lost frames"), std::string::npos) << changes[1]->reason;
  EXPECT_EQ(changes[2]->kind, EventKind::kTrackingLost);
  EXPECT_EQ(changes[2]->frame_index, 30);
  EXPECT_EQ(changes[3]->kind, EventKind::kTrackingRecovered);
  EXPECT_EQ(changes[3]->frame_index, 32);
  EXPECT_NE(changes[3]->reason.find("after 2 lost frames"), std::string::npos) << changes[3]->reason;
  EXPECT_EQ(to_string(EventKind::kTrackingLost), "tracking_lost");
  EXPECT_EQ(to_string(EventKind::kTrackingRecovered), "tracking_recovered");

  bool saw_lost_state = false, saw_good_state = false;
  for (const auto& st : seen->states) {
    if (st.tracking_lost) {
      saw_lost_state = true;
      EXPECT_DOUBLE_EQ(st.tracking_inlier_fraction, 0.2);
    } else if (std::isfinite(st.tracking_inlier_fraction)) {
      saw_good_state = true;
      EXPECT_DOUBLE_EQ(st.tracking_inlier_fraction, 0.9);
      EXPECT_DOUBLE_EQ(st.tracking_residual_m, 0.004);
    }
  }
  EXPECT_TRUE(saw_lost_state) << "no state showed tracking lost";
  EXPECT_TRUE(saw_good_state) << "no state carried the tracking quality";
  EXPECT_FALSE(seen->states.back().tracking_lost) << "the run ended tracking";
}

}  // namespace
}  // namespace slamadapt::runtime
