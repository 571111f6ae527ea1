#include "pipeline/stereo/range.h"

namespace pv {

Expected<RangeStage> RangeStage::create(const StereoCalibration& calib, const RangeParams& params) {
  RangeStage s;
  s.calib_ = calib;
  s.params_ = params;
  return s;
}

Expected<void> RangeStage::compute(const cv::Mat&, const cv::Mat&, RangeImage&) {
  return fail(Errc::kInternal, "range stage not built yet");
}

}  // namespace pv
