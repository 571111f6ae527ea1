#pragma once
// The camera contract. One class for every back-end (aravis/, v4l2/, replay/): the public
// calls are non-virtual, check the state machine and keep the statistics; back-ends fill the
// protected hooks. State machine (checked at the top of every public call):
//
//   Closed --open--> Open --start--> Streaming --stop--> Open --close--> Closed
//                      ^                 |
//                      +---- (lost) -----+   a lost device goes to Lost; reopen() retries
//
// Threading: open/start/stop/close on the owner's thread; trigger() and grab() on the
// camera's acquisition thread only (Aravis is not thread-safe beyond push/pop). stats()
// and state() may be read from any thread.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "config/camera_config.h"

namespace pv {

enum class CameraState { kClosed, kOpen, kStreaming, kLost };

// A grabbed frame. `image` views a buffer of the back-end's pool (no copy); it is valid until
// the next grab() on the same camera, or until release(). Copy it out to keep it.
struct Frame {
  cv::Mat image;                  // CV_8UC1 or CV_16UC1
  std::uint64_t sequence = 0;     // the device's frame counter (gaps = dropped frames)
  std::uint64_t triggerId = 0;    // the trigger() this frame answers; 0 in free run
  std::int64_t timestampNs = 0;   // CLOCK_MONOTONIC of the exposure (host clock)
  bool projectorOn = false;       // what the scene sequence commanded when it triggered
};

struct CameraStats {
  std::uint64_t completed = 0;
  std::uint64_t failed = 0;       // incomplete/corrupt buffers dropped
  std::uint64_t timeouts = 0;
  std::uint64_t dropped = 0;      // sequence gaps
  std::uint64_t reconnects = 0;
  std::uint64_t resent = 0;       // packets resent (GigE)
  std::uint64_t underruns = 0;    // frames lost because no buffer of the pool was free
  std::uint64_t missingPackets = 0;  // packets that never arrived, even after resend (GigE)
};

class Camera {
 public:
  virtual ~Camera() = default;
  Camera(const Camera&) = delete;
  Camera& operator=(const Camera&) = delete;

  Expected<void> open();
  Expected<void> start();
  // Software trigger of one exposure, tagged with triggerId (> 0) and the projector state
  // the frame will be captured under.
  Expected<void> trigger(std::uint64_t triggerId, bool projectorOn);
  // Waits for the next frame. Errc::kTimeout when none arrives in time (counted),
  // Errc::kCamera when the device is lost (state becomes kLost).
  Expected<Frame> grab(std::chrono::milliseconds timeout);
  Expected<void> stop();
  void close();
  // Lost -> Streaming, when the device answers again.
  Expected<void> reopen();

  CameraState state() const { return state_.load(std::memory_order_acquire); }
  CameraStats stats() const;
  const CameraConfig& config() const { return config_; }
  const std::string& name() const { return name_; }  // "left" / "right"

 protected:
  Camera(std::string name, CameraConfig config) : name_(std::move(name)), config_(std::move(config)) {}

  virtual Expected<void> doOpen() = 0;
  virtual Expected<void> doStart() = 0;
  virtual Expected<void> doTrigger(std::uint64_t triggerId, bool projectorOn) = 0;
  virtual Expected<Frame> doGrab(std::chrono::milliseconds timeout) = 0;
  virtual void doStop() = 0;
  virtual void doClose() = 0;

  // Back-ends count what only they can see.
  void countFailed() { failed_.fetch_add(1, std::memory_order_relaxed); }
  void countDropped(std::uint64_t n) { dropped_.fetch_add(n, std::memory_order_relaxed); }
  void countResent(std::uint64_t n) { resent_.fetch_add(n, std::memory_order_relaxed); }
  void countUnderruns(std::uint64_t n) { underruns_.fetch_add(n, std::memory_order_relaxed); }
  void countMissingPackets(std::uint64_t n) { missingPackets_.fetch_add(n, std::memory_order_relaxed); }
  void markLost() { state_.store(CameraState::kLost, std::memory_order_release); }

 private:
  Expected<void> requireState(CameraState want, const char* call) const;

  std::string name_;
  CameraConfig config_;
  std::atomic<CameraState> state_{CameraState::kClosed};
  std::atomic<std::uint64_t> completed_{0}, failed_{0}, timeouts_{0}, dropped_{0}, reconnects_{0}, resent_{0},
      underruns_{0}, missingPackets_{0};
};

// Creates the back-end named by config.driver ("aravis", "v4l2", "replay").
// `name` is the role ("left", "right") used in messages and statistics.
Expected<std::unique_ptr<Camera>> createCamera(const std::string& name, const CameraConfig& config);

}  // namespace pv
