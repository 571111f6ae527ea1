// The step down from a face's plane in a rendered random-dot pair: two cameras 665 mm apart,
// 3 m above the floor, looking down; a box top 200 mm above the layer below it, a neighbour of
// the same height pressed against its +x side, random dots painted on every surface. Each
// pixel is ray-cast (supersampled), so the sides' true positions are the oracle.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "pipeline/position/plane_step.h"

namespace pv::position {
namespace {

constexpr double kTopZ = 800, kLowerZ = 600, kFocal = 1900, kBaseline = 665, kCamZ = 3000;
constexpr double kBoxX = 330, kBoxY = -30, kBoxDeg = 10, kBoxL = 300, kBoxW = 200;

CameraModel camera(double cx) {
  CameraModel c;
  c.K = cv::Matx33d(kFocal, 0, 640, 0, kFocal, 512, 0, 0, 1);
  c.D = cv::Mat::zeros(1, 5, CV_64F);
  // Looking straight down: camera x = robot x, camera y = -robot y, camera z = -robot z.
  c.robotToCam = cv::Matx44d(1, 0, 0, -cx, 0, -1, 0, 0, 0, 0, -1, kCamZ, 0, 0, 0, 1);
  c.centreInRobot = cv::Point3d(cx, 0, kCamZ);
  return c;
}

// Random dots of 5 mm on a 5 mm grid, a different pattern per surface.
double dots(double x, double y, int surface) {
  const auto i = static_cast<std::int64_t>(std::floor(x / 5)), j = static_cast<std::int64_t>(std::floor(y / 5));
  std::uint64_t h = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ULL ^ static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4FULL;
  h ^= static_cast<std::uint64_t>(surface) * 0x165667B19E3779F9ULL;
  h ^= h >> 29;
  h *= 0xBF58476D1CE4E5B9ULL;
  h ^= h >> 32;
  return (h & 1) ? 200.0 : 60.0;
}

// Inside the box top (its own frame), or its neighbour pressed against side +x.
int surfaceAt(double x, double y) {
  const double a = kBoxDeg * CV_PI / 180, u = (x - kBoxX) * std::cos(a) + (y - kBoxY) * std::sin(a),
               v = -(x - kBoxX) * std::sin(a) + (y - kBoxY) * std::cos(a);
  if (std::abs(v) <= kBoxW / 2 && u >= -kBoxL / 2 && u <= kBoxL / 2 + 250) return u <= kBoxL / 2 ? 1 : 2;
  return 0;
}

cv::Mat render(const CameraModel& cam) {
  cv::Mat img(1024, 1280, CV_8U);
  const int ss = 3;
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c) {
      double sum = 0;
      for (int j = 0; j < ss; ++j)
        for (int i = 0; i < ss; ++i) {
          // The ray of the sub-pixel in the robot frame (camera axes as in camera()).
          const double dx = (c - 640 + (i + 0.5) / ss - 0.5) / kFocal, dy = (r - 512 + (j + 0.5) / ss - 0.5) / kFocal;
          const double rx = dx, ry = -dy;  // per unit of depth, going down
          auto at = [&](double z) {
            const double t = kCamZ - z;
            return cv::Point2d(cam.centreInRobot.x + rx * t, ry * t);
          };
          const cv::Point2d top = at(kTopZ);
          const int s = surfaceAt(top.x, top.y);
          if (s > 0) {
            sum += dots(top.x, top.y, s);
          } else {
            const cv::Point2d low = at(kLowerZ);
            sum += dots(low.x, low.y, 0);
          }
        }
      img.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(std::lround(sum / (ss * ss)));
    }
  return img;
}

class PlaneStep : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    pair_ = new DotPair;
    pair_->leftCam = camera(0);
    pair_->rightCam = camera(kBaseline);
    pair_->left = render(pair_->leftCam);
    pair_->right = render(pair_->rightCam);
  }
  static void TearDownTestSuite() { delete pair_; }

  // The view of the box's plane and the box's true face in it, shifted by (dx, dy) view pixels.
  static contour::Pose2 face(TopView& view, double dx = 0, double dy = 0) {
    view.z = kTopZ;
    view.pxMm = (kCamZ - kTopZ) / kFocal;
    view.x0 = kBoxX - 250;
    view.y0 = kBoxY - 250;
    view.size = cv::Size(static_cast<int>(500 / view.pxMm), static_cast<int>(500 / view.pxMm));
    const cv::Point2d c = view.toPixel(kBoxX, kBoxY);
    return {c.x + dx, c.y + dy, kBoxDeg};
  }
  static double px(const TopView& v, double mm) { return mm / v.pxMm; }

  static DotPair* pair_;
};
DotPair* PlaneStep::pair_ = nullptr;

