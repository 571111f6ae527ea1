#pragma once
// A bounded single-producer/single-consumer queue with a stated full policy and counters,
// on moodycamel's BlockingReaderWriterCircularBuffer (Debian's readerwriterqueue): the
// storage is allocated once at construction, push and pop never allocate.
//
// Full policies:
//   kRejectNewest  push() fails at once when full; the item stays with the producer, which
//                  must dispose of it (the scene is failed and counted as dropped).
//   kBlock         push() waits up to `timeout` for room, then fails like kRejectNewest.
// (Drop-oldest is not offered: only the consumer of an SPSC queue may remove items.)
//
// Exactly one thread pushes and one thread pops at a time; threads may take turns when a
// mutex orders them.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>

#include <readerwriterqueue/readerwritercircularbuffer.h>

namespace pv {

enum class FullPolicy { kRejectNewest, kBlock };

struct QueueStats {
  std::uint64_t pushed = 0;
  std::uint64_t rejected = 0;   // pushes refused because the queue was full
  std::size_t highWater = 0;    // the most items seen queued at once
  std::size_t capacity = 0;
};

template <class T>
class SpscQueue {
 public:
  SpscQueue(std::size_t capacity, FullPolicy policy, std::chrono::microseconds blockTimeout = std::chrono::seconds(1))
      : buffer_(capacity), policy_(policy), blockTimeout_(blockTimeout) {}

  // Producer thread. Returns false when the item was not queued (see the policy).
  bool push(const T& item) {
    const bool ok = policy_ == FullPolicy::kBlock ? buffer_.wait_enqueue_timed(item, blockTimeout_)
                                                  : buffer_.try_enqueue(item);
    if (!ok) {
      rejected_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    pushed_.fetch_add(1, std::memory_order_relaxed);
    const std::size_t n = buffer_.size_approx();
    std::size_t hw = highWater_.load(std::memory_order_relaxed);
    while (n > hw && !highWater_.compare_exchange_weak(hw, n, std::memory_order_relaxed)) {
    }
    return true;
  }

  // Consumer thread. Waits up to `timeout` for an item.
  template <class Rep, class Period>
  bool pop(T& out, std::chrono::duration<Rep, Period> timeout) {
    return buffer_.wait_dequeue_timed(out, timeout);
  }
  bool tryPop(T& out) { return buffer_.try_dequeue(out); }

  std::size_t size() const { return buffer_.size_approx(); }
  FullPolicy policy() const { return policy_; }
  QueueStats stats() const {
    return {pushed_.load(std::memory_order_relaxed), rejected_.load(std::memory_order_relaxed),
            highWater_.load(std::memory_order_relaxed), buffer_.max_capacity()};
  }

 private:
  moodycamel::BlockingReaderWriterCircularBuffer<T> buffer_;
  FullPolicy policy_;
  std::chrono::microseconds blockTimeout_;
  std::atomic<std::uint64_t> pushed_{0}, rejected_{0};
  std::atomic<std::size_t> highWater_{0};
};

}  // namespace pv
