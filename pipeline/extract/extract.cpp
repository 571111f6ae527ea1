#include "pipeline/extract/extract.h"

namespace pv {

Expected<ExtractStage> ExtractStage::create(const StereoCalibration&, const std::vector<ModelConfig>&,
                                            const ExtractParams&) {
  return ExtractStage();
}

Expected<void> ExtractStage::extract(const RangeImage&, std::vector<Candidate>&) {
  return fail(Errc::kInternal, "extraction stage not built yet");
}

}  // namespace pv
