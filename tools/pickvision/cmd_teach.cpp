#include <cstdio>

#include "tools/pickvision/commands.h"

namespace pv::cli {

void registerTeach(CLI::App& app, int& rc) {
  auto* cmd = app.add_subcommand("teach", "(not built yet)");
  cmd->allow_extras();
  cmd->callback([&rc] {
    std::fprintf(stderr, "pickvision teach: not built yet\n");
    rc = 1;
  });
}

}  // namespace pv::cli
