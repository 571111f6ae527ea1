// Scenes of the cell simulator (tools/sim) on which the positioning once failed, detected with
// the cell.yaml the simulator writes: every pickable box found within the handling tolerance
// (5 mm, 1 degree, z 5 mm) and no other box.
#include <gtest/gtest.h>

#include <cmath>

#include "common/angles.h"
#include "config/cell_config.h"
#include "pipeline/detector.h"
#include "tools/sim/simulator.h"

namespace pv {
namespace {

// Whether every truth object has its own detection within the tolerance and none is left over.
::testing::AssertionResult sceneSucceeds(const std::vector<TruthObject>& truth, const std::vector<Detection>& found,
                                         const std::vector<ModelConfig>& models) {
  std::vector<bool> used(found.size(), false);
  for (const TruthObject& t : truth) {
    double symmetry = 180;
    for (const ModelConfig& m : models)
      if (m.name == t.model) symmetry = m.symmetryDeg();
    bool hit = false;
    for (size_t i = 0; i < found.size() && !hit; ++i) {
      const Detection& d = found[i];
      if (used[i] || d.model != t.model || std::hypot(d.x - t.x, d.y - t.y) > 5 || std::abs(d.z - t.z) > 5 ||
          angleDiffDeg(d.rz, t.rz, symmetry) > 1)
        continue;
      used[i] = hit = true;
    }
    if (!hit)
      return ::testing::AssertionFailure() << t.model << " at " << t.x << ", " << t.y << ", rz " << t.rz
                                           << " not found within 5 mm and 1 degree";
  }
  for (size_t i = 0; i < found.size(); ++i)
    if (!used[i])
      return ::testing::AssertionFailure() << "false " << found[i].model << " at " << found[i].x << ", " << found[i].y
                                           << ", rz " << found[i].rz;
  return ::testing::AssertionSuccess();
}

void expectScenesSucceed(std::uint64_t seed, const std::vector<int>& scenes) {
  sim::SimulatorOptions o;
  o.seed = seed;
  auto sim = sim::CellSimulator::create(o);
  ASSERT_TRUE(sim) << sim.error().describe();
  auto cell = parseCellConfig(sim->cellYaml(), "cell.yaml");
  ASSERT_TRUE(cell) << cell.error().describe();
  auto detector = Detector::create(*cell, sim->calibration(), cell->jobs.front());
  ASSERT_TRUE(detector) << detector.error().describe();
  for (int index : scenes) {
    const SceneBundle b = sim->render(index);
    ASSERT_TRUE(b.truth);
    auto result = (*detector)->detect(b.left, b.right, b.gray);
    ASSERT_TRUE(result) << result.error().describe();
    EXPECT_TRUE(sceneSucceeds(*b.truth, result->objects, cell->models)) << "seed " << seed << ", scene " << index;
  }
}

// A box turned 1-2 degrees against straight neighbours: the flank of the dark core of the gap
// between them runs parallel to the neighbour, a pixel or two outside the box's side, with the
// polarity of the box's own edge. The box keeps its own angle.
TEST(PositionOnSimulatedCell, ABoxTurnedAgainstItsNeighboursKeepsItsAngle) {
  expectScenesSucceed(2026, {636, 675});
  expectScenesSucceed(303, {32, 156});
}

// Scenes that failed before the changes that made them succeed, one or more per change: the
// rotation window that grows past its end (605, 627, 765), the longer turn scan (383), the
// lower similarity and either polarity for a box alone on its layer (164, 955, 304; 3 of seed
// 303), the seam of one polarity (71) and the extraction's slack for a blob alone (33).
TEST(PositionOnSimulatedCell, ScenesThatOnceFailedSucceed) {
  expectScenesSucceed(2026, {33, 71, 164, 304, 383, 605, 627, 765, 955});
  expectScenesSucceed(303, {3});
}

}  // namespace
}  // namespace pv
