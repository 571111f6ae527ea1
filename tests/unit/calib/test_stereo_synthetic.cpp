// Stereo calibration against exact synthetic views: board corners projected through a known
// pair (distortion included) with a known noise, so the recovered calibration can be compared
// with the truth, including the sign convention of T (x_right = R x_left + T) and its unit.
#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "pipeline/calib/stereo_calibration.h"

namespace pv {
namespace {

const cv::Size kBoard(9, 6);
const ChessboardSpec kSpec{kBoard, 30.0};

StereoCalibration truth() {
  StereoCalibration c;
  c.imageSize = {1280, 1024};
  c.K1 = cv::Matx33d(1500, 0, 645, 0, 1500, 508, 0, 0, 1);
  c.K2 = cv::Matx33d(1510, 0, 630, 0, 1510, 515, 0, 0, 1);
  c.D1 = (cv::Mat_<double>(1, 5) << -0.15, 0.08, 0, 0, 0);
  c.D2 = (cv::Mat_<double>(1, 5) << -0.12, 0.05, 0, 0, 0);
  cv::Mat R;
  cv::Rodrigues(cv::Vec3d(0.004, -0.06, 0.002), R);
  c.R = cv::Matx33d(R);
  c.T = cv::Vec3d(-150, 0.8, 1.5);
  return c;
}

// Board poses 0.8 to 1.3 m in front of the left camera, tilted up to about 35 degrees.
std::vector<StereoViewInput> makeViews(const StereoCalibration& c, int n, double noisePx, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> tilt(-0.6, 0.6), spin(-0.4, 0.4), shift(-250, 100), depth(800, 1300);
  std::normal_distribution<double> noise(0, noisePx);
  const std::vector<cv::Point3f> object = chessboardObjectPoints(kSpec);
  std::vector<StereoViewInput> views;
  cv::Mat rR;
  cv::Rodrigues(cv::Mat(c.R), rR);
  while (static_cast<int>(views.size()) < n) {
    const cv::Vec3d rvec(tilt(rng), tilt(rng), spin(rng)), tvec(shift(rng), shift(rng) * 0.6, depth(rng));
    // Board pose in the right camera: x_right = R (Rb x + tb) + T.
    cv::Mat Rb;
    cv::Rodrigues(rvec, Rb);
    const cv::Mat Rr = cv::Mat(c.R) * Rb;
    const cv::Mat tr = cv::Mat(c.R) * cv::Mat(tvec) + cv::Mat(c.T);
    cv::Mat rvecR;
    cv::Rodrigues(Rr, rvecR);
    std::vector<cv::Point2f> l, r;
    cv::projectPoints(object, rvec, tvec, cv::Mat(c.K1), c.D1, l);
    cv::projectPoints(object, rvecR, tr, cv::Mat(c.K2), c.D2, r);
    bool inside = true;
    for (auto* pts : {&l, &r})
      for (auto& p : *pts) {
        inside = inside && p.x > 5 && p.y > 5 && p.x < c.imageSize.width - 5 && p.y < c.imageSize.height - 5;
        p.x += static_cast<float>(noise(rng));
        p.y += static_cast<float>(noise(rng));
      }
    if (!inside) continue;  // a board the cameras do not see whole would not be detected
    StereoViewInput v;
    v.left = "left" + std::to_string(views.size()) + ".png";
    v.right = "right" + std::to_string(views.size()) + ".png";
    v.cornersLeft = l;
    v.cornersRight = r;
    views.push_back(v);
  }
  return views;
}

}  // namespace

TEST(StereoSynthetic, RecoversTheTruePairWithinTheNoise) {
  const StereoCalibration t = truth();
  const double sigma = 0.1;
  auto r = calibrateStereo(makeViews(t, 15, sigma, 1), t.imageSize, kSpec, {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->usedViews, 15);  // nothing to reject
  // RMS of the residuals of 2-D points with sigma per coordinate: about sigma * sqrt(2).
  EXPECT_GT(r->rms, 0.6 * sigma * std::sqrt(2.0));
  EXPECT_LT(r->rms, 1.3 * sigma * std::sqrt(2.0));
  EXPECT_LT(r->epipolarMean, 0.15);
  EXPECT_NEAR(r->calib.K1(0, 0), t.K1(0, 0), 0.005 * t.K1(0, 0));
  EXPECT_NEAR(r->calib.K2(1, 1), t.K2(1, 1), 0.005 * t.K2(1, 1));
  EXPECT_NEAR(r->calib.K1(0, 2), t.K1(0, 2), 3.0);
  EXPECT_LT(cv::norm(r->calib.T - t.T), 1.0);  // mm, over a 150 mm baseline
  cv::Vec3d dr;
  cv::Rodrigues(cv::Mat(r->calib.R * t.R.t()), dr);
  EXPECT_LT(cv::norm(dr) * 180 / CV_PI, 0.1);  // degrees
  EXPECT_NEAR(r->calib.D1.at<double>(0), t.D1.at<double>(0), 0.01);
}

TEST(StereoSynthetic, TheSquareSizeSetsTheUnitOfT) {
  const StereoCalibration t = truth();
  const auto views = makeViews(t, 12, 0.05, 2);
  auto a = calibrateStereo(views, t.imageSize, kSpec, {});
  auto b = calibrateStereo(views, t.imageSize, ChessboardSpec{kBoard, 15.0}, {});
  ASSERT_TRUE(a && b);
  EXPECT_NEAR(cv::norm(b->calib.T), cv::norm(a->calib.T) / 2, 1e-3 * cv::norm(a->calib.T));
  EXPECT_NEAR(b->calib.K1(0, 0), a->calib.K1(0, 0), 1e-6 * a->calib.K1(0, 0));
}

TEST(StereoSynthetic, AViewWithLargeErrorsIsRejectedAndTheRestStillFit) {
  const StereoCalibration t = truth();
  auto views = makeViews(t, 14, 0.1, 3);
  const auto bad = makeViews(t, 1, 2.0, 4);  // a blurred view: 2 px noise
  views[6].cornersLeft = bad[0].cornersLeft;
  views[6].cornersRight = bad[0].cornersRight;
  auto r = calibrateStereo(views, t.imageSize, kSpec, {});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(r->views[6].used);
  EXPECT_NE(r->views[6].rejected.find("outlier"), std::string::npos);
  EXPECT_EQ(r->usedViews, 13);
  EXPECT_LT(cv::norm(r->calib.T - t.T), 1.0);
}

}  // namespace pv
