#pragma once
// Precise positioning (M2): contour templates (I_k, J_k, G_k) from the model geometry,
// direction-coded dilated edge image of the gray image, similarity S(dx, dy, dtheta)
// searched around each candidate, true/false by threshold, sub-pixel/sub-degree refinement.

#include <vector>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "config/calibration.h"
#include "config/models.h"
#include "config/recognition_params.h"
#include "pipeline/extract/extract.h"
#include "pipeline/scene.h"

namespace pv {

class PositionStage {
 public:
  static Expected<PositionStage> create(const StereoCalibration& calib, const std::vector<ModelConfig>& models,
                                        const PositionParams& params);
  // gray: raw left image, projector off. Output: true objects in pick order.
  Expected<void> position(const cv::Mat& gray, const std::vector<Candidate>& candidates,
                          std::vector<Detection>& out);

 private:
  PositionStage() = default;
};

}  // namespace pv
