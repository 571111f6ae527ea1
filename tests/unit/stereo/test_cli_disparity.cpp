// `pickvision disparity` as users run it: the real binary on files in a temporary directory.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "config/calibration.h"
#include "pipeline/stereo/pfm.h"
#include "pipeline/stereo/range.h"
#include "tests/unit/stereo/synthetic_scene.h"

namespace pv {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  std::string output;  // stdout and stderr
};

CliRun pickvision(const std::string& args) {
  const std::string cmd = std::string(PV_BINARY_DIR) + "/tools/pickvision/pickvision disparity " + args + " 2>&1";
  CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) r.output += buf;
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class DisparityCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pv_disp_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// An ideal rig (no distortion, parallel cameras) renders an already rectified pair.
TEST_F(DisparityCli, RectifiedPairGivesThePlaneDisparity) {
  synth::RigOptions o;
  o.distortion = false;
  o.convergeDeg = 0;
  StereoCalibration c = synth::makeRig(o);
  c.R = cv::Matx33d::eye();
  c.T = cv::Vec3d(-665, 0, 0);
  c.K2 = c.K1;
  synth::Scene scene;
  scene.floorZ = 3000;
  const synth::Pair pair = synth::render(c, scene);
  cv::imwrite(path("l.png"), pair.left);
  cv::imwrite(path("r.png"), pair.right);
  // Half resolution: disparities in pixels of the 320-wide output.
  const CliRun run = pickvision("--left " + path("l.png") + " --right " + path("r.png") +
                             " --num-disparities 64 --min-disparity 80 --width 320 --out " + path("d.pfm"));
  ASSERT_EQ(run.code, 0) << run.output;
  auto d = readPfm(path("d.pfm"));
  ASSERT_TRUE(d) << d.error().describe();
  ASSERT_EQ(d->size(), cv::Size(320, 256));
  const double expected = c.K1(0, 0) / 2 * 665 / 3000;  // f B / Z at half resolution
  int valid = 0, close = 0, inf = 0;
  for (auto it = d->begin<float>(); it != d->end<float>(); ++it) {
    if (std::isinf(*it)) {
      ++inf;
      continue;
    }
    ++valid;
    close += std::abs(*it - expected) < 0.5;
  }
  EXPECT_GT(valid, 0.5 * d->total());
  EXPECT_GT(close, 0.95 * valid);
  EXPECT_GT(inf, 0);  // the left band the right camera does not see is marked +inf
}

TEST_F(DisparityCli, WithCalibrationEqualsTheRangeStage) {
  const StereoCalibration c = synth::makeRig();
  ASSERT_TRUE(saveCalibration(path("stereo.yaml"), c));
  synth::Scene scene;
  scene.boxes.push_back({cv::Rect2d(-200, -200, 500, 400), 2900});
  const synth::Pair pair = synth::render(c, scene);
  cv::imwrite(path("l.png"), pair.left);
  cv::imwrite(path("r.png"), pair.right);
  const CliRun run = pickvision("--left " + path("l.png") + " --right " + path("r.png") + " --calib " +
                             path("stereo.yaml") + " --num-disparities 32 --min-disparity 90 --width 320 --out " +
                             path("d.pfm"));
  ASSERT_EQ(run.code, 0) << run.output;
  auto d = readPfm(path("d.pfm"));
  ASSERT_TRUE(d);
  RangeParams p;
  p.width = 320;
  p.numDisparities = 32;
  p.minDisparity = 90;
  auto stage = RangeStage::create(c, p);
  ASSERT_TRUE(stage);
  RangeImage r;
  ASSERT_TRUE(stage->compute(pair.left, pair.right, r));
  ASSERT_EQ(d->size(), r.disparity.size());
  cv::Mat expected = r.disparity.clone();
  cv::patchNaNs(expected, std::numeric_limits<float>::infinity());
  EXPECT_EQ(cv::countNonZero(*d != expected), 0);
  EXPECT_GT(r.validRatio, 0.4);
}

TEST_F(DisparityCli, BadInputExitsWithTwoNamingTheCulprit) {
  cv::imwrite(path("a.png"), cv::Mat(100, 200, CV_8UC1, cv::Scalar(5)));
  cv::imwrite(path("b.png"), cv::Mat(100, 160, CV_8UC1, cv::Scalar(5)));
  const std::string out = " --out " + path("d.pfm");
  CliRun r = pickvision("--left " + path("missing.png") + " --right " + path("a.png") + " --num-disparities 16" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("missing.png"), std::string::npos) << r.output;
  r = pickvision("--left " + path("a.png") + " --right " + path("b.png") + " --num-disparities 16" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("200x100"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("160x100"), std::string::npos) << r.output;
  r = pickvision("--left " + path("a.png") + " --right " + path("a.png") + " --num-disparities 20" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("num-disparities"), std::string::npos) << r.output;
  std::FILE* f = std::fopen(path("bad.yaml").c_str(), "w");
  std::fputs("%YAML:1.0\n---\nimage_width: 200\n", f);
  std::fclose(f);
  r = pickvision("--left " + path("a.png") + " --right " + path("a.png") + " --calib " + path("bad.yaml") +
                 " --num-disparities 16" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("bad.yaml"), std::string::npos) << r.output;
  // A good calibration for another image size.
  ASSERT_TRUE(saveCalibration(path("stereo.yaml"), synth::makeRig()));
  r = pickvision("--left " + path("a.png") + " --right " + path("a.png") + " --calib " + path("stereo.yaml") +
                 " --num-disparities 16" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("640x512"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("a.png"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("d.pfm")));
}

}  // namespace
}  // namespace pv
