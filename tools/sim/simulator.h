#pragma once
// The cell simulator: a depalletizing cell (stereo cameras 3.2 m above a EUR pallet, random-
// dot projector between them) rendered into scene bundles (DESIGN.md §3) together with the
// cell's stereo.yaml (§4) and cell.yaml (§5). `pickvision simulate` is a thin wrapper;
// tests of the range, recognition, daemon and drivers render their inputs with it.
//
// Truth convention (truth.json): every box of the highest layer whose top face lies fully
// inside both images; robot frame (z up, origin on the floor at the pallet's nominal centre);
// x, y, z the centre of the top face in mm; rz the box's length axis about z from robot x in
// degrees, wrapped to (-period/2, period/2] (period 180 for a box, 90 for a square top).
// Images and truth come from the same numbers; the calibration is the renderer's exact
// camera model.
//
// Everything is deterministic: the same options give byte-identical files, and scene i does
// not depend on which other scenes are rendered.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/error.h"
#include "config/calibration.h"
#include "config/models.h"
#include "config/range_params.h"
#include "pipeline/scene_bundle.h"
#include "tools/sim/camera_model.h"
#include "tools/sim/render.h"
#include "tools/sim/scene_gen.h"
#include "tools/sim/sim_scene.h"

namespace pv::sim {

struct SimulatorOptions {
  std::uint64_t seed = 1;
  RigOptions rig;        // cameras, projector
  SceneOptions scenes;   // load, looks; scenes.models empty -> defaultBoxModels()
  RenderOptions render;  // optics and sensor effects
};

// box600 (600x400x150), box400 (400x300x200), box300 (300x200x150).
std::vector<ModelConfig> defaultBoxModels();

// Models from names: a name of defaultBoxModels(), or "NAME:LxWxH" (mm) for another box.
// Errc::kInvalidArgument naming the entry and the known names.
Expected<std::vector<ModelConfig>> modelsFromNames(const std::vector<std::string>& names);

class CellSimulator {
 public:
  // Errc::kInvalidArgument for an image smaller than 160x128, or a model whose footprint
  // does not fit the pallet.
  static Expected<CellSimulator> create(SimulatorOptions options);
  CellSimulator(CellSimulator&&) noexcept;
  CellSimulator& operator=(CellSimulator&&) noexcept;
  ~CellSimulator();

  const SimulatorOptions& options() const;
  const StereoCalibration& calibration() const;
  const std::vector<ModelConfig>& models() const;
  const Rig& rig() const;
  const cv::Mat& pattern() const;  // the projector slide (CV_8U, 0/255 per cell)
  // `range:` parameters that cover the depths from the floor to the highest possible stack
  // at the default range width (320 px), for stereoRectify with alpha 1 and -1, with 10 %
  // margin on either side.
  RangeParams rangeParams() const;
  // cell.yaml text: calibration, models, range; loadable by loadCellConfig.
  std::string cellYaml(const std::string& calibrationFile = "stereo.yaml") const;

  // Scene `index` of the dataset (random, from the seed and the index).
  SimScene scene(int index) const;
  // A single horizontal surface at `heightMm` (mm above the floor) filling every view, with
  // the projector's dots on it: a known depth everywhere, for range tests.
  SimScene planeScene(double heightMm) const;
  // The pickable boxes of a scene (see the truth convention above).
  std::vector<TruthObject> truth(const SimScene& scene) const;
  // Ground truth for the range image: the surface point seen through the centre of every raw
  // left-image pixel, in left-camera coordinates (mm), CV_32FC3 of the image size.
  cv::Mat surfacePoints(const SimScene& scene) const;

  // Images, meta.json and truth.json of scene `index` / of any scene (custom box lists).
  SceneBundle render(int index) const;
  SceneBundle render(const SimScene& scene, int index = 0) const;

  // stereo.yaml, cell.yaml and scene_0000 ... scene_<count-1> in `dir` (created if missing;
  // the scene directories must not exist yet). Renders two scenes at a time. `progress` (may
  // be empty) is called after each scene from a worker thread.
  Expected<void> writeDataset(const std::filesystem::path& dir, int count,
                              const std::function<void(int done)>& progress = {}) const;

 private:
  struct State;
  explicit CellSimulator(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

// Name of scene directory `index` in a dataset of `count` scenes: scene_0000 (more digits
// when count > 10000).
std::string sceneDirName(int index, int count);

}  // namespace pv::sim
