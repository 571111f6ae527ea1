// The stages replaced some OpenCV calls that allocate on every call (see
// docs/daemon-proofs.md) by their own code; OpenCV is the oracle those must agree with.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "pipeline/contour/contour.h"
#include "pipeline/extract/silhouette.h"
#include "pipeline/position/top_view.h"

namespace pv {

TEST(OpenCvEquivalence, OverlapAreaOfRotatedRectanglesIsIntersectConvexConvex) {
  cv::RNG rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    cv::Point2f a[4], b[4];
    extract::rectangleCorners(rng.uniform(0.0, 40.0), rng.uniform(0.0, 40.0), rng.uniform(-180.0, 180.0),
                              rng.uniform(1.0, 30.0), rng.uniform(1.0, 30.0), a);
    extract::rectangleCorners(rng.uniform(0.0, 40.0), rng.uniform(0.0, 40.0), rng.uniform(-180.0, 180.0),
                              rng.uniform(1.0, 30.0), rng.uniform(1.0, 30.0), b);
    if (trial % 2) std::reverse(b, b + 4);  // either orientation
    cv::Mat inter;
    const float want = cv::intersectConvexConvex(cv::_InputArray(a, 4), cv::_InputArray(b, 4), inter, true);
    EXPECT_NEAR(extract::overlapArea(a, b), std::max(0.0f, want), 1e-3 + 1e-4 * want) << "trial " << trial;
  }
  cv::Point2f a[4], inner[4];
  extract::rectangleCorners(10, 10, 30, 20, 10, a);
  extract::rectangleCorners(10, 10, 30, 4, 2, inner);
  EXPECT_NEAR(extract::overlapArea(a, inner), 8.0, 1e-4) << "nested";
}

TEST(OpenCvEquivalence, ProjectToImageIsProjectPoints) {
  position::CameraModel cam;
  cam.K = cv::Matx33d(1900, 0, 640, 0, 1895, 512, 0, 0, 1);
  cam.robotToCam = cv::Matx44d::eye();
  for (const cv::Mat& d : {cv::Mat(cv::Matx<double, 1, 5>(-0.08, 0.05, 4e-4, -3e-4, 0.01)),
                           cv::Mat(cv::Matx<double, 1, 8>(-0.08, 0.05, 4e-4, -3e-4, 0.01, 0.02, -0.01, 0.003)),
                           cv::Mat(cv::Matx<double, 1, 12>(-0.08, 0.05, 4e-4, -3e-4, 0.01, 0.02, -0.01, 0.003, 1e-3,
                                                           -2e-4, 5e-4, 1e-4))}) {
    cam.D = d;
    cv::RNG rng(3);
    for (int k = 0; k < 500; ++k) {
      const cv::Point3d p(rng.uniform(-1500.0, 1500.0), rng.uniform(-1200.0, 1200.0), rng.uniform(1500.0, 3500.0));
      std::vector<cv::Point3d> obj{p};
      std::vector<cv::Point2d> img;
      cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cam.K, cam.D, img);
      const cv::Point2d got = position::projectToImage(cam, p);
      EXPECT_NEAR(got.x, img[0].x, 1e-9) << d.cols << " coefficients";
      EXPECT_NEAR(got.y, img[0].y, 1e-9) << d.cols << " coefficients";
    }
  }
}

TEST(OpenCvEquivalence, EdgeGradientsAreSobel) {
  cv::RNG rng(5);
  for (int type : {CV_8UC1, CV_16UC1}) {
    cv::Mat img(37, 53, type);
    rng.fill(img, cv::RNG::UNIFORM, 0, type == CV_8UC1 ? 256 : 4096);
    cv::Mat gx, gy, codes, wx, wy;
    contour::computeEdgeCodes(img, 10, false, gx, gy, codes);
    cv::Sobel(img, wx, CV_32F, 1, 0, 3, 1.0, 0.0, cv::BORDER_REPLICATE);
    cv::Sobel(img, wy, CV_32F, 0, 1, 3, 1.0, 0.0, cv::BORDER_REPLICATE);
    EXPECT_EQ(cv::norm(gx, wx, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(gy, wy, cv::NORM_INF), 0);
  }
}

}  // namespace pv
