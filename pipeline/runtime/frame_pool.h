#pragma once
// The preallocated pool of scene slots. acquire() hands out a free slot (waiting up to a
// timeout when every slot is in flight: back-pressure on TRIGGER), release() returns it.
// Any thread may call either; a small mutex guards the free list (it is taken twice per
// scene, never while a stage computes). Neither call allocates.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <vector>

#include "pipeline/runtime/scene_slot.h"

namespace pv {

class FramePool {
 public:
  // `size` slots; when imageSize is not empty the three images of each slot are allocated
  // now with `type` (CV_8UC1 / CV_16UC1); otherwise on the first scene.
  FramePool(int size, cv::Size imageSize, int type);

  // nullptr when no slot became free within `timeout`.
  SceneSlot* acquire(std::chrono::milliseconds timeout);
  void release(SceneSlot* slot);

  int size() const { return static_cast<int>(slots_.size()); }
  int freeCount() const;
  std::uint64_t exhausted() const;  // acquire() calls that timed out

 private:
  std::vector<SceneSlot> slots_;
  mutable std::mutex mutex_;
  std::condition_variable freed_;
  std::vector<int> free_;  // stack of free indices, capacity reserved up front
  std::uint64_t exhausted_ = 0;
};

}  // namespace pv
