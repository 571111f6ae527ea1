#include "pipeline/position/position.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "common/angles.h"
#include "common/grown_view.h"
#include "pipeline/extract/silhouette.h"

namespace pv {
namespace {

constexpr double kCoarseStepDeg = 1.0;  // rotation step of the coarse search
constexpr int kExtraSteps = 6;          // ... which may grow this many steps past the window
constexpr double kFineStepDeg = 0.5;    // ... and of the fine one, over +-1 coarse step
constexpr int kFineShiftPx = 2;         // fine translation window, +- full-resolution pixels
constexpr double kMarginMm = 15;        // view border beyond the search window
constexpr double kSameLayerMm = 30;     // candidates this close in height share one view
constexpr int kMapStep = 8;             // lattice of exact projections in the view maps

constexpr double kSeamTurnDeg = 3;      // dividing lines may turn this much (box jitter) ...
constexpr int kSeamShiftPx = 4;         // ... and shift this far
constexpr double kSeamSupport = 0.6;    // share of a dividing line that makes it a seam
constexpr double kMinSideSupport = 0.35; // share of every side that must be edge
constexpr double kReversedSupport = 0.6;  // ... or, for one side, edge of either polarity
// ... or, with one side between kTrialSideSupport and that, measured from kTrialStartDeg
// either way of S's angle.
constexpr double kTrialSideSupport = 0.2;
constexpr double kTrialStartDeg = 0.3;
// A candidate whose silhouette outline lies on the layer boundary in the range image almost
// all round is a box standing alone on its layer: no neighbour's edge lies beside its sides
// (a neighbour a gap away may take a little of the outline).
constexpr double kIsolatedBoundary = 0.9;
constexpr double kIsolatedInside = 0.9;
// Such a face may stand on a background that is brighter than it along parts of its sides
// (pallet boards, a floor marking): its similarity may be this low, and its sides are
// measured with either polarity when some have no support.
constexpr double kIsolatedScore = 0.5;
// A candidate whose outline lies on the layer boundary along most of it (a box at the end of a
// row, at a pallet's edge, beside one neighbour) has most of its outline shown by the range
// image as well; its similarity may be as low as a face alone's.
constexpr double kOutlinedBoundary = 0.7;
constexpr double kReversedSideScore = 0.35;    // S of a face with a side of the other polarity ...
constexpr double kReversedEitherScore = 0.7;   // ... and its S counted with either polarity
constexpr double kIsolatedEitherScore = 0.7;   // S with either polarity of a face alone, darker than its ground
constexpr double kReversedPeakScore = 0.9;     // S with either polarity that places a reversed face ...
constexpr double kBesideBoundary = 0.5;        // ... whose outline lies on the layer boundary along this share
constexpr double kCrossSupport = 0.95;  // share of a line across a face that makes it a seam
constexpr double kStripShare = 0.9;     // a strip narrower than this share of every model's face is no box
constexpr double kSeamEndFrom = 0.02, kSeamEndTo = 0.12;  // a seam's ends (shares of its length) ...
constexpr double kSeamEndSupport = 0.5;                  // ... have an edge along this share
constexpr double kSplitEndSupport = 0.25;                // ... a dividing line's ends, this share
constexpr double kCrossReach = 0.42;    // lines across a face lie within this share of its size
                                        // of its centre (its own sides are further out) ...
constexpr double kFlapBand = 0.25;      // ... and lines along its length this far from its
                                        // centre line at least (flap seam and sealing tape)
// The sides are searched this far (view pixels) either way of the similarity pose: along a
// row of boxes pressed together the similarity is flat over a few pixels when one short
// side shows no edge, and the face's true sides may lie that far off.
constexpr double kCaliperRangePx = 12;
// The point-wise fit of a face measured on one axis may turn it this much; a face measured
// anew at trial angles only this much.
constexpr double kFitTurnDeg = 2.0, kRemeasuredFitTurnDeg = 0.5;
// The step down from the face's plane (pipeline/position/plane_step.h): a side's step is
// where most of its parts (kStepSupport) find one, within kStepAgreePx of their median. Up to
// kMaxStepSides sides without an edge may be measured on their steps; a side measured on an
// edge whose step lies more than kStepOffPx off it (searched kNearStepPx and the on-plane
// run's length either way, so that a step just inside kNearStepPx has its run in range) is
// not the face's side.
constexpr int kMaxStepSides = 2;
constexpr double kStepSupport = 0.75;
constexpr double kStepAgreePx = 1;
constexpr double kStepOffPx = 2.5;
constexpr double kScatterPx = 3;
constexpr double kNearStepPx = 10;
// A side with no step near it whose rim inside (kNearStepPx in) is not on the face's plane
// (correlation below onPlane: on a step's own fall it may still lie above offPlane) has its
// step deeper inside: searched up to kDeepStepPx further in, where the correlation
// may take up to kDeepFallPx to fall (a face that reaches over its box's side wall seen
// beside it; so may the opposite side's step once the face has moved onto this one; 1 px
// elsewhere), and where the parts may lie within kStepAgreePx of a straight
// line instead of their median (a face that S put this far off may be turned against its box
// by up to kStepDriftDeg: its steps drift along the side).
constexpr double kDeepStepPx = 30;
constexpr double kOffBoxPx = 25;  // a face whose rim is off its plane this far inside is off its box
constexpr double kDeepFallPx = 1.5;
constexpr double kStepDriftDeg = 6;
// A face whose steps turn by kMinStepTurnDeg or more is measured again turned (turnWithSteps).
constexpr double kStepLinePx = 0.6;
constexpr double kStepTurnAgreeDeg = 1;
constexpr double kMinStepTurnDeg = 0.7;
constexpr int kStepTurnPasses = 3;
constexpr double kLooseLinePx = 1.5, kLooseTurnDeg = 1.5;  // steps off a line, a turn they give (stepTurnDeg)
constexpr double kStraighterShare = 0.5;
constexpr double kLineTurnLeftShare = 0.5;  // of a turn by the lines, what they may show after it
// A side over a gap that the left camera looks down: the tangent of its view across the side.
// A gap 10 mm wide between boxes 150 mm high shows its floor below 0.067.
constexpr double kGapViewTan = 0.07;
constexpr int kMinSidesOverGaps = 2;
// A face whose weakest side has an edge along less than this share of it may be turned by the
// lines where its steps show too small a turn (turnWithSteps), or by trial turns.
constexpr double kWeakSideSupport = 0.9;
// Trial turns of a face over gaps whose steps are tidier turned (turnToTidySteps).
constexpr double kTidyPx = 0.6;
constexpr double kTidyStepDeg = 0.25;
constexpr int kTidySteps = 12;  // either way: kTidyRangeDeg = kTidySteps * kTidyStepDeg = 3 degrees
constexpr int kMinTidyParts = 10;
constexpr double kTidyGain = 1.5;
constexpr int kTidyMargin = 4;
constexpr double kReplaceShare = 0.75;  // faces that replace a better one score at least this share of it
constexpr double kNoiseFactor = 3;      // edge threshold >= this times the median gradient

// An 8-bit mono image as it is, or a 16-bit one scaled so that its maximum is 255 (into
// `scaled`, never into the caller's image).
cv::Mat eightBit(const cv::Mat& m, cv::Mat& scaled) {
  if (m.depth() == CV_8U) return m;
  double mx = 0;
  cv::minMaxLoc(m, nullptr, &mx);
  m.convertTo(scaled, CV_8U, mx > 0 ? 255.0 / mx : 1.0);
  return scaled;
}

double faceDiagonal(const ModelConfig& m) { return std::hypot(m.sizeMm[0], m.sizeMm[1]); }

bool isolatedInRange(const Candidate& c) { return c.score >= kIsolatedBoundary && c.inside >= kIsolatedInside; }

// Every side of the measurement is an edge along kMinSideSupport of its length at least.
bool everySideSupported(const position::CaliperResult& r) {
  return *std::min_element(r.support.begin(), r.support.end()) >= kMinSideSupport;
}

// The spacing of the parts along side k of `r` (view pixels), cornerShare of it left out at
// each end.
double partSpacing(const position::CaliperResult& r, int k, double cornerShare) {
  return (k % 2 == 0 ? r.height : r.width) * (1 - 2 * cornerShare) / position::kStepSegments;
}

// The turn (degrees) of a side whose parts' steps lie on a line of `slope` pixels per part,
// `spacing` apart: turned by d, a side's offset at distance t along it changes by -t * d.
double partsTurnDeg(double slope, double spacing) { return rad2deg(-std::atan(slope / spacing)); }

// The least-squares line through a side's parts' steps (offset against part index), leaving
// part `out` out (-1: none): the slope in pixels per part, the line's offset at the side's
// middle, the largest distance of a part from it and the parts' spread (the sum of their
// squared distances from their mean index). n < 3: no line.
struct PartsLine {
  int n = 0;
  double slope = 0, middle = 0, residual = 0, spread = 0;
};
PartsLine partsLine(const std::array<double, position::kStepSegments>& parts, int out = -1) {
  PartsLine l;
  double st = 0, ss = 0;
  for (int i = 0; i < position::kStepSegments; ++i)
    if (i != out && std::isfinite(parts[i])) {
      ++l.n;
      st += i;
      ss += parts[i];
    }
  if (l.n < 3) return l;
  const double tm = st / l.n, sm = ss / l.n;
  double stt = 0, sts = 0;
  for (int i = 0; i < position::kStepSegments; ++i)
    if (i != out && std::isfinite(parts[i])) {
      stt += (i - tm) * (i - tm);
      sts += (i - tm) * (parts[i] - sm);
    }
  l.spread = stt;
  l.slope = sts / stt;
  l.middle = sm + l.slope * (0.5 * (position::kStepSegments - 1) - tm);
  for (int i = 0; i < position::kStepSegments; ++i)
    if (i != out && std::isfinite(parts[i])) l.residual = std::max(l.residual, std::abs(sm + l.slope * (i - tm) - parts[i]));
  return l;
}

// The turns of a face's sides (degrees, each with its weight: its parts' spread along it)
// and the one they agree on: at least two sides within kStepTurnAgreeDeg of each other.
// Where they do not all agree, three that do outvote the fourth, and of three sides two
// perpendicular ones outvote the third (not two parallel ones: both short sides' steps may
// drift along a face that lies on its box); of several such choices, the one whose sides
// agree best. Only `mayOutvote`; NaN otherwise, and where no side of those that agree is
// `sure` (added so).
struct SideTurns {
  double degs[4], levers[4];
  int side[4], n = 0;
  bool sure[4];
  void add(int k, double deg, double lever, bool isSure = true) {
    degs[n] = deg;
    levers[n] = lever;
    sure[n] = isSure;
    side[n++] = k;
  }
  struct Mean {
    double deg, spread;
    bool sure;
  };
  // The weighted mean of the turns (all but `without`), how far they spread, and whether one
  // of them is sure.
  Mean mean(int without) const {
    double sum = 0, weight = 0, lo = 1e300, hi = -1e300;
    bool anySure = false;
    for (int i = 0; i < n; ++i)
      if (i != without) {
        sum += degs[i] * levers[i];
        weight += levers[i];
        lo = std::min(lo, degs[i]);
        hi = std::max(hi, degs[i]);
        anySure = anySure || sure[i];
      }
    return {sum / weight, hi - lo, anySure};
  }
  double agreed(bool mayOutvote) const {
    constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
    if (n < 2) return kNone;
    const Mean all = mean(-1);
    if (all.spread <= kStepTurnAgreeDeg) return all.sure ? all.deg : kNone;
    if (!mayOutvote || n < 3) return kNone;
    double best = kNone, bestSpread = kStepTurnAgreeDeg;
    for (int out = 0; out < n; ++out) {
      if (n == 3) {
        int axes = 0;
        for (int i = 0; i < 3; ++i)
          if (i != out) axes |= 1 << (side[i] % 2);
        if (axes != 3) continue;
      }
      const Mean rest = mean(out);
      if (rest.spread <= bestSpread) {
        best = rest.sure ? rest.deg : kNone;
        bestSpread = rest.spread;
      }
    }
    return best;
  }
};

// ---- steady state without allocation: the top view's size follows the candidates, so its
// Mats are views of buffers that only grow (common/grown_view.h); sorts that must be stable
// are insertion sorts (std::stable_sort takes a temporary buffer from the heap; the lists
// are short).

template <class T, class Less>
void insertionSort(T* first, T* last, Less less) {
  for (T* i = first; i != last; ++i)
    for (T* j = i; j != first && less(*j, *(j - 1)); --j) std::swap(*j, *(j - 1));
}
template <class T, class Less>
void insertionSort(std::vector<T>& v, Less less) {
  insertionSort(v.data(), v.data() + v.size(), less);
}

// Median gradient magnitude (sampled every 4th pixel of every 4th row; 1-level histogram).
double medianMagnitude(const cv::Mat& gx, const cv::Mat& gy, std::vector<int>& hist) {
  hist.assign(1024, 0);
  int n = 0;
  for (int y = 1; y < gx.rows - 1; y += 4) {
    const float* px = gx.ptr<float>(y);
    const float* py = gy.ptr<float>(y);
    for (int x = 1; x < gx.cols - 1; x += 4) {
      const int b = std::min(1023, static_cast<int>(std::hypot(px[x], py[x])));
      ++hist[b];
      ++n;
    }
  }
  int acc = 0;
  for (int b = 0; b < 1024; ++b)
    if ((acc += hist[b]) * 2 >= n) return b + 0.5;
  return 0;
}

// The step of a side whose parts did not agree within kStepAgreePx (sideStep) but all lie
// more than kStepOffPx inside its line, within kScatterPx of each other, at least
// kStepSupport of them: the face reaches beyond its box's side, and the side is off its step
// by their median (a face on the gap beside its box, the gap's near flank scattered along the
// side). NaN otherwise. Parts scattered outside the side say nothing: beside a face on its box
// they lay 2.6-4.9 px out (a side wall, a rim below).
double scatteredInsideStep(const std::array<double, position::kStepSegments>& parts) {
  double sorted[position::kStepSegments];
  int n = 0;
  for (double v : parts)
    if (std::isfinite(v)) sorted[n++] = v;
  const int needed = static_cast<int>(std::ceil(kStepSupport * position::kStepSegments));
  if (n < needed) return std::numeric_limits<double>::quiet_NaN();
  insertionSort(sorted, sorted + n, std::less<double>());
  if (sorted[n - 1] >= -kStepOffPx || sorted[n - 1] - sorted[0] > kScatterPx)
    return std::numeric_limits<double>::quiet_NaN();
  return sorted[n / 2];
}

}  // namespace

Expected<PositionStage> PositionStage::create(const StereoCalibration& calib, const std::vector<ModelConfig>& models,
                                              const PositionParams& params) {
  if (models.empty()) return fail(Errc::kConfig, "positioning needs at least one model");
  if (auto ok = calib.validate(); !ok) return std::unexpected(ok.error());
  PositionStage s;
  s.imageSize_ = calib.imageSize;
  s.cam_.K = calib.K1;
  s.cam_.D = calib.D1.clone();
  s.cam_.robotToCam = calib.cameraToRobot.inv();
  s.cam_.centreInRobot = cv::Point3d(calib.cameraToRobot(0, 3), calib.cameraToRobot(1, 3), calib.cameraToRobot(2, 3));
  s.dots_.leftCam = s.cam_;
  s.dots_.rightCam.K = calib.K2;
  s.dots_.rightCam.D = calib.D2.clone();
  // x_right = R x_left + T (OpenCV's stereo convention).
  cv::Matx44d leftToRight = cv::Matx44d::eye();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) leftToRight(i, j) = calib.R(i, j);
    leftToRight(i, 3) = calib.T[i];
  }
  s.dots_.rightCam.robotToCam = leftToRight * s.cam_.robotToCam;
  const cv::Matx44d rightToRobot = s.dots_.rightCam.robotToCam.inv();
  s.dots_.rightCam.centreInRobot = cv::Point3d(rightToRobot(0, 3), rightToRobot(1, 3), rightToRobot(2, 3));
  s.models_ = models;
  s.params_ = params;
  s.searchMm_ = params.searchMm;
  // Both step searches reach further by the on-plane run a step needs before it, so that a
  // step at the end of their range has its run inside it.
  s.stepParams_.rangePx = kCaliperRangePx + s.stepParams_.innerPx;
  s.nearStepParams_.rangePx = kNearStepPx + s.nearStepParams_.innerPx;
  s.workers_.resize(static_cast<size_t>(params.threads > 0 ? params.threads : std::clamp(cv::getNumThreads(), 1, 8)));
  position::CaliperParams cp;
  cp.rangePx = kCaliperRangePx;
  // The coarse angles of the widest rotation window, so that growing one never allocates.
  const size_t angles = 2 * (static_cast<size_t>(std::ceil(params.searchDeg / kCoarseStepDeg)) + kExtraSteps) + 1;
  for (Worker& w : s.workers_) {
    w.caliper.reserve(cp);
    w.angleBest.reserve(angles);
    w.angleAt.reserve(angles);
  }
  s.rule_ = contour::MatchRule{1, params.polarity == EdgePolarity::kAny};
  // Templates have outward normals (a face darker than its border); a bright face flips them.
  s.flipNormals_ = params.polarity == EdgePolarity::kBrightFace;
  return s;
}

