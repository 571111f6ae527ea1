#pragma once
// The depalletizing recognition of one scene, stage after stage on the calling thread: the
// CLI's detect/eval use it as is; the daemon runs the same three stages on three threads.

#include <memory>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "config/calibration.h"
#include "config/cell_config.h"
#include "pipeline/extract/extract.h"
#include "pipeline/position/position.h"
#include "pipeline/scene.h"
#include "pipeline/stereo/range.h"

namespace pv {

class Detector {
 public:
  // Uses the models of `job` (all models when it lists none).
  static Expected<std::unique_ptr<Detector>> create(const CellConfig& cell, const StereoCalibration& calib,
                                                    const JobConfig& job);

  // left/right: projector on; gray: projector off; raw images of the calibrated size.
  Expected<SceneResult> detect(const cv::Mat& left, const cv::Mat& right, const cv::Mat& gray);

 private:
  Detector(RangeStage range, ExtractStage extract, PositionStage position);
  RangeStage range_;
  ExtractStage extract_;
  PositionStage position_;
  RangeImage rangeImage_;
  std::vector<Candidate> candidates_;
};

}  // namespace pv
