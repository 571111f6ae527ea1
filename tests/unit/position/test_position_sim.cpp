// Scenes of the cell simulator (tools/sim) on which the positioning once failed, detected with
// the cell.yaml the simulator writes: a scene succeeds when every pickable box is found within
// the handling tolerance (5 mm, 1 degree, z 5 mm) and no other box is.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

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

// How many of the scenes succeed; each failure is printed. (The scenes are ones that once
// failed, so they lie near the tolerance: another CPU's OpenCV kernels may move one across.)
int scenesSucceeding(std::uint64_t seed, const std::vector<int>& scenes) {
  sim::SimulatorOptions o;
  o.seed = seed;
  auto sim = sim::CellSimulator::create(o);
  EXPECT_TRUE(sim) << sim.error().describe();
  if (!sim) return 0;
  auto cell = parseCellConfig(sim->cellYaml(), "cell.yaml");
  EXPECT_TRUE(cell) << cell.error().describe();
  if (!cell) return 0;
  auto detector = Detector::create(*cell, sim->calibration(), cell->jobs.front());
  EXPECT_TRUE(detector) << detector.error().describe();
  if (!detector) return 0;
  int ok = 0;
  for (int index : scenes) {
    const SceneBundle b = sim->render(index);
    EXPECT_TRUE(b.truth);
    if (!b.truth) continue;
    auto result = (*detector)->detect(b.left, b.right, b.gray);
    EXPECT_TRUE(result) << result.error().describe();
    if (!result) continue;
    const ::testing::AssertionResult r = sceneSucceeds(*b.truth, result->objects, cell->models);
    if (r)
      ++ok;
    else
      std::printf("seed %llu scene %d: %s\n", static_cast<unsigned long long>(seed), index, r.message());
  }
  return ok;
}

// A box turned 1-2 degrees against straight neighbours: the flank of the dark core of the gap
// between them runs parallel to the neighbour, a pixel or two outside the box's side, with the
// polarity of the box's own edge. The box keeps its own angle.
TEST(PositionOnSimulatedCell, ABoxTurnedAgainstItsNeighboursKeepsItsAngle) {
  EXPECT_GE(scenesSucceeding(2026, {636, 675}) + scenesSucceeding(303, {32, 156}), 3);  // of 4
}

// Scenes that failed before the changes that made them succeed, one or more per change: the
// rotation window that grows past its end (605, 627, 765), the longer turn scan (383), the
// lower similarity and either polarity for a box alone on its layer (164, 955, 304; 3 of seed
// 303), the seam of one polarity (71) and the extraction's slack for a blob alone (33).
TEST(PositionOnSimulatedCell, ScenesThatOnceFailedSucceed) {
  EXPECT_GE(scenesSucceeding(2026, {33, 71, 164, 304, 383, 605, 627, 765, 955}) + scenesSucceeding(303, {3}), 9);  // of 10
}

}  // namespace
}  // namespace pv