TEST_F(PlaneStep, EachSideAgainstTheLowerSurfaceStepsOnItsLine) {
  TopView view;
  const contour::Pose2 pose = face(view);
  StepParams p;
  for (int side : {1, 2, 3}) {
    const auto steps = sideSteps(*pair_, view, kTopZ, pose, px(view, kBoxL), px(view, kBoxW), side, p);
    for (double s : steps) EXPECT_NEAR(s, 0.0, 0.75) << "side " << side;  // false for NaN
  }
}

TEST_F(PlaneStep, ASideAgainstANeighbourOfItsHeightHasNoStep) {
  TopView view;
  const contour::Pose2 pose = face(view);
  const auto steps = sideSteps(*pair_, view, kTopZ, pose, px(view, kBoxL), px(view, kBoxW), 0, StepParams{});
  for (double s : steps) EXPECT_TRUE(std::isnan(s)) << s;
}

TEST_F(PlaneStep, AFaceOffItsPlaceSeesTheStepWhereTheSideIs) {
  // Moved 4 px along its own -x axis: side 2 (-x) lies 4 px outside its step, side 3 (-y) is
  // unmoved across itself.
  TopView view;
  const double a = kBoxDeg * CV_PI / 180;
  const contour::Pose2 pose = face(view, -4 * std::cos(a), -4 * std::sin(a));
  const double w = px(view, kBoxL), h = px(view, kBoxW);
  for (double s : sideSteps(*pair_, view, kTopZ, pose, w, h, 2, StepParams{})) EXPECT_NEAR(s, -4.0, 0.75);
  for (double s : sideSteps(*pair_, view, kTopZ, pose, w, h, 3, StepParams{})) EXPECT_NEAR(s, 0.0, 0.75);
  // Moved 5 px the other way: side 2 lies inside the face, 5 px from its step (searched 8 px
  // either way: the step must have a pixel of the lower surface beyond it in the range).
  const contour::Pose2 in = face(view, 5 * std::cos(a), 5 * std::sin(a));
  StepParams wide;
  wide.rangePx = 8;
  for (double s : sideSteps(*pair_, view, kTopZ, in, w, h, 2, wide)) EXPECT_NEAR(s, 5.0, 0.75);
}

TEST_F(PlaneStep, AWrongPlaneHeightShowsNoStep) {
  // 40 mm too low, the pair does not agree on the face either: there is no plane to step from.
  TopView view;
  const contour::Pose2 pose = face(view);
  for (int side = 0; side < 4; ++side)
    for (double s : sideSteps(*pair_, view, kTopZ - 40, pose, px(view, kBoxL), px(view, kBoxW), side, StepParams{}))
      EXPECT_TRUE(std::isnan(s)) << "side " << side << ": " << s;
}

TEST_F(PlaneStep, WithoutAPairOrOutsideTheImagesThereIsNoStep) {
  TopView view;
  const contour::Pose2 pose = face(view);
  DotPair none;
  none.leftCam = pair_->leftCam;
  none.rightCam = pair_->rightCam;
  for (double s : sideSteps(none, view, kTopZ, pose, px(view, kBoxL), px(view, kBoxW), 1, StepParams{}))
    EXPECT_TRUE(std::isnan(s));
  // A face far outside both images.
  contour::Pose2 far = pose;
  far.x += 5000;
  for (double s : sideSteps(*pair_, view, kTopZ, far, px(view, kBoxL), px(view, kBoxW), 1, StepParams{}))
    EXPECT_TRUE(std::isnan(s));
}

TEST_F(PlaneStep, AScanThatMayStopEarlyFindsTheSameSteps) {
  // Asked for 3 of 4 parts, the scan stops after a second part without a step; a side whose
  // parts all have one still gives them all.
  TopView view;
  const contour::Pose2 pose = face(view);
  const double w = px(view, kBoxL), h = px(view, kBoxW);
  const auto all = sideSteps(*pair_, view, kTopZ, pose, w, h, 1, StepParams{});
  const auto early = sideSteps(*pair_, view, kTopZ, pose, w, h, 1, StepParams{}, 3);
  for (size_t i = 0; i < all.size(); ++i) {
    EXPECT_TRUE(std::isfinite(early[i]));
    EXPECT_EQ(early[i], all[i]);
  }
}

