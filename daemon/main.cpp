// pickvisiond: the pickvision daemon (DESIGN.md §2, docs/daemon.md).
#include <cstdio>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "daemon/daemon.h"

int main(int argc, char** argv) {
  CLI::App app{"pickvisiond: the pickvision robot-vision daemon"};
  app.set_version_flag("--version", "pickvisiond 0.1.0");
  pv::DaemonArgs args;
  std::string logLevel = "info";
  int tcp = -1, modbus = -1, http = -1;
  app.add_option("--config", args.config, "cell configuration (YAML)")->required();
  app.add_option("--replay", args.replay, "serve the scene bundles of this directory (looping) instead of the cameras");
  app.add_option("--tcp-port", tcp, "robot TCP port (0: any free port)")->check(CLI::Range(0, 65535));
  app.add_option("--modbus-port", modbus, "PLC Modbus TCP port (0: any free port)")->check(CLI::Range(0, 65535));
  app.add_option("--http-port", http, "HTTP status/metrics port (0: any free port)")->check(CLI::Range(0, 65535));
  app.add_option("--log-level", logLevel, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (tcp >= 0) args.tcpPort = tcp;
  if (modbus >= 0) args.modbusPort = modbus;
  if (http >= 0) args.httpPort = http;
  spdlog::set_level(spdlog::level::from_str(logLevel));
  // Logs go to stderr (the journal under systemd); stdout carries only the ports line.
  spdlog::set_default_logger(spdlog::stderr_color_mt("pickvisiond"));
  spdlog::set_level(spdlog::level::from_str(logLevel));
  return pv::runDaemon(args);
}