Expected<void> PositionStage::prepareGray(const cv::Mat& gray) {
  if (gray.empty() || gray.channels() != 1 || (gray.depth() != CV_8U && gray.depth() != CV_16U))
    return fail(Errc::kInvalidArgument, "gray image must be a non-empty 8- or 16-bit mono image");
  if (gray.size() != imageSize_)
    return fail(Errc::kCalibration, "gray image is " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) +
                                        ", the calibration is for " + std::to_string(imageSize_.width) + "x" +
                                        std::to_string(imageSize_.height));
  gray8_ = eightBit(gray, grayScaled_);
  return {};
}

Expected<void> PositionStage::setDotPair(const cv::Mat& left, const cv::Mat& right) {
  dots_.left = cv::Mat();
  dots_.right = cv::Mat();
  if (left.empty() && right.empty()) return {};
  if (left.empty() || right.empty()) return fail(Errc::kInvalidArgument, "random-dot pair: only one image is given");
  const char* names[2] = {"left", "right"};
  const cv::Mat* in[2] = {&left, &right};
  cv::Mat* scaled[2] = {&dotLeft8_, &dotRight8_};
  cv::Mat* to[2] = {&dots_.left, &dots_.right};
  for (int i = 0; i < 2; ++i) {
    const cv::Mat& m = *in[i];
    if (m.channels() != 1 || (m.depth() != CV_8U && m.depth() != CV_16U))
      return fail(Errc::kInvalidArgument, std::string("random-dot ") + names[i] + " image must be 8- or 16-bit mono");
    if (m.size() != imageSize_)
      return fail(Errc::kCalibration, std::string("random-dot ") + names[i] + " image is " + std::to_string(m.cols) +
                                          "x" + std::to_string(m.rows) + ", the calibration is for " +
                                          std::to_string(imageSize_.width) + "x" + std::to_string(imageSize_.height));
  }
  for (int i = 0; i < 2; ++i) *to[i] = eightBit(*in[i], *scaled[i]);
  return {};
}

Expected<void> PositionStage::position(const cv::Mat& gray, const std::vector<Candidate>& candidates,
                                       std::vector<Detection>& out) {
  out.clear();
  viewValid_ = false;  // a new scene
  displaced_.clear();
  return positionMore(gray, candidates, out);
}

Expected<void> PositionStage::positionMore(const cv::Mat& gray, const std::vector<Candidate>& candidates,
                                           std::vector<Detection>& inOut) {
  if (auto ok = prepareGray(gray); !ok) return ok;
  order_.clear();
  for (const Candidate& c : candidates)
    if (c.modelIndex >= 0 && c.modelIndex < static_cast<int>(models_.size())) order_.push_back(&c);
  std::sort(order_.begin(), order_.end(), [](const Candidate* a, const Candidate* b) { return a->z > b->z; });
  // One top view per group of candidates at about the same height.
  for (size_t i = 0; i < order_.size();) {
    group_.clear();
    const double z0 = order_[i]->z;
    while (i < order_.size() && z0 - order_[i]->z <= kSameLayerMm) group_.push_back(order_[i++]);
    prepareView(group_);
    positionGroup();
    for (size_t k = 0; k < group_.size(); ++k)
      if (slotOk_[k]) inOut.push_back(slots_[k]);
  }
  // The faces that lost in this scene's earlier rounds compete again: the faces found since
  // may make one of them part of a better set (heaviestInGroups).
  inOut.insert(inOut.end(), displaced_.begin(), displaced_.end());
  merged_ = inOut;
  resolveOverlaps(inOut);
  displaced_.clear();
  for (const Detection& d : merged_) {
    const bool kept = std::any_of(inOut.begin(), inOut.end(), [&](const Detection& k) {
      return k.x == d.x && k.y == d.y && k.rz == d.rz && k.modelIndex == d.modelIndex;
    });
    if (!kept) displaced_.push_back(d);
  }
  orderForPicking(inOut);
  return {};
}

// The candidates of group_ on the prepared view, on up to workers_.size() threads: each
// thread takes the next candidate and writes its own slot, so the result does not depend on
// the scheduling. Everything but a worker's scratch is only read. (A loop body object, not a
// lambda: std::function would take the lambda's captures from the heap on every call.)
class PositionStage::GroupLoop : public cv::ParallelLoopBody {
 public:
  explicit GroupLoop(PositionStage& stage) : stage_(stage) {}
  void operator()(const cv::Range& r) const override {
    const size_t n = stage_.group_.size();
    for (int wi = r.start; wi < r.end; ++wi)
      for (size_t k = next_++; k < n; k = next_++)
        stage_.slotOk_[k] = stage_.positionOne(stage_.workers_[static_cast<size_t>(wi)], *stage_.group_[k],
                                               stage_.slots_[k])
                                ? 1
                                : 0;
  }

 private:
  PositionStage& stage_;
  mutable std::atomic<size_t> next_{0};
};

void PositionStage::positionGroup() {
  const size_t n = group_.size();
  if (slots_.size() < n) slots_.resize(n);
  slotOk_.assign(n, 0);
  const GroupLoop loop(*this);
  const int threads = static_cast<int>(std::min(workers_.size(), n));
  if (threads > 1)
    cv::parallel_for_(cv::Range(0, threads), loop, threads);
  else
    loop(cv::Range(0, 1));
}

void PositionStage::prepareView(const std::vector<const Candidate*>& group) {
  double zsum = 0, lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (const Candidate* c : group) {
    const double r = faceDiagonal(models_[c->modelIndex]) / 2 + searchMm_ + kMarginMm;
    lo[0] = std::min(lo[0], c->x - r);
    lo[1] = std::min(lo[1], c->y - r);
    hi[0] = std::max(hi[0], c->x + r);
    hi[1] = std::max(hi[1], c->y + r);
    zsum += c->z;
  }
  const double z = zsum / group.size();
  // The later rounds of a scene search next to faces already found, on the same layer: the
  // view of the first round serves them when it covers them. (It is not made larger to
  // cover more: the edge threshold follows the view's content, and more floor raises it.)
  if (!(viewValid_ && std::abs(z - top_.z) <= kSameLayerMm / 2 && lo[0] >= top_.x0 && lo[1] >= top_.y0 &&
        hi[0] <= top_.x0 + top_.size.width * top_.pxMm && hi[1] <= top_.y0 + top_.size.height * top_.pxMm))
    makeView(z, lo, hi);
  // The response planes of either polarity, for faces alone on their layer and faces with
  // half their outline on the layer's boundary (positionOne's coarse search); made only for a
  // view that has such a candidate.
  if (!eitherValid_ && !rule_.ignorePolarity && std::any_of(group.begin(), group.end(), [](const Candidate* c) {
        return isolatedInRange(*c) || c->score >= kBesideBoundary;
      })) {
    contour::computeResponses(cdilated_, contour::MatchRule{rule_.codeTolerance, true}, ceither_);
    eitherValid_ = true;
  }
}

