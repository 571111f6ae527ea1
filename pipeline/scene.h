#pragma once
// What one scene yields: detections in the robot frame, in pick order, with stage timings.

#include <cstdint>
#include <string>
#include <vector>

namespace pv {

// A pose in the robot base frame (DESIGN.md §3): mm and degrees, z up, (x, y, z) the centre
// of the object's top face, rz the model's length axis about z from the robot x axis.
struct Detection {
  std::string model;
  int modelIndex = 0;  // index in CellConfig::models (the PLC map's HR16)
  double x = 0, y = 0, z = 0, rz = 0;
  double score = 0;    // positioning similarity in [0, 1]
  // Where it was found in the raw left image (pixels, degrees), for overlays and snapshots.
  double u = 0, v = 0, imageAngle = 0;
};

struct StageTimes {
  double rangeMs = 0;
  double extractMs = 0;
  double positionMs = 0;
  double totalMs = 0;
};

struct SceneResult {
  std::uint64_t sceneId = 0;
  std::vector<Detection> objects;  // pick order: highest layer first
  StageTimes timing;
  int candidates = 0;              // extraction candidates before true/false decision
};

}  // namespace pv
