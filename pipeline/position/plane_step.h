#pragma once
// Where a face's side steps down from the face's plane, seen in the random-dot pair.
//
// A side of a box top against a lower surface of the same brightness (the layer below, the
// pallet, the floor) has no edge in the gray image. The step is still there in the pair of
// projector-on images: both are sampled at the points of the face's plane z = h, which the
// two cameras see at different image positions. Where the surface lies on that plane they see
// the same dots there; beyond the side, on the lower surface or down a gap, each sees other
// dots. Along a side the normalized correlation of the two lines of samples at each outward
// offset falls from about 1 to about 0 where the side is, within a pixel, over a single
// sample's width: no correlation window blurs it.

#include <array>

#include <opencv2/core.hpp>

#include "pipeline/contour/contour.h"
#include "pipeline/position/top_view.h"

namespace pv::position {

// The raw projector-on pair and its cameras (robot frame).
struct DotPair {
  cv::Mat left, right;  // CV_8UC1, the calibration's size
  CameraModel leftCam, rightCam;
  bool valid() const { return !left.empty() && !right.empty(); }
};

struct StepParams {
  double rangePx = 6;        // outward offsets searched either way of the side's line, view pixels
  double stepPx = 0.5;       // ... at this step
  double spacingPx = 1;      // samples along the side
  double cornerShare = 0.1;  // share of the side left out at each end
  double onPlane = 0.8;      // correlation inside the step, over at least innerPx ...
  double innerPx = 2;
  double offPlane = 0.5;     // ... falls below this at the step, at most fallPx after the run ...
  double fallPx = 1;
  double outerPx = 1;        // ... and stays below onPlane for this much further
};

constexpr int kStepSegments = 4;  // a side is judged in this many equal parts

// Per side k of a face (0 = +x, 1 = +y, 2 = -x, 3 = -y), its parts' steps as sideSteps gives them.
using FaceSteps = std::array<std::array<double, kStepSegments>, 4>;

// Per part of side k of the w x h face at `pose` (pixels of `view`, whose plane is view.z; the
// face lies at height z), the outward offset of the step from the side's line in view
// pixels: the first offset, going outward, where the correlation falls below offPlane within
// fallPx of a run of at least innerPx at onPlane or above (linear between the samples), and
// stays below onPlane for outerPx more. NaN for a part with no such step (its surface
// continues at the face's height, or the part leaves the images). With `needed` > 0 it stops
// once fewer than that many parts can have a step (the rest are NaN).
std::array<double, kStepSegments> sideSteps(const DotPair& pair, const TopView& view, double z,
                                            const contour::Pose2& pose, double w, double h, int side,
                                            const StepParams& params, int needed = 0);

// Per part of side k (as in sideSteps), the correlation of the two lines at one outward
// offset: about 1 where the part lies on the face's plane there, about 0 where it does not.
// NaN for a part that leaves the images or whose lines are flat (saturated, black, no dots).
std::array<double, kStepSegments> sideCorrelation(const DotPair& pair, const TopView& view, double z,
                                                  const contour::Pose2& pose, double w, double h, int side,
                                                  double offsetPx, const StepParams& params);

// The line along which side k of a face leaves its plane, fitted to the ends of the plane's
// run in kLineParts parts of the side (finer than sideSteps' parts, and with a milder test).
// Where a gap floor of the face's brightness shows beside a box turned against its
// neighbours, the gray image has no edge there, and the caliper's sides follow the
// neighbour's dark wall beside it; the pair still sees where the face's plane ends. A part's
// run end is the first offset going outward where the correlation falls below onPlane after
// at least innerPx at or above it, when it falls below offPlane within kRunEndConfirmPx more
// (a gradual fall counts: the side's own samples blur the step over a pixel or two, and
// beyond a narrow wedge of gap the neighbour's top is on the plane again). The line through
// most of them (at least kLineMinInliers within kLineTolerancePx: print, a label or a corner
// gives outliers), refitted by least squares on those.
constexpr int kLineParts = 8;
constexpr int kLineMinInliers = 5;
constexpr double kLineTolerancePx = 0.5;
constexpr double kRunEndConfirmPx = 4;

struct StepLine {
  int inliers = 0;      // parts on the line; 0: no line
  double slope = 0;     // outward offset per pixel along the side (along its direction t)
  double middle = 0;    // outward offset at the side's middle, view pixels
  double spread = 0;    // sum over the inliers of the squared distance along the side from their mean
  bool valid() const { return inliers >= kLineMinInliers; }
};

StepLine sideStepLine(const DotPair& pair, const TopView& view, double z, const contour::Pose2& pose, double w,
                      double h, int side, const StepParams& params);

}  // namespace pv::position
