#pragma once
// pickvisiond's lifecycle, linear and symmetric (the mosquitto shape):
//
//   signals blocked -> config -> calibration + jobs -> devices (cameras or replay, projector)
//   -> pipeline -> servers -> READY=1 (+ the bound ports on stdout) -> loop -> STOPPING=1
//   -> cell drains -> servers -> pipeline -> devices
//
// The loop reads signals from a signalfd (no work in signal handlers): SIGHUP reloads the
// config and jobs without touching the servers' connections (an invalid new config keeps
// the old one and logs why); SIGTERM/SIGINT stop. It pings the systemd watchdog only while
// every pipeline thread keeps coming back to its loop.

#include <filesystem>
#include <optional>
#include <string>

namespace pv {

struct DaemonArgs {
  std::filesystem::path config;
  std::optional<std::filesystem::path> replay;  // serve these scene bundles instead of cameras
  std::optional<int> tcpPort, modbusPort, httpPort;  // override the config's ports
};

// Runs the daemon until SIGTERM/SIGINT. Returns the process exit code: 0 after a clean stop,
// 2 for an invalid configuration or calibration, 1 when a device or server cannot start.
int runDaemon(const DaemonArgs& args);

}  // namespace pv
