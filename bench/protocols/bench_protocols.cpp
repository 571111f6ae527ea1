// Protocol server figures on loopback, each against a peer measured in the same run:
// - robot PING round trip vs an HTTP GET round trip on cpp-httplib (keep-alive);
// - PLC FC3 read of HR0..HR31 through PlcServer vs a plain libmodbus server loop
//   (modbus_receive + modbus_reply on the same mapping) read by the same libmodbus client;
// - 50 robot clients pinging at once: requests per second.
// Prints one line per figure. Not part of the test run.
#include <modbus/modbus.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <httplib.h>

#include "daemon/servers/http_server.h"
#include "daemon/servers/net.h"
#include "daemon/servers/plc_server.h"
#include "daemon/servers/robot_server.h"
#include "../../tests/unit/daemon/scripted_cell.h"
#include "../../tests/unit/daemon/tcp_client.h"

namespace {

using Clock = std::chrono::steady_clock;

template <class F>
double microsPerCall(int n, F&& f) {
  const auto t0 = Clock::now();
  for (int i = 0; i < n; ++i) f();
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / n;
}

double modbusRead(int port, int n) {
  modbus_t* ctx = modbus_new_tcp("127.0.0.1", port);
  if (!ctx || modbus_connect(ctx) != 0) return -1;
  std::uint16_t regs[32];
  const double us = microsPerCall(n, [&] { modbus_read_registers(ctx, 0, 32, regs); });
  modbus_close(ctx);
  modbus_free(ctx);
  return us;
}

// The peer: the loop libmodbus's own examples use, one client at a time.
struct PlainModbusServer {
  PlainModbusServer() {
    auto fd = pv::listenTcp("127.0.0.1", 0);
    listen = std::move(*fd);
    port = pv::boundPort(listen.get());
    thread = std::thread([this] {
      modbus_t* ctx = modbus_new_tcp("127.0.0.1", port);
      modbus_mapping_t* map = modbus_mapping_new_start_address(0, 0, 0, 0, 0, 32, 0, 32);
      const int client = ::accept(listen.get(), nullptr, nullptr);
      modbus_set_socket(ctx, client);
      std::uint8_t req[MODBUS_TCP_MAX_ADU_LENGTH];
      for (;;) {
        const int rc = modbus_receive(ctx, req);
        if (rc < 0) break;
        modbus_reply(ctx, req, rc, map);
      }
      ::close(client);
      modbus_mapping_free(map);
      modbus_free(ctx);
    });
  }
  ~PlainModbusServer() { thread.join(); }
  pv::UniqueFd listen;
  int port = 0;
  std::thread thread;
};

}  // namespace

int main() {
  pv::test::ScriptedCell cell;
  pv::RobotServerOptions ro;
  ro.address = "127.0.0.1";
  ro.port = 0;
  pv::RobotServer robot(cell, ro);
  const int robotPort = *robot.start();
  pv::HttpServerOptions ho;
  ho.address = "127.0.0.1";
  ho.port = 0;
  pv::HttpServer http(cell, ho);
  const int httpPort = *http.start();
  pv::PlcServerOptions po;
  po.address = "127.0.0.1";
  po.port = 0;
  pv::PlcServer plc(cell, po);
  const int plcPort = *plc.start();

  constexpr int kN = 20000;
  pv::test::TcpClient client(robotPort);
  microsPerCall(2000, [&] { client.request("PING"); });  // warm up caches and the scheduler
  const double ping = microsPerCall(kN, [&] { client.request("PING"); });
  httplib::Client hc("127.0.0.1", httpPort);
  hc.set_keep_alive(true);
  hc.set_tcp_nodelay(true);
  const double httpGet = microsPerCall(kN / 4, [&] { hc.Get("/status"); });
  std::printf("robot PING round trip: %.1f us; cpp-httplib GET /status: %.1f us; ratio %.2f\n", ping,
              httpGet, httpGet / ping);

  client.request("TRIGGER");
  cell.publish({pv::test::object("box", 0, 1, 2, 3, 4, 0.5)});
  const double getAll = microsPerCall(kN, [&] { client.request("GET_ALL"); });
  std::printf("robot GET_ALL round trip (result ready): %.1f us\n", getAll);

  double peer = 0;
  {
    PlainModbusServer plain;
    peer = modbusRead(plain.port, kN);
  }
  const double ours = modbusRead(plcPort, kN);
  std::printf("PLC FC3 32 registers: PlcServer %.1f us; plain libmodbus loop %.1f us; ratio %.2f\n",
              ours, peer, ours / peer);

  constexpr int kClients = 50, kPerClient = 2000;
  std::vector<std::unique_ptr<pv::test::TcpClient>> clients;
  for (int i = 0; i < kClients; ++i) clients.push_back(std::make_unique<pv::test::TcpClient>(robotPort));
  std::vector<std::thread> threads;
  const auto t0 = Clock::now();
  for (auto& c : clients)
    threads.emplace_back([&c] {
      for (int k = 0; k < kPerClient; ++k) c->request("PING");
    });
  for (auto& t : threads) t.join();
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("50 robot clients: %.0f requests/s\n", kClients * kPerClient / s);
  return 0;
}
