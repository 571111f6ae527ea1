#pragma once
// The live pipeline of pickvisiond (DESIGN.md §2):
//
//   capture() caller ──cmd──> acquisition thread (left)  ──frame──> capture() caller
//                     ──cmd──> acquisition thread (right) ──frame──┘   (pairing)
//   capture() ──[slot]──> range thread ──[slot]──> extraction thread ──[slot]──> positioning
//   thread ──> ResultStore (+ retained images of the latest scene, failed-scene hook)
//
// capture() runs the scene sequence on the calling server thread (projector on, settle,
// trigger both cameras, pair by trigger id and timestamp, projector off, settle, gray grab
// from the left camera) and returns once the images are in; the three stages then compute
// while the robot moves. Captures are serialized: a second caller gets Errc::kBusy.
// A job whose stages do not need the stereo pair (SceneStages::needsStereo(), 2-D sorting)
// gets the gray grab from the left camera only, with the projector off (switched off first
// only when its state is unknown: before any scene, or after a failed write), no pairing. A
// pipeline built without a right camera (a single-camera cell) runs only such jobs.
//
// Queues (SpscQueue) and their full policies:
//   commands to a camera     capacity 4   reject-newest  (the scene fails with CAMERA)
//   frames from a camera     capacity 8   reject-newest  (the capture times out: CAMERA)
//   capture -> range         pool size    reject-newest  (the scene is dropped: BUSY)
//   range -> extract         pool size    block 1 s, then drop (BUSY)
//   extract -> position      pool size    block 1 s, then drop (BUSY)
// A slot is in at most one queue, so with queues as large as the pool the stage edges fill
// only if a stage stalls; a full pool makes capture() wait up to slotWait, then kBusy.

#include <array>
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/error.h"
#include "drivers/camera.h"
#include "drivers/pairing.h"
#include "drivers/io/projector.h"
#include "pipeline/runtime/frame_pool.h"
#include "pipeline/runtime/result_store.h"
#include "pipeline/runtime/spsc_queue.h"
#include "pipeline/runtime/stages.h"
#include "pipeline/scene_bundle.h"

namespace pv {

struct PipelineOptions {
  int poolSize = 6;
  cv::Size imageSize;              // preallocate the pool's images (empty: on first scene)
  int imageType = CV_8UC1;
  int settleOnMs = 20;
  int settleOffMs = 10;
  int pairToleranceUs = 5000;
  // Off for the replay back-end: its two roles are one synchronous source, and the time
  // stamps only say when each acquisition thread got to run.
  bool checkPairSkew = true;
  std::chrono::milliseconds frameTimeout{2000};
  std::chrono::milliseconds slotWait{2000};
  std::chrono::milliseconds reconnectBackoff{1000};  // between reopen attempts of a lost camera
};

struct LatencyStats {
  std::uint64_t count = 0;
  double lastMs = 0, meanMs = 0, maxMs = 0;
};

struct PipelineStats {
  std::uint64_t captured = 0;       // scenes whose images came in
  std::uint64_t captureFailed = 0;  // scenes failed in capture (camera, projector)
  std::uint64_t completed = 0;      // scenes computed without error
  std::uint64_t failed = 0;         // scenes that ended with an error (any stage)
  std::uint64_t dropped = 0;        // scenes dropped at a full queue
  std::uint64_t staleFrames = 0;    // frames of an earlier trigger discarded by pairing
  std::uint64_t lastPairSkewUs = 0;
  PairingStats pairing;
  LatencyStats capture, range, extract, position, cycle;  // cycle: trigger to poses
  std::array<std::pair<const char*, QueueStats>, 7> queues{};
  CameraStats left, right;
  ProjectorStats projector;
  int freeSlots = 0;
  std::uint64_t poolExhausted = 0;
};

class Pipeline {
 public:
  // Called on the positioning thread for every failed scene that has images (for automatic
  // snapshots); it must be quick: copy what it needs and return.
  using FailedSceneHook = std::function<void(const SceneSlot&)>;

