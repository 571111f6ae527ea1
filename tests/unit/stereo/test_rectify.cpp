// Rectification from the calibration: epipolar rows, the maps, the kept field.
#include <gtest/gtest.h>

#include <random>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "pipeline/stereo/rectify.h"
#include "tests/unit/stereo/synthetic_scene.h"

namespace pv {
namespace {

std::vector<cv::Point3d> pointsInView(int n) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> x(-500, 800), y(-600, 600), z(2000, 3600);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(x(rng), y(rng), z(rng));
  return pts;
}

struct Projected {
  std::vector<cv::Point2d> left, right;
};

Projected projectRaw(const StereoCalibration& c, const std::vector<cv::Point3d>& pts) {
  Projected p;
  cv::Mat rvec;
  cv::Rodrigues(cv::Mat(c.R), rvec);
  cv::projectPoints(pts, cv::Vec3d(), cv::Vec3d(), cv::Mat(c.K1), c.D1, p.left);
  cv::projectPoints(pts, rvec, cv::Mat(c.T), cv::Mat(c.K2), c.D2, p.right);
  return p;
}

cv::Point2d project(const cv::Matx34d& P, const cv::Matx33d& R, const cv::Vec3d& X) {
  const cv::Vec3d r = R * X;
  const cv::Vec3d q = P * cv::Vec4d(r[0], r[1], r[2], 1);
  return {q[0] / q[2], q[1] / q[2]};
}

cv::Point2d sampleMap(const cv::Mat& mx, const cv::Mat& my, cv::Point2d at) {
  cv::Mat px, py;
  cv::getRectSubPix(mx, cv::Size(1, 1), cv::Point2f(at), px);
  cv::getRectSubPix(my, cv::Size(1, 1), cv::Point2f(at), py);
  return {px.at<float>(0, 0), py.at<float>(0, 0)};
}

TEST(Rectification, ProjectionsOfAPointShareTheRectifiedRow) {
  const StereoCalibration c = synth::makeRig();
  auto rect = computeRectification(c, 320);
  ASSERT_TRUE(rect) << rect.error().describe();
  applyDisparityOffset(*rect, 37);
  const auto pts = pointsInView(200);
  const Projected raw = projectRaw(c, pts);
  std::vector<cv::Point2d> l, r;
  cv::undistortPoints(raw.left, l, cv::Mat(c.K1), c.D1, cv::Mat(rect->R1), cv::Mat(rect->P1));
  cv::undistortPoints(raw.right, r, cv::Mat(c.K2), c.D2, cv::Mat(rect->R2), cv::Mat(rect->P2));
  double worst = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    worst = std::max(worst, std::abs(l[i].y - r[i].y));
    // Disparity on the low-res grid = f B / Z (rectified Z), the right grid shifted by the offset.
    const double zRect = (rect->R1 * cv::Vec3d(pts[i].x, pts[i].y, pts[i].z))[2];
    const double dLow = (l[i].x - r[i].x) / rect->scale + 37;
    EXPECT_NEAR(dLow, rect->P1Low(0, 0) * rect->baselineMm / zRect, 0.01);
  }
  EXPECT_LT(worst, 0.1);
  EXPECT_NEAR(rect->baselineMm, cv::norm(c.T), 1e-6);
}

TEST(Rectification, MapsLandEachRawProjectionOnItsRectifiedCell) {
  const StereoCalibration c = synth::makeRig();
  auto rect = computeRectification(c, 320);
  ASSERT_TRUE(rect);
  applyDisparityOffset(*rect, 45);
  rect->padLeft = 17;
  const auto pts = pointsInView(200);
  const Projected raw = projectRaw(c, pts);
  for (Downsample mode : {Downsample::kAreaThenRemap, Downsample::kRemapLowRes, Downsample::kRemapThenArea}) {
    const RectifyMaps m = buildRectifyMaps(c, *rect, mode, CV_32FC1);
    const bool full = mode == Downsample::kRemapThenArea;
    const MapTarget target = mapTarget(*rect, mode);
    const cv::Matx34d P1 = target.P1, P2 = target.P2;
    // The padding moves the grid, not the geometry: the unpadded projection plus padLeft.
    const cv::Point2d probe = project(rect->P1Low, rect->R1, cv::Vec3d(100, 50, 3000));
    const cv::Point2d padded = project(matchGrid(*rect).P1, rect->R1, cv::Vec3d(100, 50, 3000));
    EXPECT_NEAR(padded.x - probe.x, 17, 1e-9);
    EXPECT_NEAR(padded.y - probe.y, 0, 1e-9);
    // Source pixels of the maps: raw, or raw resized to the grid (area_remap).
    const cv::Size src = mode == Downsample::kAreaThenRemap ? rect->lowSize : rect->rawSize;
    const double sx = static_cast<double>(src.width) / rect->rawSize.width;
    const double sy = static_cast<double>(src.height) / rect->rawSize.height;
    double worst = 0, worstRow = 0;
    int used = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
      const cv::Vec3d X(pts[i].x, pts[i].y, pts[i].z);
      const cv::Point2d gl = project(P1, rect->R1, X);
      const cv::Point2d gr = project(P2, rect->R1, X);  // P2 maps rectified-left coordinates
      const cv::Rect2d grid(1, 1, target.size.width - 3, target.size.height - 3);
      const cv::Rect2d image(2, 2, c.imageSize.width - 5, c.imageSize.height - 5);
      if (!grid.contains(gl) || !grid.contains(gr) || !image.contains(raw.left[i]) || !image.contains(raw.right[i]))
        continue;
      ++used;
      worstRow = std::max(worstRow, std::abs(gl.y - gr.y));
      const cv::Point2d al = sampleMap(m.left1, m.left2, gl), ar = sampleMap(m.right1, m.right2, gr);
      // Back in raw full-resolution pixels (undo the INTER_AREA pixel convention).
      const cv::Point2d el((al.x + 0.5) / sx - 0.5 - raw.left[i].x, (al.y + 0.5) / sy - 0.5 - raw.left[i].y);
      const cv::Point2d er((ar.x + 0.5) / sx - 0.5 - raw.right[i].x, (ar.y + 0.5) / sy - 0.5 - raw.right[i].y);
      worst = std::max({worst, cv::norm(el), cv::norm(er)});
    }
    EXPECT_GT(used, 60) << downsampleName(mode);
    EXPECT_LT(worst, 0.1) << downsampleName(mode);
    EXPECT_LT(worstRow * (full ? 1 : rect->scale), 0.1) << downsampleName(mode);
  }
}

