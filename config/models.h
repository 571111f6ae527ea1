#pragma once
// Object models of the cell (`models:` in the cell config).

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace pv {

class MapReader;

enum class ModelType { kBox };

struct ModelConfig {
  std::string name;
  ModelType type = ModelType::kBox;
  cv::Vec3d sizeMm;               // length (x), width (y), height (z) of a box
  cv::Vec3d graspOffsetMm{0, 0, 0};  // tool point relative to the top-face centre, model frame
  double graspRzDeg = 0;             // tool rotation relative to the model's length axis

  // Rotational symmetry period of the top face about z, in degrees: 180 for a box with
  // length != width, 90 for a square top face. rz is reported in (-period/2, period/2].
  double symmetryDeg() const;
};

ModelConfig parseModel(const MapReader& m);

}  // namespace pv
