#include <gtest/gtest.h>

#include <random>
#include <vector>

#include <opencv2/calib3d.hpp>

#include "pipeline/calib/epipolar.h"

namespace pv {
namespace {

StereoCalibration synthetic() {
  StereoCalibration c;
  c.imageSize = {1280, 1024};
  c.K1 = cv::Matx33d(1800, 0, 650, 0, 1805, 500, 0, 0, 1);
  c.K2 = cv::Matx33d(1790, 0, 630, 0, 1795, 520, 0, 0, 1);
  c.D1 = (cv::Mat_<double>(1, 5) << -0.12, 0.05, 0.0005, -0.0003, 0);
  c.D2 = (cv::Mat_<double>(1, 5) << -0.10, 0.03, -0.0004, 0.0002, 0);
  cv::Mat R;
  cv::Rodrigues(cv::Vec3d(0.01, -0.05, 0.004), R);
  c.R = cv::Matx33d(R);
  c.T = cv::Vec3d(-120, 1.5, 2);
  return c;
}

// Projections of random scene points 0.8 to 2 m in front of the pair, seen by both cameras.
void project(const StereoCalibration& c, std::vector<cv::Point2f>& left, std::vector<cv::Point2f>& right) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-300, 300), z(800, 2000);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 200; ++i) pts.emplace_back(xy(rng), xy(rng), z(rng));
  std::vector<cv::Point2d> l, r;
  cv::Mat rvec;
  cv::Rodrigues(cv::Mat(c.R), rvec);
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat(c.K1), c.D1, l);
  cv::projectPoints(pts, rvec, cv::Mat(c.T), cv::Mat(c.K2), c.D2, r);
  left.clear();
  right.clear();
  for (size_t i = 0; i < pts.size(); ++i) {
    left.emplace_back(static_cast<float>(l[i].x), static_cast<float>(l[i].y));
    right.emplace_back(static_cast<float>(r[i].x), static_cast<float>(r[i].y));
  }
}

}  // namespace

TEST(Epipolar, RowDisparityIsTheMeanAndMaxOfTheRowDifference) {
  const std::vector<cv::Point2f> l{{0, 10}, {5, 20}, {9, 30}};
  const std::vector<cv::Point2f> r{{3, 11}, {1, 17}, {2, 30}};
  const RowDisparity d = rowDisparity(l, r);
  EXPECT_DOUBLE_EQ(d.mean, 4.0 / 3.0);
  EXPECT_DOUBLE_EQ(d.max, 3.0);
  EXPECT_EQ(d.points, 3u);
  EXPECT_EQ(rowDisparity({}, {}).mean, 0.0);
}

TEST(Epipolar, ExactCalibrationPutsCorrespondingPointsOnOneRow) {
  const StereoCalibration c = synthetic();
  std::vector<cv::Point2f> l, r, rl, rr;
  project(c, l, r);
  const PointRectification rect = computePointRectification(c);
  rectifyPoints(c, rect, false, l, rl);
  rectifyPoints(c, rect, true, r, rr);
  ASSERT_EQ(rl.size(), l.size());
  const RowDisparity d = rowDisparity(rl, rr);
  EXPECT_LT(d.mean, 1e-3);  // float pixel coordinates
  EXPECT_LT(d.max, 5e-3);
  // Before rectification the rows differ by several pixels: the measure is not trivially 0.
  EXPECT_GT(rowDisparity(l, r).mean, 2.0);
}

TEST(Epipolar, AWrongCalibrationShowsAsRowDisparity) {
  const StereoCalibration truth = synthetic();
  std::vector<cv::Point2f> l, r, rl, rr;
  project(truth, l, r);
  StereoCalibration wrong = truth;
  cv::Mat dR;
  cv::Rodrigues(cv::Vec3d(0.001, 0, 0), dR);  // 0.06 degrees about the baseline-normal axis
  wrong.R = cv::Matx33d(dR) * truth.R;
  const PointRectification rect = computePointRectification(wrong);
  rectifyPoints(wrong, rect, false, l, rl);
  rectifyPoints(wrong, rect, true, r, rr);
  EXPECT_GT(rowDisparity(rl, rr).mean, 1.0);
}

}  // namespace pv
