// HTTP /status and /metrics on a real socket (cpp-httplib's own client as the peer).
#include <memory>

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "daemon/servers/http_server.h"
#include "daemon/servers/robot_server.h"
#include "scripted_cell.h"
#include "tcp_client.h"

namespace pv {
namespace {

using test::ScriptedCell;

TEST(HttpServer, StatusAndMetrics) {
  ScriptedCell cell;
  RobotServerOptions ro;
  ro.address = "127.0.0.1";
  ro.port = 0;
  RobotServer robot(cell, ro);
  ASSERT_TRUE(robot.start());
  HttpServerOptions o;
  o.address = "127.0.0.1";
  o.port = 0;
  o.metrics = {[&] { return robot.metricsText(); },
               [] { return std::string("pickvision_pipeline_scenes_total 12\n"); }};
  HttpServer http(cell, o);
  auto port = http.start();
  ASSERT_TRUE(port) << port.error().describe();
  ASSERT_GT(*port, 0);
  {
    test::TcpClient c(robot.port());
    EXPECT_EQ(c.request("TRIGGER"), "OK,1\r\n");
    EXPECT_EQ(c.request("NOPE"), "ERR,1,UNKNOWN_COMMAND,unknown command NOPE\r\n");
  }
  cell.failScene(Errc::kCamera, "left camera lost");

  httplib::Client client("127.0.0.1", *port);
  auto res = client.Get("/status");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  auto j = nlohmann::json::parse(res->body);
  EXPECT_EQ(j["state"], "ERROR");
  EXPECT_EQ(j["last_scene_id"], 1);
  EXPECT_EQ(j["error"]["code"], 7);
  EXPECT_EQ(j["error"]["name"], "CAMERA");
  EXPECT_EQ(j["error"]["text"], "left camera lost");
  EXPECT_EQ(j["job"], "boxes");

  res = client.Get("/metrics");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_NE(res->get_header_value("Content-Type").find("text/plain"), std::string::npos);
  const std::string& m = res->body;
  EXPECT_NE(m.find("pickvision_robot_requests_total{command=\"TRIGGER\"} 1\n"), std::string::npos) << m;
  EXPECT_NE(m.find("pickvision_robot_errors_total{code=\"1\",name=\"UNKNOWN_COMMAND\"} 1\n"),
            std::string::npos);
  EXPECT_NE(m.find("pickvision_robot_connections_total 1\n"), std::string::npos);
  EXPECT_NE(m.find("pickvision_http_requests_total{path=\"/status\"} 1\n"), std::string::npos);
  EXPECT_NE(m.find("pickvision_pipeline_scenes_total 12\n"), std::string::npos);
  EXPECT_EQ(client.Get("/nothing")->status, 404);
  http.stop();
  EXPECT_FALSE(client.Get("/status"));
}

TEST(HttpServer, AllowListAnswers403) {
  ScriptedCell cell;
  HttpServerOptions o;
  o.address = "127.0.0.1";
  o.port = 0;
  o.allowClients = {"10.1.2.3"};
  HttpServer http(cell, o);
  auto port = http.start();
  ASSERT_TRUE(port);
  httplib::Client client("127.0.0.1", *port);
  auto res = client.Get("/status");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 403);
}

TEST(HttpServer, StopRightAfterStartReturns) {
  ScriptedCell cell;
  HttpServerOptions o;
  o.address = "127.0.0.1";
  o.port = 0;
  HttpServer http(cell, o);
  ASSERT_TRUE(http.start());
  http.stop();  // must not hang
  SUCCEED();
}

}  // namespace
}  // namespace pv
