// pickvision iosim: plays the Modbus TCP I/O module that switches the projector, for tests,
// demos and trying the daemon without hardware.
#include <csignal>
#include <cstdio>

#include <spdlog/spdlog.h>

#include "drivers/io/io_module_sim.h"
#include "tools/pickvision/commands.h"

namespace pv::cli {
namespace {

std::atomic<bool> gStop{false};
extern "C" void onStopSignal(int) { gStop.store(true); }

}  // namespace

void registerIoSim(CLI::App& app, int& rc) {
  auto* cmd = app.add_subcommand("iosim", "play the Modbus TCP I/O module that switches the projector");
  auto opts = std::make_shared<IoModuleOptions>();
  auto logSwitches = std::make_shared<bool>(false);
  cmd->add_option("--port", opts->port, "TCP port; 0 picks a free one and prints {\"port\": N} on stdout")
      ->required()
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--host", opts->host, "IPv4 address to listen on")->capture_default_str();
  cmd->add_option("--unit", opts->unit, "answer only this unit id (default: every unit)")->check(CLI::Range(0, 255));
  cmd->add_option("--coils", opts->coils, "number of coils")->capture_default_str()->check(CLI::Range(1, 65535));
  cmd->add_flag("--log", *logSwitches, "print every coil switch on stdout as a JSON line");
  cmd->callback([&rc, opts, logSwitches] {
    auto sim = IoModuleSim::listen(*opts);
    if (!sim) {
      std::fprintf(stderr, "pickvision iosim: %s\n", sim.error().message.c_str());
      rc = 1;
      return;
    }
    std::signal(SIGTERM, onStopSignal);
    std::signal(SIGINT, onStopSignal);
    std::printf("{\"port\": %d}\n", (*sim)->port());
    std::fflush(stdout);
    const bool log = *logSwitches;
    auto ok = (*sim)->run(gStop, [log](int coil, bool on) {
      if (!log) return;
      std::printf("{\"coil\": %d, \"on\": %s}\n", coil, on ? "true" : "false");
      std::fflush(stdout);
    });
    if (!ok) {
      std::fprintf(stderr, "pickvision iosim: %s\n", ok.error().message.c_str());
      rc = 1;
      return;
    }
    rc = 0;
  });
}

}  // namespace pv::cli
