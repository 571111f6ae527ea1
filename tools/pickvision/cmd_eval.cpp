#include <cstdio>

#include "tools/pickvision/commands.h"

namespace pv::cli {

void registerEval(CLI::App& app, int& rc) {
  auto* cmd = app.add_subcommand("eval", "(not built yet)");
  cmd->allow_extras();
  cmd->callback([&rc] {
    std::fprintf(stderr, "pickvision eval: not built yet\n");
    rc = 1;
  });
}

}  // namespace pv::cli
