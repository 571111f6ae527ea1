#pragma once
// Caliper measurement of the four sides of a rectangular face (a box top in the metric top
// view), the step between the similarity search and the least-squares fit.
//
// Beside a box's true top edge the view holds parallel edges of the same polarity a few
// pixels outside it: the floor or the layer below seen through a gap, the bright rim of a
// lower box. Point by point the strongest of them may win and pull the whole outline out.
// Along the whole side they are told apart: per side the gradient across it is summed over
// the side's length into one profile of offsets, and of its strong peaks the innermost one is
// the face's edge (nothing of the face lies beyond its own edge; what lies outside can only
// be further out). Opposite sides are measured as a pair whose distance must match the
// model's size, so one spurious peak cannot stretch or move the face.

#include <array>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/contour/contour.h"

namespace pv::position {

struct CaliperParams {
  double rangePx = 8;         // offsets searched on each side of the predicted side, pixels
  double stepPx = 0.5;        // profile sampling step across the side
  double spacingPx = 2;       // samples along the side
  double cornerShare = 0.1;   // share of the side left out at each end (corners, neighbours)
  float minMagnitude = 10;    // weaker gradients add nothing
  bool ignorePolarity = false;
  bool brightFace = true;     // the face is brighter than its surroundings
  double minHits = 0.4;       // a peak counts if this share of the side's samples is edge there
  double sizeTolerance = 0.02;  // measured size within nominal * (1 +- this) + 1 px ...
  double shrinkPx = 3;        // ... and this much smaller still: the edge of a bevelled or
                              // rounded face lies inside the face
};

// Side k of the rectangle: 0 = +x, 1 = +y, 2 = -x, 3 = -y in its own frame (x along width).
struct SidePeaks {
  std::vector<double> offsets;    // outward offsets of the strong peaks, innermost first
  std::vector<double> strengths;  // mean gradient across the side at each
};

// Buffers of measureRectangle, reused from call to call (one per thread that measures):
// profile and hits of one side, and the peaks of the measurements it makes.
struct CaliperScratch {
  std::vector<double> profile, hits;
  std::array<SidePeaks, 4> peaks, again, last;  // peaks: those of the final measurement
  // Sized for params once, so that no call grows them.
  void reserve(const CaliperParams& params);
};

struct CaliperResult {
  contour::Pose2 pose;          // centre and angle of the measured face
  double width = 0, height = 0; // measured size, pixels
  std::array<bool, 2> measured{};  // axis x (sides 0, 2), axis y (sides 1, 3) measured as a pair
  // Per side, the share of its samples holding an edge of the expected direction within 1 px
  // of the side's measured (or, unmeasured, predicted) line: a face that is really part of a
  // bigger one has sides that cross its interior, where there is no edge.
  std::array<double, 4> support{};
};

// Profile of side k of the w x h rectangle at `pose` in the gradient images gx, gy (CV_32F):
// profile[i] = mean over the side's samples of the gradient component along the expected
// direction at outward offset (i - n) * stepPx, n = round(rangePx / stepPx); directions more
// than 45 degrees off and gradients below minMagnitude add nothing. hits[i] is the share of
// the samples that add something there. The definition the tests check the peaks against.
void sideProfile(const cv::Mat& gx, const cv::Mat& gy, const contour::Pose2& pose, double w, double h, int side,
                 const CaliperParams& params, std::vector<double>& profile, std::vector<double>& hits);

// Peaks of a profile: its local maxima inside the range where at least minHits of the side
// is edge (a straight edge along the side, not print or texture beside it), at sub-sample
// positions (parabola), innermost first. Their strength does not matter: the true edge of a
// face against a surface of the same brightness is weak next to a rim seen through a gap.
void profilePeaks(const std::vector<double>& profile, const std::vector<double>& hits, const CaliperParams& params,
                  SidePeaks& out);

// Share of the samples of side k at outward offset `offset` with an edge of the expected
// direction (gradient >= minMagnitude, within 45 degrees) within +-1 px across the side.
double sideSupport(const cv::Mat& gx, const cv::Mat& gy, const contour::Pose2& pose, double w, double h, int side,
                   double offset, const CaliperParams& params);

// Measures the rectangle: per axis the innermost pair of peaks whose distance matches
// the nominal size; an axis with no such pair keeps the predicted sides (measured = false).
// Then the angle: the rectangle turned to where its measured sides are sharpest (+-3
// degrees, further while they get sharper, up to +-6), measured again (and, after a turn of
// 3 degrees or more, turned and measured once more from there); a face measured on both axes
// is turned once more to where its sides are sharpest counting only edges on or inside their
// lines (up to 0.5 px outside), and measured again; then turned by the tilt its sides' halves
// still show (the last tenths of a degree). The first measurement searches
// rangePx; the ones after it 8 px at most. scratch.peaks: the peaks of the final measurement.
CaliperResult measureRectangle(const cv::Mat& gx, const cv::Mat& gy, const contour::Pose2& pose, double w, double h,
                               const CaliperParams& params, CaliperScratch& scratch);

// Measures the rectangle at the angle of `pose` only, without turning it: per axis the
// innermost pair of peaks whose distance matches the nominal size, as measureRectangle's
// first measurement. For an angle known from elsewhere (the steps of the random-dot pair).
CaliperResult measureAtAngle(const cv::Mat& gx, const cv::Mat& gy, const contour::Pose2& pose, double w, double h,
                             const CaliperParams& params, CaliperScratch& scratch);

// The angle of a face measured anew at each trial angle. measureRectangle turns the face
// around the centre it measured, at the size it measured; beside a box turned against its
// neighbours the sides may have paired on the neighbours' straight edges or a gap's line a
// few pixels outside the face, where the wedge of gap opens, and the face's own edges lean
// across those lines out of reach of the turn. Such a face has a side partly without edge:
// only when r's weakest side has support below 0.9 is it measured anew, at trial angles of
// 0.5 degrees up to +-5 degrees from its angle (coarser sampling; then the quarter steps
// beside the best), each trial pairing the edges that fit at its angle. When the sharpest
// trial (the sharpness of measureRectangle, counting edges on or inside the sides) has as
// many axes measured as r (at least one: a face measured on neither axis is measured anew
// too), is sharper than r by 20 %, and measured at full sampling has no side with less
// support than r's weakest, r becomes it, turned by the tilt of its sides' halves. Returns
// whether r changed (scratch.peaks: then the peaks of the new measurement).
bool remeasureTurned(const cv::Mat& gx, const cv::Mat& gy, double w, double h, const CaliperParams& params,
                     CaliperScratch& scratch, CaliperResult& r);

}  // namespace pv::position
