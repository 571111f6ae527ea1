#include <cstdio>

#include "tools/pickvision/commands.h"

namespace pv::cli {

void registerDisparity(CLI::App& app, int& rc) {
  auto* cmd = app.add_subcommand("disparity", "(not built yet)");
  cmd->allow_extras();
  cmd->callback([&rc] {
    std::fprintf(stderr, "pickvision disparity: not built yet\n");
    rc = 1;
  });
}

}  // namespace pv::cli
