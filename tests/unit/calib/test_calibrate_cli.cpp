// Black-box tests of `pickvision calibrate`: the real binary on the real opencv-doc pairs and
// on generated point-pair files.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/files.h"
#include "config/calibration.h"
#include "pipeline/calib/camera_calibration.h"
#include "pipeline/calib/plane_calibration.h"

namespace pv {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kData = "/usr/share/doc/opencv-doc/examples/data";
const std::string kBinary = std::string(PV_BINARY_DIR) + "/tools/pickvision/pickvision";

struct CliRun {
  int rc = -1;
  std::string out, err;
};

class CalibrateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("pv_calibrate_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  CliRun run(const std::string& args) const {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string cmd = kBinary + " calibrate " + args + " >" + out.string() + " 2>" + err.string();
    const int status = std::system(cmd.c_str());
    CliRun r;
    r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = readTextFile(out).value_or("");
    r.err = readTextFile(err).value_or("");
    return r;
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  static bool haveData() { return fs::exists(kData + "/left01.jpg"); }
  std::string stereoArgs(const std::string& out) const {
    return "stereo --board 9x6 --square 25 --left '" + kData + "/left[0-9]*.jpg' --right '" + kData +
           "/right[0-9]*.jpg' --out " + out;
  }

  fs::path dir_;
};

#define SKIP_WITHOUT_DATA() \
  if (!haveData()) GTEST_SKIP() << "opencv-doc is not installed (" << kData << "; scripts/packages/base.txt installs it)"

cv::Matx44d truthCameraToRobot() {
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(3.1, 0.05, 0.2), R);
  return {R(0, 0), R(0, 1), R(0, 2), 410.0, R(1, 0), R(1, 1), R(1, 2), -85.0, R(2, 0), R(2, 1), R(2, 2), 1320.0,
          0, 0, 0, 1};
}

// Writes a rigid pair file for `T`, 0.1 mm noise, with a comment and a blank line.
void writeRigidPairs(const std::string& file, const cv::Matx44d& T, int n) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-300, 300), z(800, 1500);
  std::normal_distribution<double> noise(0, 0.1);
  std::ofstream f(file);
  f << "# pointer tip seen by the stereo pair vs the robot TCP\ncam_x,cam_y,cam_z,robot_x,robot_y,robot_z\n\n";
  for (int i = 0; i < n; ++i) {
    const cv::Vec4d c(xy(rng), xy(rng), z(rng), 1), r = T * c;
    f << c[0] << "," << c[1] << "," << c[2] << "," << r[0] + noise(rng) << "," << r[1] + noise(rng) << ","
      << r[2] + noise(rng) << "\n";
  }
}

}  // namespace

