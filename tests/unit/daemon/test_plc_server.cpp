// The PLC Modbus server on real sockets: Debian's mbpoll plays the PLC for the FC16/FC3
// handshake and the float word orders; raw frames test exceptions, unit ids and framing.
#include <cstdio>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "daemon/servers/plc_server.h"
#include "scripted_cell.h"
#include "tcp_client.h"

namespace pv {
namespace {

using test::ScriptedCell;
using test::TcpClient;
using namespace std::chrono_literals;

// Runs mbpoll once; returns its stdout and exit code.
std::pair<int, std::string> mbpoll(int port, const std::string& args,
                                   const std::string& writeValues = "") {
  std::string cmd = "mbpoll -m tcp -a 1 -0 -1 -o 2 -p " + std::to_string(port) + " " + args +
                    " 127.0.0.1";
  if (!writeValues.empty()) cmd += " -- " + writeValues;
  cmd += " 2>&1";
  std::string out;
  FILE* f = ::popen(cmd.c_str(), "r");
  if (!f) return {-1, "popen failed"};
  char buf[512];
  while (std::fgets(buf, sizeof buf, f)) out += buf;
  const int rc = ::pclose(f);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, out};
}

// Parses mbpoll's "[ref]: value" lines into values by reference.
std::map<int, double> values(const std::string& out) {
  std::map<int, double> v;
  static const std::regex line(R"(\[(\d+)\]:\s+(-?[0-9.eE+-]+))");
  std::istringstream in(out);
  for (std::string l; std::getline(in, l);) {
    std::smatch m;
    if (std::regex_search(l, m, line)) v[std::stoi(m[1])] = std::stod(m[2]);
  }
  return v;
}

bool mbpollAvailable() { return std::system("command -v mbpoll >/dev/null 2>&1") == 0; }

struct PlcFixture : ::testing::Test {
  void startServer(PlcServerOptions o = {}) {
    o.address = "127.0.0.1";
    o.port = 0;
    server = std::make_unique<PlcServer>(cell, o);
    auto p = server->start();
    ASSERT_TRUE(p) << p.error().describe();
    port = *p;
  }
  // Reads HR0..HR31 with mbpoll (FC3).
  std::map<int, double> readAll() {
    auto [rc, out] = mbpoll(port, "-t 4 -r 0 -c 32");
    EXPECT_EQ(rc, 0) << out;
    return values(out);
  }
  // Writes HR0..HR2 with mbpoll (FC16): command, request id, argument.
  void command(int cmd, int requestId, int arg = 0) {
    auto [rc, out] = mbpoll(port, "-t 4 -r 0", std::to_string(cmd) + " " +
                                                 std::to_string(requestId) + " " + std::to_string(arg));
    ASSERT_EQ(rc, 0) << out;
  }
  // Polls HR10 like a PLC until it acknowledges requestId; the registers then, or empty.
  std::map<int, double> waitAck(int requestId) {
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < deadline) {
      auto regs = readAll();
      if (regs.count(10) && regs[10] == requestId) return regs;
    }
    return {};
  }
  ScriptedCell cell;
  std::unique_ptr<PlcServer> server;
  int port = 0;
};

