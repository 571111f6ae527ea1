#include <cmath>
#include <filesystem>
#include <unistd.h>

#include <gtest/gtest.h>

#include "common/angles.h"
#include "common/files.h"
#include "pipeline/calib/plane_calibration.h"

namespace pv {
namespace fs = std::filesystem;
namespace {

fs::path tempFile(const std::string& name) {
  return fs::temp_directory_path() / ("pv_plane_" + std::to_string(::getpid()) + "_" + name);
}

// A camera looking down on the table: image u along robot -y, v along robot -x (a rotation
// by -90 degrees plus a mirror), 0.5 mm per pixel.
PlaneCalibration mirroredCamera() {
  PlaneCalibration c;
  c.xy = cv::Matx23d(0, -0.5, 400, -0.5, 0, 300);
  return c;
}

}  // namespace

TEST(PlaneCalibration, MapsPositionAndFollowsTheLinearPartForAngles) {
  PlaneCalibration c;
  c.xy = cv::Matx23d(0.5, 0, 100, 0, -0.5, 200);  // v down on screen = robot -y: no mirror in the plane
  PlanePose p = imageToRobot(c, 10, 20, 0);
  EXPECT_DOUBLE_EQ(p.x, 105);
  EXPECT_DOUBLE_EQ(p.y, 190);
  EXPECT_NEAR(p.rz, 0, 1e-12);
  // Counter-clockwise on screen with v down is counter-clockwise in a y-up robot plane.
  EXPECT_NEAR(imageToRobot(c, 10, 20, 30).rz, 30, 1e-9);
  EXPECT_NEAR(imageToRobot(c, 10, 20, -170).rz, -170, 1e-9);
}

TEST(PlaneCalibration, MirroredCameraTurnsTheOtherWay) {
  const PlaneCalibration c = mirroredCamera();
  // Image u axis maps to robot -y: rz of angle 0 is -90.
  EXPECT_NEAR(imageToRobot(c, 0, 0, 0).rz, -90, 1e-9);
  // Image direction (cos 30, -sin 30) maps to (0.25, -0.433): atan2 = -60 degrees.
  EXPECT_NEAR(imageToRobot(c, 0, 0, 30).rz, -60, 1e-9);
  EXPECT_NEAR(imageToRobot(c, 0, 0, 100).rz, 10, 1e-9);
}

TEST(PlaneCalibration, MeasuredThetaRowIsTheOffsetAtAngleZero) {
  PlaneCalibration c = mirroredCamera();
  c.theta = cv::Vec3d(0.01, 0, 45);
  EXPECT_NEAR(imageToRobot(c, 100, 0, 0).rz, 46, 1e-9);
  EXPECT_NEAR(imageToRobot(c, 100, 0, 30).rz, 76, 1e-9);
  EXPECT_NEAR(imageToRobot(c, 100, 0, 170).rz, wrapAngleDeg(46 + 170), 1e-9);
}

TEST(PlaneCalibration, RoundTripsWithAndWithoutOptionalParts) {
  const auto p = tempFile("rt.yaml");
  PlaneCalibration c = mirroredCamera();
  c.rmseMm = 0.4;
  c.pairs = 12;
  ASSERT_TRUE(savePlaneCalibration(p, c));
  auto back = loadPlaneCalibration(p);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_LT(cv::norm(cv::Mat(back->xy), cv::Mat(c.xy)), 1e-12);
  EXPECT_FALSE(back->theta);
  EXPECT_TRUE(back->K.empty());
  EXPECT_EQ(back->pairs, 12);
  EXPECT_DOUBLE_EQ(back->rmseMm, 0.4);

  c.theta = cv::Vec3d(0.001, -0.002, 12.5);
  c.rmseDeg = 0.3;
  c.imageSize = {1280, 1024};
  c.K = (cv::Mat_<double>(3, 3) << 1500, 0, 640, 0, 1500, 512, 0, 0, 1);
  c.D = (cv::Mat_<double>(1, 5) << -0.1, 0.01, 0, 0, 0);
  ASSERT_TRUE(savePlaneCalibration(p, c));
  back = loadPlaneCalibration(p);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_TRUE(back->theta);
  EXPECT_LT(cv::norm(*back->theta - *c.theta), 1e-12);
  EXPECT_EQ(back->imageSize, c.imageSize);
  EXPECT_LT(cv::norm(back->K, c.K), 1e-12);
  EXPECT_LT(cv::norm(back->D, c.D), 1e-12);
  fs::remove(p);
}

TEST(PlaneCalibration, RefusesSingularOrMalformedFilesNamingTheEntry) {
  const auto p = tempFile("bad.yaml");
  PlaneCalibration c;
  c.xy = cv::Matx23d(1, 2, 0, 2, 4, 0);
  EXPECT_FALSE(savePlaneCalibration(p, c));
  EXPECT_FALSE(fs::exists(p));

  ASSERT_TRUE(writeFileAtomic(p, "%YAML:1.0\n---\nkind: \"pickvision plane calibration\"\nversion: 1\n"));
  auto r = loadPlaneCalibration(p);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::kCalibration);
  EXPECT_NE(r.error().message.find("missing 'xy'"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find(p.filename().string()), std::string::npos);

  ASSERT_TRUE(writeFileAtomic(p, "%YAML:1.0\n---\nkind: \"something else\"\nversion: 1\n"));
  r = loadPlaneCalibration(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("'kind'"), std::string::npos) << r.error().message;

  ASSERT_TRUE(writeFileAtomic(p, "not: [yaml"));
  EXPECT_FALSE(loadPlaneCalibration(p));
  fs::remove(p);
  r = loadPlaneCalibration(p);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::kNotFound);
}

}  // namespace pv
