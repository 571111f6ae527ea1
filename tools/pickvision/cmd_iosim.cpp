#include <cstdio>

#include "tools/pickvision/commands.h"

namespace pv::cli {

void registerIoSim(CLI::App& app, int& rc) {
  auto* cmd = app.add_subcommand("iosim", "(not built yet)");
  cmd->allow_extras();
  cmd->callback([&rc] {
    std::fprintf(stderr, "pickvision iosim: not built yet\n");
    rc = 1;
  });
}

}  // namespace pv::cli
