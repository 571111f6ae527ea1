// The range stage on scenes of the cell simulator (tools/sim): depth of the top faces
// against truth.json through camera_to_robot, as extraction relies on it.
#include <gtest/gtest.h>

#include <cmath>

#include "pipeline/stereo/range.h"
#include "tests/unit/stereo/top_faces.h"
#include "tools/sim/simulator.h"

namespace pv {
namespace {

sim::CellSimulator makeSim(uint64_t seed) {
  sim::SimulatorOptions o;
  o.seed = seed;
  auto s = sim::CellSimulator::create(o);
  EXPECT_TRUE(s) << s.error().describe();
  return std::move(*s);
}

TEST(RangeOnSimulatedCell, TopFacesAtTheirTrueHeight) {
  const sim::CellSimulator sim = makeSim(21);
  // The cell.yaml range section the simulator writes, as detect would use it.
  auto stage = RangeStage::create(sim.calibration(), sim.rangeParams());
  ASSERT_TRUE(stage) << stage.error().describe();
  RangeImage r;
  int faces = 0;
  for (int index : {0, 3}) {
    const SceneBundle b = sim.render(index);
    ASSERT_TRUE(b.truth);
    ASSERT_TRUE(stage->compute(b.left, b.right, r));
    EXPECT_GT(r.validRatio, 0.5);
    for (const faces::FaceStats& f : faces::measure(r, sim.calibration(), *b.truth, sim.models())) {
      ++faces;
      ASSERT_GT(f.cells, 100);
      EXPECT_GT(static_cast<double>(f.valid) / f.cells, 0.9);
      EXPECT_LT(std::abs(f.medianErr), 5.0);
      EXPECT_LT(std::abs(f.planeErr), 5.0);  // the 5 mm z target, from a plane fit as downstream does
      EXPECT_LT(f.rmsErr, 10.0);
      EXPECT_LT(f.outliers, 0.01 * f.valid + 1);
    }
  }
  EXPECT_GE(faces, 2);
}

TEST(RangeOnSimulatedCell, PlaneDepthEverywhereTheRightCameraSees) {
  const sim::CellSimulator sim = makeSim(4);
  auto stage = RangeStage::create(sim.calibration(), sim.rangeParams());
  ASSERT_TRUE(stage);
  const double height = 450;
  const SceneBundle b = sim.render(sim.planeScene(height));
  RangeImage r;
  ASSERT_TRUE(stage->compute(b.left, b.right, r));
  const cv::Matx44d& H = sim.calibration().cameraToRobot;
  std::vector<double> err;
  for (auto it = r.points.begin<cv::Vec3f>(); it != r.points.end<cv::Vec3f>(); ++it) {
    if (std::isnan((*it)[2])) continue;
    const cv::Vec4d p = H * cv::Vec4d((*it)[0], (*it)[1], (*it)[2], 1);
    err.push_back(p[2] - height);
  }
  ASSERT_GT(err.size(), 0.6 * r.points.total());
  std::sort(err.begin(), err.end());
  EXPECT_LT(std::abs(err[err.size() / 2]), 3.0);
  // Nearly every point is on the plane: mismatches survive the checks only rarely.
  const auto off = std::count_if(err.begin(), err.end(), [](double e) { return std::abs(e) > 30; });
  EXPECT_LT(off, 0.005 * err.size());
}

}  // namespace
}  // namespace pv
