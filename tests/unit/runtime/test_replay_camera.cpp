#include <gtest/gtest.h>

#include "drivers/camera.h"
#include "tests/unit/runtime/scenes_fixture.h"

namespace pv {

TEST(ReplayCamera, ServesPatternWhileOnAndGrayWhileOffLooping) {
  const auto dir = test::makeScenes("pv_replay", 2);
  auto left = createCamera("left", test::replayConfig(dir));
  auto right = createCamera("right", test::replayConfig(dir));
  ASSERT_TRUE(left && right);
  ASSERT_TRUE((*left)->open());
  ASSERT_TRUE((*left)->start());
  ASSERT_TRUE((*right)->open());
  ASSERT_TRUE((*right)->start());
  std::uint64_t id = 0;
  for (int round = 0; round < 5; ++round) {
    const int k = round % 2;
    ASSERT_TRUE((*left)->trigger(++id, true));
    ASSERT_TRUE((*right)->trigger(id, true));
    auto l = (*left)->grab(std::chrono::milliseconds(100));
    auto r = (*right)->grab(std::chrono::milliseconds(100));
    ASSERT_TRUE(l && r);
    EXPECT_EQ(l->triggerId, id);
    EXPECT_TRUE(l->projectorOn);
    EXPECT_EQ(l->image.at<uchar>(0, 0), 10 * k + 1);
    EXPECT_EQ(r->image.at<uchar>(0, 0), 10 * k + 2);
    ASSERT_TRUE((*left)->trigger(++id, false));
    auto g = (*left)->grab(std::chrono::milliseconds(100));
    ASSERT_TRUE(g);
    EXPECT_EQ(g->image.at<uchar>(0, 0), 10 * k + 3) << "projector off: gray.png of the same scene";
  }
  EXPECT_EQ((*left)->stats().completed, 10u);
  auto none = (*right)->grab(std::chrono::milliseconds(10));
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, Errc::kTimeout) << "no trigger, no frame";
  EXPECT_EQ((*right)->stats().timeouts, 1u);
  (*left)->close();
  (*right)->close();
  std::filesystem::remove_all(dir);
}

TEST(ReplayCamera, OneBundleDirectoryIsServedToo) {
  const auto dir = test::makeScenes("pv_replay_one", 1);
  auto cam = createCamera("left", test::replayConfig(dir / "scene_000"));
  ASSERT_TRUE(cam);
  ASSERT_TRUE((*cam)->open()) << "a directory that is itself a bundle";
  std::filesystem::remove_all(dir);
}

TEST(ReplayCamera, AnEmptyDirectoryIsACameraErrorNamingIt) {
  const auto dir = std::filesystem::temp_directory_path() / ("pv_replay_empty_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto cam = createCamera("right", test::replayConfig(dir));
  ASSERT_TRUE(cam);
  auto ok = (*cam)->open();
  ASSERT_FALSE(ok);
  EXPECT_EQ(ok.error().code, Errc::kCamera);
  EXPECT_NE(ok.error().message.find(dir.string()), std::string::npos) << ok.error().message;
  std::filesystem::remove_all(dir);
}

}  // namespace pv
