#pragma once
// Range module (M1, coarse): rectification derived from the calibration, block matching on
// the random-dot pair at low resolution, left-right check, speckle filtering, 3-D points.

#include <opencv2/core.hpp>

#include "common/error.h"
#include "config/calibration.h"
#include "config/range_params.h"

namespace pv {

struct RangeImage {
  // Low-resolution grid of the rectified left image. Each cell holds the 3-D point it sees
  // in the raw left camera frame (mm, the frame camera_to_robot starts from); NaN where no
  // valid disparity was found.
  cv::Mat points;      // CV_32FC3
  cv::Mat disparity;   // CV_32F, low-resolution pixels, NaN where invalid
  double scale = 1;    // low-res pixel = rectified full-res pixel / scale
  cv::Matx33d R1;      // rectified left <- raw left rotation
  cv::Matx34d P1;      // rectified left projection at full resolution
  double validRatio = 0;  // valid cells / all cells, for statistics
};

// One instance per thread: holds the rectification maps and the matcher's scratch buffers.
// compute() allocates nothing after the first call for a given image size.
class RangeStage {
 public:
  static Expected<RangeStage> create(const StereoCalibration& calib, const RangeParams& params);

  // left/right: raw (not rectified) projector-on images of the calibrated size, 8 or 16 bit.
  // Errors: Errc::kCalibration when the image size differs from the calibration.
  Expected<void> compute(const cv::Mat& left, const cv::Mat& right, RangeImage& out);

  const RangeParams& params() const { return params_; }

 private:
  RangeStage() = default;
  RangeParams params_;
  StereoCalibration calib_;
};

}  // namespace pv
