#include "pipeline/match2d/sort2d_stages.h"

#include <chrono>

#include "pipeline/match2d/sort2d_job.h"

namespace pv {
namespace {

class Sort2dStages final : public SceneStages {
 public:
  Sort2dStages(std::string name, match2d::Sort2dJob job) : SceneStages(std::move(name)), job_(std::move(job)) {}
  bool needsStereo() const override { return false; }
  Expected<void> range(SceneSlot&) override { return {}; }
  Expected<void> extract(SceneSlot&) override { return {}; }
  Expected<void> position(SceneSlot& s) override {
    const auto t0 = std::chrono::steady_clock::now();
    cv::Mat gray = s.gray;
    if (gray.depth() == CV_16U) gray.convertTo(scratch_, CV_8U, 1.0 / 256), gray = scratch_;
    auto ok = job_.detect(gray, s.objects);
    s.timing.positionMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return ok;
  }

 private:
  match2d::Sort2dJob job_;
  cv::Mat scratch_;  // 8-bit copy of a 16-bit camera image, reused
};

}  // namespace

Expected<std::shared_ptr<SceneStages>> createSort2dStages(const JobConfig& job) {
  if (job.mode != JobMode::kSort2d) return fail(Errc::kJob, "job '" + job.name + "' is not a sort2d job");
  auto loaded = match2d::Sort2dJob::load(job.sort2d);
  if (!loaded) return fail(Errc::kJob, "job '" + job.name + "': " + loaded.error().message);
  return std::shared_ptr<SceneStages>(std::make_shared<Sort2dStages>(job.name, std::move(*loaded)));
}

}  // namespace pv
