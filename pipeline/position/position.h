#pragma once
// Precise positioning (M2): contour templates (I_k, J_k, G_k) from the model geometry,
// direction-coded dilated edge image of the gray image, similarity S(dx, dy, dtheta)
// searched around each candidate, true/false by threshold, sub-pixel/sub-degree refinement.
//
// The search runs in a metric top view of the candidates' layer (pipeline/position/top_view.h):
// the raw gray image undistorted and remapped through the homography of the plane z = layer
// height, so the template is exactly the model's top face. Coarse S at half resolution over
// the whole window, fine S at full resolution around its peak, then a least-squares fit of the
// contour to the edges (contour::fitToEdges), x/y corrected along the viewing ray to the
// candidate's own measured height.
//
// Where the scene's random-dot pair is given (setDotPair), a side also has the step down from
// the face's plane (pipeline/position/plane_step.h): a side with no edge in the gray image (a
// box top against a lower surface of its brightness) is measured on its step, and a face
// measured on edges whose step lies a few pixels off is measured again on it.

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "config/calibration.h"
#include "config/models.h"
#include "config/recognition_params.h"
#include "pipeline/contour/contour.h"
#include "pipeline/extract/extract.h"
#include "pipeline/position/plane_step.h"
#include "pipeline/position/sides.h"
#include "pipeline/position/top_view.h"
#include "pipeline/scene.h"

namespace pv {

// One instance per calling thread; the candidates of a layer are positioned on up to
// `position.threads` threads of OpenCV's pool. position() allocates nothing in steady state
// beyond growth of its buffers. Detection::modelIndex is the index into the models given to
// create().
class PositionStage {
 public:
  // Errors: Errc::kConfig when no model is given, Errc::kCalibration for an invalid calibration.
  static Expected<PositionStage> create(const StereoCalibration& calib, const std::vector<ModelConfig>& models,
                                        const PositionParams& params);
  // gray: raw left image, projector off. Output: true objects in pick order.
  // Errors: Errc::kCalibration when the image size differs from the calibration,
  // Errc::kInvalidArgument for an empty or non-mono image.
  Expected<void> position(const cv::Mat& gray, const std::vector<Candidate>& candidates,
                          std::vector<Detection>& out);
  // Positions more candidates of the same gray image and merges the true ones into `inOut`
  // (of faces that clash, the better set is kept, among them the faces that lost in the
  // scene's earlier rounds; pick order restored).
  Expected<void> positionMore(const cv::Mat& gray, const std::vector<Candidate>& candidates,
                              std::vector<Detection>& inOut);

  // The raw projector-on pair of the scene that position() and positionMore() are given next;
  // empty Mats: none. With it, a side that has no edge in the gray image may still be told by
  // the step down from the face's plane (pipeline/position/plane_step.h). The Mats are
  // referenced, not copied: they must outlive the positioning of the scene.
  // Errors: Errc::kCalibration when a size differs from the calibration,
  // Errc::kInvalidArgument for only one image or a non-mono one.
  Expected<void> setDotPair(const cv::Mat& left, const cv::Mat& right);

  // Pick order: higher layers first (top faces within half the smallest model height share a
  // layer), within a layer by descending x + y, ties by descending x.
  void orderForPicking(std::vector<Detection>& objects) const;

  // The true faces of this scene that lost to better ones where they clash (after the last
  // position() or positionMore()); they compete again in the next positionMore().
  const std::vector<Detection>& displaced() const { return displaced_; }

  // The search window around each candidate (PositionParams::searchMm) scaled by `scale` for
  // the positioning that follows (1: as configured).
  void setSearchScale(double scale) { searchMm_ = params_.searchMm * scale; }

  // The top view of the last layer searched, for tests and overlays.
  const cv::Mat& lastView() const { return view_; }

