#pragma once
// Plane calibration of the 2-D sorting mode (DESIGN.md §1 second mode): the least-squares
// affine map from image pixels to the robot's table plane, T = [x y theta]^T [u v 1]^+,
// written by `pickvision calibrate robot --plane` and read by the 2-D sorting job.
//
// File format (OpenCV FileStorage YAML, lengths in mm, angles in degrees):
//   kind: "pickvision plane calibration"   version: 1
//   xy: 2x3 matrix, [x y]^T = xy * [u v 1]^T
//   theta: 1x3 matrix, optional: theta0 = theta * [u v 1]^T (see imageToRobot)
//   rmse_mm, rmse_deg (-1 when no theta), pairs: quality of the fit, informational
//   image_width, image_height, K, D: optional intrinsics of the camera; when present, (u, v)
//     are pixels of the image undistorted with cv::undistort(image, K, D) (new matrix = K).
// Unknown keys are ignored on load, so the format can grow.

#include <filesystem>
#include <optional>

#include <opencv2/core.hpp>

#include "common/error.h"

namespace pv {

struct PlaneCalibration {
  cv::Matx23d xy = cv::Matx23d(1, 0, 0, 0, 1, 0);
  std::optional<cv::Vec3d> theta;  // robot rz (deg) of an image angle of 0 at (u, v)
  double rmseMm = 0;               // RMS of |(x, y) fitted - measured| over the pairs
  double rmseDeg = -1;             // RMS of the theta residuals; -1 without theta
  int pairs = 0;
  cv::Size imageSize;  // 0x0 when the file holds no intrinsics
  cv::Mat K, D;        // empty when absent; else 3x3 and 1xN (N in 4, 5, 8, 12, 14), CV_64F

  // Finite entries, a non-degenerate linear part (|det| > 0), consistent optional intrinsics.
  Expected<void> validate() const;
};

struct PlanePose {
  double x = 0, y = 0;  // mm, robot base frame
  double rz = 0;        // degrees in (-180, 180]; fold with wrapAngleDeg for symmetric models
};

// Maps an image pose to the robot plane. (u, v) in pixels; angleDeg with the sign of OpenCV
// getRotationMatrix2D (positive = counter-clockwise on screen), 0 = the template's x axis.
// rz = theta0(u, v) + (dir(angleDeg) - dir(0)), where dir(a) is the robot-frame direction of
// the image direction (cos a, -sin a) through the linear part of xy (so a mirrored camera
// turns the other way), and theta0 = theta * [u v 1]^T when measured, else dir(0).
// Pure; any thread.
PlanePose imageToRobot(const PlaneCalibration& calib, double u, double v, double angleDeg);

// Errors name the file and the entry (Errc::kCalibration; Errc::kNotFound for a missing file).
Expected<PlaneCalibration> loadPlaneCalibration(const std::filesystem::path& path);

// Validates, then writes atomically.
Expected<void> savePlaneCalibration(const std::filesystem::path& path, const PlaneCalibration& calib);

}  // namespace pv
