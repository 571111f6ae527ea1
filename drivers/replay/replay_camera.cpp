// Replay back-end: serves a directory of scene bundles, or of single images, as one camera.
//
// The directory is one bundle (left.png, right.png, gray.png; or gray.png alone), or holds
// bundles as sub-directories, or else single images (*.png, *.pgm, *.tif, *.tiff, *.bmp,
// *.jpg) as files; served in name order and looping. A single image, like a bundle with gray.png
// only, is a gray-only scene: the projector-off image of one camera (2-D sorting cell).
// The role comes from the camera's name: "left" serves left.png under the projector and
// gray.png without it; "right" serves right.png (a right camera has no gray image in the
// bundle contract, and no gray-only scene). A trigger moves on to the next scene, except a
// projector-off trigger right after a projector-on one: that is the gray image of the same
// scene. So the stereo sequence (on, off) and the 2-D sequence (off only) both step one
// scene per scene, and the two roles stay in step as long as both are triggered with the
// pattern for every scene, which is what the scene sequence does.
//
// All images are decoded at open(): grab() then hands out views of memory that does not
// change, and the steady state allocates nothing.
//
// Fault injection for tests of the watchdog: while a file named STALL exists in the replay
// directory, grab() does not return (it checks again every 20 ms), the way a driver stuck in
// the kernel would hang the acquisition thread. Removing the file lets it go on. An empty
// file hangs every replay camera; otherwise only the cameras whose role (left, right) is
// one of the file's words hang.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <sstream>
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
    std::vector<fs::path> scenes, images;  // bundle directories; single image files
    if (isBundle(dir)) {
      scenes.push_back(dir);
    } else {
      for (const auto& e : fs::directory_iterator(dir, ec)) {
        if (e.is_directory() && isBundle(e.path())) scenes.push_back(e.path());
        else if (e.is_regular_file() && isImage(e.path())) images.push_back(e.path());
      }
      if (scenes.empty()) scenes = std::move(images);  // beside bundles, loose images are not scenes
      std::sort(scenes.begin(), scenes.end());
    }
    if (scenes.empty())
      return fail(Errc::kCamera, name() + " replay camera: no scene bundle (a directory with left.png or gray.png) " +
                                     "and no image file in " + dir.string());
    const bool left = name() != "right";
    on_.clear();
    off_.clear();
    for (const auto& s : scenes) {
      auto ok = left ? loadLeft(s) : loadRight(s);
      if (!ok) return fail(Errc::kCamera, name() + " replay camera: " + ok.error().message);
    }
    spdlog::info("{} replay camera: {} scenes from {}", name(), scenes.size(), dir.string());
    stallFile_ = (dir / "STALL").string();
    scene_ = -1;
    lastOn_ = false;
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
    if (stalled()) {
      spdlog::warn("{} replay camera: {} exists: grab() hangs until it is removed", name(), stallFile_);
      while (stalled()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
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
    if (p.projectorOn || !lastOn_ || scene_ < 0) scene_ = (scene_ + 1) % static_cast<int>(on_.size());
    lastOn_ = p.projectorOn;
    Frame f;
    f.image = p.projectorOn ? on_[static_cast<size_t>(scene_)] : off_[static_cast<size_t>(scene_)];
    if (f.image.empty()) {
      countFailed();
      return fail(Errc::kCamera, name() + " replay camera: scene " + std::to_string(scene_) +
                                     " is a gray image only; a job that needs the stereo pair cannot run on it");
    }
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

  static bool isBundle(const fs::path& d) { return fs::exists(d / "left.png") || fs::exists(d / "gray.png"); }
  static bool isImage(const fs::path& f) {
    std::string ext = f.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    return ext == ".png" || ext == ".pgm" || ext == ".tif" || ext == ".tiff" || ext == ".bmp" || ext == ".jpg" ||
           ext == ".jpeg";
  }

  // Left role: the pattern image (empty for a gray-only scene) and the projector-off image.
  Expected<void> loadLeft(const fs::path& s) {
    const bool single = !fs::is_directory(s);
    cv::Mat on;
    if (!single && fs::exists(s / "left.png")) {
      auto img = readMonoImage(s / "left.png");
      if (!img) return std::unexpected(img.error());
      on = *img;
    }
    auto off = readMonoImage(single ? s : s / "gray.png");
    if (!off) return std::unexpected(off.error());
    on_.push_back(on);
    off_.push_back(*off);
    return {};
  }

  // Right role: right.png, under the projector only.
  Expected<void> loadRight(const fs::path& s) {
    if (!fs::is_directory(s) || !fs::exists(s / "left.png"))
      return fail(Errc::kCamera, s.string() + " is a gray image only (one camera): no right image to serve");
    auto on = readMonoImage(s / "right.png");
    if (!on) return std::unexpected(on.error());
    on_.push_back(*on);
    off_.push_back(*on);
    return {};
  }

  std::vector<cv::Mat> on_, off_;  // per scene: pattern image (empty: gray only), projector-off image
  std::string stallFile_;          // fault injection, see the top of the file

  // Whether the STALL file exists and names this camera (or names none).
  bool stalled() const {
    if (::access(stallFile_.c_str(), F_OK) != 0) return false;
    auto text = readTextFile(stallFile_);
    if (!text) return true;  // it exists but cannot be read (being written): hang
    std::istringstream words(*text);
    bool any = false;
    for (std::string w; words >> w;) {
      if (w == name()) return true;
      any = true;
    }
    return !any;
  }
  int scene_ = -1;
  bool lastOn_ = false;            // the previous trigger was under the projector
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
