#include <gtest/gtest.h>

#include <thread>

#include "pipeline/runtime/frame_pool.h"
#include "pipeline/runtime/result_store.h"

namespace pv {

TEST(FramePool, HandsOutEverySlotOnceAndWaitsWhenEmpty) {
  FramePool pool(3, cv::Size(32, 16), CV_8UC1);
  SceneSlot* a = pool.acquire(std::chrono::milliseconds(0));
  SceneSlot* b = pool.acquire(std::chrono::milliseconds(0));
  SceneSlot* c = pool.acquire(std::chrono::milliseconds(0));
  ASSERT_TRUE(a && b && c);
  EXPECT_NE(a, b);
  EXPECT_NE(b, c);
  EXPECT_EQ(a->left.size(), cv::Size(32, 16)) << "images are allocated at configure time";
  EXPECT_EQ(pool.acquire(std::chrono::milliseconds(10)), nullptr);
  EXPECT_EQ(pool.exhausted(), 1u);
  const uchar* data = b->gray.data;
  b->objects.push_back(Detection{});
  pool.release(b);
  std::thread releaser([&] { pool.release(c); });
  SceneSlot* x = pool.acquire(std::chrono::seconds(5));
  SceneSlot* y = pool.acquire(std::chrono::seconds(5));  // waits for the releaser if needed
  releaser.join();
  ASSERT_TRUE(x && y);
  EXPECT_TRUE((x == b && y == c) || (x == c && y == b)) << "only released slots come back";
  EXPECT_EQ(b->gray.data, data) << "a reused slot keeps its buffers";
  EXPECT_TRUE(b->objects.empty()) << "a reused slot starts with no objects";
  EXPECT_GE(b->objects.capacity(), 1u);
}

TEST(ResultStore, ReadersKeepTheirRecordWhileNewOnesArePublished) {
  ResultStore store(3);
  EXPECT_EQ(store.latest(), nullptr);
  store.publish([](SceneRecord& r) { r.sceneId = 1, r.ok = true, r.objects.assign(2, Detection{}); });
  auto held = store.latest();
  ASSERT_TRUE(held);
  for (std::uint64_t id = 2; id < 20; ++id)
    store.publish([id](SceneRecord& r) { r.sceneId = id, r.ok = true, r.objects.assign(1, Detection{}); });
  EXPECT_EQ(held->sceneId, 1u) << "a record a reader holds is never refilled";
  EXPECT_EQ(held->objects.size(), 2u);
  EXPECT_EQ(store.latest()->sceneId, 19u);
  EXPECT_EQ(store.extraAllocations(), 0u) << "one held record leaves the ring enough free records";
}

TEST(ResultStore, WaitForReturnsWhenTheSceneIsPublished) {
  ResultStore store;
  std::thread writer([&] { store.publish([](SceneRecord& r) { r.sceneId = 7, r.ok = true; }); });
  auto r = store.waitFor(7, std::chrono::steady_clock::now() + std::chrono::seconds(10));
  writer.join();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->sceneId, 7u);
  auto none = store.waitFor(8, std::chrono::steady_clock::now() + std::chrono::milliseconds(5));
  EXPECT_EQ(none->sceneId, 7u) << "a timed-out wait returns the latest record, not a newer one";
}

}  // namespace pv
