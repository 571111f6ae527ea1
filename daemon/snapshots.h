#pragma once
// The snapshot directory: scene bundles saved on SNAPSHOT, FAILED and automatically for
// scenes whose computation failed. Each is a directory
// "<UTC time>_s<scene id>_<kind>[_<tag>]" holding left/right/gray.png and meta.json (scene
// id, tag, kind, job, capture and save times, error, detections), written atomically by
// saveSceneBundle, so `pickvision detect` can replay it. After each save the oldest bundles
// are removed until both the count and the disk-use bounds hold.

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "pipeline/scene_bundle.h"

namespace pv {

class SnapshotStore {
 public:
  SnapshotStore(std::filesystem::path dir, int maxCount, std::uint64_t maxBytes);

  // kind: "snapshot", "failed" (robot reported a failed pick) or "error" (automatic).
  // `tag` is sanitised for the directory name and kept verbatim in meta.json. Thread-safe.
  Expected<std::filesystem::path> save(SceneBundle bundle, std::uint64_t sceneId, const std::string& kind,
                                       const std::string& tag, nlohmann::json meta);

  void setLimits(int maxCount, std::uint64_t maxBytes);
  const std::filesystem::path& dir() const { return dir_; }

 private:
  void pruneLocked();

  std::filesystem::path dir_;
  int maxCount_;
  std::uint64_t maxBytes_;
  std::mutex mutex_;
};

}  // namespace pv
