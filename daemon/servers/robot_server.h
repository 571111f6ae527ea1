#pragma once
// The robot TCP server (DESIGN.md §7, docs/protocols.md). One thread accepts on the text
// port (and the optional UR port); each connection gets its own thread, up to maxClients.
// A thread per connection fits this protocol: requests on a connection are strictly
// sequential and GET blocks in the cell for up to its timeout, so a blocking call per
// connection is the natural shape, and with a bounded count (default 64, a cell has a handful
// of clients) the cost is a few idle stacks. One client's waiting GET never delays another
// client, because they never share a thread.

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/error.h"
#include "config/daemon_config.h"
#include "daemon/cell_service.h"
#include "daemon/servers/protocol_codes.h"
#include "daemon/servers/robot_codec.h"

namespace pv {

struct RobotServerOptions {
  std::string address = "0.0.0.0";
  int port = 5020;                           // 0 = any free port
  int urPort = -1;                           // listener whose connections start in UR mode; -1 none
  std::vector<std::string> allowClients;     // empty = every address; IPs and CIDR blocks
  int maxClients = 64;                       // more are answered TOO_MANY_CLIENTS and closed
  std::chrono::milliseconds idleTimeout{300000};  // no byte received for this long: closed
  std::chrono::milliseconds defaultGetTimeout{5000};
  std::chrono::milliseconds sendTimeout{5000};    // a client that does not read is dropped

  static RobotServerOptions fromConfig(const DaemonConfig& d);
};

struct RobotServerStats {
  std::uint64_t accepted = 0;     // connections served
  std::uint64_t active = 0;       // connections open now
  std::uint64_t refused = 0;      // closed at once: address not in the allow-list
  std::uint64_t rejectedFull = 0; // closed at once: maxClients reached
  std::uint64_t idleClosed = 0;   // closed by the idle timeout
  std::array<std::uint64_t, kRobotCommandCount> requests{};  // by RobotCommand
  std::array<std::uint64_t, kProtoCodeCount> errors{};       // by ProtoCode
};

class RobotServer {
 public:
  // `cell` is borrowed and must outlive the server.
  RobotServer(CellService& cell, RobotServerOptions options);
  ~RobotServer();  // stop()
  RobotServer(const RobotServer&) = delete;
  RobotServer& operator=(const RobotServer&) = delete;

  // Binds and starts serving; returns the bound text port. Call once, from the owner thread.
  // Errors: kConfig (bad allow-list), kInvalidArgument (address), kIo (bind/listen).
  Expected<int> start();
  int port() const;    // bound text port, -1 before start()
  int urPort() const;  // bound UR port, -1 when there is none
  // Stops accepting, answers requests still waiting in GET with SHUTTING_DOWN, closes every
  // connection and joins all threads. Idempotent.
  void stop();
  // Replaces the allow-list (SIGHUP reload) without touching open connections; new
  // connections are checked against it. Errors: kConfig naming the bad entry (the old list stays).
  Expected<void> setAllowClients(const std::vector<std::string>& entries);

  RobotServerStats stats() const;  // any thread
  std::string metricsText() const; // Prometheus text, any thread

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pv
