#pragma once
// Object extraction (M1): highest layer of the range image, binarized around it, silhouette
// templates of the models' top faces (sizes +-1 %, +-2 %, all rotations) matched on the
// binary image. True and false candidates are both kept.

#include <vector>

#include "common/error.h"
#include "config/calibration.h"
#include "config/models.h"
#include "config/recognition_params.h"
#include "pipeline/stereo/range.h"

namespace pv {

struct Candidate {
  int modelIndex = 0;
  double x = 0, y = 0, z = 0, rz = 0;  // rough pose, robot frame, mm and degrees
  double score = 0;                    // silhouette match score in [0, 1]
};

class ExtractStage {
 public:
  static Expected<ExtractStage> create(const StereoCalibration& calib, const std::vector<ModelConfig>& models,
                                       const ExtractParams& params);
  Expected<void> extract(const RangeImage& range, std::vector<Candidate>& out);

 private:
  ExtractStage() = default;
};

}  // namespace pv
