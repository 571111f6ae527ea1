#pragma once
// Pure kernels of the range stage over preallocated cv::Mat views: no allocation, no
// logging, no threads. Disparities in CV_16S are OpenCV's fixed point (1/16 pixel) with
// `invalid16` marking holes; float disparities and points use NaN for holes.

#include <cstddef>

#include <opencv2/core.hpp>

namespace pv {

// Brings a mono 8- or 16-bit image to 8 bit: 8-bit input is copied, 16-bit input is
// multiplied by 255 / fullScale (fullScale > 0, e.g. the maximum of the pair). dst must
// already have src's size and type CV_8UC1.
void toEightBit(const cv::Mat& src, double fullScale, cv::Mat& dst);

// Left-right consistency: a left disparity d at (x, y) survives when the right disparity at
// (x - round(d), y) (halves up) differs from d by at most maxDiff16 (1/16 px); otherwise it becomes invalid16.
// Both CV_16SC1 of the same size, right disparities indexed by right-image pixels. Right
// pixels at x >= rightKnownEnd had no disparity computed (the matcher's blind band of the
// right view): a left disparity landing there is kept.
void leftRightCheck(cv::Mat& left16, const cv::Mat& right16, int maxDiff16, int invalid16, int rightKnownEnd);
void leftRightCheckReference(cv::Mat& left16, const cv::Mat& right16, int maxDiff16, int invalid16,
                             int rightKnownEnd);

// Invalidates left disparities whose matching block reaches outside a camera's field:
// leftInside/rightInside (CV_8UC1, non-zero where the whole block lies inside the field)
// are tested at (x, y) and at the match (x - round(d), y). Near the border of a field the
// blocks see the black outside, and the two borders match each other, not the scene.
void maskOutsideField(cv::Mat& disp16, const cv::Mat& leftInside, const cv::Mat& rightInside, int invalid16);

// Fixed point -> pixels plus `offset`; entries below minValid16 (invalid16 and the
// matcher's own marks) become NaN. dst: CV_32FC1 of src's size. Returns the valid count.
size_t disparityToFloat(const cv::Mat& src16, int minValid16, float offset, cv::Mat& dst);

// Number of non-NaN entries of a CV_32FC1 image.
size_t countFinite(const cv::Mat& f32);

// Rectified-grid geometry of the points kernel: P = the grid's projection (P1Low), baseline
// in mm, R1 the rectified <- raw rotation. A cell (u, v) with disparity d has the rectified
// point Z = f * B / d, X = (u - cx) Z / f, Y = (v - cy) Z / fy, reported as R1^T (X, Y, Z).
struct PointsGeometry {
  double fx = 1, fy = 1, cx = 0, cy = 0, baselineMm = 1;
  cv::Matx33d rectToRaw = cv::Matx33d::eye();  // R1^T
};

// disp: CV_32FC1 (NaN or <= 0 -> invalid); points: CV_32FC3 of the same size, NaN where invalid.
void disparityToPoints(const cv::Mat& disp, const PointsGeometry& g, cv::Mat& points);
// The oracle: cv::reprojectImageTo3D then the rotation, one cell at a time (allocates).
void disparityToPointsReference(const cv::Mat& disp, const PointsGeometry& g, cv::Mat& points);

}  // namespace pv
