#include "pipeline/stereo/rectify.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/calib3d.hpp>

#include "config/range_params.h"

namespace pv {
namespace {

cv::Matx33d pixelScale(cv::Size full, cv::Size low) {
  const double sx = static_cast<double>(low.width) / full.width;
  const double sy = static_cast<double>(low.height) / full.height;
  return {sx, 0, 0.5 * sx - 0.5, 0, sy, 0.5 * sy - 0.5, 0, 0, 1};
}

// Border of the raw image, densely sampled, so that the bounding box of its rectified
// image is found even where distortion bends the edges.
std::vector<cv::Point2d> borderSamples(cv::Size size) {
  std::vector<cv::Point2d> pts;
  const int n = 64;
  const double w = size.width - 1, h = size.height - 1;
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    pts.emplace_back(t * w, 0);
    pts.emplace_back(t * w, h);
    pts.emplace_back(0, t * h);
    pts.emplace_back(w, t * h);
  }
  return pts;
}

}  // namespace

cv::Matx33d scaleIntrinsics(const cv::Matx33d& K, cv::Size full, cv::Size low) { return pixelScale(full, low) * K; }

cv::Matx34d scaleProjection(const cv::Matx34d& P, cv::Size full, cv::Size low) { return pixelScale(full, low) * P; }

Expected<Rectification> computeRectification(const StereoCalibration& calib, int lowWidth) {
  if (auto ok = calib.validate(); !ok) return std::unexpected(ok.error());
  const cv::Size size = calib.imageSize;
  if (lowWidth < 16 || lowWidth > size.width)
    return fail(Errc::kCalibration, "range width " + std::to_string(lowWidth) + " must be within 16.." +
                                        std::to_string(size.width) + " (the calibrated image width)");
  Rectification r;
  r.rawSize = size;
  cv::Mat R1, R2, P1, P2, Q;
  try {
    cv::stereoRectify(cv::Mat(calib.K1), calib.D1, cv::Mat(calib.K2), calib.D2, size, cv::Mat(calib.R),
                      cv::Mat(calib.T), R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 1, size);
  } catch (const cv::Exception& e) {
    return fail(Errc::kCalibration, std::string("stereo rectification failed: ") + e.what());
  }
  if (std::abs(P2.at<double>(1, 3)) > std::abs(P2.at<double>(0, 3)))
    return fail(Errc::kCalibration, "the cameras are placed one above the other; the range stage needs a "
                                    "horizontal rig (right camera to the right of the left one)");
  if (P2.at<double>(0, 3) >= 0)
    return fail(Errc::kCalibration, "the right camera lies left of the left camera (T x >= 0 after "
                                    "rectification): left and right are swapped");
  r.R1 = cv::Matx33d(R1);
  r.R2 = cv::Matx33d(R2);
  r.baselineMm = -P2.at<double>(0, 3) / P2.at<double>(0, 0);

  // Bounding box of the raw left field in normalized rectified coordinates.
  std::vector<cv::Point2d> raw = borderSamples(size), norm;
  cv::undistortPoints(raw, norm, cv::Mat(calib.K1), calib.D1, R1);
  double x0 = std::numeric_limits<double>::max(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const auto& p : norm) {
    x0 = std::min(x0, p.x), x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
  }
  if (!(x1 > x0 && y1 > y0) || !std::isfinite(x0 + x1 + y0 + y1))
    return fail(Errc::kCalibration, "rectified left field is degenerate (check K1, D1)");
  const double f = std::min((size.width - 1) / (x1 - x0), (size.height - 1) / (y1 - y0));
  const double cx = (size.width - 1) / 2.0 - f * (x0 + x1) / 2;
  const double cy = (size.height - 1) / 2.0 - f * (y0 + y1) / 2;
  r.P1 = cv::Matx34d(f, 0, cx, 0, 0, f, cy, 0, 0, 0, 1, 0);
  r.P2 = cv::Matx34d(f, 0, cx, -f * r.baselineMm, 0, f, cy, 0, 0, 0, 1, 0);

  r.lowSize = cv::Size(lowWidth, std::max(8, static_cast<int>(std::lround(static_cast<double>(size.height) *
                                                                           lowWidth / size.width))));
  r.scale = static_cast<double>(size.width) / lowWidth;
  r.P1Low = scaleProjection(r.P1, size, r.lowSize);
  r.P2Low = scaleProjection(r.P2, size, r.lowSize);
  return r;
}

