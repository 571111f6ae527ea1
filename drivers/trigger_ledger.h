#pragma once
// Which trigger a frame answers: the bookkeeping the Aravis and V4L2 back-ends share. Pure
// logic, no clocks, no allocation.
//
// Each trigger is recorded with the (host monotonic) time it was issued. A frame that
// started at time t answers the oldest recorded trigger issued before t; a frame that started
// before the oldest trigger was issued answers none (it is not an exposure we asked for). A
// gap in the device's frame ids answers one trigger per missing frame, and a trigger whose
// frame is overdue is expired, so that a lost frame never shifts the tags of later ones.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

namespace pv {

struct TriggerTag {
  std::uint64_t triggerId = 0;
  bool projectorOn = false;
  std::int64_t issuedNs = 0;
};

class TriggerLedger {
 public:
  static constexpr std::size_t kCapacity = 16;
  // A jump in frame ids beyond this is a counter restart, not lost frames.
  static constexpr std::uint64_t kMaxFrameIdGap = 1000;

  void clear();
  // Records a trigger; when kCapacity are waiting, the oldest is forgotten.
  void issue(std::uint64_t triggerId, bool projectorOn, std::int64_t issuedNs);
  // Forgets the newest trigger (its trigger command failed).
  void retract();
  // The trigger a frame that started at `startNs` answers, removed from the ledger.
  std::optional<TriggerTag> answer(std::int64_t startNs);
  // Notes the device's frame id of a frame that started at `startNs` (before answer()).
  // Returns the number of frames missing since the previous id (GigE Vision ids are 16-bit
  // and wrap from 65535 to 1) and answers one trigger per missing frame.
  std::uint64_t noteFrameId(std::uint64_t frameId, std::int64_t startNs);
  // Expires the oldest trigger if it was issued at or before `dueNs`; true if one was.
  bool expire(std::int64_t dueNs);

  std::size_t waiting() const { return size_; }
  const TriggerTag* oldest() const { return size_ ? &tags_[head_] : nullptr; }

 private:
  void popOldest();

  std::array<TriggerTag, kCapacity> tags_{};
  std::size_t head_ = 0, size_ = 0;
  bool haveFrameId_ = false;
  std::uint64_t lastFrameId_ = 0;
};

}  // namespace pv