void PositionStage::makeView(double z, const double lo[2], const double hi[2]) {
  viewValid_ = true;
  eitherValid_ = false;
  top_.z = z;
  const double distance = std::max(100.0, cam_.centreInRobot.z - top_.z);
  top_.pxMm = params_.pixelMm > 0 ? params_.pixelMm : std::max(0.2, distance / cam_.K(0, 0));
  top_.x0 = lo[0];
  top_.y0 = lo[1];
  // Bounded so that a wild candidate cannot demand a huge image.
  top_.size = cv::Size(std::clamp(static_cast<int>((hi[0] - lo[0]) / top_.pxMm) + 1, 16, 4096),
                       std::clamp(static_cast<int>((hi[1] - lo[1]) / top_.pxMm) + 1, 16, 4096));
  const cv::Size vs = top_.size, cs(vs.width / 2, vs.height / 2);
  // Each worker's fine-search planes, grown now to what the largest face at this resolution
  // needs (measureFace), whichever worker takes it.
  double halfDiag = 0;
  for (const ModelConfig& m : models_) halfDiag = std::max(halfDiag, 0.5 * std::hypot(m.sizeMm[0], m.sizeMm[1]) / top_.pxMm);
  const int extent = 2 * static_cast<int>(std::ceil(halfDiag)) + 2;
  for (Worker& w : workers_)
    grownView(w.planes, cv::Size(contour::kNarrowMapColumns + extent, contour::kDirections * (2 * kFineShiftPx + 2 + extent)),
              CV_8UC1);
  cv::Mat* views[] = {&mapx_, &mapy_, &view_, &gx_, &gy_, &codes_, &dilated_, &coarse_, &cgx_, &cgy_, &ccodes_,
                      &cdilated_, &cresponses_, &ceither_};
  const int types[] = {CV_32F, CV_32F, CV_8U, CV_32F, CV_32F, CV_8U, CV_8U,
                       CV_8U, CV_32F, CV_32F, CV_8U, CV_8U, CV_8U, CV_8U};
  for (int i = 0; i < 14; ++i)
    *views[i] = grownView(viewStores_[static_cast<size_t>(i)], i < 7 ? vs : i < 12 ? cs : cv::Size(cs.width, 8 * cs.height),
                          types[i]);
  position::topViewMaps(top_, cam_, kMapStep, mapx_, mapy_, obj_, img_);
  cv::remap(gray8_, view_, mapx_, mapy_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  contour::sobelGradients(view_, gx_, gy_);
  // Sensor noise must not make edges everywhere: the threshold is at least a few times the
  // typical gradient of the view, which flat faces dominate.
  edgeThreshold_ = std::max(params_.minContrast, kNoiseFactor * medianMagnitude(gx_, gy_, hist_));
  contour::edgeCodesFromGradients(gx_, gy_, static_cast<float>(edgeThreshold_), true, codes_);
  contour::dilateCodes(codes_, 1, dilated_);
  cv::resize(view_, coarse_, cv::Size(view_.cols / 2, view_.rows / 2), 0, 0, cv::INTER_AREA);
  contour::computeEdgeCodes(coarse_, static_cast<float>(0.5 * edgeThreshold_ + 0.5 * params_.minContrast), true, cgx_,
                            cgy_, ccodes_);
  contour::dilateCodes(ccodes_, params_.dilation, cdilated_);
  contour::computeResponses(cdilated_, rule_, cresponses_);
}

bool PositionStage::positionOne(Worker& w, const Candidate& cand, Detection& out) const {
  const ModelConfig& m = models_[cand.modelIndex];
  const double px = top_.pxMm;
  auto makeTemplate = [&](double unitMm, double spacingPx, std::vector<contour::ContourPoint>& t) {
    contour::rectangleTemplate(m.sizeMm[0] / unitMm, m.sizeMm[1] / unitMm, spacingPx, 2.0, t);
    if (flipNormals_)
      for (auto& p : t) {
        p.nx = -p.nx;
        p.ny = -p.ny;
        p.code = contour::directionCode(p.nx, p.ny);
      }
  };
  makeTemplate(2 * px, 2.0, w.coarseTmpl);
  makeTemplate(px, 2.0, w.fineTmpl);
  // Coarse: S over the whole window at half resolution.
  const cv::Point2d at = top_.toPixel(cand.x, cand.y);
  const int half = static_cast<int>(std::ceil(searchMm_ / (2 * px)));
  const cv::Rect window(static_cast<int>(std::lround(at.x / 2)) - half, static_cast<int>(std::lround(at.y / 2)) - half,
                        2 * half + 1, 2 * half + 1);
  const int steps = static_cast<int>(std::ceil(params_.searchDeg / kCoarseStepDeg));
  // The best S over the window's angles on one set of response planes, its angle and where.
  // angleBest[i], angleAt[i]: the best S and where, at angle cand.rz + (lo + i) steps.
  struct Peak {
    double s = 0, angle = 0;
    cv::Point at;
  };
  auto coarseSearch = [&](const cv::Mat& planes) {
    w.angleBest.clear();
    w.angleAt.clear();
    auto coarseAt = [&](int k, bool front) {
      contour::placeTemplate(w.coarseTmpl, cand.rz + k * kCoarseStepDeg, 1.0, w.placed);
      cv::Mat map = grownView(w.map, window.size(), CV_16UC1);
      contour::similarityMap(planes, cdilated_.rows, w.placed, window, map);
      double v = 0;
      cv::Point p;
      cv::minMaxLoc(map, nullptr, &v, nullptr, &p);
      w.angleBest.insert(front ? w.angleBest.begin() : w.angleBest.end(), v);
      w.angleAt.insert(front ? w.angleAt.begin() : w.angleAt.end(), p);
    };
    int lo = -steps, hi = steps;
    for (int k = lo; k <= hi; ++k) coarseAt(k, false);
    // The run of angles that reach the maximum. Where it touches an end of the window, the
    // candidate's angle was further off than the window allows (extraction on a blob of boxes
    // pressed together): the window grows that way, up to kExtraSteps more.
    double best = 0;
    int first = 0, last = 0;
    for (;;) {
      best = *std::max_element(w.angleBest.begin(), w.angleBest.end());
      first = 0;
      while (w.angleBest[first] < best) ++first;
      last = first;
      while (last + 1 < static_cast<int>(w.angleBest.size()) && w.angleBest[last + 1] >= best) ++last;
      if (best <= 0) break;
      if (first == 0 && lo > -steps - kExtraSteps) {
        coarseAt(--lo, true);
      } else if (last == hi - lo && hi < steps + kExtraSteps) {
        coarseAt(++hi, false);
      } else {
        break;
      }
    }
    // The middle of the run (dilation makes S flat near the maximum).
    const int mid = (first + last) / 2;
    return Peak{best / static_cast<double>(w.coarseTmpl.size()), cand.rz + (lo + mid) * kCoarseStepDeg,
                w.angleAt[mid] + window.tl()};
  };
  Peak peak = coarseSearch(cresponses_);
  if (peak.s <= 0) return false;
  // True/false is decided at the coarse level, where area averaging has halved the noise.
  const double score = peak.s;
  const bool isolated = isolatedInRange(cand);
  const bool outlined = cand.score >= kOutlinedBoundary && cand.inside >= kIsolatedInside;
  const double minScore = isolated || outlined ? std::min(params_.minScore, kIsolatedScore) : params_.minScore;
  // A face alone on its layer that is darker than the boards or floor around it along most
  // of its outline has S of its own polarity low, and its peak may lie on the boards' edges:
  // the search is repeated with either polarity, where S must reach kIsolatedEitherScore (a
  // face alone needs no other: the range image shows its outline), and the fine search
  // counts either polarity too. Its sides are then measured with either polarity
  // (eitherPolarity).
  contour::MatchRule fineRule = rule_;
  bool fromEither = false;  // the peak is S's of either polarity
  bool placed = true;       // the peak may place the face
  if (score < minScore && isolated && eitherValid_) {
    const Peak either = coarseSearch(ceither_);
    if (either.s < kIsolatedEitherScore) return false;
    peak = either;
    fineRule.ignorePolarity = true;
    fromEither = true;
  } else if (score < minScore) {
    // A face beside something brighter than itself (a bright strip in a gap, light
    // wrapping): at half resolution the narrow dark line between them blurs away, and that
    // side shows an edge of the other polarity; a long side takes a third of S (on a
    // pallet's boards, brighter than the face, most of the outline may). Counted with either
    // polarity, S must reach kReversedEitherScore then (noise and print raise S of either
    // polarity on any candidate); the sides at full resolution and the steps decide (on
    // boards, a side without an edge of either polarity may be on its step, as on any face).
    placed = !rule_.ignorePolarity && score >= kReversedSideScore &&
             coarseSimilarity(w, {rule_.codeTolerance, true}, peak.angle, peak.at) >= kReversedEitherScore;
  }
  if (placed && measureFace(w, cand, peak.angle, peak.at, fineRule, score, isolated, out)) return true;
  // A face beside something brighter than itself along most of its outline (a box at a
  // pallet's edge, with boards or a floor marking brighter than it beside its sides) may have
  // the peak of its own polarity off it, where their edges take the places of its sides: there
  // S of its own polarity may reach the threshold as well, and the face measured from there
  // fails (its sides are not the box's). Such a face has half its outline or more on the
  // layer's boundary. S of either polarity peaks on it: where that peak is sharp (an outline
  // matched almost all round) and S of its own polarity there is a reversed face's, the face
  // is measured from that peak, as a face alone would be. A face alone on its layer needs no
  // more of its own polarity there (the range image shows its outline all round; a long side
  // against a marking and a label beside it left one a third of S), nor does one with most
  // of its outline on the layer's boundary (kOutlinedBoundary: the range image shows most of
  // it; one beside a neighbour a gap away, a long side against pallet boards brighter than
  // it, had a third of S of its own polarity at a peak of 0.98). Where S of its own
  // polarity reached the threshold, only a candidate that is no alternative to a better one
  // is searched again (on dense layers, searching the alternatives too cost five times as
  // many instructions).
  if (fromEither || (score >= params_.minScore && cand.alternative) || cand.score < kBesideBoundary ||
      rule_.ignorePolarity || !eitherValid_)
    return false;
  const Peak either = coarseSearch(ceither_);
  if (either.s < kReversedPeakScore || (either.at == peak.at && either.angle == peak.angle)) return false;
  const double own = coarseSimilarity(w, rule_, either.angle, either.at);
  if (own < kReversedSideScore && !isolated && !outlined) return false;
  fineRule.ignorePolarity = true;
  return measureFace(w, cand, either.angle, either.at, fineRule, own, isolated, out);
}

// The face of `cand` from the coarse peak at `bestAt` (half-resolution pixel) and `bestAngle`:
// the fine search counted by `fineRule`, its sides measured and checked, refined. `score` is
// the face's S at the coarse peak. True, with `out` set, for a true face.
bool PositionStage::measureFace(Worker& w, const Candidate& cand, double bestAngle, cv::Point bestAt,
                                const contour::MatchRule& fineRule, double score, bool isolated,
                                Detection& out) const {
  const ModelConfig& m = models_[cand.modelIndex];
  const double px = top_.pxMm;
  // Fine: S at full resolution around the coarse peak; the centre of the plateau of its maximum.
  // S is read off response planes of the fine rule over the part of the view the template
  // reaches from the window at the fine angles; points beyond the view count nothing.
  static_assert(kFineAngles == 2 * static_cast<int>(kCoarseStepDeg / kFineStepDeg) + 1);
  double fineBest = -1, sx = 0, sy = 0, sa = 0;
  int ties = 0;
  const cv::Rect fineWindow(2 * bestAt.x - kFineShiftPx - 1, 2 * bestAt.y - kFineShiftPx - 1, 2 * kFineShiftPx + 2,
                            2 * kFineShiftPx + 2);  // coarse pixel -> its fine block, and the shifts around it
  int lo[2] = {0, 0}, hi[2] = {0, 0};                // the placed templates' extent
  for (int i = 0; i < kFineAngles; ++i) {
    auto& placed = w.finePlaced[static_cast<size_t>(i)];
    contour::placeTemplate(w.fineTmpl, bestAngle + (i - kFineAngles / 2) * kFineStepDeg, 1.0, placed);
    for (const contour::PlacedPoint& q : placed) {
      lo[0] = std::min(lo[0], q.dx);
      lo[1] = std::min(lo[1], q.dy);
      hi[0] = std::max(hi[0], q.dx);
      hi[1] = std::max(hi[1], q.dy);
    }
  }
  // (similarityMap reads a fixed run of columns for a narrow window: room for it on the right.)
  const cv::Rect planesRect = cv::Rect(fineWindow.x + lo[0], fineWindow.y + lo[1], contour::kNarrowMapColumns + hi[0] - lo[0],
                                       fineWindow.height + hi[1] - lo[1]) &
                              cv::Rect(0, 0, dilated_.cols, dilated_.rows);
  cv::Mat planes;
  if (!planesRect.empty()) {
    planes = grownView(w.planes, cv::Size(planesRect.width, contour::kDirections * planesRect.height), CV_8UC1);
    contour::computeResponses(dilated_(planesRect), fineRule, planes);
  }
  const cv::Rect planesWindow = fineWindow - planesRect.tl();
  for (int i = 0; i < kFineAngles; ++i) {
    const double da = (i - kFineAngles / 2) * kFineStepDeg;
    cv::Mat map = grownView(w.map, fineWindow.size(), CV_16UC1);
    if (planes.empty())
      map = cv::Scalar::all(0);
    else
      contour::similarityMap(planes, planesRect.height, w.finePlaced[static_cast<size_t>(i)], planesWindow, map);
    for (int dy = -kFineShiftPx - 1; dy <= kFineShiftPx; ++dy)
      for (int dx = -kFineShiftPx - 1; dx <= kFineShiftPx; ++dx) {
        const int x = 2 * bestAt.x + dx, y = 2 * bestAt.y + dy;
        const int s = map.at<std::uint16_t>(y - fineWindow.y, x - fineWindow.x);
        if (s > fineBest) {
          fineBest = s;
          sx = sy = sa = 0;
          ties = 0;
        }
        if (s == fineBest) {
          sx += x;
          sy += y;
          sa += bestAngle + da;
          ++ties;
        }
      }
  }
  contour::Pose2 pose{sx / ties, sy / ties, sa / ties};
  contour::FitParams fp;
  fp.minMagnitude = static_cast<float>(std::max(params_.minContrast, 0.5 * edgeThreshold_));
  fp.fitSize = true;  // boxes vary in size by about 1 %: fit the sides, not the nominal outline
  fp.ignorePolarity = params_.polarity == EdgePolarity::kAny;
  fp.searchPx = 3;
  // The sides measured as pairs (pipeline/position/sides.h).
  position::CaliperParams cp;
  cp.minMagnitude = fp.minMagnitude;
  cp.ignorePolarity = fp.ignorePolarity;
  cp.brightFace = params_.polarity != EdgePolarity::kDarkFace;
  cp.rangePx = kCaliperRangePx;
  position::CaliperResult sides =
      position::measureRectangle(gx_, gy_, pose, m.sizeMm[0] / px, m.sizeMm[1] / px, cp, w.caliper);
  // Every side of a true face is an edge along a good part of its length. A face that S of
  // either polarity placed has its sides measured with either polarity as a face alone does.
  const bool placedByEither = fineRule.ignorePolarity && !rule_.ignorePolarity;
  if (!everySideSupported(sides) && !eitherPolarity(pose, m, cp, w, sides, isolated || placedByEither) &&
      !stepsDown(cand, cp, w, sides) && !fromTrialStarts(pose, m, cp, w, sides))
    return false;
  // Edges of the model's size a few pixels off the face's sides: the steps tell.
  double movedPx = 0;
  if (!agreesWithSteps(cand, cp, w, sides, &movedPx)) return false;
  if (movedPx > kNearStepPx) remeasureMoved(cand, m, cp, w, isolated || placedByEither, sides);
  const bool stepsAgreed = turnWithSteps(cand, m, cp, w, sides, isolated);
  // The caliper's angle checked by measurements anew around it (sides.h: remeasureTurned); the
  // new face must agree with its steps, and neither its steps nor the lines along which the
  // sides leave the face's plane may show it turned where they show the face straighter (a
  // face the steps or the lines turned off its neighbours' edges would be turned back onto
  // them; one that lay on its box, turned onto its neighbours' edges).
  bool remeasured = false;
  if (position::CaliperResult t = sides;
      position::remeasureTurned(gx_, gy_, m.sizeMm[0] / px, m.sizeMm[1] / px, cp, w.caliper, t) &&
      agreesWithSteps(cand, cp, w, t) && !linesStraighter(cand, lineTurnDeg(cand, t, true), sides) &&
      !stepsStraighter(cand, t, w.steps, sides)) {
    sides = t;
    remeasured = true;
  }
  if (!stepsAgreed) turnToTidySteps(cand, m, cp, w, sides);
  pose = sides.pose;
  // A face measured on both axes is done: a point-wise fit would let the print and the rims
  // beside a weak side pull it again. Otherwise the fit refines what S found. A face measured
  // anew at trial angles has its angle from the sides that were sharpest there: the fit, pulled
  // by the same print and rims that turned the caliper off, may move it but hardly turn it.
  if (!sides.measured[0] || !sides.measured[1]) {
    const contour::FitResult fit = contour::fitToEdges(gx_, gy_, w.fineTmpl, pose, 1.0, fp);
    const double maxTurnDeg = remeasured ? kRemeasuredFitTurnDeg : kFitTurnDeg;
    if (fit.inliers >= static_cast<int>(0.4 * w.fineTmpl.size()) && std::hypot(fit.pose.x - pose.x, fit.pose.y - pose.y) < 5 &&
        std::abs(fit.pose.angleDeg - pose.angleDeg) < maxTurnDeg && std::abs(fit.sizeX - 1) < 0.04 &&
        std::abs(fit.sizeY - 1) < 0.04)
      pose = fit.pose;
  }
  // A box alone on its layer has no neighbour of its height to share a seam with: on a face
  // that lies on it (every side's rim inside on the face's plane in the random-dot pair), a
  // line across it is print. One that reaches beyond its box has the box's edge inside it.
  // Smaller boxes side by side may still make up its silhouette.
  // A face with a side whose rim is off its plane kNearStepPx and kOffBoxPx inside reaches
  // beyond its box by more than that: its sides were measured on the box's edge and on print
  // or the boards beside it (a box alone on pallet boards, the face moved over its edge onto
  // a label's edge and a board's).
  bool onItsBox = isolated && dots_.valid();
  for (int k = 0; k < 4 && dots_.valid(); ++k) {
    if (!rimOffPlane(cand, sides, k, kNearStepPx)) continue;
    if (rimOffPlane(cand, sides, k, kOffBoxPx)) return false;
    onItsBox = false;
  }
  if (isSplit(cand.modelIndex, pose) || (!onItsBox && crossesSeam(cand, sides, pose))) return false;
  // The face's score: S where it was measured, when that is above S's peak (a candidate far
  // off its box has the peak at the edge of its window, and the sides moved the face beyond
  // it).
  const cv::Point coarseAt(static_cast<int>(std::floor(pose.x / 2)), static_cast<int>(std::floor(pose.y / 2)));
  toDetection(cand, pose, std::max(score, coarseSimilarity(w, rule_, pose.angleDeg, coarseAt)), out);
  return true;
}

// S of the coarse template turned by angleDeg at half-resolution pixel `at`, counted by `rule`.
double PositionStage::coarseSimilarity(Worker& w, const contour::MatchRule& rule, double angleDeg, cv::Point at) const {
  contour::placeTemplate(w.coarseTmpl, angleDeg, 1.0, w.placed);
  return contour::similarityRef(cdilated_, rule, w.placed, at.x, at.y) / static_cast<double>(w.coarseTmpl.size());
}

// A face beside something brighter than itself (a white floor marking, light wrapping) has
// that side's edge of the other polarity. When it is the only side without support and holds
// an edge of either polarity along most of its length (a marking may cover part of it), or
// when the face stands alone on its layer (`isolated`: no neighbour's edge of the other
// polarity lies beside it), the face is measured again with either polarity, and `sides`
// becomes that measurement. Whether the face passes: for a face alone, whether every side of
// the new measurement has support; otherwise, if the new measurement leaves a side
// unsupported, `sides` stays the first one.
bool PositionStage::eitherPolarity(const contour::Pose2& pose, const ModelConfig& m, const position::CaliperParams& cp,
                                   Worker& w, position::CaliperResult& sides, bool isolated) const {
  if (cp.ignorePolarity) return false;
  position::CaliperParams either = cp;
  either.ignorePolarity = true;
  if (!isolated) {
    int weak = -1;
    for (int k = 0; k < 4; ++k)
      if (sides.support[k] < kMinSideSupport) {
        if (weak >= 0) return false;
        weak = k;
      }
    // Beside a floor marking that covers part of the side, the rest of it has its own polarity.
    if (position::sideSupport(gx_, gy_, sides.pose, sides.width, sides.height, weak, 0.0, either) < kReversedSupport)
      return false;
  }
  const position::CaliperResult again =
      position::measureRectangle(gx_, gy_, pose, m.sizeMm[0] / top_.pxMm, m.sizeMm[1] / top_.pxMm, either, w.caliper);
  const bool supported = everySideSupported(again);
  if (supported) sides = again;
  return supported || !isolated;
}

// A face whose measurement leaves one side with part of its edge (kTrialSideSupport up to
// kMinSideSupport) and every other side on one: where the caliper's measurement ends depends
// on the angle it starts from (which peaks pair, where its turns go), and S's angle is only
// good to a degree. Measured again from kTrialStartDeg either way of S's angle, the first
// measurement whose every side has support becomes `sides`. (The pairing alone is tried
// first: most faces that get here are not boxes, and the whole measurement with its turns
// costs ten times as much.)
bool PositionStage::fromTrialStarts(const contour::Pose2& pose, const ModelConfig& m,
                                    const position::CaliperParams& cp, Worker& w,
                                    position::CaliperResult& sides) const {
  int weak = 0;
  for (const double s : sides.support)
    if (s < kMinSideSupport && (s < kTrialSideSupport || ++weak > 1)) return false;
  const double wPx = m.sizeMm[0] / top_.pxMm, hPx = m.sizeMm[1] / top_.pxMm;
  for (const double turn : {kTrialStartDeg, -kTrialStartDeg}) {
    contour::Pose2 at = pose;
    at.angleDeg += turn;
    if (!everySideSupported(position::measureAtAngle(gx_, gy_, at, wPx, hPx, cp, w.caliper))) continue;
    const position::CaliperResult t = position::measureRectangle(gx_, gy_, at, wPx, hPx, cp, w.caliper);
    if (everySideSupported(t)) {
      sides = t;
      return true;
    }
  }
  return false;
}

// The offset of side k's step from its line in `r` (pipeline/position/plane_step.h): the mean
// of the parts within kStepAgreePx of their median when at least kStepSupport of the parts
// are; else, `mayDrift`, when at least that many lie within kStepAgreePx of a straight line
// that drifts by at most kStepDriftDeg, the line's offset at the side's middle; NaN otherwise.
double PositionStage::sideStep(const Candidate& cand, const position::CaliperResult& r, int k,
                               const position::StepParams& sp, std::array<double, position::kStepSegments>* out,
                               bool mayDrift) const {
  const int needed = static_cast<int>(std::ceil(kStepSupport * position::kStepSegments));
  const auto parts = position::sideSteps(dots_, top_, cand.z, r.pose, r.width, r.height, k, sp, needed);
  if (out) *out = parts;
  double sorted[position::kStepSegments];
  int n = 0;
  for (double v : parts)
    if (std::isfinite(v)) sorted[n++] = v;
  insertionSort(sorted, sorted + n, std::less<double>());
  const double median = n > 0 ? sorted[n / 2] : 0.0;
  double sum = 0;
  int agree = 0;
  for (int i = 0; i < n; ++i)
    if (std::abs(sorted[i] - median) <= kStepAgreePx) {
      sum += sorted[i];
      ++agree;
    }
  if (agree >= needed) return sum / agree;
  if (!mayDrift || n < needed) return std::numeric_limits<double>::quiet_NaN();
  // A face turned against its box: its parts' steps drift along the side, on a straight line
  // through all of them or, when that leaves enough, all but one (a board's edge or a shadow
  // beside one part); of those lines, the straightest.
  const double spacing = partSpacing(r, k, sp.cornerShare);
  double middle = std::numeric_limits<double>::quiet_NaN(), straightest = kStepAgreePx;
  for (int left = -1; left < (n > needed ? position::kStepSegments : 0); ++left) {
    if (left >= 0 && !std::isfinite(parts[static_cast<size_t>(left)])) continue;
    const PartsLine line = partsLine(parts, left);
    if (line.n < needed || line.residual > straightest ||
        std::abs(line.slope) > spacing * std::tan(deg2rad(kStepDriftDeg)))
      continue;
    straightest = line.residual;
    middle = line.middle;
  }
  return middle;
}

// Whether side k's rim `depthPx` inside `r` is not on the face's plane in most parts
// (kStepSupport): the face reaches beyond its box's side by more than that. Flat lines (the
// projector's shadow, a saturated label) say nothing.
bool PositionStage::rimOffPlane(const Candidate& cand, const position::CaliperResult& r, int k, double depthPx) const {
  const auto inside =
      position::sideCorrelation(dots_, top_, cand.z, r.pose, r.width, r.height, k, -depthPx, nearStepParams_);
  const int notOnPlane = static_cast<int>(std::count_if(
      inside.begin(), inside.end(), [&](double v) { return v < nearStepParams_.onPlane; }));  // false for NaN
  return notOnPlane >= static_cast<int>(std::ceil(kStepSupport * position::kStepSegments));
}

// The step of side k of `r` deeper inside than nearStepParams_ searches, when its rim is off
// the plane (rimOffPlane); NaN otherwise.
double PositionStage::deepStep(const Candidate& cand, const position::CaliperResult& r, int k) const {
  if (!rimOffPlane(cand, r, k, kNearStepPx)) return std::numeric_limits<double>::quiet_NaN();
  // Side k moved in to the middle of the deeper search. Its range reaches past kNearStepPx by
  // the run that must follow a step and a sample: the near search needs the run inside a
  // step, this one the run outside it, so a step just beyond kNearStepPx in is found here.
  const double depth = std::min(kDeepStepPx, 0.25 * (k % 2 == 0 ? r.width : r.height));
  const double overlap = nearStepParams_.outerPx + nearStepParams_.stepPx;
  const double centre = kNearStepPx + (depth - overlap) / 2;
  position::CaliperResult in = r;
  setAxis(in, k % 2, k < 2 ? -centre : 0, k < 2 ? 0 : -centre);
  position::StepParams deep = nearStepParams_;
  deep.rangePx = (depth + overlap) / 2;
  deep.fallPx = kDeepFallPx;
  return sideStep(cand, in, k, deep, nullptr, true) - centre;
}

// The step of side k of `r` searched as far either way of `expected` (an outward offset of
// its line: where the model's size puts it, the opposite side having moved onto its step) as
// the search around its line reaches; NaN if none. A face put off along its axis by the
// width of a rim beside it has the step of the side on the rim further in than that search.
double PositionStage::pairedStep(const Candidate& cand, const position::CaliperResult& r, int k,
                                 double expected) const {
  position::CaliperResult at = r;
  setAxis(at, k % 2, k < 2 ? expected : 0, k < 2 ? 0 : expected);
  return sideStep(cand, at, k, stepParams_) + expected;
}

// Whether moving the sides of `axis` of `r` out by x (side `axis`) and y (the opposite one)
// gives a face of the model's size, as the caliper pairs edges (pipeline/position/sides.h).
bool PositionStage::sizeFits(const position::CaliperResult& r, int axis, int model, double x, double y,
                             const position::CaliperParams& cp) const {
  const double nominal = models_[static_cast<size_t>(model)].sizeMm[static_cast<size_t>(axis)] / top_.pxMm;
  const double change = (axis == 0 ? r.width : r.height) + x + y - nominal;
  const double tol = cp.sizeTolerance * nominal + 1.0;
  return change <= tol && change >= -tol - cp.shrinkPx;
}

// The innermost edge of side k of `r` that pairs with the other side of its axis moved out
// by `known` at the model's size; NaN if none.
double PositionStage::edgeForPair(const position::CaliperResult& r, int k, double known, int model,
                                  const position::CaliperParams& cp, Worker& w) const {
  position::sideProfile(gx_, gy_, r.pose, r.width, r.height, k, cp, w.caliper.profile, w.caliper.hits);
  position::profilePeaks(w.caliper.profile, w.caliper.hits, cp, w.caliper.last[0]);
  for (double off : w.caliper.last[0].offsets)
    if (sizeFits(r, k % 2, model, known, off, cp)) return off;
  return std::numeric_limits<double>::quiet_NaN();
}

// Moves the sides of `axis` of `r` to outward offsets pa (side `axis`) and pb (the opposite).
void PositionStage::setAxis(position::CaliperResult& r, int axis, double pa, double pb) {
  const double ang = deg2rad(r.pose.angleDeg), c = std::cos(ang), sn = std::sin(ang);
  const double shift = (pa - pb) / 2;  // along side `axis`'s outward normal
  r.pose.x += shift * (axis == 0 ? c : -sn);
  r.pose.y += shift * (axis == 0 ? sn : c);
  (axis == 0 ? r.width : r.height) += pa + pb;
  r.measured[static_cast<size_t>(axis)] = true;
}

// Whether every side of `r` not in `step` still has its edge; then `sides` becomes `r`.
// Either polarity: a side may have been measured on an edge of the other one (eitherPolarity).
bool PositionStage::keepEdges(position::CaliperResult& r, const bool* step, const position::CaliperParams& cp,
                              position::CaliperResult& sides) const {
  position::CaliperParams either = cp;
  either.ignorePolarity = true;
  for (int k = 0; k < 4; ++k) {
    if (step[k]) continue;
    r.support[k] = position::sideSupport(gx_, gy_, r.pose, r.width, r.height, k, 0.0, either);
    if (r.support[k] < kMinSideSupport) return false;
  }
  sides = r;
  return true;
}

// A face whose sides without an edge each lie where the surface steps down from the face's
// plane in the random-dot pair, along most of their length: a box top against a lower surface
// of its own brightness. Such a side's axis was not measured as a pair of edges (or was, on
// some weaker edge beside it): the step is that side, and it is paired again with the
// innermost edge of the opposite side that gives the model's size, as the caliper pairs
// edges, or else with the opposite side's own step (the edge there was the far flank of a
// gap). At most kMaxStepSides sides may be steps. A face that is really part of a bigger one
// has no step on that side (its surface goes on at its height); one across the gap between
// two boxes has the step inside it, not on its side, and no pair of the model's size. On
// success `sides` is the new measurement.
bool PositionStage::stepsDown(const Candidate& cand, const position::CaliperParams& cp, Worker& w,
                              position::CaliperResult& sides) const {
  if (!dots_.valid()) return false;
  position::CaliperResult r = sides;
  bool step[4] = {};
  int steps = 0;
  for (int k = 0; k < 4; ++k)
    if (sides.support[k] < kMinSideSupport) {
      step[k] = true;
      ++steps;
    }
  if (steps == 0 || steps > kMaxStepSides) return false;
  for (int axis = 0; axis < 2; ++axis) {
    const int a = axis, b = axis + 2;
    if (!step[a] && !step[b]) continue;
    double pa = step[a] ? sideStep(cand, r, a, stepParams_) : 0, pb = step[b] ? sideStep(cand, r, b, stepParams_) : 0;
    if (step[a] != step[b] && !std::isfinite(step[a] ? pa : pb)) {
      // No step near the side without an edge, and inside the other side, the face's rim is
      // not on its plane: the face reaches beyond its box there (on an edge of the surface
      // below, such as a pallet board's). Moved across onto that side's step deeper inside,
      // it is measured from there, with that side on its step; the side without an edge may
      // then have its step fall as slowly as the deeper one's (kDeepFallPx).
      const int other = step[a] ? b : a;
      const double deep = deepStep(cand, r, other);
      if (!std::isfinite(deep) || ++steps > kMaxStepSides) return false;
      setAxis(r, axis, other == a ? deep : -deep, other == a ? -deep : deep);
      step[other] = true;
      position::StepParams moved = stepParams_;
      moved.fallPx = kDeepFallPx;
      pa = step[a] && other != a ? sideStep(cand, r, a, moved) : 0;
      pb = step[b] && other != b ? sideStep(cand, r, b, moved) : 0;
    }
    if (!std::isfinite(pa) || !std::isfinite(pb)) return false;
    if (step[a] != step[b]) {
      // The other side of the pair: its innermost edge that fits, or its step.
      const int other = step[a] ? b : a;
      double& into = step[a] ? pb : pa;
      into = edgeForPair(r, other, step[a] ? pa : pb, cand.modelIndex, cp, w);
      if (!std::isfinite(into)) {
        if (++steps > kMaxStepSides) return false;
        step[other] = true;
        into = sideStep(cand, r, other, stepParams_);
        if (!std::isfinite(into)) into = pairedStep(cand, r, other, -(step[a] ? pa : pb));
        if (!std::isfinite(into)) return false;
      }
    }
    if (!sizeFits(r, axis, cand.modelIndex, pa, pb, cp)) return false;
    setAxis(r, axis, pa, pb);
  }
  return keepEdges(r, step, cp, sides);
}

// A face measured on edges whose side has a step more than kStepOffPx off its line, along
// most of its length: the edges it was measured on are not its sides (beside a face against a
// floor of its brightness, the edge of a bright strip in the gap on the other side and some
// edge inside the face may give a pair of the model's size, a few pixels off). That axis is
// measured again on the step (paired as in stepsDown). Where no pair of the model's size is
// left, the face is false. A side with no step (a neighbour at the same height) says nothing;
// one whose parts' steps scatter too much to agree but all lie well inside it is off by their
// median (scatteredInsideStep).
// `movedPx` (if given): how far the face's centre moved (0: it did not move).
bool PositionStage::agreesWithSteps(const Candidate& cand, const position::CaliperParams& cp, Worker& w,
                                    position::CaliperResult& sides, double* movedPx) const {
  if (movedPx) *movedPx = 0;
  if (!dots_.valid()) return true;
  position::CaliperResult r = sides;
  bool step[4] = {};
  bool moved = false;
  for (int axis = 0; axis < 2; ++axis) {
    const int a = axis, b = axis + 2;
    double sa = sideStep(cand, r, a, nearStepParams_, &w.steps[a]), sb = sideStep(cand, r, b, nearStepParams_, &w.steps[b]);
    if (!std::isfinite(sa)) sa = deepStep(cand, r, a);
    if (!std::isfinite(sb)) sb = deepStep(cand, r, b);
    if (!std::isfinite(sa)) sa = scatteredInsideStep(w.steps[a]);
    if (!std::isfinite(sb)) sb = scatteredInsideStep(w.steps[b]);
    const bool offA = std::abs(sa) > kStepOffPx, offB = std::abs(sb) > kStepOffPx;  // false for NaN
    if (!offA && !offB) continue;
    if (std::isfinite(sa) && std::isfinite(sb) && sizeFits(r, axis, cand.modelIndex, sa, sb, cp)) {
      step[a] = step[b] = true;
      setAxis(r, axis, sa, sb);
    } else {
      // One side is off: the face moves onto its step, and the other side is its innermost
      // edge there that gives the model's size.
      const int off = offA ? a : b, other = offA ? b : a;
      const double by = offA ? sa : sb;
      setAxis(r, axis, off == a ? by : -by, off == a ? -by : by);
      double into = edgeForPair(r, other, 0, cand.modelIndex, cp, w);
      if (!std::isfinite(into)) {
        // No edge there: the other side's own step (a gap's far flank was its edge).
        into = sideStep(cand, r, other, nearStepParams_);
        if (!std::isfinite(into) || !sizeFits(r, axis, cand.modelIndex, 0, into, cp)) return false;
        step[other] = true;
      }
      step[off] = true;
      setAxis(r, axis, other == a ? into : 0, other == b ? into : 0);
    }
    moved = true;
  }
  if (!moved) return true;
  const double shift = std::hypot(r.pose.x - sides.pose.x, r.pose.y - sides.pose.y);
  if (!keepEdges(r, step, cp, sides)) return false;
  if (movedPx) *movedPx = shift;
  return true;
}

// A face that agreesWithSteps moved onto its steps further than the near search reaches was
// measured on edges that are not its sides, and its angle is theirs (a face moved a few pixels
// was measured on its sides' edges, mostly; measured again, one turned 1.1 degrees off its
// box). Measured again from where it moved (with either polarity for a face alone on its layer
// or one placed by S of either polarity, as it was measured before), the new measurement
// replaces it when both its axes are pairs of the model's size with an edge along every side
// and its steps agree with it as it is.
void PositionStage::remeasureMoved(const Candidate& cand, const ModelConfig& m, const position::CaliperParams& cp,
                                   Worker& w, bool either, position::CaliperResult& sides) const {
  position::CaliperParams p = cp;
  p.ignorePolarity = cp.ignorePolarity || either;
  position::CaliperResult t =
      position::measureRectangle(gx_, gy_, sides.pose, m.sizeMm[0] / top_.pxMm, m.sizeMm[1] / top_.pxMm, p, w.caliper);
  if (!t.measured[0] || !t.measured[1] || !everySideSupported(t)) return;
  const position::FaceSteps steps = w.steps;  // agreesWithSteps sets them for the face it checks
  double moved = 0;
  if (!agreesWithSteps(cand, cp, w, t, &moved) || moved > 0) {
    w.steps = steps;
    return;
  }
  sides = t;
}

// The turn of the face `r` that puts its sides onto their steps (`parts`, per side, as
// sideSteps gives them), degrees: the steps of a face turned against its box drift along
// each side, by the side's length times the turn. Each side whose steps lie on a straight line
// (at least 3 parts, within kStepLinePx; one part of four may be left out: a neighbour's
// corner, a shadow) gives a turn, weighted by its parts' spread along it, and the sides'
// turns are combined as SideTurns::agreed does. Outvoting only `mayOutvote`: for the first
// turn of a face, not for the passes after it, whose small turns left to make are below the
// sides' disagreement. NaN without a turn.
double PositionStage::stepTurnDeg(const position::CaliperResult& r, const position::FaceSteps& parts,
                                  bool mayOutvote, bool* shortSidesOnly) const {
  SideTurns turns;
  for (int k = 0; k < 4; ++k) {
    const double spacing = partSpacing(r, k, nearStepParams_.cornerShare);
    // The straight line through the parts' steps, all of them or all but the one left out.
    double slope = 0, lever = 0, worst = 1e300;
    for (int out = -1; out < position::kStepSegments; ++out) {
      const PartsLine line = partsLine(parts[k], out);
      if (line.n < 3) continue;
      if (line.residual <= kStepLinePx && line.residual < worst) {
        worst = line.residual;
        slope = line.slope;  // pixels per part
        lever = line.spread * spacing * spacing;
      }
      if (out == -1 && line.residual <= kStepLinePx) break;  // all parts on one line
    }
    if (lever == 0) continue;
    turns.add(k, partsTurnDeg(slope, spacing), lever);
  }
  // Whether the two short sides alone give the turn (turnWithSteps).
  if (shortSidesOnly) *shortSidesOnly = turns.n == 2 && turns.side[0] % 2 == 0 && turns.side[1] % 2 == 0;
  const double turn = turns.agreed(mayOutvote);
  if (std::isfinite(turn) || !mayOutvote) return turn;
  // A face turned a few degrees off its box (its caliper's sides on a floor marking's slanted
  // edge and a weak edge inside it) may have steps a pixel off a straight line in every part
  // of a side: three sides whose parts all lie within kLooseLinePx of a line and agree on a
  // turn of kLooseTurnDeg or more, as no noise of that size would make them, give it.
  SideTurns loose;
  for (int k = 0; k < 4; ++k) {
    const double spacing = partSpacing(r, k, nearStepParams_.cornerShare);
    const PartsLine line = partsLine(parts[k]);
    if (line.n >= 3 && line.residual <= kLooseLinePx)
      loose.add(k, partsTurnDeg(line.slope, spacing), line.spread * spacing * spacing);
  }
  const double looseTurn = loose.n >= 3 ? loose.agreed(false) : std::numeric_limits<double>::quiet_NaN();
  if (!(std::abs(looseTurn) >= kLooseTurnDeg)) return std::numeric_limits<double>::quiet_NaN();  // NaN too
  if (shortSidesOnly) *shortSidesOnly = false;
  return looseTurn;
}

// Which sides of `r` lie over a gap the left camera looks down (as lineTurnDeg says), in
// `overGap` (if given); how many.
int PositionStage::sidesOverGaps(const Candidate& cand, const position::CaliperResult& r, bool* overGap) const {
  bool over[4];
  if (!overGap) overGap = over;
  static constexpr double kOutX[4] = {1, 0, -1, 0}, kOutY[4] = {0, 1, 0, -1};
  const double ang = deg2rad(r.pose.angleDeg), c = std::cos(ang), sn = std::sin(ang);
  const double reach = kGapViewTan * (cam_.centreInRobot.z - cand.z);
  int overGaps = 0;
  for (int k = 0; k < 4; ++k) {
    const double ox = kOutX[k] * c - kOutY[k] * sn, oy = kOutX[k] * sn + kOutY[k] * c;
    const double half = 0.5 * (k % 2 == 0 ? r.width : r.height), length = k % 2 == 0 ? r.height : r.width;
    const cv::Point2d mid = top_.toRobot(r.pose.x + half * ox, r.pose.y + half * oy);
    const double dx = mid.x - cam_.centreInRobot.x, dy = mid.y - cam_.centreInRobot.y;
    overGap[k] = std::abs(dx * ox + dy * oy) <= reach &&
                 std::abs(-dx * oy + dy * ox) <= 0.5 * length * top_.pxMm + reach;
    overGaps += overGap[k];
  }
  return overGaps;
}

// The turn the lines along which a face's sides leave its plane give (plane_step.h:
// sideStepLine), combined as stepTurnDeg combines the sides' steps; NaN where fewer than two
// sides have a line or they do not agree. Only for a face near the point below the left
// camera, with at least kMinSidesOverGaps sides where the camera looks down the gap beside
// them (across the side, the horizontal distance from that point at most kGapViewTan of the
// camera's height above the face; along it, that point beside the side or at most as far
// beyond its ends), and only where one of those sides is among the sides that agree: there a
// gap's floor shows beyond the side, and nothing else tells the side. Seen from far beyond
// a side's end, the gap beside it is seen along its length at a slant: towards the side's
// far end the view down it meets the wall of whatever closes the gap there, not its floor
// (a face 630 mm from that point along its short sides, right by the caliper, was turned 1.1
// degrees off by them).
// Elsewhere a side wall lies beyond a side, its edge is in the gray image, and the lines'
// slopes are less sure than the caliper (they turned faces there 0.6-1.0 degrees off their
// boxes).
double PositionStage::lineTurnDeg(const Candidate& cand, const position::CaliperResult& r, bool mayOutvote) const {
  bool overGap[4];
  if (sidesOverGaps(cand, r, overGap) < kMinSidesOverGaps) return std::numeric_limits<double>::quiet_NaN();
  SideTurns turns;
  for (int k = 0; k < 4; ++k) {
    const position::StepLine line =
        position::sideStepLine(dots_, top_, cand.z, r.pose, r.width, r.height, k, nearStepParams_);
    if (line.valid()) turns.add(k, rad2deg(-std::atan(line.slope)), line.spread, overGap[k]);
  }
  return turns.agreed(mayOutvote);
}

namespace {

// The parts of a side that have a step, sorted, into `v`; how many; their median in `median`
// (the mean of the middle two for an even count; 0 for none).
int sortedSteps(const std::array<double, position::kStepSegments>& parts, double* v, double& median) {
  int n = 0;
  for (double s : parts)
    if (std::isfinite(s)) v[n++] = s;
  insertionSort(v, v + n, std::less<double>());  // at most kStepSegments values
  median = n == 0 ? 0.0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  return n;
}

// How far the steps of a side (at least 3 parts) scatter about their median: the mean
// absolute deviation, pixels; NaN with fewer parts. Straight along a side that lies along its
// step, they scatter by a few tenths of a pixel.
double stepScatter(const std::array<double, position::kStepSegments>& parts) {
  double v[position::kStepSegments], median;
  const int n = sortedSteps(parts, v, median);
  if (n < 3) return std::numeric_limits<double>::quiet_NaN();
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += std::abs(v[i] - median);
  return sum / n;
}

// Whether the steps of `after` lie straighter along their sides than those of `before`: over
// the sides with at least 3 parts in both (at least one), the scatter adds up to at most
// kStraighterShare of what it was.
bool straighter(const position::FaceSteps& before, const position::FaceSteps& after) {
  double was = 0, is = 0;
  int sides = 0;
  for (int k = 0; k < 4; ++k) {
    const double b = stepScatter(before[k]), a = stepScatter(after[k]);
    if (!std::isfinite(b) || !std::isfinite(a)) continue;
    was += b;
    is += a;
    ++sides;
  }
  return sides >= 1 && is <= kStraighterShare * was;
}

}  // namespace

// A face turned against its box by a degree or more: the edges it was measured on are not
// its sides over their whole length (a neighbour's straight edge, the flank of a wedge of
// gap), and the caliper's sharpest angle followed them. Its steps give the turn; turned by
// it (again, up to kStepTurnPasses times, while they still show kMinStepTurnDeg), the face is
// measured again at that angle (a face alone on its layer, `isolated`, with either polarity
// where its own gives no pairs: as eitherPolarity measures it). The new measurement replaces
// the first when both axes are pairs of the model's size with edges along every side (an axis
// the caliper left unpaired measured by pairLeftAxis), its steps agree with its sides, and
// they lie straighter along them than before or the lines along which the sides leave the
// face's plane turned the face as they did (lineTurnDeg, where it gives a turn).
// Where the steps give no turn, the lines along which the sides leave the face's plane may
// (lineTurnDeg): at a box near the point below the camera, turned against its neighbours,
// the wedges of gap beside it show the layer below, of the face's brightness, and no step
// passes sideSteps' test of a sharp fall. So may they where the steps' turn is under
// kMinStepTurnDeg on a face whose weakest side has an edge along less than kWeakSideSupport
// of it, and the lines turn it by kMinStepTurnDeg or more, within kStepTurnAgreeDeg of the
// steps' turn. Then the lines decide the passes too, and the new measurement replaces the
// first only when the lines are straighter along it (linesStraighter); after a turn by the
// steps, also then (the steps of the turned face may lack the parts to show that they are
// straighter). Returns whether the steps' sides agreed on a turn (of any size) of the face as
// it came.
bool PositionStage::turnWithSteps(const Candidate& cand, const ModelConfig& m, const position::CaliperParams& cp,
                                  Worker& w, position::CaliperResult& sides, bool isolated) const {
  if (!dots_.valid()) return false;
  bool shortSidesOnly = false;
  double turn = stepTurnDeg(sides, w.steps, true, &shortSidesOnly);
  const bool stepsAgreed = std::isfinite(turn);
  bool byLines = !stepsAgreed;
  if (byLines) {
    turn = lineTurnDeg(cand, sides, true);
  } else if (std::abs(turn) < kMinStepTurnDeg &&
             *std::min_element(sides.support.begin(), sides.support.end()) < kWeakSideSupport) {
    // A turn of the steps too small to act on, on a face with a side partly without edge,
    // where the lines show a larger one the same way (within kStepTurnAgreeDeg of it): the
    // lines decide.
    const double lines = lineTurnDeg(cand, sides, true);
    if (std::abs(lines) >= kMinStepTurnDeg && std::abs(lines - turn) <= kStepTurnAgreeDeg) {  // false for NaN
      turn = lines;
      byLines = true;
    }
  }
  if (!std::isfinite(turn) || std::abs(turn) < kMinStepTurnDeg) return stepsAgreed;
  const double firstTurn = turn;
  const position::FaceSteps before = w.steps;
  position::CaliperParams near = cp;
  near.rangePx = kNearStepPx;
  position::CaliperResult t = sides;
  auto paired = [](const position::CaliperResult& c) {
    return c.measured[0] && c.measured[1] && everySideSupported(c);
  };
  for (int pass = 0; pass < kStepTurnPasses; ++pass) {
    contour::Pose2 at = t.pose;
    at.angleDeg += turn;
    t = position::measureAtAngle(gx_, gy_, at, m.sizeMm[0] / top_.pxMm, m.sizeMm[1] / top_.pxMm, near, w.caliper);
    if (!paired(t) && isolated && !near.ignorePolarity) {
      // A box alone on its layer may have a side against something brighter (eitherPolarity).
      position::CaliperParams either = near;
      either.ignorePolarity = true;
      t = position::measureAtAngle(gx_, gy_, at, m.sizeMm[0] / top_.pxMm, m.sizeMm[1] / top_.pxMm, either, w.caliper);
    }
    if (!paired(t) && !pairLeftAxis(cand, near, w, t)) return stepsAgreed;
    if (!agreesWithSteps(cand, cp, w, t)) return stepsAgreed;
    turn = byLines ? lineTurnDeg(cand, t, false) : stepTurnDeg(t, w.steps, false);
    if (!std::isfinite(turn) || std::abs(turn) < kMinStepTurnDeg) break;
  }
  // After a turn by the steps, the lines along which the sides leave the plane showing the
  // same turn (kMinStepTurnDeg or more, within kStepTurnAgreeDeg of it) confirm it as well:
  // beside a narrow wedge of gap the steps of the turned face may lie no straighter than before.
  const double lines = byLines ? firstTurn : lineTurnDeg(cand, sides, true);
  const bool linesAgree =
      !byLines && std::abs(lines) >= kMinStepTurnDeg && std::abs(lines - firstTurn) <= kStepTurnAgreeDeg;
  // A turn by the two short sides alone, whose steps may drift along both of them on a face
  // that lies on its box (SideTurns::agreed), is not kept on the steps' straightness where a
  // long side of the turned face shows it turned: its parts' steps on a line turned by
  // kMinStepTurnDeg or more.
  auto longSideTurned = [&] {
    for (int k : {1, 3}) {
      const PartsLine line = partsLine(w.steps[static_cast<size_t>(k)]);
      if (line.n >= 3 && line.residual <= kStepLinePx &&
          std::abs(partsTurnDeg(line.slope, partSpacing(t, k, nearStepParams_.cornerShare))) >= kMinStepTurnDeg)
        return true;
    }
    return false;
  };
  const bool keptBySteps = !byLines && straighter(before, w.steps) && !(shortSidesOnly && longSideTurned());
  if (linesAgree || keptBySteps || linesStraighter(cand, lines, t)) sides = t;
  return stepsAgreed;
}

// Measures the axis the caliper left unpaired on a face it measured on the other one only, at
// an angle the face was turned to (turnWithSteps): turned onto its box, a short side beside a
// narrow wedge of gap has its edge along part of its length only, leaning across the side's
// line where the wedge opens, and its profile has no peak that enough of the side shares.
// The axis is measured on its sides' steps where both have one; otherwise from one side, on
// its step or its innermost edge, and the opposite side's innermost edge that pairs with it
// at the model's size (as stepsDown pairs them), or, where that side has no edge the caliper
// takes, at the model's size, provided it has an edge along kMinSideSupport of it there
// (boxes vary in size by about 1 %: the face's centre may then lie off by half of that on
// this axis). Every side must have an edge along kMinSideSupport of it (everySideSupported).
// Returns whether it measured the axis.
bool PositionStage::pairLeftAxis(const Candidate& cand, const position::CaliperParams& cp, Worker& w,
                                 position::CaliperResult& r) const {
  if (r.measured[0] == r.measured[1] || !everySideSupported(r)) return false;
  return pairOnSteps(cand, cp, w, r, r.measured[0] ? 1 : 0);
}

// Measures `axis` of `r` as pairLeftAxis does; whether it did.
bool PositionStage::pairOnSteps(const Candidate& cand, const position::CaliperParams& cp, Worker& w,
                                position::CaliperResult& r, int axis) const {
  const int a = axis, b = axis + 2;
  double p[2] = {sideStep(cand, r, a, nearStepParams_), sideStep(cand, r, b, nearStepParams_)};
  const int side[2] = {a, b};
  // The innermost edge the caliper takes on side `k`; NaN if none.
  auto innermostEdge = [&](int k) {
    position::sideProfile(gx_, gy_, r.pose, r.width, r.height, k, cp, w.caliper.profile, w.caliper.hits);
    position::profilePeaks(w.caliper.profile, w.caliper.hits, cp, w.caliper.last[0]);
    double best = std::numeric_limits<double>::quiet_NaN();
    for (double off : w.caliper.last[0].offsets)
      if (!(off >= best)) best = off;  // NaN at first
    return best;
  };
  for (int i = 0; i < 2 && !std::isfinite(p[0]) && !std::isfinite(p[1]); ++i) p[i] = innermostEdge(side[i]);
  if (std::isfinite(p[0]) != std::isfinite(p[1])) {
    const int known = std::isfinite(p[0]) ? 0 : 1, other = 1 - known;
    p[other] = edgeForPair(r, side[other], p[known], cand.modelIndex, cp, w);
    if (!std::isfinite(p[other]) && !std::isfinite(innermostEdge(side[other]))) {
      const double nominal = models_[static_cast<size_t>(cand.modelIndex)].sizeMm[static_cast<size_t>(axis)] / top_.pxMm;
      const double at = nominal - (axis == 0 ? r.width : r.height) - p[known];
      if (position::sideSupport(gx_, gy_, r.pose, r.width, r.height, side[other], at, cp) >= kMinSideSupport)
        p[other] = at;
    }
  }
  if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !sizeFits(r, axis, cand.modelIndex, p[0], p[1], cp)) return false;
  setAxis(r, axis, p[0], p[1]);
  return true;
}

