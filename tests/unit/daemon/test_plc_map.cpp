// The PLC register map, socket-free: float32 word orders, request checks byte for byte, and
// the command / request-id handshake.
#include <gtest/gtest.h>

#include "daemon/servers/plc_map.h"

namespace pv {
namespace {

using Regs = std::array<std::uint16_t, 2>;

TEST(Float32, Documented123456InEveryWordOrder) {
  EXPECT_EQ(encodeFloat(123456.0f, WordOrder::kABCD), (Regs{0x47F1, 0x2000}));
  EXPECT_EQ(encodeFloat(123456.0f, WordOrder::kCDAB), (Regs{0x2000, 0x47F1}));
  EXPECT_EQ(encodeFloat(123456.0f, WordOrder::kBADC), (Regs{0xF147, 0x0020}));
  EXPECT_EQ(encodeFloat(123456.0f, WordOrder::kDCBA), (Regs{0x0020, 0xF147}));
  EXPECT_EQ(encodeFloat(-1.5f, WordOrder::kABCD), (Regs{0xBFC0, 0x0000}));
  EXPECT_EQ(encodeFloat(0.0f, WordOrder::kABCD), (Regs{0, 0}));
}

TEST(Float32, RoundTrips) {
  for (WordOrder o : {WordOrder::kABCD, WordOrder::kCDAB, WordOrder::kBADC, WordOrder::kDCBA})
    for (float v : {0.0f, 1.0f, -412.25f, 123456.0f, 3.4e38f, 1e-30f})
      EXPECT_EQ(decodeFloat(encodeFloat(v, o), o), v);
  EXPECT_EQ(parseWordOrder("CDAB"), WordOrder::kCDAB);
  EXPECT_FALSE(parseWordOrder("abcd"));
}

ModbusRequest check(std::vector<std::uint8_t> pdu) { return checkModbusRequest(pdu); }

TEST(CheckModbusRequest, ReadsOfTheMap) {
  auto r = check({0x03, 0x00, 0x00, 0x00, 0x20});  // FC3 HR0..HR31
  EXPECT_EQ(r.exception, ModbusException::kNone);
  EXPECT_EQ(r.count, 32);
  EXPECT_EQ(check({0x04, 0x00, 0x14, 0x00, 0x0C}).exception, ModbusException::kNone);
  EXPECT_EQ(check({0x03, 0x00, 0x1F, 0x00, 0x02}).exception, ModbusException::kIllegalDataAddress);
  EXPECT_EQ(check({0x03, 0x00, 0x20, 0x00, 0x01}).exception, ModbusException::kIllegalDataAddress);
  EXPECT_EQ(check({0x03, 0xFF, 0xFF, 0x00, 0x01}).exception, ModbusException::kIllegalDataAddress);
  EXPECT_EQ(check({0x03, 0x00, 0x00, 0x00, 0x00}).exception, ModbusException::kIllegalDataValue);
  EXPECT_EQ(check({0x03, 0x00, 0x00, 0x00, 0x7E}).exception, ModbusException::kIllegalDataValue);
  EXPECT_EQ(check({0x03, 0x00}).exception, ModbusException::kIllegalDataValue);
}

TEST(CheckModbusRequest, WritesOnlyToHr0ToHr9) {
  auto r = check({0x10, 0x00, 0x00, 0x00, 0x03, 0x06, 0x00, 0x01, 0x00, 0x07, 0x00, 0x00});
  EXPECT_EQ(r.exception, ModbusException::kNone);
  EXPECT_EQ(r.values, (std::vector<std::uint16_t>{1, 7, 0}));
  r = check({0x06, 0x00, 0x09, 0x12, 0x34});
  EXPECT_EQ(r.exception, ModbusException::kNone);
  EXPECT_EQ(r.values, (std::vector<std::uint16_t>{0x1234}));
  EXPECT_EQ(check({0x06, 0x00, 0x0A, 0x00, 0x01}).exception, ModbusException::kIllegalDataAddress);
  EXPECT_EQ(check({0x10, 0x00, 0x08, 0x00, 0x03, 0x06, 0, 1, 0, 2, 0, 3}).exception,
            ModbusException::kIllegalDataAddress);
  EXPECT_EQ(check({0x10, 0x00, 0x00, 0x00, 0x02, 0x03, 0, 1, 0, 2}).exception,
            ModbusException::kIllegalDataValue);  // byte count != 2 * count
  EXPECT_EQ(check({0x10, 0x00, 0x00, 0x00, 0x02, 0x04, 0, 1}).exception,
            ModbusException::kIllegalDataValue);  // truncated
}

TEST(CheckModbusRequest, OtherFunctionCodesAreIllegalFunction) {
  for (std::uint8_t fc : {0x01, 0x02, 0x05, 0x07, 0x08, 0x0F, 0x11, 0x16, 0x17, 0x2B, 0x80, 0xFF})
    EXPECT_EQ(check({fc, 0x00, 0x00, 0x00, 0x01}).exception, ModbusException::kIllegalFunction)
        << int(fc);
  EXPECT_EQ(check({}).exception, ModbusException::kIllegalFunction);
}

struct MapFixture : ::testing::Test {
  PlcMap::Clock::time_point t0 = PlcMap::Clock::now();
  PlcMap map{WordOrder::kABCD, t0};
  std::uint16_t reg(int i) const { return map.registers()[static_cast<std::size_t>(i)]; }
  float floatAt(int i) const {
    return decodeFloat({reg(plc::kFloats + 2 * i), reg(plc::kFloats + 2 * i + 1)}, WordOrder::kABCD);
  }
  std::optional<PlcCommand> write(std::vector<std::uint16_t> v, int at = 0) { return map.applyWrite(at, v); }
};

TEST_F(MapFixture, ActsOncePerNewRequestId) {
  auto cmd = write({plc::kCmdTrigger, 7, 0});
  ASSERT_TRUE(cmd);
  EXPECT_EQ(cmd->requestId, 7);
  EXPECT_EQ(cmd->command, plc::kCmdTrigger);
  EXPECT_EQ(reg(plc::kState), 1);  // busy
  EXPECT_EQ(reg(plc::kAck), 0);    // not yet
  EXPECT_FALSE(write({plc::kCmdTrigger, 7, 0}));  // same id again: nothing
  EXPECT_FALSE(write({99}, 5));                   // a scratch register: nothing
  cmd = write({8}, plc::kRequestId);              // a new id alone re-runs HR0
  ASSERT_TRUE(cmd);
  EXPECT_EQ(cmd->command, plc::kCmdTrigger);
  EXPECT_FALSE(write({plc::kCmdNext}, 0));       // HR0 alone starts nothing
}

TEST_F(MapFixture, RequestIdZeroAtStartIsNoCommand) {
  EXPECT_FALSE(write({plc::kCmdTrigger, 0, 0}));
}

TEST_F(MapFixture, TriggerResultThenNextUntilEmpty) {
  ASSERT_TRUE(write({plc::kCmdTrigger, 1, 0}));
  Detection d;
  d.model = "box";
  d.modelIndex = 2;
  d.x = 123456.0, d.y = -30.5, d.z = 450, d.rz = 12.25, d.score = 0.875;
  map.publishObject(1, NextObject{0x12345, d, 3, 40}, t0);
  EXPECT_EQ(reg(plc::kAck), 1);
  EXPECT_EQ(reg(plc::kState), 2);
  EXPECT_EQ(reg(plc::kError), 0);
  EXPECT_EQ(reg(plc::kSceneId), 0x2345);
  EXPECT_EQ(reg(plc::kRemaining), 3);
  EXPECT_EQ(reg(plc::kModelIndex), 2);
  EXPECT_EQ(reg(20), 0x47F1);
  EXPECT_EQ(reg(21), 0x2000);
  EXPECT_EQ(floatAt(1), -30.5f);
  EXPECT_EQ(floatAt(3), 12.25f);
  EXPECT_EQ(floatAt(4), 0.875f);
  EXPECT_EQ(floatAt(5), 40.0f);
  map.refresh(t0 + std::chrono::milliseconds(2500));
  EXPECT_EQ(reg(plc::kHeartbeat), 2);
  EXPECT_EQ(floatAt(5), 2540.0f);  // the age goes on
  ASSERT_TRUE(write({plc::kCmdNext, 2, 0}));
  map.markBusy();
  EXPECT_EQ(reg(plc::kState), 1);
  EXPECT_EQ(reg(plc::kAck), 1);
  map.publishObject(2, NextObject{0x12345, std::nullopt, 0, 50}, t0);
  EXPECT_EQ(reg(plc::kAck), 2);
  EXPECT_EQ(reg(plc::kState), 3);  // empty
  EXPECT_EQ(reg(plc::kRemaining), 0);
  EXPECT_EQ(floatAt(0), 0.0f);
}

TEST_F(MapFixture, ErrorsAndDone) {
  ASSERT_TRUE(write({plc::kCmdNext, 5, 0}));
  map.publishError(5, ProtoCode::kNotTriggered);
  EXPECT_EQ(reg(plc::kAck), 5);
  EXPECT_EQ(reg(plc::kState), 4);
  EXPECT_EQ(reg(plc::kError), 6);
  ASSERT_TRUE(write({plc::kCmdReset, 6, 0}));
  map.publishDone(6);
  EXPECT_EQ(reg(plc::kState), 0);
  EXPECT_EQ(reg(plc::kError), 0);
  EXPECT_EQ(reg(plc::kAck), 6);
}

TEST(PlcMapWordOrder, CdabMap) {
  PlcMap map(WordOrder::kCDAB, PlcMap::Clock::now());
  Detection d;
  d.x = 123456.0;
  map.publishObject(1, NextObject{1, d, 0, 0}, PlcMap::Clock::now());
  EXPECT_EQ(map.registers()[20], 0x2000);
  EXPECT_EQ(map.registers()[21], 0x47F1);
}

}  // namespace
}  // namespace pv
