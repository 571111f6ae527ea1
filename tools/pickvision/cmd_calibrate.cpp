#include <cstdio>

#include "tools/pickvision/commands.h"

namespace pv::cli {

void registerCalibrate(CLI::App& app, int& rc) {
  auto* cmd = app.add_subcommand("calibrate", "(not built yet)");
  cmd->allow_extras();
  cmd->callback([&rc] {
    std::fprintf(stderr, "pickvision calibrate: not built yet\n");
    rc = 1;
  });
}

}  // namespace pv::cli
