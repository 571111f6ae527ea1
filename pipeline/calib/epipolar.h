#pragma once
// Epipolar error of a rectified stereo pair: after rectification corresponding points lie on
// the same image row, so |y_left - y_right| measures what is left of the calibration error.

#include <span>

#include <opencv2/core.hpp>

#include "config/calibration.h"

namespace pv {

struct RowDisparity {
  double mean = 0;  // px, mean |y_left - y_right|; 0 for no points
  double max = 0;   // px
  size_t points = 0;
};

// Over corresponding points left[i] <-> right[i] (sizes must match). Allocates nothing.
RowDisparity rowDisparity(std::span<const cv::Point2f> left, std::span<const cv::Point2f> right);

// Rectification of a calibration (cv::stereoRectify, CALIB_ZERO_DISPARITY, alpha -1).
struct Rectification {
  cv::Mat R1, R2, P1, P2, Q;
};
Rectification computeRectification(const StereoCalibration& calib);

// Raw pixel points of the left (right) camera -> rectified pixels (cv::undistortPoints with
// R1/P1 or R2/P2). `out` is resized.
void rectifyPoints(const StereoCalibration& calib, const Rectification& rect, bool rightCamera,
                   std::span<const cv::Point2f> in, std::vector<cv::Point2f>& out);

}  // namespace pv
