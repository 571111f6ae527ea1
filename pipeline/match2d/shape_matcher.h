#pragma once
// Shape matching: the gradient-direction contour matcher of the positioning stage
// (pipeline/contour) generalized to whole-image search. Contour points come from the
// template's edges; the image becomes direction-coded, dilated edge images on a pyramid.
// The top level is scored densely for every pose of a coarse rotation/scale grid; candidates
// are refined level by level with scores that stop as soon as a pose cannot beat the best
// one (early termination), and on the full-resolution image by a least-squares fit of the
// contour to the edges (sub-pixel, sub-degree; the scale too when a scale range is searched).
// Score = share of contour points that find an edge of their direction (+-45 degrees) within
// one pixel along their normal at the final pose.

#include <vector>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "pipeline/contour/contour.h"
#include "pipeline/match2d/match_types.h"

namespace pv::match2d {

class ShapeMatcher {
 public:
  // templ: 8-bit mono; mask: empty or 8-bit of templ's size, non-zero = part of the model.
  // kInvalidArgument when the template has too few edges above minContrast.
  static Expected<ShapeMatcher> create(const cv::Mat& templ, const cv::Mat& mask,
                                       const MatchParams& params);

  // image: 8-bit mono at least as large as the template. Best first, overlaps suppressed.
  Expected<std::vector<Match>> find(const cv::Mat& image) const;

  int featureCount(int level) const { return static_cast<int>(levels_.at(level).pts.size()); }
  int levelCount() const { return static_cast<int>(levels_.size()); }

 private:
  struct Level {
    std::vector<contour::ContourPoint> pts;
    double radius = 1;  // farthest point from the centre, level pixels
  };
  struct ImageLevel {
    cv::Mat gx, gy, responses;
    int rows = 0;
  };
  ShapeMatcher() = default;
  int levelsFor(cv::Size image) const;
  void prepare(const cv::Mat& gray, int level, int top, ImageLevel& out) const;
  double angleStep(int level) const;
  double scaleStep(int level) const;
  std::vector<Match> coarse(const ImageLevel& img, int level) const;
  Match refine(const std::vector<cv::Mat>& gray, int top, Match cand) const;

  std::vector<Level> levels_;
  cv::Size size_;
  cv::Point2d centre_;
  MatchParams params_;
  contour::MatchRule rule_;
};

}  // namespace pv::match2d
