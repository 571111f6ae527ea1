#include "pipeline/runtime/stages.h"

#include "pipeline/detector.h"

namespace pv {
namespace {

// The Detector's recognition split over the pipeline's threads. The residual search after the
// first positioning needs the extraction state of the same scene, so extraction, positioning
// and the residual rounds all run on the positioning thread (Detector::recognize); the range
// image is computed on the range thread. The results are those of `pickvision detect`.
class DepalletizeStages final : public SceneStages {
 public:
  DepalletizeStages(std::string job, std::unique_ptr<Detector> detector)
      : SceneStages(std::move(job)), detector_(std::move(detector)) {}

  Expected<void> range(SceneSlot& s) override { return detector_->rangeStage().compute(s.left, s.right, s.range); }
  Expected<void> extract(SceneSlot&) override { return {}; }
  Expected<void> position(SceneSlot& s) override {
    if (auto ok = detector_->recognize(s.range, s.gray, result_); !ok) return ok;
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
