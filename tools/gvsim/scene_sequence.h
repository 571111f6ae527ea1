#pragma once
// Which image the simulated camera serves for each frame: pure logic over the loaded scene
// bundles, no camera, no network.
//
// With the projector coil (--io): the scene advances on every switch-on of the coil but the
// first; while the coil is on, the left role serves left.png and the right role right.png;
// while it is off, the left role serves gray.png and the right role right.png (a bundle has
// no unpatterned right image). This follows the daemon's sequence for one scene: projector
// on, stereo grab, projector off, gray grab.
// Without the coil: the scene advances every `framesPerScene` frames; frame k of a scene
// serves left.png (k = 0) then gray.png (k >= 1) for the left role, right.png for the right.

#include <cstddef>
#include <filesystem>
#include <vector>

#include <opencv2/core.hpp>

#include "common/error.h"

namespace pv::gvsim {

enum class Role { kLeft, kRight };

struct SceneImages {
  std::filesystem::path dir;
  cv::Mat left, right, gray;  // CV_8UC1 or CV_16UC1, one size for all scenes
};

// DIR holds scene bundles in sub-directories (taken in name order), or is one bundle itself.
// Errors name the directory and the bundle that is malformed or differs in size.
Expected<std::vector<SceneImages>> loadScenes(const std::filesystem::path& dir);

class SceneSequence {
 public:
  SceneSequence(std::vector<SceneImages> scenes, Role role, int framesPerScene);

  // The image of the next frame. `haveCoil` says whether the coil is read (--io); `coilOn`
  // is its state at this exposure; `offSinceLast` whether the coil was seen off at any time
  // since the previous exposure (a camera that is not triggered while the projector is off,
  // the right one, still has to see the scene change).
  const cv::Mat& next(bool haveCoil, bool coilOn, bool offSinceLast = false);
  std::size_t sceneIndex() const { return index_; }
  cv::Size size() const { return scenes_.front().left.size(); }
  int type() const { return scenes_.front().left.type(); }

 private:
  std::vector<SceneImages> scenes_;
  Role role_;
  int framesPerScene_;
  std::size_t index_ = 0;
  int frameInScene_ = 0;
  bool sawOn_ = false, lastOn_ = false;
};

}  // namespace pv::gvsim