TEST_F(PlcFixture, MbpollHandshakeTriggerNextEmptyAbcd) {
  if (!mbpollAvailable()) GTEST_SKIP() << "mbpoll not installed";
  startServer();
  command(plc::kCmdTrigger, 101);
  ASSERT_TRUE(cell.waitForWaiters(1));  // the worker waits for poses; the loop still answers
  auto regs = readAll();
  EXPECT_EQ(regs[11], 1);  // busy
  EXPECT_NE(regs[10], 101);
  cell.publish({test::object("box", 1, 123456.0, -30.5, 450.25, 12.5, 0.875),
                test::object("sack", 2, 10, 20, 30, -45, 0.5)});
  regs = waitAck(101);
  ASSERT_FALSE(regs.empty());
  EXPECT_EQ(regs[11], 2);  // done
  EXPECT_EQ(regs[12], 0);
  EXPECT_EQ(regs[14], 1);  // scene id
  EXPECT_EQ(regs[15], 1);  // one remains after this one
  EXPECT_EQ(regs[16], 1);  // model index
  EXPECT_EQ(regs[20], 0x47F1);
  EXPECT_EQ(regs[21], 0x2000);
  auto [rc, out] = mbpoll(port, "-t 4:float -B -r 20 -c 5");
  ASSERT_EQ(rc, 0) << out;
  auto f = values(out);
  EXPECT_DOUBLE_EQ(f[20], 123456.0) << out;
  EXPECT_DOUBLE_EQ(f[22], -30.5) << out;
  EXPECT_DOUBLE_EQ(f[24], 450.25) << out;
  EXPECT_DOUBLE_EQ(f[26], 12.5) << out;
  EXPECT_DOUBLE_EQ(f[28], 0.875) << out;

  command(plc::kCmdNext, 102);
  regs = waitAck(102);
  ASSERT_FALSE(regs.empty());
  EXPECT_EQ(regs[11], 2);
  EXPECT_EQ(regs[15], 0);
  EXPECT_EQ(regs[16], 2);
  command(plc::kCmdNext, 103);
  regs = waitAck(103);
  ASSERT_FALSE(regs.empty());
  EXPECT_EQ(regs[11], 3);  // empty
  // The same request id again starts nothing.
  command(plc::kCmdTrigger, 103);
  EXPECT_EQ(cell.triggers(), 1);
  EXPECT_EQ(server->stats().commands[0], 1u);
}

TEST_F(PlcFixture, MbpollReadsCdabFloatsInItsDefaultWordOrder) {
  if (!mbpollAvailable()) GTEST_SKIP() << "mbpoll not installed";
  PlcServerOptions o;
  o.wordOrder = WordOrder::kCDAB;
  startServer(o);
  command(plc::kCmdTrigger, 1);
  ASSERT_TRUE(cell.waitForWaiters(1));
  cell.publish({test::object("box", 0, 123456.0, -412.75, 3.5, 90, 1)});
  ASSERT_FALSE(waitAck(1).empty());
  auto regs = readAll();
  EXPECT_EQ(regs[20], 0x2000);
  EXPECT_EQ(regs[21], 0x47F1);
  auto [rc, out] = mbpoll(port, "-t 4:float -r 20 -c 4");
  ASSERT_EQ(rc, 0) << out;
  auto f = values(out);
  EXPECT_DOUBLE_EQ(f[20], 123456.0) << out;
  EXPECT_DOUBLE_EQ(f[22], -412.75) << out;
  EXPECT_DOUBLE_EQ(f[26], 90) << out;
}

TEST_F(PlcFixture, ErrorsJobAndResetThroughTheMap) {
  if (!mbpollAvailable()) GTEST_SKIP() << "mbpoll not installed";
  startServer();
  command(plc::kCmdNext, 1);
  auto regs = waitAck(1);
  EXPECT_EQ(regs[11], 4);
  EXPECT_EQ(regs[12], static_cast<int>(ProtoCode::kNotTriggered));
  command(plc::kCmdJob, 2, 1);  // job index 1 = "sacks"
  regs = waitAck(2);
  EXPECT_EQ(regs[11], 0);
  EXPECT_EQ(cell.status().job, "sacks");
  command(plc::kCmdJob, 3, 7);
  regs = waitAck(3);
  EXPECT_EQ(regs[11], 4);
  EXPECT_EQ(regs[12], static_cast<int>(ProtoCode::kJob));
  cell.failNextTrigger(Errc::kProjector);
  command(plc::kCmdTrigger, 4);
  regs = waitAck(4);
  EXPECT_EQ(regs[12], static_cast<int>(ProtoCode::kProjector));
  command(plc::kCmdReset, 5);
  regs = waitAck(5);
  EXPECT_EQ(regs[11], 0);
  EXPECT_EQ(regs[12], 0);
  EXPECT_EQ(cell.resets(), 1);
  command(42, 6);
  regs = waitAck(6);
  EXPECT_EQ(regs[12], static_cast<int>(ProtoCode::kUnknownCommand));
  // A write outside HR0..HR9 is refused by the server; mbpoll reports the exception.
  auto [rc, out] = mbpoll(port, "-t 4 -r 10", "5");
  EXPECT_NE(rc, 0);
  EXPECT_NE(out.find("Illegal data address"), std::string::npos) << out;
}

