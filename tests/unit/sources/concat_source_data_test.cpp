// concat: on the two shared fr1_rpy folders (frames 0-239 and 240-439 of one recording): one
// 425-frame stream, stamps as recorded (the second folder already follows the first), ground truth
// on every frame.
#include <gtest/gtest.h>

#include "slamadapt/runtime/sources/sources.hpp"
#include "test_data.hpp"

namespace slamadapt::runtime {
namespace {

TEST(ConcatSourceData, TheTwoFr1RpyFoldersMakeOneStreamWithRecordedStamps) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy_b");
  const std::string a = "tum:" + test::data_path("tum_fr1_rpy").string();
  const std::string b = "tum:" + test::data_path("tum_fr1_rpy_b").string();
  SourceOptions o;
  o.load_colour = false;
  const auto whole = open_source("concat:" + a + "," + b, o);
  const auto first = open_source(a, o);
  const auto second = open_source(b, o);
  ASSERT_TRUE(whole->info().frame_count && first->info().frame_count && second->info().frame_count);
  EXPECT_EQ(*whole->info().frame_count, *first->info().frame_count + *second->info().frame_count);
  EXPECT_TRUE(whole->info().has_ground_truth);

  Frame f, g;
  std::int64_t n = 0;
  double last_t = -1.0;
  for (auto* part : {first.get(), second.get()}) {
    while (part->next(g).status == PullStatus::kFrame) {
      ASSERT_EQ(whole->next(f).status, PullStatus::kFrame) << n;
      EXPECT_EQ(f.index, n);
      EXPECT_DOUBLE_EQ(f.t_s, g.t_s) << "frame " << n << ": the second folder follows the first";
      EXPECT_GT(f.t_s, last_t);
      ASSERT_TRUE(f.T_world_cam_gt.has_value());
      EXPECT_TRUE(f.T_world_cam_gt->isApprox(*g.T_world_cam_gt));
      last_t = f.t_s;
      ++n;
    }
  }
  EXPECT_EQ(whole->next(f).status, PullStatus::kEnd);
  EXPECT_EQ(n, 425);
}

}  // namespace
}  // namespace slamadapt::runtime
