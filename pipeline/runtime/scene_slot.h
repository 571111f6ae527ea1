#pragma once
// One scene travelling through the live pipeline. Slots live in the FramePool and are
// reused: every buffer (images, range image, candidate and detection vectors) keeps its
// capacity from one scene to the next, so the steady state allocates nothing.
//
// Ownership: a slot belongs to exactly one thread at a time (capture, then range, extract,
// position); it is handed over through the pipeline's queues, which order the accesses.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "pipeline/extract/extract.h"
#include "pipeline/scene.h"
#include "pipeline/stereo/range.h"

namespace pv {

class SceneStages;

struct SceneSlot {
  using Clock = std::chrono::steady_clock;

  int index = -1;                        // position in the pool
  std::uint64_t sceneId = 0;
  std::shared_ptr<SceneStages> stages;   // the job's stages, fixed at capture time
  cv::Mat left, right, gray;             // projector on (pair), projector off (left)
  bool pair = false;                     // left/right hold this scene's pair (false: gray only)
  std::int64_t leftNs = 0, rightNs = 0, grayNs = 0;  // exposure timestamps (monotonic)
  std::int64_t captureWallNs = 0;        // CLOCK_REALTIME when the images were in
  Clock::time_point triggered{}, captured{}, done{};
  RangeImage range;
  std::vector<Candidate> candidates;
  std::vector<Detection> objects;        // pick order
  StageTimes timing;
  bool failed = false;
  Error error;                           // set when failed

  // Clears the per-scene fields; keeps every buffer's capacity.
  void reset() {
    sceneId = 0;
    stages.reset();
    pair = false;
    leftNs = rightNs = grayNs = captureWallNs = 0;
    triggered = captured = done = {};
    candidates.clear();
    objects.clear();
    timing = {};
    failed = false;
    error.code = Errc::kOk;
    error.message.clear();
  }
  void setError(Error e) {
    failed = true;
    error = std::move(e);
  }
};

}  // namespace pv
