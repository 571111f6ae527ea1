#pragma once
// What one simulated scene is made of: boxes (the load and the pallet's boards and blocks)
// with their look, the floor, and the lighting of the two captures (projector on / off).
// A SimScene can be generated at random (scene_gen.h) or built by hand for tests.

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "tools/sim/raycast.h"

namespace pv::sim {

enum class Material : std::uint8_t { kCardboard, kWood, kMatte };

struct SimBox {
  SolidBox solid;
  Material material = Material::kCardboard;
  float albedo = 0.6f;      // base reflectance, 0..1
  int topTexture = -1;      // index into SimScene::textures (top-face albedo), -1: plain
  float bevel = 0.0f;       // darkening at the rounded edges of the top face, 0..1
  float bevelWidthMm = 1.6f;
  cv::Point2f noiseOffset;  // where this box samples the shared material noise (mm)
  int layer = -1;           // 0 = first layer on the pallet; -1 = not part of the load
  std::string model;        // model name in truth.json; empty for pallet parts and clutter
  double symmetryDeg = 180; // rz period of the model (180: box, 90: square top face)
};

struct Lighting {
  double grayGain = 230;       // DN per unit of (albedo x ambient), projector off
  double onAmbientGain = 100;  // projector on: the room-light part
  double projectorGain = 140;  // projector on: DN per unit of (albedo x projector light)
  double rightGain = 1.0;      // right camera sensitivity relative to the left
  double black = 4;            // black level, DN
  double gradX = 0, gradY = 0; // ambient illumination slope, relative change per metre
  double noiseRead = 1.0;      // sensor noise: sigma^2 = read^2 + shot * signal (DN)
  double noiseShot = 0.05;
};

struct SimScene {
  std::vector<SimBox> boxes;
  // CV_8UC1 top-face albedo x 255, 1 texel per mm, as seen from above: columns run along the
  // box's local x (length), rows along its local -y (so text painted with putText reads right).
  std::vector<cv::Mat> textures;
  float floorAlbedo = 0.38f;
  Lighting lighting;
  std::uint64_t noiseSeed = 0;
  std::string model;  // the box model of the load, empty for an empty pallet
  int layers = 0;     // layers of the load
};

}  // namespace pv::sim