// Whether the steps of `turned`, a face measured anew at another angle than `before` (its
// sides' parts in `parts`), turn it by kMinStepTurnDeg or more (the two short sides alone
// count here), and those of `before` turn it by at most kLineTurnLeftShare of that: then
// `before` lies straighter on its steps (8181/157: a face 0.3 degrees off its box, measured
// anew 2 degrees off on its neighbours' edges below the camera, where both its short sides'
// steps drifted by 2.3 degrees).
bool PositionStage::stepsStraighter(const Candidate& cand, const position::CaliperResult& turned,
                                    const position::FaceSteps& parts, const position::CaliperResult& before) const {
  if (!dots_.valid()) return false;
  const double turn = stepTurnDeg(turned, parts, false);
  if (!(std::abs(turn) >= kMinStepTurnDeg)) return false;  // NaN too
  position::FaceSteps was;
  for (int k = 0; k < 4; ++k)
    was[static_cast<size_t>(k)] =
        position::sideSteps(dots_, top_, cand.z, before.pose, before.width, before.height, k, nearStepParams_);
  const double left = stepTurnDeg(before, was, false);
  return std::isfinite(left) && std::abs(left) <= kLineTurnLeftShare * std::abs(turn);
}

// Whether `was`, the turn the lines along which the sides leave the face's plane gave a face
// before (lineTurnDeg, outvoting), is kMinStepTurnDeg or more, and they turn `after` by at
// most kLineTurnLeftShare of it.
bool PositionStage::linesStraighter(const Candidate& cand, double was, const position::CaliperResult& after) const {
  if (!(std::abs(was) >= kMinStepTurnDeg)) return false;  // NaN too
  const double is = lineTurnDeg(cand, after, true);
  return std::isfinite(is) && std::abs(is) <= kLineTurnLeftShare * std::abs(was);
}

