#include <gtest/gtest.h>

#include <random>
#include <vector>

#include <opencv2/calib3d.hpp>

#include "pipeline/calib/rigid_fit.h"

namespace pv {
namespace {

cv::Matx44d makeTransform(const cv::Vec3d& rvec, const cv::Vec3d& t) {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  cv::Matx44d T = cv::Matx44d::eye();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T(r, c) = R(r, c);
    T(r, 3) = t[r];
  }
  return T;
}

cv::Point3d apply(const cv::Matx44d& T, const cv::Point3d& p) {
  const cv::Vec4d q = T * cv::Vec4d(p.x, p.y, p.z, 1);
  return {q[0], q[1], q[2]};
}

// A camera 1.5 m above a table looking down, in mm: what a cell measures.
const cv::Matx44d kTruth = makeTransform({3.0, 0.1, -0.2}, {250, -120, 1480});

struct Pairs {
  std::vector<cv::Point3d> cam, robot;
};

Pairs generate(int n, double noiseMm, unsigned seed, bool planar = false) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> xy(-400, 400), z(900, 1600);
  std::normal_distribution<double> noise(0, noiseMm);
  Pairs p;
  for (int i = 0; i < n; ++i) {
    const cv::Point3d c(xy(rng), xy(rng), planar ? 1200.0 : z(rng));
    p.cam.push_back(c);
    const cv::Point3d r = apply(kTruth, c);
    p.robot.emplace_back(r.x + noise(rng), r.y + noise(rng), r.z + noise(rng));
  }
  return p;
}

double maxAbsDiff(const cv::Matx44d& a, const cv::Matx44d& b) { return cv::norm(cv::Mat(a - b), cv::NORM_INF); }

}  // namespace

TEST(RigidFit, RecoversAnExactTransform) {
  const Pairs p = generate(12, 0.0, 1);
  auto T = fitRigid(p.cam, p.robot);
  ASSERT_TRUE(T) << T.error().message;
  EXPECT_LT(maxAbsDiff(*T, kTruth), 1e-8);
  std::vector<double> res(p.cam.size());
  EXPECT_LT(rigidResiduals(*T, p.cam, p.robot, res), 1e-8);
}

TEST(RigidFit, ThreePairsAreEnough) {
  const Pairs p = generate(3, 0.0, 2);
  auto T = fitRigid(p.cam, p.robot);
  ASSERT_TRUE(T) << T.error().message;
  EXPECT_LT(maxAbsDiff(*T, kTruth), 1e-7);
}

TEST(RigidFit, NoisyPairsGiveTheLeastSquaresSolutionWithinTheNoise) {
  const double sigma = 0.2;
  const Pairs p = generate(40, sigma, 3);
  auto T = fitRigid(p.cam, p.robot);
  ASSERT_TRUE(T) << T.error().message;
  // Same minimiser as Eigen's Umeyama.
  EXPECT_LT(maxAbsDiff(*T, fitRigidReference(p.cam, p.robot)), 1e-9);
  // A 0.2 mm noise moves the transform by far less than a millimetre over an 800 mm field.
  for (const auto& c : p.cam) EXPECT_LT(cv::norm(apply(*T, c) - apply(kTruth, c)), 0.25);
  std::vector<double> res(p.cam.size());
  const double rmse = rigidResiduals(*T, p.cam, p.robot, res);
  // Expected RMSE: sigma * sqrt(3 (n - 2) / n) for 6 parameters fitted to 3n numbers.
  EXPECT_GT(rmse, 0.6 * sigma * std::sqrt(3.0));
  EXPECT_LT(rmse, 1.3 * sigma * std::sqrt(3.0));
}

TEST(RigidFit, CoplanarNoisyPointsStillGiveAProperRotation) {
  // With all points in one plane the plain SVD solution is a reflection about half the time.
  for (unsigned seed = 10; seed < 30; ++seed) {
    const Pairs p = generate(6, 0.3, seed, true);
    auto T = fitRigid(p.cam, p.robot);
    ASSERT_TRUE(T) << T.error().message;
    const cv::Matx33d R((*T)(0, 0), (*T)(0, 1), (*T)(0, 2), (*T)(1, 0), (*T)(1, 1), (*T)(1, 2), (*T)(2, 0),
                        (*T)(2, 1), (*T)(2, 2));
    EXPECT_NEAR(cv::determinant(R), 1.0, 1e-9);
    EXPECT_LT(maxAbsDiff(*T, fitRigidReference(p.cam, p.robot)), 1e-6);
    for (const auto& c : p.cam) EXPECT_LT(cv::norm(apply(*T, c) - apply(kTruth, c)), 1.5);
  }
}

TEST(RigidFit, MirroredDataGivesARotationAndAVisibleResidual) {
  Pairs p = generate(10, 0.0, 4);
  for (auto& r : p.robot) r.x = -r.x;  // a left-handed robot frame: no rotation can fit it
  auto T = fitRigid(p.cam, p.robot);
  ASSERT_TRUE(T) << T.error().message;
  const cv::Matx33d R((*T)(0, 0), (*T)(0, 1), (*T)(0, 2), (*T)(1, 0), (*T)(1, 1), (*T)(1, 2), (*T)(2, 0), (*T)(2, 1),
                      (*T)(2, 2));
  EXPECT_NEAR(cv::determinant(R), 1.0, 1e-9);
  std::vector<double> res(p.cam.size());
  EXPECT_GT(rigidResiduals(*T, p.cam, p.robot, res), 10.0);
}

TEST(RigidFit, RefusesDegenerateInput) {
  Pairs p = generate(2, 0.0, 5);
  auto r = fitRigid(p.cam, p.robot);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::kInvalidArgument);
  EXPECT_NE(r.error().message.find("at least 3"), std::string::npos) << r.error().message;

  Pairs line;
  for (int i = 0; i < 6; ++i) {
    line.cam.emplace_back(10.0 * i, 5.0 * i, 1000 + 2.0 * i);
    line.robot.push_back(apply(kTruth, line.cam.back()));
  }
  r = fitRigid(line.cam, line.robot);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("collinear"), std::string::npos) << r.error().message;

  Pairs same;
  for (int i = 0; i < 4; ++i) {
    same.cam.emplace_back(1, 2, 3);
    same.robot.emplace_back(4, 5, 6);
  }
  r = fitRigid(same.cam, same.robot);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("coincident"), std::string::npos) << r.error().message;

  p = generate(5, 0.0, 6);
  p.robot[2].y = std::numeric_limits<double>::quiet_NaN();
  r = fitRigid(p.cam, p.robot);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("pair 2"), std::string::npos) << r.error().message;

  p = generate(5, 0.0, 7);
  p.robot.pop_back();
  EXPECT_FALSE(fitRigid(p.cam, p.robot));
}

}  // namespace pv