 private:
  PositionStage() = default;
  Expected<void> prepareGray(const cv::Mat& gray);
  void prepareView(const std::vector<const Candidate*>& group);
  void makeView(double z, const double lo[2], const double hi[2]);
  // Scratch of one positioning thread.
  static constexpr int kFineAngles = 5;  // the fine search's angles, over +-1 coarse step
  struct Worker {
    std::vector<contour::ContourPoint> fineTmpl, coarseTmpl;
    std::vector<contour::PlacedPoint> placed;
    std::array<std::vector<contour::PlacedPoint>, kFineAngles> finePlaced;
    std::vector<double> angleBest;
    position::CaliperScratch caliper;
    std::vector<cv::Point> angleAt;
    cv::Mat map;     // grows in place
    cv::Mat planes;  // the fine search's response planes; grows in place
    position::FaceSteps steps;  // per side, the steps' parts agreesWithSteps saw
  };
  class GroupLoop;
  void positionGroup();
  bool positionOne(Worker& w, const Candidate& c, Detection& out) const;
  bool measureFace(Worker& w, const Candidate& cand, double bestAngle, cv::Point bestAt,
                   const contour::MatchRule& fineRule, double score, bool isolated, Detection& out) const;
  double coarseSimilarity(Worker& w, const contour::MatchRule& rule, double angleDeg, cv::Point at) const;
  void toDetection(const Candidate& c, const contour::Pose2& pose, double score, Detection& out) const;
  void resolveOverlaps(std::vector<Detection>& objects);
  void keepBest(std::vector<Detection>& objects, std::vector<Detection>& kept);
  void heaviestInGroups(const std::vector<Detection>& objects);
  bool clashes(const Detection& d, const Detection& k) const;
  double weight(const Detection& d) const;
  bool eitherPolarity(const contour::Pose2& pose, const ModelConfig& m, const position::CaliperParams& cp, Worker& w,
                      position::CaliperResult& sides, bool isolated) const;
  bool fromTrialStarts(const contour::Pose2& pose, const ModelConfig& m, const position::CaliperParams& cp, Worker& w,
                       position::CaliperResult& sides) const;
  double lineSupport(cv::Point2d a, cv::Point2d b, double needed = 0, int polarity = 0) const;
  double sideStep(const Candidate& cand, const position::CaliperResult& r, int k, const position::StepParams& sp,
                  std::array<double, position::kStepSegments>* parts = nullptr, bool mayDrift = false) const;
  double stepTurnDeg(const position::CaliperResult& r, const position::FaceSteps& parts, bool mayOutvote,
                     bool* shortSidesOnly = nullptr) const;
  bool stepsStraighter(const Candidate& cand, const position::CaliperResult& turned, const position::FaceSteps& parts,
                       const position::CaliperResult& before) const;
  double lineTurnDeg(const Candidate& cand, const position::CaliperResult& r, bool mayOutvote) const;
  bool linesStraighter(const Candidate& cand, double was, const position::CaliperResult& after) const;
  bool turnWithSteps(const Candidate& cand, const ModelConfig& m, const position::CaliperParams& cp, Worker& w,
                     position::CaliperResult& sides, bool isolated) const;
  int sidesOverGaps(const Candidate& cand, const position::CaliperResult& r, bool* overGap = nullptr) const;
  int tidySteps(const Candidate& cand, const position::CaliperResult& r, double turn) const;
  void turnToTidySteps(const Candidate& cand, const ModelConfig& m, const position::CaliperParams& cp, Worker& w,
                       position::CaliperResult& sides) const;
  bool sizeFits(const position::CaliperResult& r, int axis, int model, double x, double y,
                const position::CaliperParams& cp) const;
  bool rimOffPlane(const Candidate& cand, const position::CaliperResult& r, int k, double depthPx) const;
  double deepStep(const Candidate& cand, const position::CaliperResult& r, int k) const;
  double pairedStep(const Candidate& cand, const position::CaliperResult& r, int k, double expected) const;
  double edgeForPair(const position::CaliperResult& r, int k, double known, int model,
                     const position::CaliperParams& cp, Worker& w) const;
  static void setAxis(position::CaliperResult& r, int axis, double pa, double pb);
  bool keepEdges(position::CaliperResult& r, const bool* step, const position::CaliperParams& cp,
                 position::CaliperResult& sides) const;
  bool stepsDown(const Candidate& cand, const position::CaliperParams& cp, Worker& w,
                 position::CaliperResult& sides) const;
  bool agreesWithSteps(const Candidate& cand, const position::CaliperParams& cp, Worker& w,
                       position::CaliperResult& sides, double* movedPx = nullptr) const;
  void remeasureMoved(const Candidate& cand, const ModelConfig& m, const position::CaliperParams& cp, Worker& w,
                      bool either, position::CaliperResult& sides) const;
  bool pairLeftAxis(const Candidate& cand, const position::CaliperParams& cp, Worker& w,
                    position::CaliperResult& r) const;
  bool pairOnSteps(const Candidate& cand, const position::CaliperParams& cp, Worker& w, position::CaliperResult& r,
                   int axis) const;
  bool isSplit(int model, const contour::Pose2& pose) const;
  bool crossesSeam(const Candidate& cand, const position::CaliperResult& sides, const contour::Pose2& pose) const;
  double smallestSidePx() const;

  position::CameraModel cam_;
  position::DotPair dots_;     // the scene's, when given; leftCam is cam_
  position::StepParams stepParams_, nearStepParams_;
  cv::Mat grayScaled_, dotLeft8_, dotRight8_;  // 16-bit images scaled to 8 bits
  cv::Size imageSize_;
  std::vector<ModelConfig> models_;
  PositionParams params_;
  double searchMm_ = 0;  // params_.searchMm, scaled by setSearchScale
  contour::MatchRule rule_;
  bool flipNormals_ = false;
  position::TopView top_;
  std::vector<Worker> workers_;
  std::vector<Detection> slots_;  // per candidate of a group; slotOk_ says which are true
  std::vector<char> slotOk_;
  std::vector<cv::Point3d> obj_;
  std::vector<cv::Point2d> img_;
  std::vector<Detection> found_, result_, best_, perModel_;
  // Faces of this scene's rounds that lost to others: a later round may find the faces that
  // make one of them part of a better set.
  std::vector<Detection> displaced_, merged_;
  std::vector<size_t> keptIndex_, replacing_;  // keepBest's, by index into its objects
  std::vector<char> isKept_;
  // heaviestInGroups': faces it may keep, those already in a group, one group (by index into
  // keepBest's objects) and its faces' clashes (bit j of clashMask_[i]: faces i and j clash).
  std::vector<char> eligible_, grouped_;
  std::vector<size_t> clashGroup_;
  std::vector<std::uint32_t> clashMask_;
  std::vector<const Candidate*> order_, group_;
  std::vector<int> hist_;
  double edgeThreshold_ = 0;
  bool viewValid_ = false;  // top_ and its images belong to the scene being positioned
  cv::Mat gray8_, mapx_, mapy_, view_, gx_, gy_, codes_, dilated_;
  cv::Mat coarse_, cgx_, cgy_, ccodes_, cdilated_, cresponses_, ceither_;
  bool eitherValid_ = false;  // ceither_ belongs to the view
  // Steady state without allocation: the view-sized Mats above are views of these grow-only
  // buffers (each worker's map grows in place); orderForPicking's scratch.
  std::array<cv::Mat, 14> viewStores_;
  mutable std::vector<std::pair<int, size_t>> keyed_;
  mutable std::vector<Detection> sorted_;
};

}  // namespace pv