// How many parts of the sides of `r` turned by `turn` have their step within kTidyPx of their
// side's median, over the sides with a step in at least 2 parts (sideSteps, near search).
int PositionStage::tidySteps(const Candidate& cand, const position::CaliperResult& r, double turn) const {
  contour::Pose2 at = r.pose;
  at.angleDeg += turn;
  int tidy = 0;
  for (int k = 0; k < 4; ++k) {
    const auto parts = position::sideSteps(dots_, top_, cand.z, at, r.width, r.height, k, nearStepParams_, 2);
    double v[position::kStepSegments], median;
    const int n = sortedSteps(parts, v, median);
    if (n < 2) continue;
    for (int i = 0; i < n; ++i) tidy += std::abs(v[i] - median) <= kTidyPx;
  }
  return tidy;
}

// A face near the point below the left camera (at least kMinSidesOverGaps sides over gaps it
// looks down, as lineTurnDeg has them), turned against its box by a degree or more: the
// gray image has an edge along parts of its sides only (the wedges of gap show the layer
// below, of the face's brightness), the caliper followed its neighbours' walls, a side has
// an edge along less than kWeakSideSupport of it, and the steps' sides agreed on no turn
// (the caller asks that). Along each side the steps of its parts lie at one offset only at
// the box's angle. Trial turns up to kTidyRangeDeg either way, every other one of those
// kTidyStepDeg apart first and then the two beside the tidiest (tidySteps; of equal counts
// among those three, the middle): the tidiest is taken when it has at least kMinTidyParts
// parts, kTidyGain times and kTidyMargin more than the face's own angle has, and more than
// the trial turns on either side of that angle. There the face
// is measured again: by the caliper, an axis it leaves unpaired as pairLeftAxis measures it
// (on its steps, or a step and the innermost edge that pairs with it); every side must keep
// an edge along kMinSideSupport of it (either polarity) or lie within kStepAgreePx of its
// step, and the face must agree with its steps. That measurement replaces the face.
void PositionStage::turnToTidySteps(const Candidate& cand, const ModelConfig& m, const position::CaliperParams& cp,
                                    Worker& w, position::CaliperResult& sides) const {
  if (!dots_.valid() || *std::min_element(sides.support.begin(), sides.support.end()) >= kWeakSideSupport ||
      sidesOverGaps(cand, sides) < kMinSidesOverGaps)
    return;
  // The count at trial turn i * kTidyStepDeg, each counted once.
  std::array<int, 2 * kTidySteps + 1> counted;
  counted.fill(-1);
  auto tidyAt = [&](int i) {
    int& c = counted[static_cast<size_t>(i + kTidySteps)];
    if (c < 0) c = tidySteps(cand, sides, i * kTidyStepDeg);
    return c;
  };
  const int now = tidyAt(0);
  // No turn can gain enough over a face whose steps are tidy already.
  if (kTidyGain * now > 4 * position::kStepSegments || now + kTidyMargin > 4 * position::kStepSegments) return;
  // Every other trial turn first, then the two beside the tidiest of them.
  int best = now, coarse = 0;
  for (int i = -kTidySteps; i <= kTidySteps; i += 2)
    if (tidyAt(i) > best) {
      best = tidyAt(i);
      coarse = i;
    }
  if (best < kMinTidyParts) return;
  int from = coarse, to = coarse;
  for (const int i : {coarse - 1, coarse + 1}) {
    if (std::abs(i) > kTidySteps) continue;
    if (tidyAt(i) > best) {
      best = tidyAt(i);
      from = to = i;
    } else if (tidyAt(i) == best) {
      from = std::min(from, i);
      to = std::max(to, i);
    }
  }
  if (best < kTidyGain * now || best - now < kTidyMargin) return;
  // A part's step may come and go with a quarter of a degree: the tidiest must beat the trial
  // turns beside the face's angle as well.
  if (tidyAt(-1) >= best || tidyAt(1) >= best) return;
  contour::Pose2 at = sides.pose;
  at.angleDeg += 0.5 * (from + to) * kTidyStepDeg;
  position::CaliperParams near = cp;
  near.rangePx = kNearStepPx;
  position::CaliperResult t =
      position::measureAtAngle(gx_, gy_, at, m.sizeMm[0] / top_.pxMm, m.sizeMm[1] / top_.pxMm, near, w.caliper);
  for (int axis = 0; axis < 2; ++axis)
    if (!t.measured[axis] && !pairOnSteps(cand, near, w, t, axis)) return;
  position::CaliperParams either = near;
  either.ignorePolarity = true;
  for (int k = 0; k < 4; ++k) {
    t.support[k] = std::max(t.support[k], position::sideSupport(gx_, gy_, t.pose, t.width, t.height, k, 0.0, either));
    if (t.support[k] < kMinSideSupport && !(std::abs(sideStep(cand, t, k, nearStepParams_)) <= kStepAgreePx)) return;
  }
  if (!agreesWithSteps(cand, cp, w, t)) return;
  sides = t;
}

