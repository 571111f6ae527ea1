#pragma once
// Silhouette template matching on the binarized top layer (M1). The outline of each model's top
// face (sizes 98..102 %, all rotations) is matched against the direction-coded boundary of the
// layer mask with the contour kernels: a template fits many places inside a blob of touching
// boxes, but only where it lies on the blob's boundary do its points find boundary of the
// right direction. Blobs are resolved greedily (best hypothesis, its area marked explained,
// next pass on the rest), so boxes inside a blob gain boundary from their explained
// neighbours.

#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/contour/contour.h"

namespace pv::extract {

struct SilhouetteModel {
  double lengthCells = 0, widthCells = 0;  // top face in grid cells
  double periodDeg = 180;                  // rotational symmetry of the top face
};

struct Hypothesis {
  int model = 0;
  double c = 0, r = 0;     // centre, grid cells
  double angleDeg = 0;     // equation (2) angle in the grid (= robot rz)
  double scale = 1;
  double boundary = 0;     // fraction of outline points on layer boundary of the right direction
  double inside = 0;       // fraction of the face that is top layer
};

// Fraction of a lattice (one sample per cell) over the rectangle w x h (cells) at (c, r, angle)
// whose cell is set in `mask` (CV_8U); samples outside the mask image count as unset.
double insideFraction(const cv::Mat& mask, double c, double r, double angleDeg, double w, double h);

// The corners of the rectangle, for drawing and overlap tests.
void rectangleCorners(double c, double r, double angleDeg, double w, double h, cv::Point2f out[4]);

// Area of the intersection of two such rectangles, in cells.
double overlapArea(const cv::Point2f a[4], const cv::Point2f b[4]);

class SilhouetteSearch {
 public:
  // Rebuilds the outline templates; call when the models or the cell size change.
  void configure(const std::vector<SilhouetteModel>& models, double coarseStepDeg, double fineStepDeg,
                 const std::vector<double>& scales);

  // Hypotheses on `mask` (CV_8U, 0 or 255) whose boundary fraction >= minBoundary and inside
  // fraction >= minInside (minInside - 0.05 for one whose boundary fraction is >= 0.95: a box
  // alone on its layer, its blob eaten into along a side): coarse search over every rotation at
  // the nominal size, then each local maximum refined over the sizes, the fine angle step and
  // +-1 cell. Not sorted. The coarse rotations are shared among OpenCV's threads; the result
  // does not depend on their number.
  void search(const cv::Mat& mask, double minBoundary, double minInside, std::vector<Hypothesis>& out);

  // Restricts search() to the models whose entry is true (empty: all models).
  void setEnabled(const std::vector<bool>& enabled) { enabled_ = enabled; }

 private:
  struct Outline {
    std::vector<contour::ContourPoint> points;
  };
  std::vector<SilhouetteModel> models_;
  std::vector<Outline> outlines_;  // per model, nominal size
  std::vector<double> scales_{1.0};
  std::vector<bool> enabled_;
  double coarseStep_ = 4, fineStep_ = 2;
  contour::MatchRule rule_{1, false};
  // A coarse search's share of the codes: its own maps (grow only) and placed template.
  struct Lane {
    cv::Mat map, best, bestAngle;
    std::vector<contour::PlacedPoint> placed;
  };
  // A coarse (model, angle) of the search, and its number among all models' angles.
  struct Code {
    int model, angle, code;
  };
  static constexpr int kMaxLanes = 8;
  class CoarseLoop;
  void coarseLane(int l, int lanes, int maskRows, cv::Rect box);
  // Scratch, reused between scenes.
  cv::Mat gx_, gy_, codes_, dilated_, responses_, cells_;  // cells_: S of a maximum and the cells around it
  std::vector<int> extents_;  // of responses_' rows
  std::vector<contour::PlacedPoint> placed_;
  std::vector<int> angleCount_;
  std::vector<Code> coarseCodes_;
  std::vector<Lane> lanes_;
};

}  // namespace pv::extract
