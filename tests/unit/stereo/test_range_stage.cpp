// RangeStage on synthetic random-dot scenes with known geometry.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "pipeline/stereo/range.h"
#include "tests/unit/stereo/synthetic_scene.h"

namespace pv {
namespace {

// Depth errors of the valid cells that see `box` (-1: the floor) at least `margin` mm from
// its edges and that the right camera sees too.
struct DepthStats {
  double bias = 0, rms = 0, validRatio = 0;
  int cells = 0;
};

DepthStats depthStats(const RangeImage& r, const StereoCalibration& c, const synth::Scene& scene, int box,
                      double margin) {
  DepthStats s;
  std::vector<double> err;
  int total = 0;
  for (int v = 0; v < r.points.rows; ++v)
    for (int u = 0; u < r.points.cols; ++u) {
      const cv::Vec3d ray =
          r.R1.t() * cv::Vec3d((u - r.P1Low(0, 2)) / r.P1Low(0, 0), (v - r.P1Low(1, 2)) / r.P1Low(1, 1), 1);
      const synth::Hit h = synth::trace(c, scene, ray, 8);
      if (h.box != box || !h.seenByRight || (box >= 0 && h.edgeDist < margin)) continue;
      ++total;
      const cv::Vec3f q = r.points.at<cv::Vec3f>(v, u);
      if (std::isnan(q[2])) continue;
      err.push_back(q[2] - h.point[2]);
    }
  s.cells = total;
  s.validRatio = total ? static_cast<double>(err.size()) / total : 0;
  if (err.empty()) return s;
  // Robust statistics: a few mismatches must not hide a bias.
  std::sort(err.begin(), err.end());
  s.bias = err[err.size() / 2];
  double sq = 0;
  int n = 0;
  for (double e : err)
    if (std::abs(e - s.bias) < 50) sq += (e - s.bias) * (e - s.bias), ++n;
  s.rms = n ? std::sqrt(sq / n) : 0;
  return s;
}

TEST(RangeStage, FrontoParallelPlaneMatchesAnalyticDepth) {
  const StereoCalibration calib = synth::makeRig();
  synth::Scene scene;
  scene.floorZ = 3000;
  const synth::Pair pair = synth::render(calib, scene);
  RangeParams p;
  p.width = 160;
  p.blockSize = 15;  // a large block: the plain reference case
  p.depthNearMm = 2500;
  p.depthFarMm = 3500;
  auto stage = RangeStage::create(calib, p);
  ASSERT_TRUE(stage) << stage.error().describe();
  RangeImage r;
  ASSERT_TRUE(stage->compute(pair.left, pair.right, r)) ;
  const DepthStats s = depthStats(r, calib, scene, -1, 0);
  std::printf("plane: cells %d valid %.3f bias %.2f mm rms %.2f mm (overall valid %.3f)\n", s.cells, s.validRatio,
              s.bias, s.rms, r.validRatio);
  EXPECT_GT(s.cells, 1000);
  EXPECT_GT(s.validRatio, 0.8);
  EXPECT_LT(std::abs(s.bias), 5.0);
}

synth::Scene boxScene() {
  synth::Scene scene;
  scene.floorZ = 3200;
  // Two layers: a 300 mm box beside a 150 mm one, each 600x400 mm.
  scene.boxes.push_back({cv::Rect2d(-250, -350, 600, 400), 3200 - 300});
  scene.boxes.push_back({cv::Rect2d(-250, 80, 600, 400), 3200 - 150});
  return scene;
}

RangeParams testParams() {
  RangeParams p;
  p.width = 320;
  p.depthNearMm = 2600;
  p.depthFarMm = 3400;
  return p;
}

TEST(RangeStage, BoxTopsAtTheirDepth) {
  const StereoCalibration calib = synth::makeRig();
  const synth::Scene scene = boxScene();
  const synth::Pair pair = synth::render(calib, scene);
  auto stage = RangeStage::create(calib, testParams());
  ASSERT_TRUE(stage) << stage.error().describe();
  RangeImage r;
  ASSERT_TRUE(stage->compute(pair.left, pair.right, r));
  for (int box = 0; box < 2; ++box) {
    const DepthStats s = depthStats(r, calib, scene, box, 30);
    std::printf("box %d: cells %d valid %.3f bias %.2f mm rms %.2f mm\n", box, s.cells, s.validRatio, s.bias, s.rms);
    EXPECT_GT(s.cells, 500);
    EXPECT_GT(s.validRatio, 0.9);
    EXPECT_LT(std::abs(s.bias), 5.0);
    EXPECT_LT(s.rms, 15.0);
  }
}

TEST(RangeStage, ComputeReusesItsBuffers) {
  const StereoCalibration calib = synth::makeRig();
  const synth::Pair a = synth::render(calib, boxScene());
  synth::Scene other = boxScene();
  other.boxes.pop_back();
  synth::RenderOptions o;
  o.seed = 7;
  const synth::Pair b = synth::render(calib, other, o);
  auto stage = RangeStage::create(calib, testParams());
  ASSERT_TRUE(stage);
  RangeImage r;
  ASSERT_TRUE(stage->compute(a.left, a.right, r));
  const void* points = r.points.data;
  const void* disparity = r.disparity.data;
  const void* rectL = stage->rectifiedLeft().data;
  const cv::Mat first = r.points.clone();
  ASSERT_TRUE(stage->compute(b.left, b.right, r));
  EXPECT_EQ(points, r.points.data);
  EXPECT_EQ(disparity, r.disparity.data);
  EXPECT_EQ(rectL, stage->rectifiedLeft().data);
  // The second scene (one box less) was really computed into the same buffers.
  int changed = 0;
  for (int v = 0; v < first.rows; ++v)
    for (int u = 0; u < first.cols; ++u) {
      const float z1 = first.at<cv::Vec3f>(v, u)[2], z2 = r.points.at<cv::Vec3f>(v, u)[2];
      changed += std::abs(z1 - z2) > 100;  // NaN compares false
    }
  EXPECT_GT(changed, 1000);
}

TEST(RangeStage, SixteenBitInputGivesTheSameDepth) {
  const StereoCalibration calib = synth::makeRig();
  const synth::Scene scene = boxScene();
  synth::RenderOptions o;
  o.sixteenBit = true;
  const synth::Pair pair = synth::render(calib, scene, o);
  ASSERT_EQ(pair.left.depth(), CV_16U);
  auto stage = RangeStage::create(calib, testParams());
  ASSERT_TRUE(stage);
  RangeImage r;
  ASSERT_TRUE(stage->compute(pair.left, pair.right, r));
  const DepthStats s = depthStats(r, calib, scene, 0, 30);
  EXPECT_GT(s.validRatio, 0.9);
  EXPECT_LT(std::abs(s.bias), 5.0);
}

TEST(RangeStage, RejectsImagesOfAnotherSize) {
  const StereoCalibration calib = synth::makeRig();
  auto stage = RangeStage::create(calib, testParams());
  ASSERT_TRUE(stage);
  RangeImage r;
  const cv::Mat good(calib.imageSize, CV_8UC1, cv::Scalar(100)), small(300, 400, CV_8UC1, cv::Scalar(100));
  auto e = stage->compute(good, small, r);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().code, Errc::kCalibration);
  EXPECT_NE(e.error().message.find("400x300"), std::string::npos) << e.error().message;
  EXPECT_NE(e.error().message.find("640x512"), std::string::npos) << e.error().message;
  EXPECT_NE(e.error().message.find("right"), std::string::npos) << e.error().message;
  const cv::Mat colour(calib.imageSize, CV_8UC3);
  EXPECT_EQ(stage->compute(colour, good, r).error().code, Errc::kInvalidArgument);
  EXPECT_EQ(stage->compute(cv::Mat(), good, r).error().code, Errc::kInvalidArgument);
}

TEST(RangeStage, RejectsUnusableCalibrationOrRange) {
  StereoCalibration calib = synth::makeRig();
  RangeParams p = testParams();
  p.width = 10000;
  EXPECT_EQ(RangeStage::create(calib, p).error().code, Errc::kCalibration);
  p = testParams();
  p.depthNearMm = 100;  // disparity search wider than the grid
  EXPECT_EQ(RangeStage::create(calib, p).error().code, Errc::kConfig);
  StereoCalibration swapped = calib;
  swapped.T = -swapped.T;
  auto e = RangeStage::create(swapped, testParams());
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().code, Errc::kCalibration);
  EXPECT_NE(e.error().message.find("swapped"), std::string::npos) << e.error().message;
}

}  // namespace
}  // namespace pv
