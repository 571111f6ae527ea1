#include "config/models.h"

#include <cmath>

#include "config/yaml_reader.h"

namespace pv {

double ModelConfig::symmetryDeg() const {
  if (type == ModelType::kBox && std::abs(sizeMm[0] - sizeMm[1]) < 1e-9) return 90.0;
  return 180.0;
}

ModelConfig parseModel(const MapReader& m) {
  ModelConfig model;
  model.name = m.string("name");
  if (model.name.empty() || model.name.find_first_of(",\r\n\"") != std::string::npos)
    m.error("name", "must be non-empty and hold no comma, quote or line break");
  m.choice("type", {"box"}, "box");
  model.type = ModelType::kBox;
  const auto size = m.numbers("size_mm", 3, 10.0, 5000.0);
  model.sizeMm = cv::Vec3d(size[0], size[1], size[2]);
  if (m.has("grasp_offset_mm")) {
    const auto g = m.numbers("grasp_offset_mm", 3, -5000.0, 5000.0);
    model.graspOffsetMm = cv::Vec3d(g[0], g[1], g[2]);
  }
  m.allow("grasp_offset_mm");
  model.graspRzDeg = m.number("grasp_rz_deg", 0.0, -180.0, 180.0);
  m.finish();
  return model;
}

}  // namespace pv
