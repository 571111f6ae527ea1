#pragma once
// Depth of the top faces of simulated boxes as the range image reports them, against
// truth.json (robot frame through camera_to_robot). Shared by the tests and bench/stereo.

#include <vector>

#include "config/calibration.h"
#include "config/models.h"
#include "pipeline/scene_bundle.h"
#include "pipeline/stereo/range.h"

namespace pv::faces {

struct FaceStats {
  int cells = 0;          // grid cells whose ray meets the face at least marginMm inside its edges
  int valid = 0;          // of those, cells with a point
  double medianErr = 0;   // robot z of the points - truth z, median (mm)
  double rmsErr = 0;      // per-cell error around the median, rms (mm), gross outliers (> 50 mm) left out
  double planeErr = 0;    // least-squares plane through the valid points, at the face centre - truth z
  int outliers = 0;       // valid cells off by more than 50 mm
};

std::vector<FaceStats> measure(const RangeImage& r, const StereoCalibration& calib,
                               const std::vector<TruthObject>& truth, const std::vector<ModelConfig>& models,
                               double marginMm = 30);

}  // namespace pv::faces
