#include "config/recognition_params.h"

#include <string>

#include "config/yaml_reader.h"

namespace pv {

ExtractParams parseExtractParams(const MapReader& m) {
  ExtractParams p;
  p.layerToleranceMm = m.number("layer_tolerance_mm", p.layerToleranceMm, 1.0, 1000.0);
  p.angleStepDeg = m.number("angle_step_deg", p.angleStepDeg, 0.1, 45.0);
  p.minScore = m.number("min_score", p.minScore, 0.0, 1.0);
  p.minBoundary = m.number("min_boundary", p.minBoundary, 0.0, 1.0);
  p.cellMm = m.number("cell_mm", p.cellMm, 1.0, 100.0);
  p.passes = m.integer("passes", p.passes, 1, 50);
  p.maxCandidates = m.integer("max_candidates", p.maxCandidates, 1, 10000);
  p.minLayerZMm = m.number("min_layer_z_mm", p.minLayerZMm, -1e6, 1e6);
  m.finish();
  return p;
}

PositionParams parsePositionParams(const MapReader& m) {
  PositionParams p;
  p.searchMm = m.number("search_mm", p.searchMm, 0.0, 1000.0);
  p.searchDeg = m.number("search_deg", p.searchDeg, 0.0, 180.0);
  p.minScore = m.number("min_score", p.minScore, 0.0, 1.0);
  p.dilation = m.integer("dilation", p.dilation, 0, 10);
  p.minContrast = m.number("min_contrast", p.minContrast, 0.0, 65535.0);
  p.pixelMm = m.number("pixel_mm", p.pixelMm, 0.0, 50.0);
  const std::string pol = m.choice("polarity", {"any", "bright", "dark"}, "bright");
  p.polarity = pol == "bright" ? EdgePolarity::kBrightFace : pol == "dark" ? EdgePolarity::kDarkFace : EdgePolarity::kAny;
  p.maxOverlap = m.number("max_overlap", p.maxOverlap, 0.0, 1.0);
  p.oneModelPerLayer = m.boolean("one_model_per_layer", p.oneModelPerLayer);
  p.threads = m.integer("threads", p.threads, 0, 64);
  m.finish();
  return p;
}

}  // namespace pv
