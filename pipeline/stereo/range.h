#pragma once
// Range module (M1, coarse): rectification derived from the calibration, block matching on
// the random-dot pair at low resolution, left-right check, speckle filtering, 3-D points.
// docs/range.md explains the choices (matcher, downsampling, rectified field) with figures.

#include <optional>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "config/calibration.h"
#include "config/range_params.h"
#include "pipeline/stereo/disparity_kernels.h"
#include "pipeline/stereo/matcher.h"
#include "pipeline/stereo/rectify.h"

namespace pv {

struct RangeImage {
  // Low-resolution grid of the rectified left image. Each cell holds the 3-D point it sees
  // in the raw left camera frame (mm, the frame camera_to_robot starts from); NaN where no
  // valid disparity was found.
  cv::Mat points;      // CV_32FC3
  // True disparity f * B / Z in low-res pixels (zero at infinity), NaN where invalid. The
  // right grid is shifted by disparityOffset, see Rectification.
  cv::Mat disparity;   // CV_32F
  double scale = 1;    // low-res pixel = rectified full-res pixel / scale (see rectify.h)
  cv::Matx33d R1;      // rectified left <- raw left rotation
  cv::Matx34d P1;      // rectified left projection at full resolution
  cv::Matx34d P1Low;   // the same for the low-resolution grid (pixel centres as in rectify.h)
  double baselineMm = 0;
  int disparityOffset = 0;
  double validRatio = 0;  // valid cells / all cells, for statistics
};

// Time of the last compute(), per step (statistics; see StepTime).
struct RangeTimings {
  StepTime rectify, match, filter, points;
  double totalWallMs() const { return rectify.wallMs + match.wallMs + filter.wallMs + points.wallMs; }
  double totalCpuMs() const { return rectify.cpuMs + match.cpuMs + filter.cpuMs + points.cpuMs; }
};

// One instance per thread: holds the rectification maps and the matcher's scratch buffers.
// compute() allocates nothing after the first call (for the same output RangeImage).
// Move-only: the matcher's buffers are not shared.
class RangeStage {
 public:
  // Errors: Errc::kCalibration (invalid or unsupported rig), Errc::kConfig (range that
  // does not fit the grid).
  static Expected<RangeStage> create(const StereoCalibration& calib, const RangeParams& params);

  RangeStage(RangeStage&&) noexcept = default;
  RangeStage& operator=(RangeStage&&) noexcept = default;
  RangeStage(const RangeStage&) = delete;
  RangeStage& operator=(const RangeStage&) = delete;

  // left/right: raw (not rectified) projector-on images of the calibrated size, mono 8 or
  // 16 bit (16 bit is scaled to 8 bit by the pair's maximum). Errors: Errc::kCalibration
  // when an image size differs from the calibration (both sizes named),
  // Errc::kInvalidArgument for empty, colour or other-depth images.
  Expected<void> compute(const cv::Mat& left, const cv::Mat& right, RangeImage& out);

  const RangeParams& params() const { return params_; }
  const Rectification& rectification() const { return rect_; }
  const DisparitySearch& search() const { return search_; }
  const RangeTimings& lastTimings() const { return timings_; }
  // The low-resolution rectified pair of the last compute() (8 bit, views of the range
  // image's grid; the right one shifted by the disparity offset), for tools and tests.
  cv::Mat rectifiedLeft() const { return rectL_(roi_); }
  cv::Mat rectifiedRight() const { return rectR_(roi_); }

 private:
  RangeStage() = default;
  Expected<void> check(const cv::Mat& left, const cv::Mat& right) const;
  void rectify(const cv::Mat& left8, const cv::Mat& right8);

  RangeParams params_;
  StereoCalibration calib_;
  Rectification rect_;
  DisparitySearch search_;
  PointsGeometry geometry_;
  std::optional<RectifiedMatcher> matcher_;
  cv::Mat mapL1_, mapL2_, mapR1_, mapR2_;  // fixed-point maps onto the grid the mode samples
  cv::Mat left8_, right8_;                 // 16-bit input brought to 8 bit
  cv::Mat stepL_, stepR_;                  // intermediate: raw at low res, or rectified at full res
  cv::Mat rectL_, rectR_;                  // padded matching grid (Rectification::padLeft)
  cv::Mat dispGrid_;
  cv::Rect roi_;                           // the range image inside the padded grid
  RangeTimings timings_;
};

}  // namespace pv
