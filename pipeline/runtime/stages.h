#pragma once
// The recognition of one job as three stages, each run on its own pipeline thread: range on
// the range thread, extract on the extraction thread, position on the positioning thread.
// A stage object is only ever touched by its own thread, so stages keep their scratch
// buffers without locks. A slot carries the stages it was captured with, so a job switch or
// a reload never mixes two configurations in one scene.

#include <memory>
#include <string>

#include "common/error.h"
#include "config/calibration.h"
#include "config/cell_config.h"
#include "pipeline/runtime/scene_slot.h"

namespace pv {

class SceneStages {
 public:
  virtual ~SceneStages() = default;
  virtual Expected<void> range(SceneSlot& slot) = 0;     // range thread
  virtual Expected<void> extract(SceneSlot& slot) = 0;   // extraction thread
  virtual Expected<void> position(SceneSlot& slot) = 0;  // positioning thread
  // True: the scene sequence grabs the stereo pair under the projector, then the gray image.
  // False: the gray image of the left camera only, projector off (2-D sorting, one camera).
  virtual bool needsStereo() const { return true; }
  const std::string& job() const { return job_; }

 protected:
  explicit SceneStages(std::string job) : job_(std::move(job)) {}

 private:
  std::string job_;
};

// The depalletizing stages (pipeline/stereo, extract, position) for `job` of `cell`.
Expected<std::shared_ptr<SceneStages>> createDepalletizeStages(const CellConfig& cell, const StereoCalibration& calib,
                                                               const JobConfig& job);

}  // namespace pv
