// The built-in pipeline's worker threads run on the CPUs of the thread that calls process()
// (slam::Pipeline's contract; what `slamadapt run --cpu-affinity slam=...` relies on).
#include <gtest/gtest.h>
#include <sched.h>
#include <unistd.h>

#include <string>
#include <thread>

#include "kinfu_scene.hpp"
#include "slamadapt/base/threads.hpp"
#include "slamadapt/slam/kinfu.hpp"
#include "thread_cpus.hpp"

namespace slamadapt::slam {
namespace {

TEST(KinfuThreads, WorkersFollowTheCpusOfTheThreadThatCallsProcess) {
#if defined(SLAMADAPT_TSAN)
  GTEST_SKIP() << "TBB runs on one thread under ThreadSanitizer (slam/src/tsan_serial_tbb.cpp): no workers";
#endif
  const std::vector<int> allowed = process_cpus();
  if (allowed.size() < 2) GTEST_SKIP() << "needs 2 CPUs, this process may use " << format_cpu_list(allowed);
  const int cpu = allowed.back();
  test::BoxRoom room;
  KinfuPipeline kinfu;
  std::size_t pinned_workers = 0;
  std::thread caller([&] {
    ASSERT_EQ(pin_this_thread({cpu}), "");
    kinfu.start({{"volume_resolution", std::int64_t{64}}, {"threads", std::int64_t{2}}},
                test::BoxRoom::path_pose(0));
    for (int i = 0; i < 4; ++i) (void)kinfu.process(room.render(test::BoxRoom::path_pose(i), 160, 120, i / 30.0));
    // The main thread (gtest's) is not pinned: a thread on `cpu` but this caller is a worker.
    const std::string self = std::to_string(gettid());
    for (const auto& t : test::thread_cpus_of("self")) pinned_workers += t.tid != self && t.cpus == std::to_string(cpu);
  });
  caller.join();
  EXPECT_GE(pinned_workers, 1u) << "no worker took CPU " << cpu;
}

}  // namespace
}  // namespace slamadapt::slam