TEST_F(PlaneStep, TheRimInsideASideLiesOnThePlaneAndBeyondItDoesNot) {
  TopView view;
  const contour::Pose2 pose = face(view);
  const double w = px(view, kBoxL), h = px(view, kBoxW);
  const StepParams p;
  for (int side : {1, 2, 3}) {
    for (double c : sideCorrelation(*pair_, view, kTopZ, pose, w, h, side, -3, p)) EXPECT_GT(c, 0.9) << "side " << side;
    for (double c : sideCorrelation(*pair_, view, kTopZ, pose, w, h, side, 3, p))
      EXPECT_LT(c, p.offPlane) << "side " << side;  // false for NaN
  }
  // Beside the neighbour of the same height the plane goes on.
  for (double c : sideCorrelation(*pair_, view, kTopZ, pose, w, h, 0, 3, p)) EXPECT_GT(c, 0.9);
  // A face 20 px beyond its box on side 2: its rim 10 px inside that side is still off the
  // plane in most parts (the lower surface's lines correlate by chance now and then), and a
  // search over 10 px either way finds no step there.
  const double a = kBoxDeg * CV_PI / 180;
  const contour::Pose2 off = face(view, -20 * std::cos(a), -20 * std::sin(a));
  int offPlane = 0;
  for (double c : sideCorrelation(*pair_, view, kTopZ, off, w, h, 2, -10, p)) offPlane += c < p.offPlane;
  EXPECT_GE(offPlane, 3);
  StepParams near;
  near.rangePx = 10;
  for (double s : sideSteps(*pair_, view, kTopZ, off, w, h, 2, near)) EXPECT_TRUE(std::isnan(s)) << s;
}

TEST_F(PlaneStep, TheLineOfTheRunEndsLiesOnEachSideAgainstTheLowerSurface) {
  TopView view;
  const contour::Pose2 pose = face(view);
  const StepParams p;
  for (int side : {1, 2, 3}) {
    const StepLine line = sideStepLine(*pair_, view, kTopZ, pose, px(view, kBoxL), px(view, kBoxW), side, p);
    ASSERT_TRUE(line.valid()) << "side " << side;
    EXPECT_NEAR(std::atan(line.slope) * 180 / CV_PI, 0.0, 0.2) << "side " << side;
    EXPECT_NEAR(line.middle, 0.0, 0.75) << "side " << side;
    EXPECT_GT(line.spread, 0.0);
  }
  // Beside the neighbour of its height the plane goes on: no run ends, no line.
  EXPECT_FALSE(sideStepLine(*pair_, view, kTopZ, pose, px(view, kBoxL), px(view, kBoxW), 0, p).valid());
  DotPair none;
  none.leftCam = pair_->leftCam;
  none.rightCam = pair_->rightCam;
  EXPECT_FALSE(sideStepLine(none, view, kTopZ, pose, px(view, kBoxL), px(view, kBoxW), 1, p).valid());
}

TEST_F(PlaneStep, TheLinesOfAFaceTurnedAgainstItsBoxGiveTheTurnBack) {
  // Turned 1.5 degrees about its centre: each side's run ends drift along it, and the line
  // through them turns the face back by -atan(slope).
  TopView view;
  contour::Pose2 pose = face(view);
  pose.angleDeg += 1.5;
  StepParams p;
  p.rangePx = 12;  // the side's ends lie up to 4 px off their steps
  for (int side : {1, 2, 3}) {
    const StepLine line = sideStepLine(*pair_, view, kTopZ, pose, px(view, kBoxL), px(view, kBoxW), side, p);
    ASSERT_TRUE(line.valid()) << "side " << side;
    EXPECT_NEAR(-std::atan(line.slope) * 180 / CV_PI, -1.5, 0.25) << "side " << side;
    EXPECT_NEAR(line.middle, 0.0, 0.75) << "side " << side;
  }
}

TEST_F(PlaneStep, FlatLinesGiveNoCorrelation) {
  TopView view;
  const contour::Pose2 pose = face(view);
  DotPair flat = *pair_;
  flat.left = cv::Mat(pair_->left.size(), CV_8U, cv::Scalar(255));
  flat.right = cv::Mat(pair_->right.size(), CV_8U, cv::Scalar(255));
  for (double c : sideCorrelation(flat, view, kTopZ, pose, px(view, kBoxL), px(view, kBoxW), 1, -3, StepParams{}))
    EXPECT_TRUE(std::isnan(c)) << c;
}

}  // namespace
}  // namespace pv::position
