#pragma once
// Intrinsic calibration of one camera (the 2-D mode removes lens distortion with it) and its
// file. File format (OpenCV FileStorage YAML): image_width, image_height, K (3x3), D (1xN),
// rms_px (informational). loadIntrinsics also reads the left camera (K1, D1) of a stereo
// calibration file (DESIGN.md §4), so either can be given wherever intrinsics are asked for.

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "pipeline/calib/stereo_calibration.h"

namespace pv {

struct CameraIntrinsics {
  cv::Size imageSize;
  cv::Mat K, D;  // 3x3 and 1xN, CV_64F
  double rms = -1;
};

struct CameraViewReport {
  std::string file;
  bool found = false;
  double rms = -1;  // px, last calibration the view took part in
  bool used = false;
  std::string rejected;
};

struct CameraCalibResult {
  CameraIntrinsics intrinsics;
  int usedViews = 0;
  std::vector<CameraViewReport> views;
};

// corners[i] of files[i]; empty = board not found. Rejects outlier views like calibrateStereo.
// Errors: Errc::kInvalidArgument (bad board or corner count, fewer than minViews views with
// the board; the message lists the files without it), Errc::kCalibration (OpenCV failed).
Expected<CameraCalibResult> calibrateCameraViews(const std::vector<std::string>& files,
                                                 const std::vector<std::vector<cv::Point2f>>& corners,
                                                 cv::Size imageSize, const ChessboardSpec& board,
                                                 const StereoCalibOptions& options);

// Reads K/D or, failing that, K1/D1 (a stereo calibration). Errors name the file and entry.
Expected<CameraIntrinsics> loadIntrinsics(const std::filesystem::path& path);

// Writes atomically.
Expected<void> saveIntrinsics(const std::filesystem::path& path, const CameraIntrinsics& intrinsics);

}  // namespace pv