  // `right` may be null: a single-camera cell (gray-only jobs; a stereo job's capture fails
  // with Errc::kJob).
  Pipeline(std::unique_ptr<Camera> left, std::unique_ptr<Camera> right, Projector& projector, ResultStore& results,
           PipelineOptions options);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  // Opens and starts the cameras, then the threads. Errc::kCamera naming the camera.
  Expected<void> start();
  // Refuses new captures, lets the scenes in flight finish (published to the ResultStore),
  // joins every thread and closes the cameras. Idempotent.
  void stop();

  // Any thread. Captures one scene computed with `stages`; returns its id once the images
  // are in. Errors: kBusy (another capture under way, or no free slot), kCamera,
  // kProjector, kState (stopping). A scene whose capture failed still gets an id and a
  // failed record in the ResultStore, so a GET after a failed TRIGGER reports the error
  // instead of an older scene's objects.
  Expected<std::uint64_t> capture(std::shared_ptr<SceneStages> stages);

  std::uint64_t lastSceneId() const { return lastSceneId_.load(std::memory_order_acquire); }
  bool capturing() const { return capturing_.load(std::memory_order_acquire); }
  // True when every pipeline thread came back to its loop within `window` (watchdog).
  bool healthy(std::chrono::milliseconds window) const;
  // The names of the pipeline threads that have not come back within `window`, comma
  // separated ("pv-acq-left", "pv-acq-right", "pv-range", "pv-extract", "pv-position");
  // empty if none.
  std::string stalledThreads(std::chrono::milliseconds window) const;
  PipelineStats stats() const;
  // Copies of the images of the latest finished scene, when it is `sceneId`; kNotFound else.
  // A gray-only scene's bundle has empty left and right images.
  Expected<SceneBundle> imagesOf(std::uint64_t sceneId) const;
  bool hasRightCamera() const { return workers_[1] != nullptr; }

  void setFailedSceneHook(FailedSceneHook hook);
  void setSettleTimes(int onMs, int offMs);

 private:
  struct CameraCommand {
    std::uint64_t triggerId = 0;
    bool projectorOn = false;
  };
  struct CameraReply {
    std::uint64_t triggerId = 0;
    Errc code = Errc::kOk;
    cv::Mat image;  // view of the camera's buffer, valid until its next grab
    std::int64_t timestampNs = 0;
    std::array<char, 200> message{};
  };
  struct Worker;
  struct Latency;

  Expected<void> runSequence(SceneSlot& slot);
  Expected<void> exposeAndWait(std::uint64_t tid, bool projectorOn, bool withRight, SceneSlot& slot);
  void cameraLoop(Worker& w);
  void stageLoop(int stage);
  void finishScene(SceneSlot& slot);
  void dropScene(SceneSlot& slot, const char* edge);
  void publish(const SceneSlot& slot);
  void beat(int thread);

  PipelineOptions options_;
  Projector& projector_;
  ResultStore& results_;
  FramePool pool_;
  FramePairer pairer_;  // capture thread only (under captureMutex_)
  mutable std::mutex pairingMutex_;
  PairingStats pairingStats_;  // copy of pairer_.stats() for readers
  std::unique_ptr<Worker> workers_[2];
  SpscQueue<SceneSlot*> toRange_, toExtract_, toPosition_;
  std::thread stageThreads_[3];
  std::atomic<std::int64_t> heartbeats_[5];  // left, right, range, extract, position

  std::mutex captureMutex_;
  std::atomic<bool> capturing_{false}, stopping_{false}, running_{false}, started_{false};
  std::atomic<std::uint64_t> lastSceneId_{0};
  std::uint64_t nextTriggerId_ = 0;
  bool projectorKnownOff_ = false;  // the last coil write switched it off (under captureMutex_)
  std::atomic<int> settleOnMs_, settleOffMs_;

  std::mutex publishMutex_;
  mutable std::mutex retainMutex_;
  SceneSlot* retained_ = nullptr;  // latest finished scene, kept for SNAPSHOT
  std::mutex hookMutex_;
  FailedSceneHook failedHook_;

  std::unique_ptr<Latency> latency_;
  std::atomic<std::uint64_t> captured_{0}, captureFailed_{0}, completed_{0}, failed_{0}, dropped_{0}, stale_{0},
      skewUs_{0};
};

}  // namespace pv
