// The pure kernels of the range stage against their plain references.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <opencv2/calib3d.hpp>

#include "pipeline/stereo/disparity_kernels.h"

namespace pv {
namespace {

TEST(LeftRightCheck, MatchesReferenceOnRandomDisparities) {
  std::mt19937 rng(3);
  const int invalid16 = -16;
  for (int trial = 0; trial < 20; ++trial) {
    cv::Mat left(17, 61, CV_16SC1), right(17, 61, CV_16SC1);
    std::uniform_int_distribution<int> d(-1, 30 * 16);
    for (cv::Mat* m : {&left, &right})
      for (auto it = m->begin<short>(); it != m->end<short>(); ++it) {
        const int v = d(rng);
        *it = static_cast<short>(v < 0 ? invalid16 : v);
      }
    // Make part of the right view consistent so that both outcomes occur.
    for (int y = 0; y < left.rows; ++y)
      for (int x = 0; x < left.cols; x += 2) {
        const int dl = left.at<short>(y, x);
        const int xr = x - ((dl + 8) >> 4);
        if (dl != invalid16 && xr >= 0) right.at<short>(y, xr) = static_cast<short>(dl + (x % 3) * 8);
      }
    const int knownEnd = 40 + trial;
    cv::Mat fast = left.clone(), ref = left.clone();
    leftRightCheck(fast, right, 16, invalid16, knownEnd);
    leftRightCheckReference(ref, right, 16, invalid16, knownEnd);
    EXPECT_EQ(cv::countNonZero(fast != ref), 0) << "trial " << trial;
    EXPECT_GT(cv::countNonZero(fast == invalid16), cv::countNonZero(left == invalid16));
    EXPECT_LT(cv::countNonZero(fast == invalid16), left.total());
  }
}

TEST(LeftRightCheck, KeepsConsistentAndDropsInconsistentPixels) {
  cv::Mat left(1, 8, CV_16SC1, cv::Scalar(3 * 16)), right(1, 8, CV_16SC1, cv::Scalar(3 * 16));
  right.at<short>(0, 2) = 6 * 16;  // left x = 5 points here and disagrees
  leftRightCheck(left, right, 16, -16, 8);
  EXPECT_EQ(left.at<short>(0, 5), -16);
  EXPECT_EQ(left.at<short>(0, 4), 3 * 16);
  EXPECT_EQ(left.at<short>(0, 1), -16);  // its match x - 3 falls outside the right image
}

TEST(MaskOutsideField, DropsMatchesWhoseBlockLeavesEitherField) {
  cv::Mat d(1, 10, CV_16SC1, cv::Scalar(2 * 16));
  cv::Mat left(1, 10, CV_8UC1, cv::Scalar(255)), right(1, 10, CV_8UC1, cv::Scalar(255));
  left.at<uint8_t>(0, 9) = 0;   // outside the left field
  right.at<uint8_t>(0, 3) = 0;  // left x = 5 matches here
  d.at<short>(0, 7) = -16;      // already invalid stays so
  maskOutsideField(d, left, right, -16);
  const cv::Mat expected = (cv::Mat_<short>(1, 10) << -16, -16, 32, 32, 32, -16, 32, -16, 32, -16);
  EXPECT_EQ(cv::countNonZero(d != expected), 0) << d;
}

TEST(DisparityToFloat, ConvertsFixedPointAndMarksHoles) {
  cv::Mat d16 = (cv::Mat_<short>(1, 4) << -16, 0, 40, 17);
  cv::Mat f(1, 4, CV_32FC1);
  EXPECT_EQ(disparityToFloat(d16, 0, 10.0f, f), 3u);
  EXPECT_TRUE(std::isnan(f.at<float>(0, 0)));
  EXPECT_FLOAT_EQ(f.at<float>(0, 1), 10.0f);
  EXPECT_FLOAT_EQ(f.at<float>(0, 2), 12.5f);
  EXPECT_FLOAT_EQ(f.at<float>(0, 3), 10.0f + 17.0f / 16);
}

TEST(DisparityToPoints, MatchesReprojectImageTo3D) {
  PointsGeometry g;
  g.fx = 480.5, g.fy = 482.25, g.cx = 161.3, g.cy = 127.8, g.baselineMm = 665;
  cv::Mat rvec = (cv::Mat_<double>(3, 1) << 0.01, -0.03, 0.005), R;
  cv::Rodrigues(rvec, R);
  g.rectToRaw = cv::Matx33d(R);
  cv::Mat disp(64, 80, CV_32FC1);
  cv::randu(disp, -5, 200);
  disp.at<float>(3, 4) = std::numeric_limits<float>::quiet_NaN();
  cv::Mat fast(disp.size(), CV_32FC3), ref(disp.size(), CV_32FC3);
  disparityToPoints(disp, g, fast);
  disparityToPointsReference(disp, g, ref);
  int valid = 0;
  for (int v = 0; v < disp.rows; ++v)
    for (int u = 0; u < disp.cols; ++u) {
      const cv::Vec3f a = fast.at<cv::Vec3f>(v, u), b = ref.at<cv::Vec3f>(v, u);
      if (!(disp.at<float>(v, u) > 0)) {
        EXPECT_TRUE(std::isnan(a[0]) && std::isnan(a[2])) << u << "," << v;
        continue;
      }
      ++valid;
      // float arithmetic on both sides: relative agreement
      EXPECT_LT(cv::norm(a - b), 1e-4 * cv::norm(b) + 1e-3) << u << "," << v;
    }
  EXPECT_GT(valid, 4000);
}

TEST(DisparityToPoints, PointLiesOnTheCellRayAtTheStereoDepth) {
  PointsGeometry g;
  g.fx = g.fy = 500, g.cx = 100, g.cy = 80, g.baselineMm = 600;
  cv::Mat disp(1, 1, CV_32FC1, cv::Scalar(100)), pts(1, 1, CV_32FC3);
  disparityToPoints(disp, g, pts);
  const cv::Vec3f p = pts.at<cv::Vec3f>(0, 0);
  EXPECT_NEAR(p[2], 3000, 1e-2);  // 500 * 600 / 100
  EXPECT_NEAR(p[0], -100 * 3000 / 500.0, 1e-2);
  EXPECT_NEAR(p[1], -80 * 3000 / 500.0, 1e-2);
}

TEST(ToEightBit, ScalesSixteenBitByTheFullScale) {
  cv::Mat src = (cv::Mat_<uint16_t>(1, 3) << 0, 2048, 4095), dst(1, 3, CV_8UC1);
  toEightBit(src, 4095, dst);
  EXPECT_EQ(dst.at<uint8_t>(0, 0), 0);
  EXPECT_EQ(dst.at<uint8_t>(0, 1), 128);
  EXPECT_EQ(dst.at<uint8_t>(0, 2), 255);
}

}  // namespace
}  // namespace pv