// A raw Modbus TCP frame: MBAP (transaction, protocol 0, length, unit) + PDU.
std::string frame(std::uint16_t tid, std::uint8_t unit, const std::vector<std::uint8_t>& pdu,
                  int lengthOverride = -1) {
  const int len = lengthOverride >= 0 ? lengthOverride : static_cast<int>(pdu.size()) + 1;
  std::string f = {char(tid >> 8), char(tid & 0xff), 0, 0, char(len >> 8), char(len & 0xff), char(unit)};
  f.append(pdu.begin(), pdu.end());
  return f;
}

std::string exceptionReply(std::uint16_t tid, std::uint8_t unit, std::uint8_t fc, std::uint8_t code) {
  return frame(tid, unit, {static_cast<std::uint8_t>(fc | 0x80), code});
}

TEST_F(PlcFixture, RawFramesExceptionsByteForByte) {
  startServer();
  TcpClient c(port);
  ASSERT_TRUE(c.send(frame(1, 1, {0x01, 0x00, 0x00, 0x00, 0x08})));  // FC1 read coils
  EXPECT_EQ(c.readBytes(9), exceptionReply(1, 1, 0x01, 0x01));
  ASSERT_TRUE(c.send(frame(2, 1, {0x05, 0x00, 0x00, 0xFF, 0x00})));  // FC5 write coil
  EXPECT_EQ(c.readBytes(9), exceptionReply(2, 1, 0x05, 0x01));
  ASSERT_TRUE(c.send(frame(3, 1, {0x03, 0x00, 0x1E, 0x00, 0x05})));  // HR30..34: beyond the map
  EXPECT_EQ(c.readBytes(9), exceptionReply(3, 1, 0x03, 0x02));
  ASSERT_TRUE(c.send(frame(4, 1, {0x06, 0x00, 0x0A, 0x00, 0x01})));  // write HR10
  EXPECT_EQ(c.readBytes(9), exceptionReply(4, 1, 0x06, 0x02));
  ASSERT_TRUE(c.send(frame(5, 1, {0x10, 0x00, 0x08, 0x00, 0x03, 0x06, 0, 1, 0, 2, 0, 3})));
  EXPECT_EQ(c.readBytes(9), exceptionReply(5, 1, 0x10, 0x02));
  ASSERT_TRUE(c.send(frame(6, 1, {0x03, 0x00, 0x00, 0x00, 0x00})));  // count 0
  EXPECT_EQ(c.readBytes(9), exceptionReply(6, 1, 0x03, 0x03));
  // FC 0x2B with a payload libmodbus does not frame: drained, the next request is clean.
  ASSERT_TRUE(c.send(frame(7, 1, {0x2B, 0x0E, 0x01, 0x00}) + frame(8, 1, {0x04, 0x00, 0x0B, 0x00, 0x01})));
  EXPECT_EQ(c.readBytes(9), exceptionReply(7, 1, 0x2B, 0x01));
  EXPECT_EQ(c.readBytes(11), frame(8, 1, {0x04, 0x02, 0x00, 0x00}));  // FC4 mirrors HR11 = 0
  // Unit ids other than 1 and 255.
  ASSERT_TRUE(c.send(frame(9, 7, {0x03, 0x00, 0x00, 0x00, 0x01})));
  EXPECT_EQ(c.readBytes(9), exceptionReply(9, 7, 0x03, 0x0B));
  ASSERT_TRUE(c.send(frame(10, 255, {0x06, 0x00, 0x05, 0x12, 0x34})));  // FC6 echo
  EXPECT_EQ(c.readBytes(12), frame(10, 255, {0x06, 0x00, 0x05, 0x12, 0x34}));
  ASSERT_TRUE(c.send(frame(11, 1, {0x03, 0x00, 0x05, 0x00, 0x01})));
  EXPECT_EQ(c.readBytes(11), frame(11, 1, {0x03, 0x02, 0x12, 0x34}));
  const auto st = server->stats();
  EXPECT_EQ(st.exceptions[1], 3u);
  EXPECT_EQ(st.exceptions[2], 3u);
  EXPECT_EQ(st.otherUnit, 1u);
}

