// pickvision: the offline CLI (simulate, detect, evaluate, calibrate, teach, match).
#include <cstdio>

#include <spdlog/spdlog.h>

#include "tools/pickvision/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"pickvision: offline tools of the pickvision robot-vision appliance"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "pickvision 0.1.0");
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "log progress on stderr");
  int rc = 0;
  pv::cli::registerSimulate(app, rc);
  pv::cli::registerDetect(app, rc);
  pv::cli::registerEval(app, rc);
  pv::cli::registerDisparity(app, rc);
  pv::cli::registerMatch(app, rc);
  pv::cli::registerCalibrate(app, rc);
  pv::cli::registerTeach(app, rc);
  pv::cli::registerIoSim(app, rc);
  app.parse_complete_callback([&] {
    spdlog::set_default_logger(spdlog::default_logger());
    spdlog::set_level(verbose ? spdlog::level::info : spdlog::level::warn);
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return rc;
}
