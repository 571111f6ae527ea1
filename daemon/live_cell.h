#pragma once
// The CellService of pickvisiond on the live pipeline: the servers' view of the cell.
//
// "The latest scene" is the scene of the latest TRIGGER (Pipeline::lastSceneId()); a GET
// waits for that scene's record in the ResultStore and never answers with an older one, so
// the results of two scenes are never mixed. The pick cursor (one per cell) restarts with
// every new scene.

#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "daemon/cell_service.h"
#include "daemon/snapshots.h"
#include "pipeline/runtime/pipeline.h"

namespace pv {

// The jobs of one configuration, ready to run (built by the daemon at start and reload).
struct JobSet {
  std::vector<std::string> names;                     // index = the PLC's job number
  std::vector<std::shared_ptr<SceneStages>> stages;   // same order
  std::vector<JobMode> modes;                         // same order
  std::vector<std::string> models;                    // CellConfig::models names (HR16 index)
};

class LiveCell final : public CellService {
 public:
  LiveCell(Pipeline& pipeline, ResultStore& results, SnapshotStore& snapshots, JobSet jobs, bool autoSnapshot);
  ~LiveCell() override;

  // SIGHUP: the new configuration's jobs. The active job stays when it still exists.
  void replaceJobs(JobSet jobs, bool autoSnapshot);
  // SIGTERM: refuses new triggers, gives scenes in flight up to `wait` to finish, then wakes
  // every waiting client (they get kShutdown "the daemon is stopping").
  void shutdown(std::chrono::milliseconds wait);

  Expected<std::uint64_t> trigger(const std::string& job) override;
  Expected<NextObject> next(std::chrono::milliseconds timeout) override;
  Expected<SceneObjects> allObjects(std::chrono::milliseconds timeout) override;
  CellStatus status() const override;
  Expected<std::string> setJob(const std::string& name) override;
  std::vector<std::string> jobNames() const override;
  Expected<std::string> snapshot(const std::string& tag, bool failed) override;
  void resetError() override;

  // Prometheus text exposition of the pipeline statistics (HTTP /metrics).
  std::string metricsText() const;
  // One line for systemd's STATUS=.
  std::string statusLine() const;

 private:
  using RecordPtr = std::shared_ptr<const SceneRecord>;
  Expected<RecordPtr> awaitLatest(std::chrono::milliseconds timeout) const;
  // awaitLatest, and the scene's own error (noted as the last error) when it failed.
  Expected<RecordPtr> awaitSucceeded(std::chrono::milliseconds timeout);
  void noteError(const Error& e) const;
  // HR16: a depalletize job's objects get their index in CellConfig::models; a sort2d job's
  // keep the index of the model in its job file.
  void fixModelIndex(Detection& d, const std::string& job) const;
  void onFailedScene(const SceneSlot& slot);
  void writerLoop();

  Pipeline& pipeline_;
  ResultStore& results_;
  SnapshotStore& snapshots_;

  mutable std::mutex jobsMutex_;
  JobSet jobs_;
  std::size_t active_ = 0;
  bool autoSnapshot_ = true;

  mutable std::mutex cursorMutex_;
  std::uint64_t cursorScene_ = 0;
  std::size_t cursor_ = 0;

  mutable std::mutex errorMutex_;
  mutable Error lastError_{Errc::kOk, {}};
  mutable std::uint64_t errorSeenScene_ = 0;

  std::atomic<bool> stopping_{false}, drained_{false};

  struct PendingSnapshot {
    SceneBundle bundle;
    std::uint64_t sceneId = 0;
    nlohmann::json meta;
  };
  std::mutex writerMutex_;
  std::condition_variable writerWake_;
  std::deque<PendingSnapshot> pending_;
  bool writerStop_ = false;
  std::atomic<std::uint64_t> snapshotsSaved_{0}, snapshotsDropped_{0};
  std::thread writer_;
};

}  // namespace pv