TEST_F(PlcFixture, IncompleteFrameHitsTheIndicationTimeoutOthersServed) {
  PlcServerOptions o;
  o.indicationTimeout = 200ms;
  startServer(o);
  TcpClient stuck(port), good(port);
  ASSERT_TRUE(stuck.send(frame(1, 1, {0x03, 0x00, 0x00, 0x00, 0x01}).substr(0, 9)));
  EXPECT_TRUE(stuck.waitClosed());
  ASSERT_TRUE(good.send(frame(2, 1, {0x03, 0x00, 0x0B, 0x00, 0x01})));
  EXPECT_EQ(good.readBytes(11), frame(2, 1, {0x03, 0x02, 0x00, 0x00}));
  EXPECT_GE(server->stats().badFrames, 1u);
}

TEST_F(PlcFixture, SilentPlcConnectionIsClosedByIdleTimeout) {
  PlcServerOptions o;
  o.idleTimeout = 300ms;
  startServer(o);
  TcpClient silent(port);
  ASSERT_TRUE(silent.connected());
  EXPECT_TRUE(silent.waitClosed());
  EXPECT_EQ(server->stats().idleClosed, 1u);
  TcpClient next(port);
  ASSERT_TRUE(next.send(frame(1, 1, {0x03, 0x00, 0x0B, 0x00, 0x01})));
  EXPECT_EQ(next.readBytes(11), frame(1, 1, {0x03, 0x02, 0x00, 0x00}));
}

TEST_F(PlcFixture, GarbageProtocolIdClosesTheConnection) {
  startServer();
  TcpClient c(port);
  std::string f = frame(1, 1, {0x03, 0x00, 0x00, 0x00, 0x01});
  f[2] = 0x12;
  ASSERT_TRUE(c.send(f));
  EXPECT_TRUE(c.waitClosed());
}

TEST_F(PlcFixture, AllowListAndConnectionLimit) {
  PlcServerOptions o;
  o.allowClients = {"192.0.2.0/24"};
  startServer(o);
  TcpClient c(port);
  EXPECT_TRUE(c.waitClosed());
  EXPECT_EQ(server->stats().refused, 1u);
  server->stop();
  PlcServerOptions o2;
  o2.maxClients = 1;
  startServer(o2);
  TcpClient a(port), b(port);
  EXPECT_TRUE(b.waitClosed());
  ASSERT_TRUE(a.send(frame(1, 1, {0x03, 0x00, 0x00, 0x00, 0x01})));
  EXPECT_EQ(a.readBytes(11), frame(1, 1, {0x03, 0x02, 0x00, 0x00}));
}

TEST_F(PlcFixture, StopEndsARunningCommand) {
  startServer();
  TcpClient c(port);
  ASSERT_TRUE(c.send(frame(1, 1, {0x10, 0x00, 0x00, 0x00, 0x02, 0x04, 0x00, 0x01, 0x00, 0x09})));
  ASSERT_TRUE(c.readBytes(12));
  ASSERT_TRUE(cell.waitForWaiters(1));
  server->stop();
  const auto regs = server->registers();
  EXPECT_EQ(regs[10], 9);
  EXPECT_EQ(regs[12], static_cast<int>(ProtoCode::kShuttingDown));
}

TEST_F(PlcFixture, HeartbeatCounts) {
  startServer();
  const auto first = server->registers()[plc::kHeartbeat];
  // Wait (bounded) for the next second to pass rather than sleeping a fixed time.
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  std::uint16_t now = first;
  TcpClient c(port);
  for (std::uint16_t tid = 1; now == first && std::chrono::steady_clock::now() < deadline; ++tid) {
    ASSERT_TRUE(c.send(frame(tid, 1, {0x03, 0x00, 0x0D, 0x00, 0x01})));
    auto r = c.readBytes(11);
    ASSERT_TRUE(r);
    now = static_cast<std::uint16_t>((static_cast<std::uint8_t>((*r)[9]) << 8) |
                                     static_cast<std::uint8_t>((*r)[10]));
  }
  EXPECT_GT(now, first);  // +1 per second; a loaded machine may skip past one
}

}  // namespace
}  // namespace pv