// Support of a straight line segment in the dilated code image: the best fraction of its
// samples that hold an edge across it, over small shifts and turns (neighbours are jittered).
// With `needed` > 0 it stops at the first shift and turn that reaches that fraction, and
// gives up on each as soon as it cannot (then the result only says whether it was reached).
// `polarity` 0 takes an edge of either polarity; +1 only gradients along the line's normal
// (the left-hand normal from a to b), -1 only against it.
double PositionStage::lineSupport(cv::Point2d a, cv::Point2d b, double needed, int polarity) const {
  const cv::Point2d mid = 0.5 * (a + b), half = 0.5 * (b - a);
  const double len = 2 * std::hypot(half.x, half.y);
  const int n = std::max(4, static_cast<int>(len / 2));
  const int allowedMisses = needed > 0 ? n - static_cast<int>(std::ceil(needed * n)) : n;
  const contour::MatchRule rule{1, polarity == 0};
  double best = 0;
  for (double turn = -kSeamTurnDeg; turn <= kSeamTurnDeg + 1e-9; turn += 1.0) {
    const double t = deg2rad(turn), c = std::cos(t), s = std::sin(t);
    const cv::Point2d h(half.x * c - half.y * s, half.x * s + half.y * c);
    const cv::Point2d dir = h * (1.0 / std::hypot(h.x, h.y)), normal(-dir.y, dir.x);
    const double sign = polarity < 0 ? -1.0 : 1.0;
    const std::uint8_t accept =
        rule.accept(contour::directionCode(static_cast<float>(sign * normal.x), static_cast<float>(sign * normal.y)));
    for (int off = -kSeamShiftPx; off <= kSeamShiftPx; ++off) {
      int hits = 0, misses = 0;
      for (int k = 0; k < n && misses <= allowedMisses; ++k) {
        const double f = 0.8 * (2.0 * (k + 0.5) / n - 1.0);  // the inner 80 % of the segment
        const cv::Point2d p = mid + f * h + off * normal;
        const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
        if (x >= 0 && y >= 0 && x < dilated_.cols && y < dilated_.rows && (dilated_.at<std::uint8_t>(y, x) & accept))
          ++hits;
        else
          ++misses;
      }
      if (misses > allowedMisses) continue;
      best = std::max(best, static_cast<double>(hits) / n);
      if (needed > 0) return best;
    }
  }
  return best;
}

