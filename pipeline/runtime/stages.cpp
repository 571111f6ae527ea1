#include "pipeline/runtime/stages.h"

#include <algorithm>

#include "pipeline/extract/extract.h"
#include "pipeline/position/position.h"
#include "pipeline/stereo/range.h"

namespace pv {
namespace {

class DepalletizeStages final : public SceneStages {
 public:
  DepalletizeStages(std::string job, RangeStage range, ExtractStage extract, PositionStage position)
      : SceneStages(std::move(job)),
        range_(std::move(range)),
        extract_(std::move(extract)),
        position_(std::move(position)) {}

  Expected<void> range(SceneSlot& s) override { return range_.compute(s.left, s.right, s.range); }
  Expected<void> extract(SceneSlot& s) override { return extract_.extract(s.range, s.candidates); }
  Expected<void> position(SceneSlot& s) override { return position_.position(s.gray, s.candidates, s.objects); }

 private:
  RangeStage range_;
  ExtractStage extract_;
  PositionStage position_;
};

}  // namespace

Expected<std::shared_ptr<SceneStages>> createDepalletizeStages(const CellConfig& cell, const StereoCalibration& calib,
                                                               const JobConfig& job) {
  if (job.mode != JobMode::kDepalletize)
    return fail(Errc::kJob, "job '" + job.name + "': only depalletize jobs run in the daemon yet");
  std::vector<ModelConfig> models;
  for (const auto& m : cell.models)
    if (job.models.empty() || std::find(job.models.begin(), job.models.end(), m.name) != job.models.end())
      models.push_back(m);
  auto range = RangeStage::create(calib, cell.range);
  if (!range) return std::unexpected(range.error());
  auto extract = ExtractStage::create(calib, models, cell.extract);
  if (!extract) return std::unexpected(extract.error());
  auto position = PositionStage::create(calib, models, cell.position);
  if (!position) return std::unexpected(position.error());
  return std::shared_ptr<SceneStages>(
      std::make_shared<DepalletizeStages>(job.name, std::move(*range), std::move(*extract), std::move(*position)));
}

}  // namespace pv
