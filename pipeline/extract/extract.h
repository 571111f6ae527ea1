#pragma once
// Object extraction (M1): highest layer of the range image, binarized around it, silhouette
// templates of the models' top faces (sizes +-1 %, +-2 %, all rotations) matched on the
// binary image. True and false candidates are both kept.
//
// The range points are first resampled into an orthographic top-view height map in the robot
// frame (pipeline/extract/height_map.h), where a top face is an exact rectangle of the model's
// size; the silhouettes are matched there (pipeline/extract/silhouette.h).

#include <array>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "config/calibration.h"
#include "config/models.h"
#include "config/recognition_params.h"
#include "pipeline/extract/height_map.h"
#include "pipeline/extract/silhouette.h"
#include "pipeline/stereo/range.h"

namespace pv {

struct Candidate {
  int modelIndex = 0;                  // index into the models the stage was created with
  double x = 0, y = 0, z = 0, rz = 0;  // rough pose, robot frame, mm and degrees
  double score = 0;                    // silhouette match score in [0, 1] (boundary fraction)
  double inside = 0;                   // fraction of the silhouette that is top layer
  double sizeScale = 1;                // the size variant that fitted best
  double layerZ = 0;                   // height of the layer the candidate belongs to
  bool alternative = false;            // overlaps a better candidate (kept for M2 to decide)
};

// One instance per thread. extract() allocates nothing in steady state beyond growth of its
// buffers to the largest scene seen.
class ExtractStage {
 public:
  // Errors: Errc::kConfig when no model is given.
  static Expected<ExtractStage> create(const StereoCalibration& calib, const std::vector<ModelConfig>& models,
                                       const ExtractParams& params);

  // Candidates of the highest layer, best first; none for an empty scene. Errors:
  // Errc::kInvalidArgument when range.points is not CV_32FC3.
  Expected<void> extract(const RangeImage& range, std::vector<Candidate>& out);

  // extract() up to the layer (height maps, the layer's height and mask) without searching
  // it for candidates: what extractResidual() and measureHeight() need, for a second stage
  // that searches a scene another one has extracted (the daemon's positioning thread).
  Expected<void> extractLayer(const RangeImage& range);

  // Height map input: the same from robot-frame points (CV_32FC3, NaN invalid), for tests and
  // tools that have no range image.
  Expected<void> extractFromRobotPoints(const cv::Mat& robotPoints, cv::Point2d lo, cv::Point2d hi,
                                        std::vector<Candidate>& out);

  // After extract() or extractFromRobotPoints(): candidates for the part of the same layer
  // that the faces of `found` (poses of confirmed objects, modelIndex as in out) leave
  // unexplained. Resolves blobs of touching boxes whose inner boxes have no boundary of their
  // own until their neighbours are known. With foundModelsOnly, only the models of `found`
  // are searched (a layer holds one model). Errors: Errc::kState before any extraction.
  Expected<void> extractResidual(const std::vector<Candidate>& found, std::vector<Candidate>& out,
                                 bool foundModelsOnly = false);

  // After an extraction: the height of the face of `c` (its model, x, y, rz) measured like a
  // candidate's (median over its inner 80 %); the layer's height where no range data lies.
  double measureHeight(const Candidate& c) const;

  // What the last call saw, for tests, overlays and statistics.
  const extract::GridSpec& grid() const { return grid_; }
  const cv::Mat& heightMap() const { return height_; }
  const cv::Mat& layerMask() const { return layerMaskOut_; }
  std::optional<double> layerZ() const { return layerZ_; }

 private:
  ExtractStage() = default;
  Expected<void> extractScene(const RangeImage& range, std::vector<Candidate>* out);
  Expected<void> layerFromRobotPoints(const cv::Mat& robotPoints, cv::Point2d lo, cv::Point2d hi);
  void resolveLayer(std::vector<Candidate>& out);
  void faceCorners(const Candidate& c, double grow, std::array<cv::Point2f, 4>& out) const;
  double faceHeight(double c, double r, double angleDeg, double w, double h) const;

  cv::Matx44d camToRobot_ = cv::Matx44d::eye();
  std::vector<ModelConfig> models_;
  ExtractParams params_;
  extract::SilhouetteSearch search_;
  double configuredCell_ = 0;
  int minSupportCells_ = 1;
  extract::GridSpec grid_;
  std::optional<double> layerZ_;
  cv::Mat robot_, height_, meanHeight_, count_, scratch_, mask_, layerMaskOut_, morphTmp_;  // grid-sized: views of the stores
  cv::Mat heightStore_, meanStore_, countStore_, scratchStore_, maskStore_, layerStore_, morphStore_;  // grow only
  std::vector<int> hist_;
  std::vector<bool> enabled_;
  std::vector<extract::Hypothesis> hyps_;
  std::vector<std::array<cv::Point2f, 4>> taken_;
  mutable std::vector<float> samples_;
};

}  // namespace pv
