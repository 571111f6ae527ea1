#include "tools/gvsim/scene_sequence.h"

#include <algorithm>

#include "pipeline/scene_bundle.h"

namespace pv::gvsim {
namespace fs = std::filesystem;

Expected<std::vector<SceneImages>> loadScenes(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return fail(Errc::kNotFound, "--scenes " + dir.string() + " is not a directory");
  std::vector<fs::path> dirs;
  if (fs::exists(dir / "left.png")) {
    dirs.push_back(dir);
  } else {
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.is_directory() && fs::exists(e.path() / "left.png")) dirs.push_back(e.path());
    std::sort(dirs.begin(), dirs.end());
  }
  if (dirs.empty()) return fail(Errc::kNotFound, "--scenes " + dir.string() + " holds no scene bundle (left.png)");
  std::vector<SceneImages> scenes;
  for (const auto& d : dirs) {
    auto b = loadSceneBundle(d);
    if (!b) return std::unexpected(b.error());
    if (!scenes.empty() && (b->left.size() != scenes.front().left.size() || b->left.type() != scenes.front().left.type()))
      return fail(Errc::kParse, "scene " + d.string() + " differs in image size or depth from " +
                                    scenes.front().dir.string());
    scenes.push_back({d, b->left, b->right, b->gray});
  }
  return scenes;
}

SceneSequence::SceneSequence(std::vector<SceneImages> scenes, Role role, int framesPerScene)
    : scenes_(std::move(scenes)), role_(role), framesPerScene_(std::max(1, framesPerScene)) {}

const cv::Mat& SceneSequence::next(bool haveCoil, bool coilOn, bool offSinceLast) {
  bool pattern = true;
  if (haveCoil) {
    if (coilOn && (!lastOn_ || offSinceLast)) {
      if (sawOn_) index_ = (index_ + 1) % scenes_.size();
      sawOn_ = true;
    }
    lastOn_ = coilOn;
    pattern = coilOn;
  } else {
    if (frameInScene_ == framesPerScene_) {
      frameInScene_ = 0;
      index_ = (index_ + 1) % scenes_.size();
    }
    pattern = frameInScene_ == 0;
    ++frameInScene_;
  }
  const SceneImages& s = scenes_[index_];
  if (role_ == Role::kRight) return s.right;
  return pattern ? s.left : s.gray;
}

}  // namespace pv::gvsim
