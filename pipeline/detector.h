#pragma once
// The depalletizing recognition of one scene, stage after stage on the calling thread: the
// CLI's detect/eval use it as is; the daemon runs the same three stages on three threads.
//
// After the first positioning, the part of the top layer that no confirmed object explains
// is searched again (ExtractStage::extractResidual, then PositionStage::positionMore): boxes
// inside a blob of touching boxes have no boundary of their own in the range image until
// their neighbours are known. Then each confirmed face proposes the faces next to it
// (growFromNeighbours), which finds the inner boxes of dense layers that have no boundary of
// their own in the range image at all. The daemon runs the first extraction on its extraction
// thread (extractCandidates) and the rest on its positioning thread (positionCandidates).

#include <filesystem>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "config/calibration.h"
#include "config/cell_config.h"
#include "pipeline/extract/extract.h"
#include "pipeline/position/position.h"
#include "pipeline/scene.h"
#include "pipeline/stereo/range.h"

namespace pv {

class Detector {
 public:
  // Uses the models of `job` (all models when it lists none).
  static Expected<std::unique_ptr<Detector>> create(const CellConfig& cell, const StereoCalibration& calib,
                                                    const JobConfig& job);

  // left/right: projector on; gray: projector off; raw images of the calibrated size.
  // Detection::modelIndex is the index in CellConfig::models.
  Expected<SceneResult> detect(const cv::Mat& left, const cv::Mat& right, const cv::Mat& gray);

  // The range stage alone, for a caller that runs it on a thread of its own (the daemon).
  RangeStage& rangeStage() { return range_; }

  // Everything after the range image: extraction, positioning and the residual rounds.
  // Touches nothing rangeStage() uses, so the daemon runs the two on two threads for two
  // different scenes. left/right: the pair the range image came from, which the positioning
  // looks at where a side shows no edge in the gray image (they may be empty: then it does
  // not). result.objects and result.candidates are replaced; the timings of extraction and
  // positioning are set.
  Expected<void> recognize(const RangeImage& range, const cv::Mat& left, const cv::Mat& right, const cv::Mat& gray,
                           SceneResult& result);

  // recognize() in two halves for two threads, which may run them for two different scenes
  // at once. extractCandidates() is the first extraction; positionCandidates() takes its
  // candidates (`first` is copied before anything else, so it may be storage the caller
  // overwrites afterwards) and gives what recognize() gives. The positioning half extracts the
  // layer again on a stage of its own (the height maps, not the costly silhouette search) for
  // the residual rounds and the neighbour proposals; result.timing.extractMs counts that and
  // the residual extractions, not extractCandidates().
  Expected<void> extractCandidates(const RangeImage& range, std::vector<Candidate>& first);
  Expected<void> positionCandidates(const RangeImage& range, const cv::Mat& left, const cv::Mat& right,
                                    const cv::Mat& gray, const std::vector<Candidate>& first, SceneResult& result);

  // Every candidate of the last recognize(), residual rounds included.
  const std::vector<Candidate>& lastCandidates() const { return tried_; }

  // Rounds of residual search after the first positioning (0 disables it).
  static constexpr int kResidualRounds = 3;
  // Rounds of neighbour proposals after them (0 disables them).
  static constexpr int kGrowRounds = 3;
  // The search window of the second positioning of a scene whose first found nothing, as a
  // multiple of position.search_mm.
  static constexpr double kWideSearchScale = 2;

 private:
  Detector(RangeStage range, ExtractStage extract, PositionStage position, std::vector<ModelConfig> models,
           bool oneModelPerLayer, double minScore, std::vector<int> cellIndex);
  Candidate faceOf(const Detection& d) const;
  // Whether a face of c's model with a score of at least minScore lies within radiusMm and deg
  // (under the model's symmetry).
  bool repeats(const Candidate& c, const std::vector<Candidate>& faces, double radiusMm, double deg,
               double minScore = 0) const;
  bool overlapsFound(const Candidate& c) const;
  double overlapMm2(const Candidate& c, const Candidate& f) const;
  // Positioning of the first candidates (in candidates_), then the residual rounds and the
  // neighbour proposals on the layer `extract` holds.
  Expected<void> positionRounds(ExtractStage& extract, const cv::Mat& gray, SceneResult& result);
  void proposeNeighbours(const ExtractStage& extract, const std::vector<Detection>& objects,
                         const std::vector<Detection>& displaced, std::vector<Candidate>& out);
  Expected<void> growFromNeighbours(const ExtractStage& extract, const cv::Mat& gray, SceneResult& result);
  RangeStage range_;
  ExtractStage extract_;       // recognize()'s, and the extraction thread's
  ExtractStage layerStage_;    // the positioning thread's (positionCandidates)
  PositionStage position_;
  std::vector<ModelConfig> models_;  // the stages' models
  bool oneModelPerLayer_ = true;
  // position.min_score: a found face settles its neighbours' proposals around it (a circle of
  // kRepeatShare of their width) only from this score up; below it, within kTriedRadiusMm.
  double minScore_ = 0.6;
  std::vector<int> cellIndex_;  // stage model index -> CellConfig::models index
  RangeImage rangeImage_;
  std::vector<Candidate> candidates_, found_, tried_;
};

// Loads the cell config and its calibration and builds the detector of the default job (the
// first one). Errors name the file and key (Errc::kConfig, Errc::kCalibration).
struct LoadedCell {
  CellConfig cell;
  StereoCalibration calib;
  std::unique_ptr<Detector> detector;
};
Expected<LoadedCell> loadDetector(const std::filesystem::path& configFile);

}  // namespace pv
