// The image sequence pickvision-gvsim serves, by role and projector coil.
#include <gtest/gtest.h>

#include "tools/gvsim/scene_sequence.h"

namespace pv::gvsim {
namespace {

std::vector<SceneImages> scenes(int n) {
  std::vector<SceneImages> s;
  for (int i = 0; i < n; ++i)
    s.push_back({"scene" + std::to_string(i), cv::Mat(2, 2, CV_8UC1, cv::Scalar(10 * i + 1)),
                 cv::Mat(2, 2, CV_8UC1, cv::Scalar(10 * i + 2)), cv::Mat(2, 2, CV_8UC1, cv::Scalar(10 * i + 3))});
  return s;
}

int v(const cv::Mat& m) { return m.at<std::uint8_t>(0, 0); }

TEST(SceneSequence, WithTheCoilTheLeftCameraServesPatternThenGrayAndAdvancesOnEachSwitchOn) {
  SceneSequence left(scenes(2), Role::kLeft, 1);
  EXPECT_EQ(v(left.next(true, true)), 1);   // scene 0, projector on: left.png
  EXPECT_EQ(v(left.next(true, true)), 1);   // retries stay in the scene
  EXPECT_EQ(v(left.next(true, false)), 3);  // projector off: gray.png
  EXPECT_EQ(v(left.next(true, true)), 11);  // switched on again: scene 1
  EXPECT_EQ(v(left.next(true, false)), 13);
  EXPECT_EQ(v(left.next(true, true)), 1);   // loops
}

TEST(SceneSequence, WithTheCoilTheRightCameraServesRight) {
  SceneSequence right(scenes(2), Role::kRight, 1);
  EXPECT_EQ(v(right.next(true, true)), 2);
  EXPECT_EQ(v(right.next(true, false)), 2);
  EXPECT_EQ(v(right.next(true, true)), 12);
}

TEST(SceneSequence, ASwitchOffBetweenExposuresAdvancesTheScene) {
  // The right camera is not triggered for the gray grab: it only learns of the off phase.
  SceneSequence right(scenes(3), Role::kRight, 1);
  EXPECT_EQ(v(right.next(true, true)), 2);
  EXPECT_EQ(v(right.next(true, true, true)), 12);
  EXPECT_EQ(v(right.next(true, true, false)), 12);  // a retry within the scene
  EXPECT_EQ(v(right.next(true, true, true)), 22);
}

TEST(SceneSequence, WithoutTheCoilFramesPerSceneSetsTheRhythm) {
  SceneSequence one(scenes(2), Role::kLeft, 1);
  EXPECT_EQ(v(one.next(false, false)), 1);
  EXPECT_EQ(v(one.next(false, false)), 11);
  EXPECT_EQ(v(one.next(false, false)), 1);
  SceneSequence two(scenes(2), Role::kLeft, 2);
  EXPECT_EQ(v(two.next(false, false)), 1);
  EXPECT_EQ(v(two.next(false, false)), 3);
  EXPECT_EQ(v(two.next(false, false)), 11);
  EXPECT_EQ(v(two.next(false, false)), 13);
}

}  // namespace
}  // namespace pv::gvsim
