#include "pipeline/runtime/stages.h"

#include "pipeline/detector.h"

namespace pv {
namespace {

// The Detector's recognition split over the pipeline's threads: the range image on the range
// thread, the first extraction (the silhouette search of the layer) on the extraction thread,
// positioning with the residual rounds and the neighbour proposals on the positioning thread.
// The slot carries the first candidates from one thread to the next (its candidates field,
// which the positioning then replaces with every candidate tried). The results are those of
// `pickvision detect`.
class DepalletizeStages final : public SceneStages {
 public:
  DepalletizeStages(std::string job, std::unique_ptr<Detector> detector)
      : SceneStages(std::move(job)), detector_(std::move(detector)) {}

  Expected<void> range(SceneSlot& s) override { return detector_->rangeStage().compute(s.left, s.right, s.range); }
  Expected<void> extract(SceneSlot& s) override {
    return detector_->extractCandidates(s.range, s.candidates);
  }
  Expected<void> position(SceneSlot& s) override {
    if (auto ok = detector_->positionCandidates(s.range, s.left, s.right, s.gray, s.candidates, result_); !ok) return ok;
    s.objects.assign(result_.objects.begin(), result_.objects.end());
    s.candidates.assign(detector_->lastCandidates().begin(), detector_->lastCandidates().end());
    return {};
  }

 private:
  std::unique_ptr<Detector> detector_;
  SceneResult result_;  // reused scene after scene
};

}  // namespace

Expected<std::shared_ptr<SceneStages>> createDepalletizeStages(const CellConfig& cell, const StereoCalibration& calib,
                                                               const JobConfig& job) {
  if (job.mode != JobMode::kDepalletize)
    return fail(Errc::kJob, "job '" + job.name + "' is not a depalletize job");
  auto detector = Detector::create(cell, calib, job);
  if (!detector) return std::unexpected(detector.error());
  return std::shared_ptr<SceneStages>(std::make_shared<DepalletizeStages>(job.name, std::move(*detector)));
}

}  // namespace pv
