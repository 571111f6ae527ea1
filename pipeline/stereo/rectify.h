#pragma once
// Rectification geometry of a calibrated pair and the low-resolution grid it is matched on.
//
// Pixel convention of the low-resolution grid: cell (u, v) covers the full-resolution
// rectified pixels whose centres lie in [u*s, (u+1)*s) - 0.5 (s = scale), so its centre is
// the full-resolution point ((u + 0.5) * s - 0.5, (v + 0.5) * s - 0.5), which is what
// INTER_AREA produces. P1Low/P2Low include this shift.

#include <opencv2/core.hpp>

#include "common/error.h"
#include "config/calibration.h"
#include "config/range_params.h"

namespace pv {

struct Rectification {
  cv::Size rawSize;            // calibrated image size = full-resolution rectified size
  cv::Size lowSize;            // grid that is matched
  double scale = 1;            // full-res rectified pixel / low-res pixel (x); y may differ by rounding
  cv::Matx33d R1, R2;          // rectified <- raw rotations (cv::stereoRectify)
  cv::Matx34d P1, P2;          // rectified projections at full resolution
  cv::Matx34d P1Low, P2Low;    // the same for the low-resolution grid
  double baselineMm = 0;       // distance between the rectified centres, > 0
  // The right grid's principal point lies disparityOffset low-res pixels right of the left
  // one, so a point at disparity d (= f B / Z, low-res px) appears at x - (d - offset) in
  // the right grid: the right field that a convergent camera sees beyond the left grid's
  // edge stays inside the grid, and the matcher searches from zero.
  int disparityOffset = 0;
  // Columns added on the left of both low-res grids for matching: the matcher cannot search
  // its whole range in its first numDisparities-1 columns, so those columns are placed
  // outside the left field while the right grid shows what the right camera sees there. The
  // range image itself is the unpadded lowSize grid.
  int padLeft = 0;
};

// The grid a downsampling mode's maps fill: the padded low-res grid, or for kRemapThenArea
// its full-resolution counterpart, with the left and right projections onto it.
struct MapTarget {
  cv::Size size;
  cv::Matx34d P1, P2;
};
MapTarget mapTarget(const Rectification& rect, Downsample mode);
// The padded low-res grid the matcher works on (= mapTarget of kAreaThenRemap).
MapTarget matchGrid(const Rectification& rect);

// The matcher's search range on the grid, relative to the offset: true disparities
// [offset + minDisparity, offset + minDisparity + numDisparities).
struct DisparitySearch {
  int offset = 0;
  int minDisparity = 0;     // of the image disparity the matcher sees
  int numDisparities = 16;  // multiple of 16
};

// R1/R2 come from cv::stereoRectify (CALIB_ZERO_DISPARITY). The common rectified camera
// matrix is then chosen so that the whole raw LEFT field fits the rectified image with
// square pixels (alpha = 1 for the left image): every pixel the gray-scale stage sees has a
// range cell, and no resolution is spent on the part of the right field the left camera
// never sees. Errors (Errc::kCalibration): invalid calibration, vertical or swapped rig,
// width out of range.
Expected<Rectification> computeRectification(const StereoCalibration& calib, int lowWidth);

// Centres the search on the true-disparity range wanted: RangeParams' explicit range when
// numDisparities > 0, otherwise the one of depthNearMm..depthFarMm on this grid.
// Errors (Errc::kConfig): an empty or non-positive range.
Expected<DisparitySearch> chooseDisparitySearch(const Rectification& rect, const RangeParams& params);

// Moves the right grids (P2, P2Low) by `offset` low-res pixels (see disparityOffset).
void applyDisparityOffset(Rectification& rect, int offset);
// The padding of the search: its blind columns plus half a block.
int paddingFor(const DisparitySearch& search, int blockSize);

// Maps (cv::remap) from the image a downsampling mode samples onto mapTarget(rect, mode):
// kRemapLowRes: raw -> padded low-res grid; kRemapThenArea: raw -> padded full-res grid;
// kAreaThenRemap: raw resized to lowSize with INTER_AREA -> padded low-res grid.
// m1type: CV_16SC2 (fast, fixed point) or CV_32FC1 (exact, for tests).
struct RectifyMaps {
  cv::Mat left1, left2, right1, right2;
};
RectifyMaps buildRectifyMaps(const StereoCalibration& calib, const Rectification& rect, Downsample mode,
                             int m1type);

// The intrinsics of an image resized from `full` to `low` pixels with INTER_AREA (the
// pixel-centre shift above applied to K).
cv::Matx33d scaleIntrinsics(const cv::Matx33d& K, cv::Size full, cv::Size low);

// Low-res grid projection from a full-resolution one (same convention).
cv::Matx34d scaleProjection(const cv::Matx34d& P, cv::Size full, cv::Size low);

}  // namespace pv
