#pragma once
// The PLC Modbus TCP server (DESIGN.md §8, docs/protocols.md) on libmodbus. One thread polls
// the listening socket and every PLC connection and answers each request from the register
// map; a second thread (the worker) runs the commands the PLC starts (TRIGGER waits for the
// capture and then the poses), so a long command never blocks the Modbus loop. The worker
// publishes each result into the map when it is done.

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/error.h"
#include "config/daemon_config.h"
#include "daemon/cell_service.h"
#include "daemon/servers/plc_map.h"

namespace pv {

struct PlcServerOptions {
  std::string address = "0.0.0.0";
  int port = 1502;                             // 0 = any free port
  std::vector<std::string> allowClients;       // empty = every address; IPs and CIDR blocks
  int maxClients = 8;                          // more are closed at once
  std::chrono::milliseconds indicationTimeout{1000};  // a begun request must complete within
  std::chrono::milliseconds idleTimeout{300000};      // no request for this long: closed
  std::chrono::milliseconds resultTimeout{10000};     // TRIGGER / NEXT wait for poses
  WordOrder wordOrder = WordOrder::kABCD;

  static PlcServerOptions fromConfig(const DaemonConfig& d);
};

struct PlcServerStats {
  std::uint64_t accepted = 0, active = 0, refused = 0, rejectedFull = 0, idleClosed = 0;
  std::uint64_t badFrames = 0;        // connections dropped: timeout inside a frame, bad MBAP
  std::uint64_t otherUnit = 0;        // requests to a unit id other than 1 / 255
  std::array<std::uint64_t, 5> requests{};    // FC 3, 4, 6, 16, other
  std::array<std::uint64_t, 12> exceptions{}; // by Modbus exception code
  std::array<std::uint64_t, 5> commands{};    // TRIGGER, NEXT, JOB, RESET, unknown
  std::uint64_t superseded = 0;       // commands replaced by a newer request id before running
};

class PlcServer {
 public:
  // `cell` is borrowed and must outlive the server.
  PlcServer(CellService& cell, PlcServerOptions options);
  ~PlcServer();  // stop()
  PlcServer(const PlcServer&) = delete;
  PlcServer& operator=(const PlcServer&) = delete;

  // Binds and starts the loop and the worker; returns the bound port. Call once.
  // Errors: kConfig (bad allow-list), kInvalidArgument (address), kIo (bind, libmodbus).
  Expected<int> start();
  int port() const;
  // Stops the loop, ends a running command with SHUTTING_DOWN, joins both threads. Idempotent.
  void stop();
  // Replaces the allow-list (SIGHUP reload) without touching open connections; new
  // connections are checked against it. Errors: kConfig naming the bad entry (the old list stays).
  Expected<void> setAllowClients(const std::vector<std::string>& entries);

  PlcServerStats stats() const;     // any thread
  std::string metricsText() const;  // Prometheus text, any thread
  std::array<std::uint16_t, kPlcRegisterCount> registers() const;  // a copy, any thread

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pv
