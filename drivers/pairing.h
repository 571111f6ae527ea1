#pragma once
// Stereo frame pairing: pure logic, no threads, no clocks, no allocation after construction.
// The acquisition threads offer the tags of the frames each camera delivers; the pairer
// answers with the pair a frame completes and hands back the frames it gives up on, so
// that their owner can return them to its pool.
//
// Triggered mode (both tags carry a trigger id > 0): two frames pair only when they answer
// the same trigger AND their timestamps lie within the tolerance. Frames of two different
// triggers are never paired. Pairs come out in increasing trigger order: when trigger T
// pairs, frames still waiting for older triggers are given up (an older pair would come out
// of order). A frame for a trigger that is already resolved (late, or a duplicate) is given
// up at once. A same-trigger pair whose skew exceeds the tolerance is given up as a whole.
//
// Free run (trigger id 0, e.g. two UVC cameras): a frame pairs with the waiting frame of the
// other camera that is closest in time, if within the tolerance; frames of the other camera
// that are older than this frame by more than the tolerance can no longer pair and are given up.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

namespace pv {

enum class Side { kLeft = 0, kRight = 1 };

// What the pairer needs to know of a frame. `slot` is the owner's handle (a pool index).
struct FrameTag {
  std::uint64_t triggerId = 0;   // 0 = free run
  std::int64_t timestampNs = 0;  // host CLOCK_MONOTONIC (drivers/camera.h)
  std::uint64_t sequence = 0;
  std::uint32_t slot = 0;
};

struct FramePair {
  FrameTag left, right;
  std::int64_t skewNs = 0;  // right minus left
};

struct PairingStats {
  std::uint64_t pairs = 0;
  std::uint64_t unmatched = 0;       // given up without a partner (the other frame was lost)
  std::uint64_t outOfTolerance = 0;  // same trigger, timestamps too far apart (counts frames)
  std::uint64_t late = 0;            // trigger already resolved: late or duplicate frames
  std::int64_t maxAbsSkewNs = 0;
  double sumAbsSkewNs = 0;
};

class FramePairer {
 public:
  static constexpr std::size_t kWindow = 16;  // frames waiting per camera at most

  explicit FramePairer(std::int64_t toleranceNs);

  // Offers one frame. Returns the pair it completes, if any. Then drain given-up frames
  // with popDiscarded().
  std::optional<FramePair> offer(Side side, const FrameTag& tag);
  // The next frame the pairer gave up on, oldest first; false when none is left.
  bool popDiscarded(FrameTag& out);
  // Gives up every waiting frame (e.g. after a camera was lost); drain with popDiscarded().
  void flush();

  std::size_t waiting(Side side) const { return pending_[index(side)].size; }
  const PairingStats& stats() const { return stats_; }
  std::int64_t toleranceNs() const { return toleranceNs_; }

 private:
  struct Ring {  // frames of one camera waiting for a partner, in arrival order
    std::array<FrameTag, kWindow> tags{};
    std::size_t size = 0;
    void erase(std::size_t i);
  };
  static std::size_t index(Side s) { return static_cast<std::size_t>(s); }

  std::optional<FramePair> offerTriggered(std::size_t self, const FrameTag& tag);
  std::optional<FramePair> offerFreeRun(std::size_t self, const FrameTag& tag);
  void store(std::size_t self, const FrameTag& tag);
  void discard(const FrameTag& tag);
  void dropWhere(std::size_t side, bool (*pred)(const FrameTag&, const FrameTag&), const FrameTag& ref);
  FramePair makePair(std::size_t self, const FrameTag& mine, const FrameTag& other);

  std::int64_t toleranceNs_;
  std::array<Ring, 2> pending_{};
  std::uint64_t resolvedTrigger_ = 0;  // highest trigger id paired or given up as a whole
  std::array<FrameTag, 2 * kWindow + 2> discarded_{};
  std::size_t discardedHead_ = 0, discardedSize_ = 0;
  PairingStats stats_;
};

}  // namespace pv
