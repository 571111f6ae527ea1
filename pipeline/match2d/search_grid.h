#pragma once
// Pose grids and template warping shared by the NCC and shape matchers.

#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/match2d/match_types.h"

namespace pv::match2d {

// Evenly spaced samples of [lo, hi] no further apart than `step`; with `circle` the range
// is a full turn and `hi` (= lo + 360) is not repeated.
std::vector<double> gridSamples(double lo, double hi, double step, bool circle);

// Brings a refined angle back into the user's range: wrapped into [angleMin, angleMin + 360)
// for a full circle, clamped otherwise.
double normalizeAngle(double angle, const MatchParams& params);

// Number of 2x pyramid levels above full resolution so that the template keeps at least
// `minSide` pixels on its short side and the image at least 2 * minSide.
int autoPyramidLevels(cv::Size templ, cv::Size image, double scaleMin, int minSide);

// Warps templ (8U) by getRotationMatrix2D(centre, angle, scale) into a canvas of size
// `canvas` whose centre ((cw-1)/2, (ch-1)/2) receives `centre`. outMask (8U, 0/255) marks the
// canvas pixels that come from inside the template and inside `mask` (empty = all valid).
void warpTemplate(const cv::Mat& templ, const cv::Mat& mask, cv::Point2d centre, double angle,
                  double scale, cv::Size canvas, cv::Mat& outTempl, cv::Mat& outMask);

// Odd square canvas that holds the template at any rotation and scale <= maxScale, clipped to
// `limit` (the image size).
cv::Size rotationCanvas(cv::Size templ, double maxScale, cv::Size limit);

// 2x downsampling chain: out[0] = src, out[l] = pyrDown(out[l-1]); pixel i of level l is
// pixel 2^l * i of level 0 (the Gaussian is centred on even pixels).
void buildPyramid(const cv::Mat& src, int levels, std::vector<cv::Mat>& out);

}  // namespace pv::match2d
