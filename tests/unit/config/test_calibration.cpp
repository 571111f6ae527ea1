#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/calib3d.hpp>

#include "common/files.h"
#include "config/calibration.h"

namespace pv {
namespace fs = std::filesystem;

namespace {

StereoCalibration example() {
  StereoCalibration c;
  c.imageSize = {1280, 1024};
  c.K1 = cv::Matx33d(2000, 0, 640, 0, 2000, 512, 0, 0, 1);
  c.K2 = cv::Matx33d(2010, 0, 630, 0, 2010, 515, 0, 0, 1);
  c.D1 = (cv::Mat_<double>(1, 5) << -0.1, 0.02, 0.001, -0.001, 0);
  c.D2 = (cv::Mat_<double>(1, 5) << -0.09, 0.01, 0, 0.001, 0);
  cv::Mat R;
  cv::Rodrigues(cv::Vec3d(0, -0.2, 0.01), R);
  c.R = cv::Matx33d(R);
  c.T = cv::Vec3d(-665, 2, 1);
  c.cameraToRobot = cv::Matx44d(1, 0, 0, 10, 0, -1, 0, 20, 0, 0, -1, 3200, 0, 0, 0, 1);
  return c;
}

fs::path tempFile(const std::string& name) {
  return fs::temp_directory_path() / ("pv_calib_" + std::to_string(::getpid()) + "_" + name);
}

}  // namespace

TEST(Calibration, RoundTripsThroughFileStorage) {
  const auto p = tempFile("rt.yaml");
  const StereoCalibration c = example();
  ASSERT_TRUE(saveCalibration(p, c));
  auto back = loadCalibration(p);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->imageSize, c.imageSize);
  EXPECT_LT(cv::norm(cv::Mat(back->K1), cv::Mat(c.K1)), 1e-9);
  EXPECT_LT(cv::norm(back->D2, c.D2), 1e-12);
  EXPECT_LT(cv::norm(cv::Mat(back->R), cv::Mat(c.R)), 1e-12);
  EXPECT_LT(cv::norm(back->T - c.T), 1e-12);
  EXPECT_LT(cv::norm(cv::Mat(back->cameraToRobot), cv::Mat(c.cameraToRobot)), 1e-12);
  fs::remove(p);
}

TEST(Calibration, ErrorsNameFileAndEntry) {
  const auto p = tempFile("bad.yaml");
  ASSERT_TRUE(writeFileAtomic(p, "%YAML:1.0\n---\nimage_width: 1280\nimage_height: 1024\n"));
  auto r = loadCalibration(p);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::kCalibration);
  EXPECT_NE(r.error().message.find("missing 'K1'"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find(p.filename().string()), std::string::npos);

  auto none = loadCalibration(tempFile("none.yaml"));
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("not found"), std::string::npos);
  fs::remove(p);
}

TEST(Calibration, RejectsImplausibleValues) {
  StereoCalibration c = example();
  c.R = cv::Matx33d(1, 0, 0, 0, 1, 0, 0, 0, 2);
  EXPECT_FALSE(c.validate());
  c = example();
  c.T = cv::Vec3d(0, 0, 0);
  EXPECT_FALSE(c.validate());
  c = example();
  c.cameraToRobot(3, 3) = 2;
  EXPECT_FALSE(c.validate());
  EXPECT_FALSE(saveCalibration(tempFile("never.yaml"), c));
  EXPECT_FALSE(fs::exists(tempFile("never.yaml")));
}

}  // namespace pv
