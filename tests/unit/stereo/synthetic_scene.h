#pragma once
// Small synthetic stereo scenes for the range tests and bench: a convergent, distorted
// calibrated pair looking down at a floor with box tops, lit by a random-dot projector
// placed between the cameras. Everything is in the raw left camera frame (mm, z = depth).

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "config/calibration.h"

namespace pv::synth {

struct RigOptions {
  cv::Size size{640, 512};
  double focalPx = 1000;      // full-resolution focal length
  double baselineMm = 665;
  double convergeDeg = 3;     // right camera yawed toward the left one
  bool distortion = true;
};

StereoCalibration makeRig(const RigOptions& o = {});

struct BoxTop {
  cv::Rect2d xy;  // extent in left camera x, y (mm)
  double z = 0;   // depth of the top face (mm)
};

struct Scene {
  double floorZ = 3200;
  std::vector<BoxTop> boxes;
};

struct RenderOptions {
  uint64_t seed = 1;
  double dotRad = 2.5e-3;  // projector pattern cell, normalized projector units (2.5 px at f 1000)
  int supersample = 2;     // per axis, integrates the dots over each pixel
  double noise = 2.0;      // sensor noise sigma, gray levels (8 bit)
  bool sixteenBit = false; // 12-bit data in a 16-bit image
};

struct Pair {
  cv::Mat left, right;
};

// Depth seen by the left camera along the ray of each raw pixel centre: the truth.
Pair render(const StereoCalibration& calib, const Scene& scene, const RenderOptions& o = {});

// What the left camera sees along a ray (raw left frame, any length, z > 0).
struct Hit {
  cv::Vec3d point;
  int box = -1;            // index into Scene::boxes, -1 = floor
  double edgeDist = 1e9;   // mm from the point to the nearest edge of its box top
  bool seenByRight = false;  // inside the right image, `margin` pixels from its border
};
Hit trace(const StereoCalibration& calib, const Scene& scene, const cv::Vec3d& ray, double margin = 0);

}  // namespace pv::synth