// Whether the face at `pose` (view pixels) lies across the seam of two boxes: a straight edge
// of one polarity runs across its whole interior, on to its sides (a flank of the dark gap
// between them, or the step between two boxes of different brightness). A box top has none
// across its length (print and labels break off; a row of print in line with a label's edge
// changes polarity where one ends and the other begins, or stops short of the sides), and
// along its length only the flap seam and the sealing tape near its centre line. A face that
// is half of one box and half of its neighbour, or one made of parts of three smaller boxes,
// has the gap between them inside it. Where the side on either side of such a line is on its
// step down (`sides`, measured for `cand`), the box on that side of the line would end there,
// narrower than any model's face: the line is print (a label's edge in line with a row of
// text; the part beyond it and the part before it may both be that narrow).
bool PositionStage::crossesSeam(const Candidate& cand, const position::CaliperResult& sides,
                                const contour::Pose2& pose) const {
  const ModelConfig& m = models_[cand.modelIndex];
  const double L = m.sizeMm[0] / top_.pxMm, W = m.sizeMm[1] / top_.pxMm;
  const double ang = deg2rad(pose.angleDeg), c = std::cos(ang), s = std::sin(ang);
  auto toView = [&](double x, double y) { return cv::Point2d(pose.x + x * c - y * s, pose.y + x * s + y * c); };
  const double step = 2 * kSeamShiftPx;  // lineSupport looks kSeamShiftPx either way
  // Along the whole line and up to both of the face's sides: the gap or step between two boxes
  // runs on to the face's sides; print and a label's edge in line with it stop short of them.
  auto seam = [&](cv::Point2d a, cv::Point2d b) {
    const cv::Point2d d = b - a;
    for (int polarity : {1, -1})
      if (lineSupport(a, b, kCrossSupport, polarity) >= kCrossSupport &&
          lineSupport(a + kSeamEndFrom * d, a + kSeamEndTo * d, kSeamEndSupport, polarity) >= kSeamEndSupport &&
          lineSupport(b - kSeamEndTo * d, b - kSeamEndFrom * d, kSeamEndSupport, polarity) >= kSeamEndSupport)
        return true;
    return false;
  };
  // Side k, `strip` pixels beyond a line, ends a box: the strip is narrower than every
  // model's face and the side is on its step.
  auto endsStrip = [&](int k, double strip) {
    return strip < kStripShare * smallestSidePx() && std::isfinite(sideStep(cand, sides, k, nearStepParams_));
  };
  for (double x = -kCrossReach * L; x <= kCrossReach * L; x += step)
    if (seam(toView(x, -W / 2), toView(x, W / 2)) && !endsStrip(x > 0 ? 0 : 2, L / 2 - std::abs(x)) &&
        !endsStrip(x > 0 ? 2 : 0, L / 2 + std::abs(x)))
      return true;
  for (double y = kFlapBand * W; y <= kCrossReach * W; y += step)
    for (double sign : {-1.0, 1.0})
      if (seam(toView(-L / 2, sign * y), toView(L / 2, sign * y)) && !endsStrip(sign > 0 ? 1 : 3, W / 2 - y) &&
          !endsStrip(sign > 0 ? 3 : 1, W / 2 + y))
        return true;
  return false;
}

// The shortest side of any model's face, in view pixels.
double PositionStage::smallestSidePx() const {
  double mm = std::numeric_limits<double>::infinity();
  for (const ModelConfig& m : models_) mm = std::min({mm, m.sizeMm[0], m.sizeMm[1]});
  return mm / top_.pxMm;
}

// Whether the face at `pose` (view pixels) is really smaller models side by side: for every
// smaller model whose faces tile this one, every dividing line of the tiling shows a seam
// that runs on to the face's sides.
bool PositionStage::isSplit(int model, const contour::Pose2& pose) const {
  const ModelConfig& a = models_[model];
  const double L = a.sizeMm[0] / top_.pxMm, W = a.sizeMm[1] / top_.pxMm;
  const double ang = deg2rad(pose.angleDeg), c = std::cos(ang), s = std::sin(ang);
  auto toView = [&](double x, double y) { return cv::Point2d(pose.x + x * c - y * s, pose.y + x * s + y * c); };
  // A dividing line's support; 0 unless it runs on to the face's sides, as the gap between
  // two boxes does (print and a label's edge that happen to line up stop short of them). Its
  // ends need less than a seam's: the gap between two boxes turned against each other is a
  // wedge that leaves the dividing line near one end.
  auto dividing = [&](cv::Point2d p, cv::Point2d q) {
    const cv::Point2d d = q - p;
    if (lineSupport(p + kSeamEndFrom * d, p + kSeamEndTo * d, kSplitEndSupport) < kSplitEndSupport ||
        lineSupport(q - kSeamEndTo * d, q - kSeamEndFrom * d, kSplitEndSupport) < kSplitEndSupport)
      return 0.0;
    return lineSupport(p, q);
  };
  for (size_t bi = 0; bi < models_.size(); ++bi) {
    const ModelConfig& b = models_[bi];
    if (static_cast<int>(bi) == model || b.sizeMm[0] * b.sizeMm[1] >= a.sizeMm[0] * a.sizeMm[1]) continue;
    for (int turn = 0; turn < 2; ++turn) {
      const double bl = (turn ? b.sizeMm[1] : b.sizeMm[0]) / top_.pxMm, bw = (turn ? b.sizeMm[0] : b.sizeMm[1]) / top_.pxMm;
      const double kx = L / bl, ky = W / bw;
      const int nx = static_cast<int>(std::lround(kx)), ny = static_cast<int>(std::lround(ky));
      if (nx < 1 || ny < 1 || nx * ny < 2 || std::abs(kx - nx) > 0.05 * nx || std::abs(ky - ny) > 0.05 * ny) continue;
      double weakest = 1;
      for (int i = 1; i < nx; ++i)
        weakest = std::min(weakest, dividing(toView(-L / 2 + i * L / nx, -W / 2), toView(-L / 2 + i * L / nx, W / 2)));
      for (int j = 1; j < ny; ++j)
        weakest = std::min(weakest, dividing(toView(-L / 2, -W / 2 + j * W / ny), toView(L / 2, -W / 2 + j * W / ny)));
      if (weakest >= kSeamSupport) return true;
    }
  }
  return false;
}

