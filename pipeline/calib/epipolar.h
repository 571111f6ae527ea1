#pragma once
// Epipolar error of a rectified stereo pair: after rectification corresponding points lie on
// the same image row, so |y_left - y_right| measures what is left of the calibration error.
// Pure functions, callable from any thread.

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

// Rectifying transforms of a calibration for points (cv::stereoRectify, CALIB_ZERO_DISPARITY,
// alpha -1); the image rectification of the range stage is pipeline/stereo/rectify.h.
struct PointRectification {
  cv::Mat R1, R2, P1, P2, Q;
};
PointRectification computePointRectification(const StereoCalibration& calib);

// Raw pixel points of the left (right) camera -> rectified pixels (cv::undistortPoints with
// R1/P1 or R2/P2). `out` is resized.
void rectifyPoints(const StereoCalibration& calib, const PointRectification& rect, bool rightCamera,
                   std::span<const cv::Point2f> in, std::vector<cv::Point2f>& out);

}  // namespace pv
