#pragma once
// Image-to-robot mapping of the 2-D mode: the least-squares affine fit
// T = [x y theta]^T [u v 1]^+ over measured point pairs (seed 001, eq. 3), into a
// PlaneCalibration (plane_calibration.h). Pure functions, callable from any thread.

#include <cmath>
#include <limits>
#include <span>

#include "common/error.h"
#include "pipeline/calib/plane_calibration.h"

namespace pv {

struct PlanePair {
  double u = 0, v = 0;                            // pixels
  double x = 0, y = 0;                            // mm, robot frame
  double theta = std::numeric_limits<double>::quiet_NaN();  // degrees; NaN = not measured
};

// Fits xy (and theta when every pair has one; pairs must then all have it). Theta values are
// unwrapped against the first pair before the fit, so measurements straddling +-180 are fine.
// Fills xy, theta, rmseMm, rmseDeg and pairs; leaves the intrinsics empty. Allocates nothing.
// Errors (Errc::kInvalidArgument): fewer than 3 pairs, a non-finite number (names the pair,
// 0-based), theta on some pairs only, image points coincident or collinear (the spread ratio
// of kMinSpreadRatio in rigid_fit.h), or robot points collinear.
Expected<PlaneCalibration> fitPlaneAffine(std::span<const PlanePair> pairs);

// Oracle for the tests: the literal pseudo-inverse of seed 001 (Eigen complete orthogonal
// decomposition), xy and theta only, no checks. Allocates.
PlaneCalibration fitPlaneAffineReference(std::span<const PlanePair> pairs);

// mm[i] = |(x, y) mapped - measured|; deg[i] = |theta0 mapped - measured| wrapped (0 when the
// calibration or the pair has no theta). Spans as long as `pairs`.
void planeResiduals(const PlaneCalibration& calib, std::span<const PlanePair> pairs, std::span<double> mm,
                    std::span<double> deg);

}  // namespace pv
