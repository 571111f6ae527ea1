#pragma once
// What the daemon's servers (robot TCP, PLC Modbus, HTTP) ask of the cell. The servers hold
// a CellService& and never see cameras, stages or threads; daemon/ implements it on the live
// pipeline, and tests may run the servers on the same implementation with the replay camera.
//
// Semantics shared by every server (DESIGN.md §7, §8):
// - trigger() returns once the images of a new scene are captured; computation goes on.
// - The latest scene has one pick cursor shared by all clients (one robot per cell): next()
//   hands out its objects in pick order, each once; allObjects() does not consume.
// - Calls that wait (next, allObjects) wait only while the latest scene is still computed.
// All methods are thread-safe and may be called from any server thread.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/error.h"
#include "pipeline/scene.h"

namespace pv {

// The PLC map's HR11 values.
enum class CellState : int { kIdle = 0, kBusy = 1, kDone = 2, kEmpty = 3, kError = 4 };

struct CellStatus {
  CellState state = CellState::kIdle;
  std::uint64_t lastSceneId = 0;
  double lastCycleMs = 0;           // trigger to poses of the last finished scene
  Errc lastError = Errc::kOk;       // cleared by resetError()
  std::string lastErrorText;
  std::string job;                  // the active job
};

struct NextObject {
  std::uint64_t sceneId = 0;
  std::optional<Detection> object;  // empty: none left (EMPTY)
  int remaining = 0;                // objects left after this one
  double ageMs = 0;                 // time since the scene's images were captured
};

struct SceneObjects {
  std::uint64_t sceneId = 0;
  std::vector<Detection> objects;   // pick order
};

class CellService {
 public:
  virtual ~CellService() = default;

  // Errors: kBusy (a capture is under way), kCamera, kProjector, kJob (unknown job).
  // An empty job keeps the active one.
  virtual Expected<std::uint64_t> trigger(const std::string& job) = 0;
  // Errors: kState (never triggered), kTimeout, or the error of the scene's computation.
  virtual Expected<NextObject> next(std::chrono::milliseconds timeout) = 0;
  virtual Expected<SceneObjects> allObjects(std::chrono::milliseconds timeout) = 0;
  virtual CellStatus status() const = 0;
  virtual Expected<std::string> setJob(const std::string& name) = 0;
  virtual std::vector<std::string> jobNames() const = 0;  // index = the PLC's job number
  // Saves the current scene as a bundle under the snapshot directory; returns its path.
  // failed = the robot reports a failed pick (FAILED).
  virtual Expected<std::string> snapshot(const std::string& tag, bool failed) = 0;
  virtual void resetError() = 0;
};

}  // namespace pv
