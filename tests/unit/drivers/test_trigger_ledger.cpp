// Which trigger a frame answers, with scripted frames: in order, spoilt, missing, unsolicited,
// overdue, and frame ids wrapping at 16 bits.
#include <gtest/gtest.h>

#include "drivers/trigger_ledger.h"

namespace pv {
namespace {

TEST(TriggerLedger, FramesAnswerTriggersInOrder) {
  TriggerLedger l;
  l.issue(1, true, 100);
  l.issue(2, false, 200);
  EXPECT_EQ(l.noteFrameId(10, 150), 0u);
  auto a = l.answer(150);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->triggerId, 1u);
  EXPECT_TRUE(a->projectorOn);
  EXPECT_EQ(l.noteFrameId(11, 250), 0u);
  auto b = l.answer(250);
  ASSERT_TRUE(b);
  EXPECT_EQ(b->triggerId, 2u);
  EXPECT_FALSE(b->projectorOn);
  EXPECT_EQ(l.waiting(), 0u);
}

TEST(TriggerLedger, AFrameStartedBeforeTheTriggerAnswersNone) {
  TriggerLedger l;
  l.issue(7, true, 1000);
  EXPECT_FALSE(l.answer(999));  // exposed before we asked: not ours
  EXPECT_EQ(l.waiting(), 1u);
  EXPECT_EQ(l.answer(1001)->triggerId, 7u);
}

TEST(TriggerLedger, AMissingFrameIdConsumesItsTrigger) {
  TriggerLedger l;
  l.issue(1, true, 0);
  l.noteFrameId(5, 10);
  l.answer(10);
  l.issue(2, true, 100);
  l.issue(3, true, 200);
  // Frame 6 (trigger 2) never arrived at all; frame 7 is trigger 3's.
  EXPECT_EQ(l.noteFrameId(7, 300), 1u);
  EXPECT_EQ(l.answer(300)->triggerId, 3u);
}

TEST(TriggerLedger, FrameIdsWrapAt16Bits) {
  TriggerLedger l;
  l.noteFrameId(65534, 0);
  EXPECT_EQ(l.noteFrameId(65535, 1), 0u);
  EXPECT_EQ(l.noteFrameId(1, 2), 0u);  // 0 is skipped by GigE Vision
  EXPECT_EQ(l.noteFrameId(3, 3), 1u);
  l.noteFrameId(65535, 4);
  EXPECT_EQ(l.noteFrameId(2, 5), 1u);
}

TEST(TriggerLedger, ACounterRestartIsNoLoss) {
  TriggerLedger l;
  l.issue(1, true, 0);
  l.noteFrameId(40000, 1);
  EXPECT_EQ(l.noteFrameId(1, 2), 0u);
  EXPECT_EQ(l.noteFrameId(5000, 3), 0u);
  EXPECT_EQ(l.waiting(), 1u);
}

TEST(TriggerLedger, OverdueTriggersExpireAndFailedCommandsRetract) {
  TriggerLedger l;
  l.issue(1, true, 100);
  EXPECT_FALSE(l.expire(99));
  EXPECT_TRUE(l.expire(100));
  EXPECT_EQ(l.waiting(), 0u);
  l.issue(2, true, 200);
  l.issue(3, true, 300);
  l.retract();  // trigger 3's command failed
  EXPECT_EQ(l.waiting(), 1u);
  EXPECT_EQ(l.oldest()->triggerId, 2u);
}

TEST(TriggerLedger, AFullLedgerForgetsTheOldest) {
  TriggerLedger l;
  for (std::uint64_t i = 1; i <= TriggerLedger::kCapacity + 1; ++i) l.issue(i, true, static_cast<std::int64_t>(i));
  EXPECT_EQ(l.waiting(), TriggerLedger::kCapacity);
  EXPECT_EQ(l.oldest()->triggerId, 2u);
}

}  // namespace
}  // namespace pv
