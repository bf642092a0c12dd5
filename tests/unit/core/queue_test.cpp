// BoundedQueue: FIFO order, the two full policies, close(), and no allocation after construction.
// This binary counts allocations (tests/support/alloc_counter.hpp).
#include "slamadapt/runtime/core/queue.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <random>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"

using slamadapt::test::g_allocations;
using slamadapt::test::g_counting;

namespace slamadapt::runtime {
namespace {

using namespace std::chrono_literals;

TEST(BoundedQueue, DeliversInFifoOrder) {
  BoundedQueue<int> q(4);
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(q.try_push(int(i)));
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(q.try_pop(v), PopStatus::kValue);
    EXPECT_EQ(v, i);
  }
  EXPECT_EQ(q.try_pop(v), PopStatus::kTimeout);
}

TEST(BoundedQueue, DropOldestHandsBackTheOldestAndCountsIt) {
  BoundedQueue<int> q(3);
  int dropped = -1;
  for (int i = 0; i < 3; ++i) ASSERT_EQ(q.push_drop_oldest(int(i), dropped), PushStatus::kPushed);
  EXPECT_FALSE(q.try_push(99));
  ASSERT_EQ(q.push_drop_oldest(3, dropped), PushStatus::kDroppedOldest);
  EXPECT_EQ(dropped, 0);
  ASSERT_EQ(q.push_drop_oldest(4, dropped), PushStatus::kDroppedOldest);
  EXPECT_EQ(dropped, 1);
  EXPECT_EQ(q.dropped(), 2u);
  EXPECT_EQ(q.size(), 3u);
  int v = -1;
  for (int expect : {2, 3, 4}) {
    ASSERT_EQ(q.try_pop(v), PopStatus::kValue);
    EXPECT_EQ(v, expect);
  }
}

TEST(BoundedQueue, PushWaitWaitsForRoom) {
  BoundedQueue<int> q(1);
  ASSERT_TRUE(q.try_push(1));
  std::atomic<bool> pushed{false};
  std::thread producer([&] {
    EXPECT_EQ(q.push_wait(2), PushStatus::kPushed);
    pushed = true;
  });
  std::this_thread::sleep_for(50ms);
  EXPECT_FALSE(pushed.load());  // still waiting: the queue is full
  int v = 0;
  ASSERT_EQ(q.pop(v, 1s), PopStatus::kValue);
  EXPECT_EQ(v, 1);
  ASSERT_EQ(q.pop(v, 2s), PopStatus::kValue);
  EXPECT_EQ(v, 2);
  producer.join();
  EXPECT_TRUE(pushed.load());
}

TEST(BoundedQueue, CloseWakesWaitersAndDrainsWhatIsLeft) {
  BoundedQueue<int> q(2);
  ASSERT_TRUE(q.try_push(7));
  ASSERT_TRUE(q.try_push(8));
  std::thread blocked_producer([&] { EXPECT_EQ(q.push_wait(9), PushStatus::kClosed); });
  std::this_thread::sleep_for(20ms);
  q.close();
  blocked_producer.join();
  int dropped = 0;
  EXPECT_EQ(q.push_drop_oldest(10, dropped), PushStatus::kClosed);
  int v = 0;
  EXPECT_EQ(q.pop(v), PopStatus::kValue);
  EXPECT_EQ(v, 7);
  EXPECT_EQ(q.pop(v), PopStatus::kValue);
  EXPECT_EQ(v, 8);
  EXPECT_EQ(q.pop(v), PopStatus::kClosed);

  BoundedQueue<int> empty(1);
  std::thread blocked_consumer([&] {
    int x = 0;
    EXPECT_EQ(empty.pop(x), PopStatus::kClosed);
  });
  std::this_thread::sleep_for(20ms);
  empty.close();
  blocked_consumer.join();
}

TEST(BoundedQueue, PopTimesOutWhenNothingArrives) {
  BoundedQueue<int> q(1);
  int v = 0;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(q.pop(v, 30ms), PopStatus::kTimeout);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 25ms);
}

// Property: with a producer that never waits and a consumer that is sometimes slow, every value is
// either delivered or handed back as dropped, exactly once, and delivered values keep their order.
TEST(BoundedQueue, EveryValueIsDeliveredOrDroppedExactlyOnce) {
  constexpr int kValues = 20000;
  BoundedQueue<int> q(8);
  std::vector<int> seen(kValues, 0);
  std::vector<int> delivered;
  delivered.reserve(kValues);
  std::thread consumer([&] {
    std::mt19937 rng(42);
    int v = 0;
    while (q.pop(v) == PopStatus::kValue) {
      delivered.push_back(v);
      if (rng() % 64 == 0) std::this_thread::sleep_for(50us);
    }
  });
  std::vector<int> dropped_values;
  dropped_values.reserve(kValues);
  for (int i = 0; i < kValues; ++i) {
    int dropped = -1;
    if (q.push_drop_oldest(int(i), dropped) == PushStatus::kDroppedOldest) {
      dropped_values.push_back(dropped);
    }
  }
  q.close();
  consumer.join();
  for (int v : delivered) ++seen[size_t(v)];
  for (int v : dropped_values) ++seen[size_t(v)];
  for (int i = 0; i < kValues; ++i) ASSERT_EQ(seen[size_t(i)], 1) << "value " << i;
  for (size_t i = 1; i < delivered.size(); ++i) ASSERT_LT(delivered[i - 1], delivered[i]);
  EXPECT_EQ(q.dropped(), dropped_values.size());
}

TEST(BoundedQueue, SteadyStateDoesNotAllocate) {
  BoundedQueue<std::vector<float>> q(4);
  // Values whose buffers circulate: the consumer hands each buffer back to the producer.
  std::vector<std::vector<float>> spare(6, std::vector<float>(640 * 480));
  g_allocations = 0;
  g_counting = true;
  for (int round = 0; round < 1000; ++round) {
    std::vector<float> dropped;
    auto& buf = spare[size_t(round % 6)];
    (void)q.push_drop_oldest(std::move(buf), dropped);
    if (!dropped.empty()) buf = std::move(dropped);
    std::vector<float> out;
    if (round % 2 == 0 && q.try_pop(out) == PopStatus::kValue) {
      spare[size_t((round + 3) % 6)].swap(out);
    }
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace slamadapt::runtime
