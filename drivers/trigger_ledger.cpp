#include "drivers/trigger_ledger.h"

namespace pv {

void TriggerLedger::clear() {
  head_ = size_ = 0;
  haveFrameId_ = false;
}

void TriggerLedger::issue(std::uint64_t triggerId, bool projectorOn, std::int64_t issuedNs) {
  if (size_ == kCapacity) popOldest();
  tags_[(head_ + size_) % kCapacity] = {triggerId, projectorOn, issuedNs};
  ++size_;
}

void TriggerLedger::retract() {
  if (size_ > 0) --size_;
}

void TriggerLedger::popOldest() {
  head_ = (head_ + 1) % kCapacity;
  --size_;
}

std::optional<TriggerTag> TriggerLedger::answer(std::int64_t startNs) {
  if (size_ == 0 || tags_[head_].issuedNs > startNs) return std::nullopt;
  const TriggerTag t = tags_[head_];
  popOldest();
  return t;
}

std::uint64_t TriggerLedger::noteFrameId(std::uint64_t frameId, std::int64_t startNs) {
  std::uint64_t gap = 0;
  if (haveFrameId_) {
    if (frameId > lastFrameId_) gap = frameId - lastFrameId_ - 1;
    else if (lastFrameId_ > 65535 - kMaxFrameIdGap && frameId <= kMaxFrameIdGap) gap = (65535 - lastFrameId_) + (frameId - 1);
    if (gap > kMaxFrameIdGap) gap = 0;
  }
  haveFrameId_ = true;
  lastFrameId_ = frameId;
  for (std::uint64_t i = 0; i < gap && size_ > 0; ++i) answer(startNs);
  return gap;
}

bool TriggerLedger::expire(std::int64_t dueNs) {
  if (size_ == 0 || tags_[head_].issuedNs > dueNs) return false;
  popOldest();
  return true;
}

}  // namespace pv
