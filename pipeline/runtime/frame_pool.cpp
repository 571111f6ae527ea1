#include "pipeline/runtime/frame_pool.h"

namespace pv {

FramePool::FramePool(int size, cv::Size imageSize, int type) : slots_(static_cast<size_t>(size)) {
  free_.reserve(slots_.size());
  for (int i = size - 1; i >= 0; --i) {
    SceneSlot& s = slots_[static_cast<size_t>(i)];
    s.index = i;
    if (!imageSize.empty()) {
      s.left.create(imageSize, type);
      s.right.create(imageSize, type);
      s.gray.create(imageSize, type);
    }
    // The depalletize job tries at most 64 candidates in each of its 4 rounds; a scene within
    // these sizes allocates nothing, whichever slot it lands in.
    s.candidates.reserve(256);
    s.objects.reserve(64);
    free_.push_back(i);
  }
}

SceneSlot* FramePool::acquire(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!freed_.wait_for(lock, timeout, [&] { return !free_.empty(); })) {
    ++exhausted_;
    return nullptr;
  }
  const int i = free_.back();
  free_.pop_back();
  SceneSlot* s = &slots_[static_cast<size_t>(i)];
  s->reset();
  return s;
}

void FramePool::release(SceneSlot* slot) {
  if (!slot) return;
  slot->stages.reset();  // a reloaded job's old stages die with their last scene
  {
    std::lock_guard lock(mutex_);
    free_.push_back(slot->index);
  }
  freed_.notify_one();
}

int FramePool::freeCount() const {
  std::lock_guard lock(mutex_);
  return static_cast<int>(free_.size());
}

std::uint64_t FramePool::exhausted() const {
  std::lock_guard lock(mutex_);
  return exhausted_;
}

}  // namespace pv
