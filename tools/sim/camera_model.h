#pragma once
// The simulated optics: pinhole cameras with OpenCV's 5-coefficient distortion model posed in
// the robot frame, the projector, and the stereo rig they form. The rig's StereoCalibration
// is written to stereo.yaml and is, by construction, exactly the camera model the renderer
// uses (no calibration error: the recognition is measured against the truth alone).

#include <opencv2/core.hpp>

#include "config/calibration.h"

namespace pv::sim {

// OpenCV's distortion (k1, k2, p1, p2, k3) applied to normalized ideal coordinates.
cv::Point2d distortNormalized(const cv::Point2d& ideal, const cv::Vec<double, 5>& d);
// Its exact inverse (Newton iterations to ~1e-14), for points inside the image and a margin.
cv::Point2d undistortNormalized(const cv::Point2d& distorted, const cv::Vec<double, 5>& d);

struct CameraModel {
  cv::Size size;
  cv::Matx33d K = cv::Matx33d::eye();
  cv::Vec<double, 5> dist{0, 0, 0, 0, 0};
  cv::Matx33d camToRobot = cv::Matx33d::eye();  // columns: camera axes in the robot frame
  cv::Vec3d centre;                             // optical centre in the robot frame, mm

  cv::Vec3d toCamera(const cv::Vec3d& robot) const { return camToRobot.t() * (robot - centre); }
  // Distorted pixel (OpenCV convention: integer coordinates are pixel centres), as
  // cv::projectPoints computes it. `inFront` is false for points behind the camera or so far
  // outside the field of view that the distortion polynomial is no longer meaningful.
  cv::Point2d project(const cv::Vec3d& robot, bool* inFront = nullptr) const;
  // Robot-frame direction of the ray through the distorted pixel (u, v); not normalized.
  cv::Vec3d rayThrough(double u, double v) const;
};

// Ideal normalized coordinates (x/z, y/z) of the ray through every pixel CORNER of `cam`:
// CV_32FC2 of (height + 1) x (width + 1); corner (i, j) is the pixel position (i - 0.5, j - 0.5).
// Bilinear interpolation inside a cell gives the ray of any sub-pixel sample to ~1e-5 px.
cv::Mat cornerRayMap(const CameraModel& cam);

struct RigOptions {
  cv::Size imageSize{1280, 1024};
  double focalPx = 1900;        // at 1280 px width; scaled with the width (same field of view)
  double heightMm = 3200;       // camera centres above the floor
  double baselineMm = 665;
  double toeInDeg = 6;          // each camera turned this much towards the other
  cv::Vec<double, 5> distLeft{-0.080, 0.050, 4.0e-4, -3.0e-4, 0.0};
  cv::Vec<double, 5> distRight{-0.074, 0.044, -3.0e-4, 2.5e-4, 0.0};
  cv::Vec3d rigOffsetMm{12, -8, 0};  // rig centre relative to the pallet's nominal centre
  double rigYawDeg = 0.6;
  cv::Vec3d projectorOffsetMm{10, 45, 0};  // projector relative to the rig centre
  cv::Size patternCells{200, 160};         // projector slide resolution
  double projectorHalfFovMm = 1150;        // half width lit at the floor
};

struct Rig {
  CameraModel left, right;
  CameraModel projector;  // no distortion; pixels are pattern cells
  StereoCalibration calibration;
};

Rig buildRig(const RigOptions& options);

}  // namespace pv::sim
