#pragma once
// Normalized-correlation template matching over rotations and scales (cv::TM_CCOEFF_NORMED
// semantics, masks supported). find() searches coarse-to-fine: every pose of a coarse grid on
// the top pyramid level, then the best candidates are refined level by level, and on the
// full-resolution image below a pixel (parabola on the score surface) and below a degree
// (bracket halving, then a parabola in angle). findExhaustive() is the plain sweep: every
// angle of the full-resolution grid over the whole image, the reference for tests and benches.

#include <vector>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "pipeline/match2d/match_types.h"
#include "pipeline/match2d/ncc_kernel.h"

namespace pv::match2d {

class NccMatcher {
 public:
  // templ: 8-bit mono; mask: empty or 8-bit of templ's size, non-zero = use the pixel.
  // kInvalidArgument for an empty template, a mask of another size or bad params.
  static Expected<NccMatcher> create(const cv::Mat& templ, const cv::Mat& mask,
                                     const MatchParams& params);

  // image: 8-bit mono, at least as large as the template (kInvalidArgument otherwise).
  // Matches with score >= minScore, best first, overlaps suppressed.
  Expected<std::vector<Match>> find(const cv::Mat& image) const;
  Expected<std::vector<Match>> findExhaustive(const cv::Mat& image) const;

  // Score of one pose (full resolution), for classification and scale optimization:
  // the best correlation within +-radius pixels of (x, y) at this angle and scale
  // (-2 when the pose does not fit in the image).
  double scoreAt(const NccImage& image, const Match& pose, int radius) const;

  const MatchParams& params() const { return params_; }
  double angleStep() const { return angleStep_; }  // at full resolution, degrees

 private:
  struct Eval {
    double score = -2;
    cv::Point2d pos;  // refined centre, level pixels
  };
  NccMatcher() = default;
  Expected<void> checkImage(const cv::Mat& image) const;
  int levelsFor(cv::Size image) const;
  // Best correlation of the pose (angle, scale) with the centre within +-radius of `centre`,
  // on level `level` of the template pyramid against image `img`; subPixel fits a parabola.
  Eval evalAt(const NccImage& img, int level, cv::Size canvas, double angle, double scale,
              cv::Point2d centre, int radius, bool subPixel) const;
  std::vector<Match> coarseCandidates(const cv::Mat& img, int level, cv::Size canvas,
                                      const std::vector<double>& angles,
                                      const std::vector<double>& scales, double threshold,
                                      int maxCount) const;
  Match refine(const std::vector<cv::Mat>& pyr, int top, Match cand) const;
  void prepareAround(const cv::Mat& gray, cv::Size canvas, cv::Point2d centre, NccImage& out) const;

  std::vector<cv::Mat> templ_, mask_;  // template pyramid
  cv::Point2d centre_;                 // ((w-1)/2, (h-1)/2) at full resolution
  MatchParams params_;
  double angleStep_ = 2;
  double scaleStep_ = 0.02;
};

}  // namespace pv::match2d
