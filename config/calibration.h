#pragma once
// The calibration file (DESIGN.md §4, a contract): OpenCV FileStorage YAML, lengths in mm.
// image_width, image_height, K1, D1, K2, D2, R, T (x_right = R x_left + T) and
// camera_to_robot (4x4, left camera -> robot base). Rectification is derived from these by
// pipeline/stereo at load time, never stored.

#include <filesystem>

#include <opencv2/core.hpp>

#include "common/error.h"

namespace pv {

struct StereoCalibration {
  cv::Size imageSize;
  cv::Matx33d K1 = cv::Matx33d::eye(), K2 = cv::Matx33d::eye();
  cv::Mat D1 = cv::Mat::zeros(1, 5, CV_64F), D2 = cv::Mat::zeros(1, 5, CV_64F);  // 1xN, N in {4,5,8,12,14}
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Vec3d T;
  cv::Matx44d cameraToRobot = cv::Matx44d::eye();

  // Checks shapes and plausibility (positive focal lengths, R a rotation, non-zero baseline).
  Expected<void> validate() const;
};

// Errors name the file and the entry that is missing or malformed (Errc::kCalibration).
Expected<StereoCalibration> loadCalibration(const std::filesystem::path& path);

// Writes atomically; keeps any key the contract does not name out of the file.
Expected<void> saveCalibration(const std::filesystem::path& path, const StereoCalibration& calib);

}  // namespace pv
