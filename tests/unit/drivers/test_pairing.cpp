// Scripted frame arrivals against the stereo pairer: in order, out of order, one frame
// missing, late duplicates, skew beyond the tolerance, free run.
#include <gtest/gtest.h>

#include <vector>

#include "drivers/pairing.h"

namespace pv {
namespace {

constexpr std::int64_t kMs = 1'000'000;

FrameTag tag(std::uint64_t trigger, std::int64_t tsNs, std::uint32_t slot) { return {trigger, tsNs, 0, slot}; }

std::vector<std::uint32_t> drain(FramePairer& p) {
  std::vector<std::uint32_t> slots;
  FrameTag t;
  while (p.popDiscarded(t)) slots.push_back(t.slot);
  return slots;
}

TEST(FramePairer, PairsFramesOfOneTriggerAndReportsSkew) {
  FramePairer p(5 * kMs);
  EXPECT_FALSE(p.offer(Side::kLeft, tag(1, 100 * kMs, 10)));
  auto pair = p.offer(Side::kRight, tag(1, 100 * kMs + 300'000, 20));
  ASSERT_TRUE(pair);
  EXPECT_EQ(pair->left.slot, 10u);
  EXPECT_EQ(pair->right.slot, 20u);
  EXPECT_EQ(pair->skewNs, 300'000);
  EXPECT_EQ(p.stats().pairs, 1u);
  EXPECT_EQ(p.stats().maxAbsSkewNs, 300'000);
  EXPECT_TRUE(drain(p).empty());
}

TEST(FramePairer, RightBeforeLeftAndInterleavedTriggers) {
  FramePairer p(5 * kMs);
  EXPECT_FALSE(p.offer(Side::kLeft, tag(1, 0, 1)));
  EXPECT_FALSE(p.offer(Side::kLeft, tag(2, 40 * kMs, 2)));
  auto a = p.offer(Side::kRight, tag(1, 1 * kMs, 11));
  ASSERT_TRUE(a);
  EXPECT_EQ(a->left.slot, 1u);
  EXPECT_EQ(a->skewNs, 1 * kMs);
  auto b = p.offer(Side::kRight, tag(2, 39 * kMs, 12));
  ASSERT_TRUE(b);
  EXPECT_EQ(b->left.slot, 2u);
  EXPECT_EQ(b->skewNs, -1 * kMs);
  EXPECT_EQ(p.waiting(Side::kLeft), 0u);
}

TEST(FramePairer, NeverPairsFramesOfTwoTriggersEvenWhenCloseInTime) {
  FramePairer p(50 * kMs);
  EXPECT_FALSE(p.offer(Side::kLeft, tag(1, 0, 1)));
  EXPECT_FALSE(p.offer(Side::kRight, tag(2, 1 * kMs, 2)));
  EXPECT_EQ(p.stats().pairs, 0u);
  EXPECT_EQ(p.waiting(Side::kLeft), 1u);
  EXPECT_EQ(p.waiting(Side::kRight), 1u);
}

TEST(FramePairer, OneFrameMissingGivesUpItsPartnerWhenTheNextTriggerPairs) {
  FramePairer p(5 * kMs);
  EXPECT_FALSE(p.offer(Side::kLeft, tag(1, 0, 1)));  // right frame of trigger 1 never comes
  EXPECT_FALSE(p.offer(Side::kLeft, tag(2, 50 * kMs, 2)));
  auto pair = p.offer(Side::kRight, tag(2, 51 * kMs, 12));
  ASSERT_TRUE(pair);
  EXPECT_EQ(pair->left.slot, 2u);
  EXPECT_EQ(drain(p), std::vector<std::uint32_t>{1});
  EXPECT_EQ(p.stats().unmatched, 1u);
  // The missing frame arriving after all is late: never paired with anything.
  EXPECT_FALSE(p.offer(Side::kRight, tag(1, 2 * kMs, 11)));
  EXPECT_EQ(drain(p), std::vector<std::uint32_t>{11});
  EXPECT_EQ(p.stats().late, 1u);
}

TEST(FramePairer, LateDuplicatesAreGivenUp) {
  FramePairer p(5 * kMs);
  EXPECT_FALSE(p.offer(Side::kLeft, tag(3, 0, 1)));
  EXPECT_FALSE(p.offer(Side::kLeft, tag(3, 1 * kMs, 2)));  // duplicate while waiting
  EXPECT_EQ(drain(p), std::vector<std::uint32_t>{2});
  ASSERT_TRUE(p.offer(Side::kRight, tag(3, 0, 3)));
  EXPECT_FALSE(p.offer(Side::kRight, tag(3, 0, 4)));  // duplicate after pairing
  EXPECT_FALSE(p.offer(Side::kLeft, tag(3, 0, 5)));
  EXPECT_EQ(drain(p), (std::vector<std::uint32_t>{4, 5}));
  EXPECT_EQ(p.stats().late, 3u);
  EXPECT_EQ(p.stats().pairs, 1u);
}

TEST(FramePairer, SameTriggerBeyondToleranceIsGivenUpAsAWhole) {
  FramePairer p(2 * kMs);
  EXPECT_FALSE(p.offer(Side::kLeft, tag(1, 0, 1)));
  EXPECT_FALSE(p.offer(Side::kRight, tag(1, 3 * kMs, 2)));
  EXPECT_EQ(drain(p), (std::vector<std::uint32_t>{1, 2}));
  EXPECT_EQ(p.stats().outOfTolerance, 2u);
  EXPECT_EQ(p.stats().pairs, 0u);
  // The trigger is resolved: another frame for it does not pair either.
  EXPECT_FALSE(p.offer(Side::kRight, tag(1, 0, 3)));
  EXPECT_EQ(drain(p), std::vector<std::uint32_t>{3});
}

TEST(FramePairer, OutOfOrderPairsComeOutInTriggerOrder) {
  FramePairer p(5 * kMs);
  EXPECT_FALSE(p.offer(Side::kLeft, tag(1, 0, 1)));
  EXPECT_FALSE(p.offer(Side::kLeft, tag(2, 10 * kMs, 2)));
  EXPECT_TRUE(p.offer(Side::kRight, tag(2, 10 * kMs, 12)));
  // Trigger 2 pairs first; trigger 1 is given up on the left and comes too late on the right.
  EXPECT_EQ(p.stats().pairs, 1u);
  EXPECT_EQ(drain(p), std::vector<std::uint32_t>{1});
  EXPECT_FALSE(p.offer(Side::kRight, tag(1, 0, 11)));
  EXPECT_EQ(drain(p), std::vector<std::uint32_t>{11});
}

TEST(FramePairer, AWindowFullOfUnansweredFramesDropsTheOldest) {
  FramePairer p(5 * kMs);
  for (std::uint32_t i = 1; i <= FramePairer::kWindow + 2; ++i)
    EXPECT_FALSE(p.offer(Side::kLeft, tag(i, i * 40 * kMs, i)));
  EXPECT_EQ(p.waiting(Side::kLeft), FramePairer::kWindow);
  EXPECT_EQ(drain(p), (std::vector<std::uint32_t>{1, 2}));
  p.flush();
  EXPECT_EQ(drain(p).size(), FramePairer::kWindow);
  EXPECT_EQ(p.waiting(Side::kLeft), 0u);
}

TEST(FramePairer, FreeRunPairsTheClosestFrameWithinTolerance) {
  FramePairer p(10 * kMs);
  // Two cameras at ~30 fps with a 4 ms offset; the right camera drops one frame.
  EXPECT_FALSE(p.offer(Side::kLeft, tag(0, 0, 1)));
  auto a = p.offer(Side::kRight, tag(0, 4 * kMs, 11));
  ASSERT_TRUE(a);
  EXPECT_EQ(a->left.slot, 1u);
  EXPECT_FALSE(p.offer(Side::kLeft, tag(0, 33 * kMs, 2)));  // right frame at 37 ms is lost
  EXPECT_FALSE(p.offer(Side::kLeft, tag(0, 66 * kMs, 3)));
  auto b = p.offer(Side::kRight, tag(0, 70 * kMs, 13));
  ASSERT_TRUE(b);
  EXPECT_EQ(b->left.slot, 3u);
  EXPECT_EQ(b->skewNs, 4 * kMs);
  EXPECT_EQ(drain(p), std::vector<std::uint32_t>{2});
}

TEST(FramePairer, FreeRunGivesUpFramesTooOldToPair) {
  FramePairer p(5 * kMs);
  EXPECT_FALSE(p.offer(Side::kLeft, tag(0, 0, 1)));
  EXPECT_FALSE(p.offer(Side::kRight, tag(0, 20 * kMs, 11)));
  EXPECT_EQ(drain(p), std::vector<std::uint32_t>{1});
  EXPECT_EQ(p.waiting(Side::kRight), 1u);
}

}  // namespace
}  // namespace pv
