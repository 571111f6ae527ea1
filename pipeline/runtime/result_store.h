#pragma once
// The latest finished scene, published by the pipeline and read by the servers.
//
// Readers never lock: latest() is one load of an std::atomic<std::shared_ptr<const
// SceneRecord>>. The writer reuses a ring of preallocated records: a record is refilled
// only when nobody but the ring holds it (use_count() == 1) and it is not the current one,
// so a reader's record never changes under it and publishing allocates nothing once the
// records' vectors have grown to the scene size. Waiters (GET while the scene is computed)
// sleep on a condition variable that publish() notifies.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/error.h"
#include "pipeline/scene.h"

namespace pv {

struct SceneRecord {
  std::uint64_t sceneId = 0;
  std::string job;
  bool ok = false;
  Error error;                          // when !ok
  std::vector<Detection> objects;       // pick order
  StageTimes timing;
  int candidates = 0;
  std::chrono::steady_clock::time_point triggered{}, captured{}, done{};
  std::int64_t captureWallNs = 0;
};

class ResultStore {
 public:
  explicit ResultStore(int ringSize = 8);

  // Writer side (one thread at a time). `fill` writes the record in place; it must assign
  // every field it cares about (records are reused). Notifies waiters.
  template <class Fill>
  void publish(Fill&& fill) {
    std::shared_ptr<SceneRecord> r = freeRecord();
    fill(*r);
    current_.store(std::shared_ptr<const SceneRecord>(r), std::memory_order_release);
    {
      std::lock_guard lock(waitMutex_);  // orders the store before a waiter's predicate check
    }
    published_.notify_all();
  }

  // Any thread, lock-free. nullptr before the first scene.
  std::shared_ptr<const SceneRecord> latest() const { return current_.load(std::memory_order_acquire); }

  // Waits until a record with sceneId >= id is published, or the deadline passes, or
  // wake() is called. Returns latest() either way.
  std::shared_ptr<const SceneRecord> waitFor(std::uint64_t id, std::chrono::steady_clock::time_point deadline);
  // Wakes every waiter (shutdown, or a newer trigger that changes what they wait for).
  void wake();

  std::uint64_t extraAllocations() const { return extra_.load(std::memory_order_relaxed); }

 private:
  std::shared_ptr<SceneRecord> freeRecord();

  std::vector<std::shared_ptr<SceneRecord>> ring_;
  std::size_t next_ = 0;
  std::atomic<std::shared_ptr<const SceneRecord>> current_;
  std::atomic<std::uint64_t> extra_{0};  // ring exhausted by readers holding records: allocated
  std::mutex waitMutex_;
  std::condition_variable published_;
  std::uint64_t wakes_ = 0;
};

}  // namespace pv