TEST(Rectification, FixedPointMapsAgreeWithExactOnes) {
  const StereoCalibration c = synth::makeRig();
  auto rect = computeRectification(c, 320);
  ASSERT_TRUE(rect);
  const RectifyMaps exact = buildRectifyMaps(c, *rect, Downsample::kAreaThenRemap, CV_32FC1);
  const RectifyMaps fixed = buildRectifyMaps(c, *rect, Downsample::kAreaThenRemap, CV_16SC2);
  cv::Mat fx, fy;
  cv::convertMaps(fixed.left1, fixed.left2, fx, fy, CV_32FC1);
  cv::Mat inside = (exact.left1 > 1) & (exact.left1 < 318) & (exact.left2 > 1) & (exact.left2 < 254);
  double ex = 0, ey = 0;
  cv::minMaxLoc(cv::abs(fx - exact.left1), nullptr, &ex, nullptr, nullptr, inside);
  cv::minMaxLoc(cv::abs(fy - exact.left2), nullptr, &ey, nullptr, nullptr, inside);
  EXPECT_LE(ex, 1.0 / 32 + 1e-4);
  EXPECT_LE(ey, 1.0 / 32 + 1e-4);
}

TEST(Rectification, KeepsTheWholeRawLeftField) {
  const StereoCalibration c = synth::makeRig();
  auto rect = computeRectification(c, 320);
  ASSERT_TRUE(rect);
  std::vector<cv::Point2d> border, out;
  for (int i = 0; i <= 100; ++i) {
    const double t = i / 100.0;
    border.emplace_back(t * (c.imageSize.width - 1), 0);
    border.emplace_back(t * (c.imageSize.width - 1), c.imageSize.height - 1);
    border.emplace_back(0, t * (c.imageSize.height - 1));
    border.emplace_back(c.imageSize.width - 1, t * (c.imageSize.height - 1));
  }
  cv::undistortPoints(border, out, cv::Mat(c.K1), c.D1, cv::Mat(rect->R1), cv::Mat(rect->P1));
  double minX = 1e9, maxX = -1e9, minY = 1e9, maxY = -1e9;
  for (const auto& p : out) {
    minX = std::min(minX, p.x), maxX = std::max(maxX, p.x);
    minY = std::min(minY, p.y), maxY = std::max(maxY, p.y);
  }
  EXPECT_GE(minX, -0.5);
  EXPECT_LE(maxX, c.imageSize.width - 0.5);
  EXPECT_GE(minY, -0.5);
  EXPECT_LE(maxY, c.imageSize.height - 0.5);
  // ... and wastes little: the field touches the rectified image on two opposite sides.
  EXPECT_TRUE((minX < 0.5 && maxX > c.imageSize.width - 1.5) || (minY < 0.5 && maxY > c.imageSize.height - 1.5));
}

TEST(Rectification, RejectsAVerticalRig) {
  StereoCalibration c = synth::makeRig();
  c.R = cv::Matx33d::eye();
  c.T = cv::Vec3d(0, -600, 0);
  auto rect = computeRectification(c, 320);
  ASSERT_FALSE(rect);
  EXPECT_EQ(rect.error().code, Errc::kCalibration);
  EXPECT_NE(rect.error().message.find("horizontal"), std::string::npos);
}

}  // namespace
}  // namespace pv
