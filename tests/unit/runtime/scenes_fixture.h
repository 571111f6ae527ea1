#pragma once
// Tiny replay scenes for the runtime tests: scene k has constant images, left = 10k+1,
// right = 10k+2, gray = 10k+3, so every result tells which images it was computed from.

#include <unistd.h>

#include <filesystem>
#include <string>

#include "drivers/camera.h"
#include "pipeline/runtime/stages.h"
#include "pipeline/scene_bundle.h"

namespace pv::test {

inline std::filesystem::path makeScenes(const std::string& name, int count, cv::Size size = {64, 48}) {
  const auto dir = std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  for (int k = 0; k < count; ++k) {
    SceneBundle b;
    b.left = cv::Mat(size, CV_8UC1, cv::Scalar(10 * k + 1));
    b.right = cv::Mat(size, CV_8UC1, cv::Scalar(10 * k + 2));
    b.gray = cv::Mat(size, CV_8UC1, cv::Scalar(10 * k + 3));
    char sub[32];
    std::snprintf(sub, sizeof sub, "scene_%03d", k);
    if (!saveSceneBundle(dir / sub, b)) return {};
  }
  return dir;
}

inline CameraConfig replayConfig(const std::filesystem::path& dir) {
  CameraConfig c;
  c.driver = "replay";
  c.id = dir.string();
  c.frameTimeoutMs = 500;
  return c;
}

// Stages that read the images back into one detection: x = left, y = right, z = gray pixel.
// They allocate nothing (the detection vector keeps its capacity, "marker" fits in SSO).
class MarkerStages final : public SceneStages {
 public:
  explicit MarkerStages(std::string job = "default") : SceneStages(std::move(job)) {}
  Expected<void> range(SceneSlot& s) override {
    l_ = s.left.at<std::uint8_t>(0, 0);
    r_ = s.right.at<std::uint8_t>(0, 0);
    return {};
  }
  Expected<void> extract(SceneSlot& s) override {
    s.candidates.clear();
    s.candidates.push_back(Candidate{0, double(l_), double(r_), 0, 0, 1});
    return {};
  }
  Expected<void> position(SceneSlot& s) override {
    s.objects.clear();
    const Candidate& c = s.candidates.front();
    Detection d;
    d.model = "marker";
    d.x = c.x;
    d.y = c.y;
    d.z = s.gray.at<std::uint8_t>(0, 0);
    d.score = 1;
    s.objects.push_back(d);
    return {};
  }

 private:
  int l_ = 0, r_ = 0;  // range thread only: handed to extract through the slot's candidates
};

}  // namespace pv::test
