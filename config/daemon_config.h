#pragma once
// `daemon:` of the cell config: servers, limits and snapshots of pickvisiond.

#include <filesystem>
#include <string>
#include <vector>

namespace pv {

class MapReader;

struct DaemonConfig {
  int tcpPort = 5020;
  int modbusPort = 1502;
  int httpPort = 8080;
  // Pipeline and lifecycle (docs/daemon.md).
  bool autoSnapshot = true;               // save every scene that fails in computation
  int framePool = 6;                      // scene slots in flight (capture .. positioning)
  int slotWaitMs = 2000;                  // TRIGGER waits this long for a free slot, then BUSY
  int shutdownWaitMs = 5000;              // SIGTERM: how long scenes in flight may finish
  std::vector<std::string> allowClients;  // empty = every address; else IPs or CIDR blocks
  int idleTimeoutS = 300;
  std::string floatWordOrder = "ABCD";    // PLC map float32 word order: ABCD | CDAB
  std::filesystem::path snapshotDir;      // empty = <state dir>/snapshots
  int snapshotMaxCount = 200;
  int snapshotMaxMb = 2048;
  // Servers (daemon/servers, docs/protocols.md).
  std::string tcpAddress = "0.0.0.0";     // numeric IPv4/IPv6 listen address; "::" dual stack
  int urPort = -1;                        // robot listener in UR mode; -1 none, 0 any free port
  int maxClients = 64;                    // robot connections served at once
  int getTimeoutMs = 5000;                // GET / GET_ALL without a timeout argument
  std::string modbusAddress = "0.0.0.0";
  int modbusMaxClients = 8;
  int modbusIndicationTimeoutMs = 1000;   // a started Modbus frame must complete within this
  int plcResultTimeoutMs = 10000;         // TRIGGER / NEXT wait for the result at most this
  std::string httpAddress = "0.0.0.0";
};

DaemonConfig parseDaemonConfig(const MapReader& m);

}  // namespace pv
