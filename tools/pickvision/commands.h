#pragma once
// Sub-commands of the pickvision CLI. Each register function adds one sub-command to `app`;
// its callback stores the process exit code in `rc` (0 ok, 1 failure, 2 bad usage/input).

#include <CLI/CLI.hpp>

namespace pv::cli {

void registerSimulate(CLI::App& app, int& rc);
void registerDetect(CLI::App& app, int& rc);
void registerEval(CLI::App& app, int& rc);
void registerDisparity(CLI::App& app, int& rc);
void registerMatch(CLI::App& app, int& rc);
void registerCalibrate(CLI::App& app, int& rc);
void registerTeach(CLI::App& app, int& rc);
void registerIoSim(CLI::App& app, int& rc);

}  // namespace pv::cli
