#pragma once
// Pieces the shape matcher adds on top of pipeline/contour: contour points taken from a
// template image, and the pose score with early termination.

#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/contour/contour.h"

namespace pv::match2d {

// Contour points of an 8-bit template image: thinned edges (gradient magnitude >= minContrast,
// Sobel 3x3 units) whose 3x3 neighbourhood lies inside `mask` (empty = whole image but the
// border), spread evenly along the edges, at most maxPoints. Coordinates relative to
// `centre`; normals are the unit gradient (towards brighter).
void templateContour(const cv::Mat& templ, const cv::Mat& mask, cv::Point2d centre,
                     float minContrast, int maxPoints, std::vector<contour::ContourPoint>& out);

// S of one placement (points counted on the response planes of contour::computeResponses),
// giving up as soon as `needed` cannot be reached any more: returns the count so far then,
// which is then below `needed`. Points outside the image count 0.
int scorePoseEarly(const cv::Mat& responses, int imageRows, std::span<const contour::PlacedPoint> pts,
                   int x, int y, int needed);

}  // namespace pv::match2d

namespace pv::match2d {

// fitToEdges of pipeline/contour with the scale as a fourth unknown (a scale range needs
// it): Gauss-Newton on (x, y, angle, scale) with Huber weights over the same point-to-edge
// residuals (strongest gradient maximum of the expected direction along each normal).
// Angles in the contour convention (positive = clockwise on screen).
struct SimilarityFit {
  contour::Pose2 pose;
  double scale = 1;
  int inliers = 0;
  double rmsPx = 0;
};
SimilarityFit fitSimilarity(const cv::Mat& gx, const cv::Mat& gy, std::span<const contour::ContourPoint> tmpl,
                            contour::Pose2 start, double scale, const contour::FitParams& params);

}  // namespace pv::match2d
