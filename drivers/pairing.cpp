#include "drivers/pairing.h"

#include <cstdlib>

namespace pv {

void FramePairer::Ring::erase(std::size_t i) {
  for (std::size_t k = i + 1; k < size; ++k) tags[k - 1] = tags[k];
  --size;
}

FramePairer::FramePairer(std::int64_t toleranceNs) : toleranceNs_(toleranceNs < 0 ? 0 : toleranceNs) {}

std::optional<FramePair> FramePairer::offer(Side side, const FrameTag& tag) {
  const std::size_t self = index(side);
  return tag.triggerId > 0 ? offerTriggered(self, tag) : offerFreeRun(self, tag);
}

std::optional<FramePair> FramePairer::offerTriggered(std::size_t self, const FrameTag& tag) {
  const std::size_t other = 1 - self;
  if (tag.triggerId <= resolvedTrigger_) {
    ++stats_.late;
    discard(tag);
    return std::nullopt;
  }
  Ring& mine = pending_[self];
  for (std::size_t i = 0; i < mine.size; ++i) {
    if (mine.tags[i].triggerId == tag.triggerId) {  // a second frame for one trigger
      ++stats_.late;
      discard(tag);
      return std::nullopt;
    }
  }
  Ring& theirs = pending_[other];
  for (std::size_t i = 0; i < theirs.size; ++i) {
    if (theirs.tags[i].triggerId != tag.triggerId) continue;
    const FrameTag partner = theirs.tags[i];
    theirs.erase(i);
    resolvedTrigger_ = tag.triggerId;
    // Older triggers can no longer come out in order.
    dropWhere(0, [](const FrameTag& t, const FrameTag& ref) { return t.triggerId < ref.triggerId; }, tag);
    dropWhere(1, [](const FrameTag& t, const FrameTag& ref) { return t.triggerId < ref.triggerId; }, tag);
    if (std::llabs(partner.timestampNs - tag.timestampNs) > toleranceNs_) {
      stats_.outOfTolerance += 2;
      discard(partner);
      discard(tag);
      return std::nullopt;
    }
    return makePair(self, tag, partner);
  }
  store(self, tag);
  return std::nullopt;
}

std::optional<FramePair> FramePairer::offerFreeRun(std::size_t self, const FrameTag& tag) {
  const std::size_t other = 1 - self;
  // Frames of the other camera this much older than the newest frame can never pair.
  dropWhere(other, [](const FrameTag& t, const FrameTag& ref) { return t.timestampNs < ref.timestampNs; },
            FrameTag{0, tag.timestampNs - toleranceNs_, 0, 0});
  Ring& theirs = pending_[other];
  std::size_t best = theirs.size;
  std::int64_t bestDt = 0;
  for (std::size_t i = 0; i < theirs.size; ++i) {
    if (theirs.tags[i].triggerId != 0) continue;
    const std::int64_t dt = std::llabs(theirs.tags[i].timestampNs - tag.timestampNs);
    if (dt <= toleranceNs_ && (best == theirs.size || dt < bestDt)) {
      best = i;
      bestDt = dt;
    }
  }
  if (best == theirs.size) {
    store(self, tag);
    return std::nullopt;
  }
  const FrameTag partner = theirs.tags[best];
  theirs.erase(best);
  // Our own older frames lost their chance: the other camera has moved past them.
  dropWhere(self, [](const FrameTag& t, const FrameTag& ref) { return t.timestampNs < ref.timestampNs; },
            FrameTag{0, partner.timestampNs - toleranceNs_, 0, 0});
  return makePair(self, tag, partner);
}

FramePair FramePairer::makePair(std::size_t self, const FrameTag& mine, const FrameTag& other) {
  FramePair p;
  p.left = self == 0 ? mine : other;
  p.right = self == 0 ? other : mine;
  p.skewNs = p.right.timestampNs - p.left.timestampNs;
  ++stats_.pairs;
  const std::int64_t a = std::llabs(p.skewNs);
  stats_.sumAbsSkewNs += static_cast<double>(a);
  if (a > stats_.maxAbsSkewNs) stats_.maxAbsSkewNs = a;
  return p;
}

void FramePairer::store(std::size_t self, const FrameTag& tag) {
  Ring& r = pending_[self];
  if (r.size == kWindow) {  // the other camera stopped answering: give up the oldest
    ++stats_.unmatched;
    discard(r.tags[0]);
    r.erase(0);
  }
  r.tags[r.size++] = tag;
}

void FramePairer::dropWhere(std::size_t side, bool (*pred)(const FrameTag&, const FrameTag&), const FrameTag& ref) {
  Ring& r = pending_[side];
  for (std::size_t i = 0; i < r.size;) {
    if (pred(r.tags[i], ref)) {
      ++stats_.unmatched;
      discard(r.tags[i]);
      r.erase(i);
    } else {
      ++i;
    }
  }
}

void FramePairer::discard(const FrameTag& tag) {
  // Sized for everything one offer() can give up; the oldest entry is overwritten only if
  // the caller never drains, which the contract forbids.
  const std::size_t cap = discarded_.size();
  if (discardedSize_ == cap) {
    discardedHead_ = (discardedHead_ + 1) % cap;
    --discardedSize_;
  }
  discarded_[(discardedHead_ + discardedSize_) % cap] = tag;
  ++discardedSize_;
}

bool FramePairer::popDiscarded(FrameTag& out) {
  if (discardedSize_ == 0) return false;
  out = discarded_[discardedHead_];
  discardedHead_ = (discardedHead_ + 1) % discarded_.size();
  --discardedSize_;
  return true;
}

void FramePairer::flush() {
  for (std::size_t s = 0; s < 2; ++s) {
    Ring& r = pending_[s];
    for (std::size_t i = 0; i < r.size; ++i) {
      ++stats_.unmatched;
      discard(r.tags[i]);
    }
    r.size = 0;
  }
}

}  // namespace pv
