#pragma once
// Stereo calibration from chessboard views (DESIGN.md §6 `calibrate stereo`): corner
// detection, intrinsics of each camera, the stereo extrinsics, and rejection of bad views
// (board not found, or a per-view reprojection error that is an outlier: drop the worst,
// recalibrate, repeat), with a per-view report. Calibration takes seconds of CPU: call it from
// a tool or a worker thread, never from the real-time path. No shared state.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "config/calibration.h"
#include "pipeline/calib/view_rejection.h"

namespace pv {

struct ChessboardSpec {
  cv::Size inner;         // inner corners: columns x rows
  double squareMm = 0;    // side of one square; the unit of T
};

// Finds the inner corners of a chessboard in an 8-bit mono image: the classic detector
// refined with cornerSubPix, falling back to findChessboardCornersSB. Row-major order.
// Returns false (corners empty) when the whole board is not found.
bool detectChessboard(const cv::Mat& gray, cv::Size inner, std::vector<cv::Point2f>& corners);

// A board with as many rows as columns swapped, or a camera pair rolled apart, can give the
// two images opposite corner orders. Reverses `other` when its first-to-last corner
// direction opposes the one of `reference`; returns whether it did.
bool alignCornerOrder(const std::vector<cv::Point2f>& reference, std::vector<cv::Point2f>& other);

// The board's 3-D corner positions (z = 0) in mm, in the order of detectChessboard.
std::vector<cv::Point3f> chessboardObjectPoints(const ChessboardSpec& board);

struct StereoViewInput {
  std::string left, right;                     // file names, for the report
  std::vector<cv::Point2f> cornersLeft, cornersRight;  // empty = board not found
};

struct StereoViewReport {
  std::string left, right;
  bool foundLeft = false, foundRight = false;
  double rmsLeft = -1, rmsRight = -1;  // px, per camera, last calibration the view took part in
  double rms = -1;                     // px, stereo per-view RMS (both cameras)
  double epipolarMean = -1, epipolarMax = -1;  // px, with the final calibration (also when rejected)
  bool used = false;
  std::string rejected;                // why it is not used; empty when used
};

struct StereoCalibOptions {
  int minViews = 5;             // never reject below this many views
  ViewRejection rejection;
  bool rationalModel = false;   // 8 distortion coefficients instead of 5
  bool fixK3 = false;           // keep k3 at 0 (narrow lenses, few views)
};

struct StereoCalibResult {
  StereoCalibration calib;     // camera_to_robot identity
  double rms = 0;              // px, stereo RMS reprojection error over the used views
  double rmsLeft = 0, rmsRight = 0;  // px, intrinsic calibration of each camera
  double epipolarMean = 0, epipolarMax = 0;  // px, |y_left - y_right| after rectification
  int usedViews = 0;
  std::vector<StereoViewReport> views;  // one per input view, in input order
};

// Errors: Errc::kInvalidArgument for input that cannot calibrate (a bad board, corner counts
// that do not fit it, fewer than minViews pairs with the board in both images: the message
// lists the files where it was not found); Errc::kCalibration when OpenCV fails or the result
// is implausible. imageSize is the common size of all images.
Expected<StereoCalibResult> calibrateStereo(const std::vector<StereoViewInput>& views, cv::Size imageSize,
                                            const ChessboardSpec& board, const StereoCalibOptions& options);

}  // namespace pv
