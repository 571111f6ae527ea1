#pragma once
// Camera-to-robot from measured 3-D point pairs: the rigid least-squares transform
// (rotation + translation, no scale) that maps camera-frame points onto robot-frame points.
// Pure functions, callable from any thread.

#include <span>

#include <opencv2/core.hpp>

#include "common/error.h"

namespace pv {

// Point sets whose second principal spread is below this fraction of the first are taken as
// collinear (a rotation about their line would not be determined).
constexpr double kMinSpreadRatio = 1e-3;
// Point sets spread less than this (RMS distance to their centroid, in the points' unit) are
// taken as coincident.
constexpr double kMinSpread = 1e-6;

// Kabsch/Umeyama fit without scale, with the reflection fix (det R = +1):
// to_i ~= R from_i + t, returned as a 4x4 homogeneous matrix. Allocates nothing.
// Errors (Errc::kInvalidArgument): sizes differ, fewer than 3 pairs, a non-finite coordinate
// (names the pair index, 0-based), either set coincident or collinear.
Expected<cv::Matx44d> fitRigid(std::span<const cv::Point3d> from, std::span<const cv::Point3d> to);

// Oracle for the tests: Eigen::umeyama without scaling, no checks. Allocates.
cv::Matx44d fitRigidReference(std::span<const cv::Point3d> from, std::span<const cv::Point3d> to);

// residuals[i] = |T from_i - to_i|; returns the RMS of them. Sizes must match.
double rigidResiduals(const cv::Matx44d& T, std::span<const cv::Point3d> from, std::span<const cv::Point3d> to,
                      std::span<double> residuals);

}  // namespace pv
