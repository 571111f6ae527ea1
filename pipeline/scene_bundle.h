#pragma once
// The scene bundle (DESIGN.md §3, a contract): a directory with left.png, right.png
// (projector on, raw), gray.png (left camera, projector off), optional meta.json and
// truth.json.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "common/error.h"

namespace pv {

struct TruthObject {
  std::string model;
  double x = 0, y = 0, z = 0, rz = 0;
};

struct SceneBundle {
  cv::Mat left, right, gray;                // CV_8UC1 or CV_16UC1
  std::optional<nlohmann::json> meta;       // meta.json as read
  std::optional<std::vector<TruthObject>> truth;
};

// Errors name the directory and the file that is missing or unreadable, and report images
// whose sizes differ.
Expected<SceneBundle> loadSceneBundle(const std::filesystem::path& dir);

// Writes into a temporary sibling directory and renames it onto `dir`, so a reader never
// sees half a bundle. `dir` must not exist yet. Empty left and right images are left out
// (a 2-D sorting scene of one camera is gray.png only).
Expected<void> saveSceneBundle(const std::filesystem::path& dir, const SceneBundle& bundle);

nlohmann::json truthToJson(const std::vector<TruthObject>& truth);
Expected<std::vector<TruthObject>> truthFromJson(const nlohmann::json& j, const std::string& what);

}  // namespace pv