TEST_F(CalibrateCli, StereoOnTheOpencvDocPairsMeetsTheTargets) {
  SKIP_WITHOUT_DATA();
  const std::string out = path("stereo.yaml");
  cv::FileStorage c2r(path("c2r.yaml"), cv::FileStorage::WRITE);
  c2r << "camera_to_robot" << cv::Mat(truthCameraToRobot());
  c2r.release();
  const CliRun r = run(stereoArgs(out) + " --json --max-rms 0.5 --max-epipolar 0.5 --camera-to-robot " + path("c2r.yaml"));
  ASSERT_EQ(r.rc, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_TRUE(j["ok"].get<bool>());
  EXPECT_LE(j["rms_px"].get<double>(), 0.5);
  EXPECT_LE(j["epipolar_mean_px"].get<double>(), 0.5);
  ASSERT_EQ(j["views"].size(), 13u);
  int used = 0;
  for (const auto& v : j["views"]) {
    EXPECT_TRUE(v["found_left"].get<bool>());
    used += v["used"].get<bool>() ? 1 : 0;
    if (!v["used"].get<bool>()) {
      EXPECT_TRUE(v["rejected"].is_string());
    }
  }
  EXPECT_EQ(used, j["used_views"].get<int>());
  EXPECT_EQ(j["views"][0]["left"].get<std::string>(), kData + "/left01.jpg");
  auto calib = loadCalibration(out);
  ASSERT_TRUE(calib) << calib.error().message;
  EXPECT_EQ(calib->imageSize, cv::Size(640, 480));
  EXPECT_LT(cv::norm(cv::Mat(calib->cameraToRobot), cv::Mat(truthCameraToRobot())), 1e-12);
  EXPECT_EQ(j["camera_to_robot"].get<std::string>(), "from " + path("c2r.yaml"));
  EXPECT_NEAR(cv::norm(calib->T), j["baseline"].get<double>(), 1e-9);
}

TEST_F(CalibrateCli, RobotCalibrationSurvivesAStereoRecalibration) {
  SKIP_WITHOUT_DATA();
  const std::string out = path("stereo.yaml");
  ASSERT_EQ(run(stereoArgs(out)).rc, 0);
  const auto before = loadCalibration(out);
  ASSERT_TRUE(before);
  EXPECT_LT(cv::norm(cv::Mat(before->cameraToRobot), cv::Mat(cv::Matx44d::eye())), 1e-12);  // none given yet
  const cv::Matx44d truth = truthCameraToRobot();
  writeRigidPairs(path("pairs.csv"), truth, 12);
  CliRun r = run("robot --pairs " + path("pairs.csv") + " --calib " + out + " --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_LT(j["rmse_mm"].get<double>(), 0.3);
  EXPECT_EQ(j["points"].size(), 12u);
  EXPECT_EQ(j["points"][0]["line"].get<int>(), 4);
  auto after = loadCalibration(out);
  ASSERT_TRUE(after) << after.error().message;
  EXPECT_LT(cv::norm(cv::Mat(after->cameraToRobot), cv::Mat(truth), cv::NORM_INF), 0.5);
  EXPECT_EQ(cv::Mat(after->K1).at<double>(0, 0), cv::Mat(before->K1).at<double>(0, 0));  // only camera_to_robot changed
  EXPECT_EQ(after->T, before->T);

  // The stereo pair re-calibrated into the same file keeps the robot calibration.
  r = run(stereoArgs(out));
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("RMS reprojection error:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("mean epipolar error after rectification:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("camera_to_robot: kept from the existing"), std::string::npos) << r.out;
  auto again = loadCalibration(out);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->cameraToRobot, after->cameraToRobot);
}

TEST_F(CalibrateCli, StereoInputErrorsExitTwoNamingTheFiles) {
  SKIP_WITHOUT_DATA();
  CliRun r = run("stereo --board 9x6 --square 25 --left '" + path("nothing*.png") + "' --right '" + kData +
              "/right0*.jpg' --out " + path("s.yaml"));
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("nothing*.png' matches no file"), std::string::npos) << r.err;

  r = run("stereo --board 9x6 --square 25 --left '" + kData + "/left0[1-5].jpg' --right '" + kData +
          "/right0[1-4].jpg' --out " + path("s.yaml"));
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("--left matches 5 files"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--right matches 4"), std::string::npos) << r.err;

  const cv::Mat left = cv::imread(kData + "/left01.jpg", cv::IMREAD_GRAYSCALE);
  cv::Mat small;
  cv::resize(left, small, {320, 240});
  ASSERT_TRUE(cv::imwrite(path("l1.png"), left));
  ASSERT_TRUE(cv::imwrite(path("r1.png"), small));
  r = run("stereo --board 9x6 --square 25 --left '" + path("l*.png") + "' --right '" + path("r*.png") + "' --out " +
          path("s.yaml"));
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("image sizes differ"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("r1.png is 320x240"), std::string::npos) << r.err;

  cv::FileStorage skew(path("skew.yaml"), cv::FileStorage::WRITE);
  skew << "camera_to_robot" << cv::Mat(cv::Matx44d(2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1));
  skew.release();
  r = run(stereoArgs(path("s.yaml")) + " --camera-to-robot " + path("skew.yaml"));
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("skew.yaml: camera_to_robot rotation part is not a rotation"), std::string::npos) << r.err;

  r = run("stereo --board 9by6 --square 25 --left x --right y --out " + path("s.yaml"));
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("--board '9by6'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("s.yaml")));
}

TEST_F(CalibrateCli, TooFewViewsWithTheBoardExitTwo) {
  const cv::Mat flat(480, 640, CV_8UC1, cv::Scalar(90));
  for (int i = 1; i <= 2; ++i) {
    ASSERT_TRUE(cv::imwrite(path("left" + std::to_string(i) + ".png"), flat));
    ASSERT_TRUE(cv::imwrite(path("right" + std::to_string(i) + ".png"), flat));
  }
  const CliRun r = run("stereo --board 9x6 --square 25 --left '" + path("left*.png") + "' --right '" + path("right*.png") +
                    "' --out " + path("s.yaml") + " --json");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("too few valid views: 0 of 2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("left2.png"), std::string::npos) << r.err;
  const json j = json::parse(r.out);
  EXPECT_FALSE(j["ok"].get<bool>());
  EXPECT_FALSE(fs::exists(path("s.yaml")));
}

TEST_F(CalibrateCli, RobotRefusesBadPairFilesAndLeavesTheCalibrationAlone) {
  StereoCalibration c;
  c.imageSize = {640, 480};
  c.K1 = c.K2 = cv::Matx33d(500, 0, 320, 0, 500, 240, 0, 0, 1);
  c.T = cv::Vec3d(-80, 0, 0);
  ASSERT_TRUE(saveCalibration(path("stereo.yaml"), c));
  const std::string original = readTextFile(path("stereo.yaml")).value();

  ASSERT_TRUE(writeFileAtomic(path("bad.csv"), "cam_x,cam_y,cam_z,robot_x,robot_y,robot_z\n1,2,3,4,5,6\n\n1,2,3,4,five,6\n"));
  CliRun r = run("robot --pairs " + path("bad.csv") + " --calib " + path("stereo.yaml"));
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("bad.csv:4: 'five' in column robot_y is not a number"), std::string::npos) << r.err;

  ASSERT_TRUE(writeFileAtomic(path("line.csv"),
                              "cam_x,cam_y,cam_z,robot_x,robot_y,robot_z\n0,0,1000,0,0,0\n10,0,1000,10,0,0\n"
                              "20,0,1000,20,0,0\n30,0,1000,30,0,0\n"));
  r = run("robot --pairs " + path("line.csv") + " --calib " + path("stereo.yaml"));
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("collinear"), std::string::npos) << r.err;

  ASSERT_TRUE(writeFileAtomic(path("two.csv"), "cam_x,cam_y,cam_z,robot_x,robot_y,robot_z\n0,0,1,0,0,0\n1,0,1,1,0,0\n"));
  r = run("robot --pairs " + path("two.csv") + " --calib " + path("stereo.yaml"));
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("at least 3"), std::string::npos) << r.err;

  r = run("robot --pairs " + path("two.csv"));
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("--calib"), std::string::npos) << r.err;
  EXPECT_EQ(readTextFile(path("stereo.yaml")).value(), original);
}

