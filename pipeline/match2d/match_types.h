#pragma once
// Results and parameters shared by the 2-D matchers (DESIGN.md §6 `pickvision match`).
//
// Pose convention: the instance is the template warped by
// cv::getRotationMatrix2D(centre, angle, scale) (centre = ((w-1)/2, (h-1)/2), angle in
// degrees, positive = counter-clockwise on screen) and moved so that the template's centre
// lies at (x, y) in the image.

#include <vector>

#include "common/error.h"

namespace pv::match2d {

struct Match {
  double x = 0, y = 0;  // image position of the template centre, pixels, sub-pixel
  double angle = 0;     // degrees, getRotationMatrix2D sign, in [angleMin, angleMax)
  double scale = 1;
  double score = 0;     // ncc: correlation coefficient; shape: mean gradient agreement
};

struct MatchParams {
  double angleMin = 0, angleMax = 360;  // a span of 360 or more is the full circle
  double angleStep = 0;                 // degrees at full resolution; 0 = from template size
  double scaleMin = 1, scaleMax = 1;
  double scaleStep = 0;                 // 0 = from template size
  double minScore = 0.8;
  int maxMatches = 1;
  double maxOverlap = 0.5;  // two matches whose centres are closer than
                            // (1 - maxOverlap) * min(w, h) * scale are one instance
  int pyramidLevels = -1;   // -1 = from template size; 0 = full resolution only
  double minContrast = 20;  // shape: gradient magnitude (gray levels per pixel) of an edge
  int maxFeatures = 0;      // shape: contour points at full resolution; 0 = automatic

  // kInvalidArgument naming the first bad field.
  Expected<void> validate() const;
  bool fullCircle() const { return angleMax - angleMin >= 360.0 - 1e-9; }
};

// Keeps the best-scoring matches that do not overlap (centre distance rule above), at most
// `maxMatches`, sorted by descending score. `minDim` is min(w, h) of the template.
std::vector<Match> suppressOverlaps(std::vector<Match> matches, double minDim,
                                    const MatchParams& params);

// Vertex offset of the parabola through (-1, fm), (0, f0), (1, fp), clamped to [-0.5, 0.5].
double parabolaPeak(double fm, double f0, double fp);

}  // namespace pv::match2d