Expected<DisparitySearch> chooseDisparitySearch(const Rectification& rect, const RangeParams& params) {
  int lo = params.minDisparity, n = params.numDisparities;
  if (n <= 0) {
    const double fb = rect.P1Low(0, 0) * rect.baselineMm;
    lo = static_cast<int>(std::floor(fb / params.depthFarMm)) - 1;
    const int hi = static_cast<int>(std::ceil(fb / params.depthNearMm)) + 1;
    n = (hi - lo + 15) / 16 * 16;
  }
  if (n <= 0 || n % 16 != 0)
    return fail(Errc::kConfig, "range: num_disparities must be a positive multiple of 16, is " + std::to_string(n));
  if (n >= rect.lowSize.width / 2)
    return fail(Errc::kConfig, "range: the disparity search (" + std::to_string(n) +
                                   " px) does not fit the grid width " + std::to_string(rect.lowSize.width) +
                                   "; narrow depth_near_mm..depth_far_mm or num_disparities");
  DisparitySearch s;
  // The far end of the range (the floor) lines up across the grids and the matcher searches
  // from zero; its blind first columns are covered by the padding (padLeft).
  s.offset = lo;
  s.minDisparity = 0;
  s.numDisparities = n;
  return s;
}

namespace {

cv::Matx34d shiftX(cv::Matx34d P, double dx) {
  // x' = x + dx for every projected point: add dx times the third row to the first.
  for (int c = 0; c < 4; ++c) P(0, c) += dx * P(2, c);
  return P;
}

}  // namespace

MapTarget mapTarget(const Rectification& rect, Downsample mode) {
  MapTarget t;
  if (mode == Downsample::kRemapThenArea) {
    const double padFull = rect.padLeft * rect.scale;
    t.size = cv::Size(rect.rawSize.width + static_cast<int>(std::lround(padFull)), rect.rawSize.height);
    t.P1 = shiftX(rect.P1, padFull);
    t.P2 = shiftX(rect.P2, padFull);
    return t;
  }
  t.size = cv::Size(rect.lowSize.width + rect.padLeft, rect.lowSize.height);
  t.P1 = shiftX(rect.P1Low, rect.padLeft);
  t.P2 = shiftX(rect.P2Low, rect.padLeft);
  return t;
}

MapTarget matchGrid(const Rectification& rect) { return mapTarget(rect, Downsample::kAreaThenRemap); }

int paddingFor(const DisparitySearch& search, int blockSize) {
  return std::max(search.numDisparities - 1 + search.minDisparity, 0) + blockSize / 2 + 1;
}

RectifyMaps buildRectifyMaps(const StereoCalibration& calib, const Rectification& rect, Downsample mode,
                             int m1type) {
  RectifyMaps m;
  auto one = [&](const cv::Matx33d& K, const cv::Mat& D, const cv::Matx33d& R, const cv::Matx34d& P, cv::Size size,
                 cv::Mat& m1, cv::Mat& m2) {
    const cv::Matx33d newK(P(0, 0), P(0, 1), P(0, 2), P(1, 0), P(1, 1), P(1, 2), P(2, 0), P(2, 1), P(2, 2));
    cv::initUndistortRectifyMap(cv::Mat(K), D, cv::Mat(R), cv::Mat(newK), size, m1type, m1, m2);
  };
  const MapTarget t = mapTarget(rect, mode);
  if (mode == Downsample::kAreaThenRemap) {
    // The raw image resized with INTER_AREA has intrinsics scaled the same way;
    // distortion is in normalized coordinates and stays as it is.
    one(scaleIntrinsics(calib.K1, rect.rawSize, rect.lowSize), calib.D1, rect.R1, t.P1, t.size, m.left1, m.left2);
    one(scaleIntrinsics(calib.K2, rect.rawSize, rect.lowSize), calib.D2, rect.R2, t.P2, t.size, m.right1, m.right2);
  } else {
    one(calib.K1, calib.D1, rect.R1, t.P1, t.size, m.left1, m.left2);
    one(calib.K2, calib.D2, rect.R2, t.P2, t.size, m.right1, m.right2);
  }
  return m;
}

void applyDisparityOffset(Rectification& rect, int offset) {
  const int delta = offset - rect.disparityOffset;
  rect.disparityOffset = offset;
  const double sx = static_cast<double>(rect.lowSize.width) / rect.rawSize.width;
  // The principal point moves; the baseline column f * (-B) stays as it is.
  rect.P2Low(0, 2) += delta;
  rect.P2(0, 2) += delta / sx;
}

}  // namespace pv
