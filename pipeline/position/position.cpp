#include "pipeline/position/position.h"

namespace pv {

Expected<PositionStage> PositionStage::create(const StereoCalibration&, const std::vector<ModelConfig>&,
                                              const PositionParams&) {
  return PositionStage();
}

Expected<void> PositionStage::position(const cv::Mat&, const std::vector<Candidate>&, std::vector<Detection>&) {
  return fail(Errc::kInternal, "positioning stage not built yet");
}

}  // namespace pv
