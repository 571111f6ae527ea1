#pragma once
// Random scenes of a depalletizing cell: a EUR pallet (1200 x 800 x 144 mm, top deck of
// boards with gaps) placed roughly at the robot frame's origin, carrying 1-4 layers of one
// box model in band patterns (some bands turned 90 degrees, odd layers mirrored so that the
// layers interlock), boxes touching or a few mm apart, jittered and slightly rotated, sizes
// varying within +-1 %, a partial top layer, printed tops and per-scene lighting.

#include <cstdint>
#include <vector>

#include "config/models.h"
#include "tools/sim/materials.h"
#include "tools/sim/sim_scene.h"

namespace pv::sim {

struct SceneOptions {
  std::vector<ModelConfig> models;  // one is drawn per scene
  double emptyRatio = 0.05;         // share of empty pallets
  int minLayers = 1, maxLayers = 4;
  double maxGapMm = 10;             // gaps between neighbours are 0 (touching) .. this
  double touchChance = 0.35;        // chance that a gap is exactly 0
  double maxRotationDeg = 3;        // per-box rotation jitter
  double sizeVariation = 0.01;      // per-box relative size variation (each dimension)
  double fullTopLayerChance = 0.3;  // else the top layer keeps a random subset
  bool decorations = true;          // tape, labels, print on the top faces
  bool bevels = true;               // dark rounded edges where boxes meet
  bool lightingVariation = true;    // gain, gradient, ambient vary between scenes
};

// The EUR pallet's 20 parts (deck boards, stringer boards, blocks, bottom boards) with their
// centre at `centre` (mm) turned by `angleRad` about z.
std::vector<SimBox> eurPallet(cv::Point2d centre, double angleRad, Rng& rng);
constexpr double kPalletHeightMm = 144;

// Whether two footprints (rotated rectangles), each shrunk by `shrinkMm`, overlap.
bool footprintsOverlap(const SolidBox& a, const SolidBox& b, double shrinkMm);

// A random scene; the same seed gives the same scene.
SimScene generateScene(const SceneOptions& options, const TextureBank& bank, std::uint64_t seed);

}  // namespace pv::sim
