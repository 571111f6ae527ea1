#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "common/angles.h"
#include "pipeline/calib/affine_fit.h"

namespace pv {
namespace {

// A 1280x1024 camera over a table: about 0.4 mm per pixel, slightly rotated and sheared,
// robot x along image -v (a mirror, as for a camera looking down on a z-up frame).
const cv::Matx23d kXY(0.012, -0.41, 620.0, -0.405, -0.008, 255.0);
const cv::Vec3d kTheta(0.002, -0.001, 88.0);

std::vector<PlanePair> generate(int n, double noiseMm, double noiseDeg, bool theta, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(40, 1240), v(40, 984);
  std::normal_distribution<double> nmm(0, noiseMm), ndeg(0, noiseDeg);
  std::vector<PlanePair> pairs;
  for (int i = 0; i < n; ++i) {
    PlanePair p;
    p.u = u(rng);
    p.v = v(rng);
    p.x = kXY(0, 0) * p.u + kXY(0, 1) * p.v + kXY(0, 2) + nmm(rng);
    p.y = kXY(1, 0) * p.u + kXY(1, 1) * p.v + kXY(1, 2) + nmm(rng);
    if (theta) p.theta = wrapAngleDeg(kTheta[0] * p.u + kTheta[1] * p.v + kTheta[2] + ndeg(rng));
    pairs.push_back(p);
  }
  return pairs;
}

double maxDiff(const cv::Matx23d& a, const cv::Matx23d& b) { return cv::norm(cv::Mat(a - b), cv::NORM_INF); }

}  // namespace

TEST(AffineFit, RecoversAnExactMapping) {
  const auto pairs = generate(24, 0, 0, true, 1);
  auto c = fitPlaneAffine(pairs);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_LT(maxDiff(c->xy, kXY), 1e-9);
  ASSERT_TRUE(c->theta);
  EXPECT_LT(cv::norm(*c->theta - kTheta), 1e-8);
  EXPECT_LT(c->rmseMm, 1e-9);
  EXPECT_LT(c->rmseDeg, 1e-9);
  EXPECT_EQ(c->pairs, 24);
}

TEST(AffineFit, MatchesThePseudoInverseOfTheSeedOnNoisyPairs) {
  const double sigma = 0.5;
  const auto pairs = generate(24, sigma, 0.3, true, 2);
  auto c = fitPlaneAffine(pairs);
  ASSERT_TRUE(c) << c.error().message;
  const PlaneCalibration ref = fitPlaneAffineReference(pairs);
  EXPECT_LT(maxDiff(c->xy, ref.xy), 1e-8);
  EXPECT_LT(cv::norm(*c->theta - *ref.theta), 1e-7);
  // Within the noise of the truth at every measured point, and an RMSE near sigma*sqrt(2).
  for (const auto& p : pairs) {
    const PlanePose q = imageToRobot(*c, p.u, p.v, 0);
    EXPECT_LT(std::hypot(q.x - (kXY(0, 0) * p.u + kXY(0, 1) * p.v + kXY(0, 2)),
                         q.y - (kXY(1, 0) * p.u + kXY(1, 1) * p.v + kXY(1, 2))),
              3 * sigma);
  }
  EXPECT_GT(c->rmseMm, 0.6 * sigma * std::sqrt(2.0));
  EXPECT_LT(c->rmseMm, 1.3 * sigma * std::sqrt(2.0));
  std::vector<double> mm(pairs.size()), deg(pairs.size());
  planeResiduals(*c, pairs, mm, deg);
  double sum = 0;
  for (double e : mm) sum += e * e;
  EXPECT_NEAR(std::sqrt(sum / static_cast<double>(mm.size())), c->rmseMm, 1e-9);
}

TEST(AffineFit, ThetaStraddlingTheHalfTurnIsUnwrapped) {
  std::vector<PlanePair> pairs;
  const double us[] = {0, 1000, 0, 1000, 500};
  const double vs[] = {0, 0, 800, 800, 400};
  for (int i = 0; i < 5; ++i) {
    // 179.5 .. 180.5 degrees: the measured values jump from 179.x to -179.x.
    pairs.push_back({us[i], vs[i], us[i] * 0.4, vs[i] * 0.4, wrapAngleDeg(179.5 + us[i] * 0.001)});
  }
  auto c = fitPlaneAffine(pairs);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_LT(c->rmseDeg, 1e-9);
  EXPECT_NEAR(imageToRobot(*c, 1000, 0, 0).rz, -179.5, 1e-9);
}

TEST(AffineFit, WithoutThetaTheAngleFollowsTheGeometry) {
  const auto pairs = generate(10, 0, 0, false, 3);
  auto c = fitPlaneAffine(pairs);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_FALSE(c->theta);
  EXPECT_EQ(c->rmseDeg, -1);
}

TEST(AffineFit, RefusesDegenerateInput) {
  auto pairs = generate(2, 0, 0, false, 4);
  auto r = fitPlaneAffine(pairs);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("at least 3"), std::string::npos) << r.error().message;

  std::vector<PlanePair> line;
  for (int i = 0; i < 8; ++i) line.push_back({100.0 + 50 * i, 200.0 + 25 * i, 10.0 * i, 3.0 * i});
  r = fitPlaneAffine(line);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("image points are collinear"), std::string::npos) << r.error().message;

  std::vector<PlanePair> same(4, PlanePair{100, 100, 5, 5});
  r = fitPlaneAffine(same);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("coincident"), std::string::npos) << r.error().message;

  // Robot points on a line while the image points are spread: a mapping onto a line.
  std::vector<PlanePair> flat;
  for (int i = 0; i < 6; ++i) flat.push_back({100.0 * i, 37.0 * (i % 3), 10.0 * i, 0.0});
  r = fitPlaneAffine(flat);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("robot points are collinear"), std::string::npos) << r.error().message;

  pairs = generate(6, 0, 0, true, 5);
  pairs[3].theta = std::numeric_limits<double>::quiet_NaN();
  r = fitPlaneAffine(pairs);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("5 of 6"), std::string::npos) << r.error().message;

  pairs = generate(6, 0, 0, false, 6);
  pairs[4].u = std::numeric_limits<double>::infinity();
  r = fitPlaneAffine(pairs);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("pair 4"), std::string::npos) << r.error().message;
}

}  // namespace pv
