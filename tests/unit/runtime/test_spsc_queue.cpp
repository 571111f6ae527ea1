#include <gtest/gtest.h>

#include <thread>

#include "pipeline/runtime/spsc_queue.h"

namespace pv {

TEST(SpscQueue, RejectNewestRefusesWhenFullAndCounts) {
  SpscQueue<int> q(3, FullPolicy::kRejectNewest);
  EXPECT_TRUE(q.push(1));
  EXPECT_TRUE(q.push(2));
  EXPECT_TRUE(q.push(3));
  EXPECT_FALSE(q.push(4)) << "a full reject-newest queue must refuse";
  const QueueStats s = q.stats();
  EXPECT_EQ(s.pushed, 3u);
  EXPECT_EQ(s.rejected, 1u);
  EXPECT_EQ(s.highWater, 3u);
  int v = 0;
  ASSERT_TRUE(q.tryPop(v));
  EXPECT_EQ(v, 1) << "the oldest item stays first: nothing was overwritten";
  EXPECT_TRUE(q.push(5));
}

TEST(SpscQueue, BlockWaitsForRoomThenGivesUp) {
  SpscQueue<int> q(1, FullPolicy::kBlock, std::chrono::milliseconds(20));
  ASSERT_TRUE(q.push(1));
  EXPECT_FALSE(q.push(2)) << "nobody pops: the blocking push must time out";
  EXPECT_EQ(q.stats().rejected, 1u);
  std::thread consumer([&] {
    int v = 0;
    q.pop(v, std::chrono::seconds(5));
  });
  SpscQueue<int> big(1, FullPolicy::kBlock, std::chrono::seconds(5));
  ASSERT_TRUE(big.push(1));
  std::thread c2([&] {
    int v = 0;
    big.pop(v, std::chrono::seconds(5));
  });
  EXPECT_TRUE(big.push(2)) << "a blocking push succeeds once the consumer makes room";
  consumer.join();
  c2.join();
}

TEST(SpscQueue, KeepsOrderAcrossThreads) {
  SpscQueue<int> q(8, FullPolicy::kBlock, std::chrono::seconds(5));
  constexpr int kN = 20000;
  std::thread producer([&] {
    for (int i = 0; i < kN; ++i) ASSERT_TRUE(q.push(i));
  });
  for (int i = 0; i < kN; ++i) {
    int v = -1;
    ASSERT_TRUE(q.pop(v, std::chrono::seconds(5)));
    ASSERT_EQ(v, i);
  }
  producer.join();
  EXPECT_EQ(q.stats().rejected, 0u);
  EXPECT_LE(q.stats().highWater, 8u);
}

}  // namespace pv