TEST_F(CalibrateCli, PlaneCalibrationFromMeasuredPairs) {
  // 24 points over the field of view, 0.4 mm/px, robot x along image -v, 0.2 mm noise.
  const cv::Matx23d truth(0.01, -0.4, 600, -0.4, -0.01, 250);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.2);
  std::string csv = "u,v,x,y\n";
  for (int i = 0; i < 24; ++i) {
    const double u = 100 + 200 * (i % 6), v = 100 + 250 * (i / 6);
    csv += std::to_string(u) + "," + std::to_string(v) + "," +
           std::to_string(truth(0, 0) * u + truth(0, 1) * v + truth(0, 2) + noise(rng)) + "," +
           std::to_string(truth(1, 0) * u + truth(1, 1) * v + truth(1, 2) + noise(rng)) + "\n";
  }
  ASSERT_TRUE(writeFileAtomic(path("plane.csv"), csv));
  CliRun r = run("robot --plane --pairs " + path("plane.csv") + " --out " + path("plane.yaml") + " --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_GT(j["rmse_mm"].get<double>(), 0.1);
  EXPECT_LT(j["rmse_mm"].get<double>(), 0.4);
  EXPECT_EQ(j["points"].size(), 24u);
  auto plane = loadPlaneCalibration(path("plane.yaml"));
  ASSERT_TRUE(plane) << plane.error().message;
  EXPECT_EQ(plane->pairs, 24);
  const PlanePose p = imageToRobot(*plane, 640, 512, 0);
  EXPECT_NEAR(p.x, truth(0, 0) * 640 + truth(0, 1) * 512 + truth(0, 2), 0.3);
  EXPECT_NEAR(p.y, truth(1, 0) * 640 + truth(1, 1) * 512 + truth(1, 2), 0.3);
  EXPECT_TRUE(plane->K.empty());

  ASSERT_TRUE(writeFileAtomic(path("few.csv"), "u,v,x,y\n0,0,0,0\n100,0,40,0\n"));
  r = run("robot --plane --pairs " + path("few.csv") + " --out " + path("few.yaml"));
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("at least 3"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("few.yaml")));
}

TEST_F(CalibrateCli, CameraIntrinsicsGoIntoThePlaneCalibration) {
  SKIP_WITHOUT_DATA();
  CliRun r = run("camera --board 9x6 --square 25 --images '" + kData + "/left[0-9]*.jpg' --out " + path("cam.yaml") +
                 " --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_LE(j["rms_px"].get<double>(), 0.5);
  EXPECT_EQ(j["views"].size(), 13u);
  auto cam = loadIntrinsics(path("cam.yaml"));
  ASSERT_TRUE(cam) << cam.error().message;

  ASSERT_TRUE(writeFileAtomic(path("p.csv"), "u v x y theta\n0 0 0 0 90\n600 0 0 -240 90\n0 400 -160 0 90\n"
                                             "600 400 -160 -240 90\n"));
  r = run("robot --plane --pairs " + path("p.csv") + " --out " + path("plane.yaml") + " --intrinsics " +
          path("cam.yaml"));
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("RMSE:"), std::string::npos) << r.out;
  auto plane = loadPlaneCalibration(path("plane.yaml"));
  ASSERT_TRUE(plane) << plane.error().message;
  EXPECT_LT(cv::norm(plane->K, cam->K), 1e-9);
  EXPECT_EQ(plane->imageSize, cv::Size(640, 480));
  ASSERT_TRUE(plane->theta);
  EXPECT_NEAR(imageToRobot(*plane, 300, 200, 0).rz, 90, 1e-6);
  EXPECT_NEAR(imageToRobot(*plane, 300, 200, 0).x, -80, 1e-6);
}

}  // namespace pv
