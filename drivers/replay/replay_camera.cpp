// Replay back-end: serves a directory of scene bundles as one camera of a stereo pair.
//
// The directory is either one bundle (left.png, right.png, gray.png) or holds bundles as
// sub-directories, served in name order and looping. The role comes from the camera's
// name: "left" serves left.png under the projector and gray.png without it; "right" serves
// right.png (a right camera has no gray image in the bundle contract). Each projector-on
// trigger starts the next scene, so the two roles stay in step as long as both are
// triggered with the pattern for every scene, which is what the scene sequence does.
//
// All images are decoded at open(): grab() then hands out views of memory that does not
// change, and the steady state allocates nothing.
//
// Fault injection for tests of the watchdog: while a file named STALL exists in the replay
// directory, grab() does not return (it checks again every 20 ms), the way a driver stuck in
// the kernel would hang the acquisition thread. Removing the file lets it go on.
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/files.h"
#include "drivers/camera.h"

namespace pv {
namespace {

namespace fs = std::filesystem;

std::int64_t monotonicNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

class ReplayCamera final : public Camera {
 public:
  ReplayCamera(std::string name, CameraConfig config) : Camera(std::move(name), std::move(config)) {}

 protected:
  Expected<void> doOpen() override {
    const fs::path dir(config().id);
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
      return fail(Errc::kCamera, name() + " replay camera: '" + dir.string() + "' is not a directory");
    std::vector<fs::path> scenes;
    if (fs::exists(dir / "left.png")) {
      scenes.push_back(dir);
    } else {
      for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.is_directory() && fs::exists(e.path() / "left.png")) scenes.push_back(e.path());
      std::sort(scenes.begin(), scenes.end());
    }
    if (scenes.empty())
      return fail(Errc::kCamera, name() + " replay camera: no scene bundle (a directory with left.png) in " +
                                     dir.string());
    const bool left = name() != "right";
    on_.clear();
    off_.clear();
    for (const auto& s : scenes) {
      auto on = readMonoImage(s / (left ? "left.png" : "right.png"));
      if (!on) return fail(Errc::kCamera, name() + " replay camera: " + on.error().message);
      auto off = left ? readMonoImage(s / "gray.png") : on;
      if (!off) return fail(Errc::kCamera, name() + " replay camera: " + off.error().message);
      on_.push_back(*on);
      off_.push_back(*off);
    }
    spdlog::info("{} replay camera: {} scenes from {}", name(), scenes.size(), dir.string());
    stallFile_ = (dir / "STALL").string();
    scene_ = -1;
    return {};
  }

  Expected<void> doStart() override {
    pendingCount_ = 0;
    return {};
  }

  Expected<void> doTrigger(std::uint64_t triggerId, bool projectorOn) override {
    if (pendingCount_ == kMaxPending) return fail(Errc::kBusy, name() + " replay camera: too many pending triggers");
    pending_[(pendingHead_ + pendingCount_) % kMaxPending] = Pending{triggerId, projectorOn, monotonicNs()};
    ++pendingCount_;
    return {};
  }

  Expected<Frame> doGrab(std::chrono::milliseconds timeout) override {
    if (::access(stallFile_.c_str(), F_OK) == 0) {
      spdlog::warn("{} replay camera: {} exists: grab() hangs until it is removed", name(), stallFile_);
      while (::access(stallFile_.c_str(), F_OK) == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (pendingCount_ == 0) {
      if (config().trigger != "free") {
        // Nothing was triggered, so nothing can arrive: wait like a camera would.
        std::this_thread::sleep_for(timeout);
        return fail(Errc::kTimeout, name() + " replay camera: no frame within " + std::to_string(timeout.count()) +
                                        " ms (not triggered)");
      }
      doTrigger(0, true);
    }
    const Pending p = pending_[pendingHead_];
    pendingHead_ = (pendingHead_ + 1) % kMaxPending;
    --pendingCount_;
    if (p.projectorOn || scene_ < 0) scene_ = (scene_ + 1) % static_cast<int>(on_.size());
    Frame f;
    f.image = p.projectorOn ? on_[static_cast<size_t>(scene_)] : off_[static_cast<size_t>(scene_)];
    f.sequence = ++sequence_;
    f.triggerId = p.triggerId;
    f.timestampNs = p.timestampNs;
    f.projectorOn = p.projectorOn;
    return f;
  }

  void doStop() override { pendingCount_ = 0; }
  void doClose() override {
    on_.clear();
    off_.clear();
  }

 private:
  struct Pending {
    std::uint64_t triggerId = 0;
    bool projectorOn = false;
    std::int64_t timestampNs = 0;
  };
  static constexpr int kMaxPending = 8;

  std::vector<cv::Mat> on_, off_;  // per scene: pattern image and projector-off image
  std::string stallFile_;          // fault injection, see the top of the file
  int scene_ = -1;
  std::uint64_t sequence_ = 0;
  Pending pending_[kMaxPending];
  int pendingHead_ = 0, pendingCount_ = 0;
};

}  // namespace

Expected<std::unique_ptr<Camera>> createReplayCamera(const std::string& name, const CameraConfig& config) {
  if (config.id.empty()) return fail(Errc::kConfig, name + " replay camera: 'id' must name a directory");
  return std::unique_ptr<Camera>(new ReplayCamera(name, config));
}

}  // namespace pv
