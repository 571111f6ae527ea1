#include "pipeline/runtime/result_store.h"

namespace pv {

ResultStore::ResultStore(int ringSize) {
  for (int i = 0; i < ringSize; ++i) {
    auto r = std::make_shared<SceneRecord>();
    r->objects.reserve(64);
    r->job.reserve(32);
    r->error.message.reserve(128);
    ring_.push_back(std::move(r));
  }
}

std::shared_ptr<SceneRecord> ResultStore::freeRecord() {
  const std::shared_ptr<const SceneRecord> cur = latest();
  for (std::size_t k = 0; k < ring_.size(); ++k) {
    std::shared_ptr<SceneRecord>& r = ring_[(next_ + k) % ring_.size()];
    // Only the ring holds r (cur is not r): no reader has it, and none can get it anymore.
    if (r.get() != cur.get() && r.use_count() == 1) {
      next_ = (next_ + k + 1) % ring_.size();
      return r;
    }
  }
  // Every record is held by a reader: replace one slot of the ring with a fresh record; the
  // readers keep the old one alive as long as they need it.
  extra_.fetch_add(1, std::memory_order_relaxed);
  if (ring_[next_].get() == cur.get()) next_ = (next_ + 1) % ring_.size();
  ring_[next_] = std::make_shared<SceneRecord>();
  const std::size_t i = next_;
  next_ = (next_ + 1) % ring_.size();
  return ring_[i];
}

std::shared_ptr<const SceneRecord> ResultStore::waitFor(std::uint64_t id,
                                                         std::chrono::steady_clock::time_point deadline) {
  std::unique_lock lock(waitMutex_);
  const std::uint64_t wakes = wakes_;
  published_.wait_until(lock, deadline, [&] {
    auto r = latest();
    return (r && r->sceneId >= id) || wakes_ != wakes;
  });
  return latest();
}

void ResultStore::wake() {
  {
    std::lock_guard lock(waitMutex_);
    ++wakes_;
  }
  published_.notify_all();
}

}  // namespace pv
