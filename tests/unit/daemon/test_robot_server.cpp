// The robot TCP server on real sockets (127.0.0.1, port 0) against a scripted cell.
#include <future>
#include <memory>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "daemon/servers/robot_server.h"
#include "scripted_cell.h"
#include "tcp_client.h"

namespace pv {
namespace {

using test::ScriptedCell;
using test::TcpClient;
using namespace std::chrono_literals;

RobotServerOptions localOptions() {
  RobotServerOptions o;
  o.address = "127.0.0.1";
  o.port = 0;
  return o;
}

struct Fixture : ::testing::Test {
  void startServer(RobotServerOptions o = localOptions()) {
    server = std::make_unique<RobotServer>(cell, o);
    auto p = server->start();
    ASSERT_TRUE(p) << p.error().describe();
    port = *p;
    ASSERT_GT(port, 0);
  }
  ScriptedCell cell;
  std::unique_ptr<RobotServer> server;
  int port = 0;
};

TEST_F(Fixture, CommandSequenceByteForByte) {
  startServer();
  TcpClient c(port);
  ASSERT_TRUE(c.connected());
  EXPECT_EQ(c.request("PING"), "OK,PONG\r\n");
  EXPECT_EQ(c.request("GET"), "ERR,6,NOT_TRIGGERED,never triggered\r\n");
  EXPECT_EQ(c.request("TRIGGER"), "OK,1\r\n");
  EXPECT_EQ(c.request("GET,0"), "ERR,5,TIMEOUT,result not ready\r\n");
  EXPECT_EQ(c.request("STATUS"), "OK,BUSY,1,0.000,0\r\n");
  cell.publish({test::object("box", 0, 12.5, -30, 450, 12, 0.91),
                test::object("box", 0, 100, 200, 300, -45.5, 0.8)});
  EXPECT_EQ(c.request("GET_ALL"),
            "OK,1,2,box,12.500,-30.000,450.000,12.000,0.910,box,100.000,200.000,300.000,-45.500,0.800\r\n");
  EXPECT_EQ(c.request("GET"), "OK,1,1,box,12.500,-30.000,450.000,12.000,0.910\r\n");
  EXPECT_EQ(c.request("GET,100"), "OK,1,0,box,100.000,200.000,300.000,-45.500,0.800\r\n");
  EXPECT_EQ(c.request("GET"), "EMPTY,1\r\n");
  EXPECT_EQ(c.request("STATUS"), "OK,DONE,1,42.500,0\r\n");
  EXPECT_EQ(c.request("JOB,sacks"), "OK,sacks\r\n");
  EXPECT_EQ(c.request("JOB,bottles"), "ERR,10,JOB,unknown job bottles\r\n");
  EXPECT_EQ(c.request("TRIGGER,bottles"), "ERR,10,JOB,unknown job bottles\r\n");
  cell.failNextTrigger(Errc::kBusy);
  EXPECT_EQ(c.request("TRIGGER"), "ERR,4,BUSY,scripted trigger failure\r\n");
  cell.failNextTrigger(Errc::kProjector);
  EXPECT_EQ(c.request("TRIGGER"), "ERR,8,PROJECTOR,scripted trigger failure\r\n");
  EXPECT_EQ(c.request("SNAPSHOT,left_cam"), "OK,/var/lib/pickvision/snapshots/snap/1-left_cam\r\n");
  EXPECT_EQ(c.request("FAILED"), "OK,/var/lib/pickvision/snapshots/failed/1-\r\n");
  EXPECT_EQ(c.request("TRIGGER"), "OK,2\r\n");
  cell.failScene(Errc::kCamera, "right camera lost");
  EXPECT_EQ(c.request("GET"), "ERR,7,CAMERA,right camera lost\r\n");
  EXPECT_EQ(c.request("STATUS"), "OK,ERROR,2,42.500,7\r\n");
  EXPECT_EQ(c.request("RESET"), "OK,RESET\r\n");
  EXPECT_EQ(cell.resets(), 1);
  const auto st = server->stats();
  EXPECT_EQ(st.requests[static_cast<int>(RobotCommand::kGet)], 6u);
  EXPECT_EQ(st.errors[static_cast<int>(ProtoCode::kJob)], 2u);
}

TEST_F(Fixture, MalformedOversizedAndBinaryLinesKeepTheConnection) {
  startServer();
  TcpClient c(port);
  EXPECT_EQ(c.request("FLY,HIGH"), "ERR,1,UNKNOWN_COMMAND,unknown command FLY\r\n");
  EXPECT_EQ(c.request("GET,soon"), "ERR,2,BAD_ARGUMENT,GET: timeout_ms must be 0..600000\r\n");
  EXPECT_EQ(c.request(std::string("\0\x01\x02\xff\xfe", 5)),
            "ERR,1,UNKNOWN_COMMAND,unknown command _____\r\n");
  EXPECT_EQ(c.request(std::string("JOB,\0\xff", 6)),
            "ERR,2,BAD_ARGUMENT,JOB: argument holds control or non-ASCII bytes\r\n");
  // 300 bytes, then a second line in the same segment: one LINE_TOO_LONG, then PONG.
  ASSERT_TRUE(c.send(std::string(300, 'X') + "\nPING\n"));
  EXPECT_EQ(c.readLine(), "ERR,3,LINE_TOO_LONG,line longer than 256 bytes discarded\r\n");
  EXPECT_EQ(c.readLine(), "OK,PONG\r\n");
  // 100 kB without a terminator: still one error, the connection survives.
  ASSERT_TRUE(c.send(std::string(100000, 'Y')));
  EXPECT_EQ(c.readLine(), "ERR,3,LINE_TOO_LONG,line longer than 256 bytes discarded\r\n");
  ASSERT_TRUE(c.send("\rPING\r"));
  EXPECT_EQ(c.readLine(), "OK,PONG\r\n");
  EXPECT_EQ(c.request("{\"cmd\": \"GET\", \"timeout_ms\": \"x\"}"),
            "{\"cmd\":\"GET\",\"error\":{\"code\":2,\"name\":\"BAD_ARGUMENT\",\"text\":\"GET: timeout_ms must "
            "be an integer 0..600000\"},\"status\":\"ERR\"}\r\n");
  EXPECT_EQ(c.request("{not json"),
            "{\"cmd\":\"UNKNOWN\",\"error\":{\"code\":2,\"name\":\"BAD_ARGUMENT\",\"text\":\"malformed JSON "
            "request\"},\"status\":\"ERR\"}\r\n");
  EXPECT_EQ(c.request("PING"), "OK,PONG\r\n");
  EXPECT_EQ(server->stats().errors[static_cast<int>(ProtoCode::kLineTooLong)], 2u);
}

TEST_F(Fixture, JsonRequestsGetJsonReplies) {
  startServer();
  TcpClient c(port);
  auto j = nlohmann::json::parse(c.request(R"({"cmd": "TRIGGER", "id": "t1"})"));
  EXPECT_EQ(j["status"], "OK");
  EXPECT_EQ(j["scene_id"], 1);
  EXPECT_EQ(j["id"], "t1");
  cell.publish({test::object("box", 0, 1, 2, 3, 4, 0.5)});
  j = nlohmann::json::parse(c.request(R"({"cmd": "GET", "timeout_ms": 100})"));
  EXPECT_EQ(j["status"], "OK");
  EXPECT_EQ(j["remaining"], 0);
  EXPECT_EQ(j["object"]["model"], "box");
  EXPECT_DOUBLE_EQ(j["object"]["z"].get<double>(), 3.0);
  j = nlohmann::json::parse(c.request(R"({"cmd": "GET"})"));
  EXPECT_EQ(j["status"], "EMPTY");
  j = nlohmann::json::parse(c.request(R"({"cmd": "STATUS"})"));
  EXPECT_EQ(j["state"], "DONE");
  EXPECT_EQ(j["job"], "boxes");
}

TEST_F(Fixture, WaitingGetIsAnsweredWhenTheResultArrives) {
  startServer();
  TcpClient robot(port);
  EXPECT_EQ(robot.request("TRIGGER"), "OK,1\r\n");
  ASSERT_TRUE(robot.send("GET,10000\r\n"));
  ASSERT_TRUE(cell.waitForWaiters(1));
  cell.publish({test::object("box", 0, 1, 2, 3, 4, 0.5)});
  EXPECT_EQ(robot.readLine(), "OK,1,0,box,1.000,2.000,3.000,4.000,0.500\r\n");
}

TEST_F(Fixture, GetTimesOutWithoutConsuming) {
  startServer();
  TcpClient robot(port);
  EXPECT_EQ(robot.request("TRIGGER"), "OK,1\r\n");
  EXPECT_EQ(robot.request("GET,250"), "ERR,5,TIMEOUT,result not ready\r\n");
  EXPECT_EQ(robot.request("GET_ALL,150"), "ERR,5,TIMEOUT,result not ready\r\n");
  cell.publish({test::object("box", 0, 1, 2, 3, 4, 0.5)});
  EXPECT_EQ(robot.request("GET,250"), "OK,1,0,box,1.000,2.000,3.000,4.000,0.500\r\n");
}

TEST_F(Fixture, BusyPortFailsStartNamingTheKey) {
  startServer();
  auto o = localOptions();
  o.port = port;
  RobotServer second(cell, o);
  auto p = second.start();
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().code, Errc::kIo);
  EXPECT_NE(p.error().message.find("tcp_port"), std::string::npos) << p.error().message;
}

TEST_F(Fixture, BlockedGetNeverStallsAnotherClient) {
  startServer();
  TcpClient robot(port), other(port);
  EXPECT_EQ(robot.request("TRIGGER"), "OK,1\r\n");
  ASSERT_TRUE(robot.send("GET,60000\r\n"));
  ASSERT_TRUE(cell.waitForWaiters(1));
  // The other client is served while the first one waits (a stalled server would leave
  // these without a reply until the 60 s GET ends; readLine gives up after 10 s).
  EXPECT_EQ(other.request("PING"), "OK,PONG\r\n");
  EXPECT_EQ(other.request("STATUS"), "OK,BUSY,1,0.000,0\r\n");
  cell.publish({});
  EXPECT_EQ(robot.readLine(), "EMPTY,1\r\n");
}

TEST_F(Fixture, FiftyConcurrentClients) {
  startServer();
  EXPECT_EQ(TcpClient(port).request("TRIGGER"), "OK,1\r\n");
  constexpr int kClients = 50;
  std::vector<std::unique_ptr<TcpClient>> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.push_back(std::make_unique<TcpClient>(port));
    ASSERT_TRUE(clients.back()->connected());
  }
  // Every client waits in GET_ALL at the same time; one result answers all of them.
  for (auto& c : clients) ASSERT_TRUE(c->send("GET_ALL,20000\r\n"));
  ASSERT_TRUE(cell.waitForWaiters(kClients));
  cell.publish({test::object("box", 0, 1, 2, 3, 4, 0.5)});
  for (auto& c : clients) EXPECT_EQ(c->readLine(), "OK,1,1,box,1.000,2.000,3.000,4.000,0.500\r\n");
  std::vector<std::thread> threads;
  std::atomic<int> pongs{0};
  for (auto& c : clients)
    threads.emplace_back([&pongs, &c] {
      for (int k = 0; k < 20; ++k)
        if (c->request("PING") == "OK,PONG\r\n") ++pongs;
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(pongs.load(), kClients * 20);
  EXPECT_EQ(server->stats().active, static_cast<std::uint64_t>(kClients));
}

TEST_F(Fixture, SilentClientIsClosedByIdleTimeoutWhileOthersAreServed) {
  auto o = localOptions();
  o.idleTimeout = 300ms;
  startServer(o);
  TcpClient silent(port), busy(port);
  ASSERT_TRUE(silent.connected());
  EXPECT_EQ(busy.request("PING"), "OK,PONG\r\n");
  EXPECT_TRUE(silent.waitClosed());
  EXPECT_GE(server->stats().idleClosed, 1u);
  TcpClient later(port);
  EXPECT_EQ(later.request("PING"), "OK,PONG\r\n");
}

TEST_F(Fixture, AllowListRefusesOtherAddresses) {
  auto o = localOptions();
  o.allowClients = {"10.0.0.0/8", "fd00::/8"};
  startServer(o);
  TcpClient c(port);
  ASSERT_TRUE(c.connected());  // the kernel accepts; the server closes at once
  EXPECT_TRUE(c.waitClosed());
  EXPECT_EQ(server->stats().refused, 1u);
  EXPECT_EQ(server->stats().accepted, 0u);
}

TEST_F(Fixture, AllowListAdmitsMatchingBlock) {
  auto o = localOptions();
  o.allowClients = {"10.0.0.0/8", "127.0.0.0/8"};
  startServer(o);
  TcpClient c(port);
  EXPECT_EQ(c.request("PING"), "OK,PONG\r\n");
}

TEST_F(Fixture, AllowListReloadKeepsOpenConnections) {
  startServer();
  TcpClient before(port);
  EXPECT_EQ(before.request("PING"), "OK,PONG\r\n");
  ASSERT_FALSE(server->setAllowClients({"not-an-address"}));  // rejected, old list stays
  TcpClient still(port);
  EXPECT_EQ(still.request("PING"), "OK,PONG\r\n");
  ASSERT_TRUE(server->setAllowClients({"192.0.2.1"}));
  TcpClient after(port);
  EXPECT_TRUE(after.waitClosed());
  EXPECT_EQ(before.request("PING"), "OK,PONG\r\n");  // an open connection is not dropped
  EXPECT_EQ(server->stats().refused, 1u);
}

TEST_F(Fixture, Ipv6LoopbackAndCidr) {
  auto o = localOptions();
  o.address = "::";
  o.allowClients = {"::1/128", "127.0.0.1"};
  server = std::make_unique<RobotServer>(cell, o);
  auto p = server->start();
  if (!p) GTEST_SKIP() << "no IPv6 here: " << p.error().describe();
  TcpClient v6(*p, "::1");
  if (!v6.connected()) GTEST_SKIP() << "no IPv6 loopback";
  EXPECT_EQ(v6.request("PING"), "OK,PONG\r\n");
  TcpClient v4(*p, "127.0.0.1");  // IPv4-mapped on the dual-stack socket
  EXPECT_EQ(v4.request("PING"), "OK,PONG\r\n");
}

TEST_F(Fixture, BadAllowListEntryFailsStart) {
  auto o = localOptions();
  o.allowClients = {"192.168.1.0/33"};
  RobotServer s(cell, o);
  auto p = s.start();
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().code, Errc::kConfig);
  EXPECT_NE(p.error().message.find("192.168.1.0/33"), std::string::npos);
}

TEST_F(Fixture, ConnectionLimit) {
  auto o = localOptions();
  o.maxClients = 2;
  startServer(o);
  TcpClient a(port), b(port);
  EXPECT_EQ(a.request("PING"), "OK,PONG\r\n");
  EXPECT_EQ(b.request("PING"), "OK,PONG\r\n");
  TcpClient third(port);
  EXPECT_EQ(third.readLine(), "ERR,13,TOO_MANY_CLIENTS,at most 2 clients\r\n");
  EXPECT_TRUE(third.waitClosed());
  EXPECT_EQ(server->stats().rejectedFull, 1u);
}

TEST_F(Fixture, StopAnswersWaitingClients) {
  startServer();
  TcpClient robot(port);
  EXPECT_EQ(robot.request("TRIGGER"), "OK,1\r\n");
  ASSERT_TRUE(robot.send("GET,60000\r\n"));
  ASSERT_TRUE(cell.waitForWaiters(1));
  auto stopped = std::async(std::launch::async, [&] { server->stop(); });
  EXPECT_EQ(robot.readLine(), "ERR,12,SHUTTING_DOWN,server stopping\r\n");
  EXPECT_TRUE(robot.waitClosed());
  stopped.get();
}

TEST_F(Fixture, UrListenerAndFormatCommand) {
  auto o = localOptions();
  o.urPort = 0;
  startServer(o);
  ASSERT_GT(server->urPort(), 0);
  ASSERT_NE(server->urPort(), port);
  TcpClient ur(server->urPort()), text(port);
  EXPECT_EQ(ur.request("GET"), "(-1,6.000000,0.000000,0.000000,0.000000,0.000000,0.000000)\r\n");
  EXPECT_EQ(ur.request("TRIGGER"), "OK,1\r\n");
  cell.publish({test::object("box", 0, 412.5, -30.25, 450, 0, 0.9),
                test::object("box", 0, 0, 0, 100, 0, 0.9)});
  EXPECT_EQ(ur.request("GET"), "(1,0.412500,-0.030250,0.450000,3.141593,0.000000,0.000000)\r\n");
  EXPECT_EQ(text.request("FORMAT,UR"), "OK,UR\r\n");
  EXPECT_EQ(text.request("GET"), "(1,0.000000,0.000000,0.100000,3.141593,0.000000,0.000000)\r\n");
  EXPECT_EQ(text.request("GET"), "(0,0.000000,0.000000,0.000000,0.000000,0.000000,0.000000)\r\n");
  EXPECT_EQ(text.request("format,text"), "OK,TEXT\r\n");
  EXPECT_EQ(text.request("GET"), "EMPTY,1\r\n");
}

}  // namespace
}  // namespace pv