void PositionStage::toDetection(const Candidate& c, const contour::Pose2& pose, double score, Detection& out) const {
  const ModelConfig& m = models_[c.modelIndex];
  // The edges were found on the plane of the view; the face lies on the same viewing ray at
  // the candidate's own height.
  const cv::Point2d onPlane = top_.toRobot(pose.x, pose.y);
  const cv::Point3d C = cam_.centreInRobot;
  const cv::Point3d P(onPlane.x, onPlane.y, top_.z);
  const double t = std::abs(P.z - C.z) > 1e-6 ? (c.z - C.z) / (P.z - C.z) : 1.0;
  const cv::Point3d face = C + t * (P - C);
  out.model = m.name;
  out.modelIndex = c.modelIndex;
  out.score = score;
  const double rz = pose.angleDeg;
  const double a = deg2rad(rz), cs = std::cos(a), sn = std::sin(a);
  const cv::Vec3d& g = m.graspOffsetMm;
  out.x = face.x + g[0] * cs - g[1] * sn;
  out.y = face.y + g[0] * sn + g[1] * cs;
  out.z = face.z + g[2];
  out.rz = wrapAngleDeg(rz + m.graspRzDeg, m.symmetryDeg());
  const cv::Point2d uv = position::projectToImage(cam_, face);
  const cv::Point2d tip = position::projectToImage(cam_, face + cv::Point3d(100 * cs, 100 * sn, 0));
  out.u = uv.x;
  out.v = uv.y;
  out.imageAngle = rad2deg(std::atan2(-(tip.y - uv.y), tip.x - uv.x));  // counter-clockwise on screen
}

// Whether two detections cannot both be true: on the same layer and overlapping by more than
// max_overlap of the smaller face.
bool PositionStage::clashes(const Detection& d, const Detection& k) const {
  const ModelConfig& m = models_[d.modelIndex];
  const ModelConfig& mk = models_[k.modelIndex];
  if (std::hypot(d.x - k.x, d.y - k.y) >= (faceDiagonal(m) + faceDiagonal(mk)) / 2) return false;
  cv::Point2f a[4], b[4];
  extract::rectangleCorners(d.x, d.y, d.rz - m.graspRzDeg, m.sizeMm[0], m.sizeMm[1], a);
  extract::rectangleCorners(k.x, k.y, k.rz - mk.graspRzDeg, mk.sizeMm[0], mk.sizeMm[1], b);
  return std::abs(k.z - d.z) < 0.5 * std::min(m.sizeMm[2], mk.sizeMm[2]) &&
         extract::overlapArea(a, b) >
             params_.maxOverlap * std::min(m.sizeMm[0] * m.sizeMm[1], mk.sizeMm[0] * mk.sizeMm[1]);
}

double PositionStage::weight(const Detection& d) const {
  const ModelConfig& m = models_[d.modelIndex];
  return d.score * m.sizeMm[0] * m.sizeMm[1];
}

// Greedy by score: a face that overlaps a better one of the same layer goes. Then a kept face
// that two or more of the faces it displaced would replace is replaced by them, when they
// clash with no other kept face nor with each other, each scores at least kReplaceShare of
// it and together they weigh more (score x area). In a block of boxes pressed together, a
// face offset by half a box has every side on a flap seam or tape and scores as high as the
// true faces; the two true faces it covers halves of are the better explanation.
void PositionStage::keepBest(std::vector<Detection>& objects, std::vector<Detection>& kept) {
  insertionSort(objects, [](const Detection& a, const Detection& b) { return a.score > b.score; });
  const size_t n = objects.size();
  keptIndex_.clear();
  isKept_.assign(n, 0);
  for (size_t i = 0; i < n; ++i) {
    bool clash = false;
    for (size_t k : keptIndex_) clash = clash || clashes(objects[i], objects[k]);
    if (!clash) {
      keptIndex_.push_back(i);
      isKept_[i] = 1;
    }
  }
  // Each replacement keeps one face more, so this ends.
  for (size_t ki = 0; ki < keptIndex_.size(); ++ki) {
    const Detection& k = objects[keptIndex_[ki]];
    replacing_.clear();
    double w = 0;
    for (size_t i = 0; i < n; ++i) {
      const Detection& d = objects[i];
      if (isKept_[i] || d.score < kReplaceShare * k.score || !clashes(d, k)) continue;
      bool free = true;
      for (size_t kj = 0; kj < keptIndex_.size() && free; ++kj) free = kj == ki || !clashes(d, objects[keptIndex_[kj]]);
      for (size_t r : replacing_) free = free && !clashes(d, objects[r]);
      if (!free) continue;
      replacing_.push_back(i);
      w += weight(d);
    }
    if (replacing_.size() < 2 || w <= weight(k)) continue;
    isKept_[keptIndex_[ki]] = 0;
    keptIndex_.erase(keptIndex_.begin() + static_cast<std::ptrdiff_t>(ki));
    for (size_t r : replacing_) {
      keptIndex_.push_back(r);
      isKept_[r] = 1;
    }
    ki = static_cast<size_t>(-1);  // from the start: the kept set has changed
  }
  heaviestInGroups(objects);
  keptIndex_.clear();
  for (size_t i = 0; i < n; ++i)
    if (isKept_[i]) keptIndex_.push_back(i);  // best score first, as before
  kept.clear();
  for (size_t k : keptIndex_) kept.push_back(objects[k]);
}

namespace {

// The heaviest set of faces of which no two clash, by branch and bound: faces in order of
// weight, each taken or left, a branch given up when all that is left cannot make it heavier.
struct HeaviestSet {
  const double* weights;
  const std::uint32_t* clash;
  int n;
  double bestWeight = -1;
  std::uint32_t best = 0;
  long steps = 0;  // given up (complete = false) past kMaxSteps
  bool complete = true;
  static constexpr long kMaxSteps = 1L << 16;
  void search(int i, std::uint32_t taken, std::uint32_t blocked, double w, double left) {
    if (w + left <= bestWeight || !complete) return;
    if (++steps > kMaxSteps) {
      complete = false;
      return;
    }
    if (i == n) {
      bestWeight = w;
      best = taken;
      return;
    }
    const std::uint32_t bit = 1u << i;
    if (!(blocked & bit)) search(i + 1, taken | bit, blocked | clash[i], w + weights[i], left - weights[i]);
    search(i + 1, taken, blocked, w, left - weights[i]);
  }
};

// Faces of one group at most: the search takes up to 2^n steps.
constexpr size_t kExactFaces = 24;

}  // namespace

// The greedy choice and its replacements decide face by face. Along a row of boxes pressed
// together, faces offset by half a box score as high as the true ones, and the greedy choice
// may start the row with one: then every true face clashes with a kept offset face on either
// side, and no single kept face is worth replacing. Within each group of faces linked by
// clashes (up to kExactFaces), the set of faces of which no two clash with the most faces (of
// those, the heaviest) replaces the kept faces of the group when it has more faces than they:
// the row of true faces explains one box more than the row offset by half a box. A face may
// enter it only as a replacement could, scoring at least kReplaceShare of each kept face it
// clashes with. (Weight alone, without the count, was measured: at the end of a row a true
// face seen in part scores low, and an offset row of as many faces won by a hundredth.)
void PositionStage::heaviestInGroups(const std::vector<Detection>& objects) {
  const size_t n = objects.size();
  eligible_.assign(n, 0);
  for (size_t i = 0; i < n; ++i) {
    bool ok = true;
    for (size_t k = 0; k < n && ok && !isKept_[i]; ++k)
      ok = !isKept_[k] || objects[i].score >= kReplaceShare * objects[k].score || !clashes(objects[i], objects[k]);
    eligible_[i] = ok ? 1 : 0;
  }
  grouped_.assign(n, 0);
  std::array<double, kExactFaces> weights{};
  for (size_t start = 0; start < n; ++start) {
    if (!eligible_[start] || grouped_[start]) continue;
    clashGroup_.clear();
    clashGroup_.push_back(start);
    grouped_[start] = 1;
    for (size_t q = 0; q < clashGroup_.size(); ++q)
      for (size_t j = 0; j < n; ++j)
        if (eligible_[j] && !grouped_[j] && clashes(objects[clashGroup_[q]], objects[j])) {
          clashGroup_.push_back(j);
          grouped_[j] = 1;
        }
    const size_t g = clashGroup_.size();
    bool anyLeft = false;
    for (size_t i : clashGroup_) anyLeft = anyLeft || !isKept_[i];
    if (!anyLeft || g > kExactFaces) continue;
    insertionSort(clashGroup_, [&](size_t a, size_t b) { return weight(objects[a]) > weight(objects[b]); });
    clashMask_.assign(g, 0);
    // Most faces first, then the heaviest: each face weighs one more than all of them together.
    double one = 0;
    for (size_t i : clashGroup_) one += weight(objects[i]);
    double total = 0;
    int keptCount = 0;
    for (size_t a = 0; a < g; ++a) {
      weights[a] = one + weight(objects[clashGroup_[a]]);
      total += weights[a];
      keptCount += isKept_[clashGroup_[a]] ? 1 : 0;
      for (size_t b = a + 1; b < g; ++b)
        if (clashes(objects[clashGroup_[a]], objects[clashGroup_[b]])) {
          clashMask_[a] |= 1u << b;
          clashMask_[b] |= 1u << a;
        }
    }
    HeaviestSet h{weights.data(), clashMask_.data(), static_cast<int>(g)};
    h.search(0, 0, 0, 0.0, total);
    if (!h.complete || std::popcount(h.best) <= keptCount) continue;
    for (size_t a = 0; a < g; ++a) isKept_[clashGroup_[a]] = (h.best >> a) & 1u ? 1 : 0;
  }
}

// Overlapping detections cannot both be true. With one model per layer (the cell's rule), the
// layer goes to the model whose confirmed faces explain it best (sum of score x face area):
// a smaller model fits inside bigger faces where print completes its outline, and bigger
// faces made of smaller boxes side by side were already rejected by their seams (isSplit).
void PositionStage::resolveOverlaps(std::vector<Detection>& objects) {
  if (!params_.oneModelPerLayer || models_.size() < 2) {
    keepBest(objects, found_);
    objects = found_;  // a copy, not a swap: each vector keeps its own capacity
    return;
  }
  double minHeight = 1e300;
  for (const auto& m : models_) minHeight = std::min(minHeight, m.sizeMm[2]);
  std::sort(objects.begin(), objects.end(), [](const Detection& a, const Detection& b) { return a.z > b.z; });
  result_.clear();
  for (size_t i = 0; i < objects.size();) {
    size_t j = i + 1;
    while (j < objects.size() && objects[j - 1].z - objects[j].z <= 0.5 * minHeight) ++j;
    double bestQ = -1;
    best_.clear();
    for (size_t m = 0; m < models_.size(); ++m) {
      perModel_.clear();
      for (size_t k = i; k < j; ++k)
        if (objects[k].modelIndex == static_cast<int>(m)) perModel_.push_back(objects[k]);
      if (perModel_.empty()) continue;
      keepBest(perModel_, found_);
      double q = 0;
      for (const Detection& d : found_) q += weight(d);
      if (q > bestQ) {
        bestQ = q;
        best_ = found_;
      }
    }
    result_.insert(result_.end(), best_.begin(), best_.end());
    i = j;
  }
  objects = result_;  // a copy, not a swap: each vector keeps its own capacity
}

void PositionStage::orderForPicking(std::vector<Detection>& objects) const {
  if (objects.empty()) return;
  double minHeight = 1e300;
  for (const auto& m : models_) minHeight = std::min(minHeight, m.sizeMm[2]);
  std::sort(objects.begin(), objects.end(), [](const Detection& a, const Detection& b) { return a.z > b.z; });
  // Layer index per object: a new layer starts where the height drops by half a model height.
  std::vector<std::pair<int, size_t>>& keyed = keyed_;
  keyed.clear();
  int layer = 0;
  for (size_t i = 0; i < objects.size(); ++i) {
    if (i > 0 && objects[i - 1].z - objects[i].z > 0.5 * minHeight) ++layer;
    keyed.emplace_back(layer, i);
  }
  std::vector<Detection>& sorted = sorted_;
  sorted.clear();
  insertionSort(keyed, [&](const auto& a, const auto& b) {
    if (a.first != b.first) return a.first < b.first;
    const Detection &da = objects[a.second], &db = objects[b.second];
    if (da.x + da.y != db.x + db.y) return da.x + da.y > db.x + db.y;
    return da.x > db.x;
  });
  for (const auto& k : keyed) sorted.push_back(objects[k.second]);
  objects = sorted;  // a copy, not a swap: each vector keeps its own capacity
}

}  // namespace pv
