// pickvision simulate: scene bundles of a simulated depalletizing cell plus the cell.yaml
// and stereo.yaml that detect/eval accept as they are (DESIGN.md §6, docs/simulator.md).
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "tools/pickvision/commands.h"
#include "tools/sim/simulator.h"

namespace pv::cli {
namespace {

struct SimulateArgs {
  std::string out;
  int scenes = 10;
  std::uint64_t seed = 1;
  std::vector<std::string> models;
  double emptyRatio = 0.05;
  int width = 1280, height = 0;
  int maxLayers = 4;
};

int runSimulate(const SimulateArgs& a) {
  sim::SimulatorOptions o;
  o.seed = a.seed;
  if (!a.models.empty()) {
    auto models = sim::modelsFromNames(a.models);
    if (!models) {
      std::fprintf(stderr, "pickvision simulate: --models: %s\n", models.error().message.c_str());
      return 2;
    }
    o.scenes.models = *models;
  }
  o.scenes.emptyRatio = a.emptyRatio;
  o.scenes.maxLayers = a.maxLayers;
  o.rig.imageSize = cv::Size(a.width, a.height > 0 ? a.height : a.width * 4 / 5);
  auto simulator = sim::CellSimulator::create(o);
  if (!simulator) {
    std::fprintf(stderr, "pickvision simulate: %s\n", simulator.error().describe().c_str());
    return 2;
  }
  const auto start = std::chrono::steady_clock::now();
  auto ok = simulator->writeDataset(a.out, a.scenes, [&](int done) {
    if (done % 50 == 0 || done == a.scenes) spdlog::info("simulate: {}/{} scenes", done, a.scenes);
  });
  if (!ok) {
    std::fprintf(stderr, "pickvision simulate: %s\n", ok.error().describe().c_str());
    return 1;
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("wrote %d scenes, cell.yaml and stereo.yaml to %s in %.1f s (%.0f ms per scene)\n", a.scenes,
              a.out.c_str(), s, a.scenes > 0 ? 1000 * s / a.scenes : 0.0);
  return 0;
}

}  // namespace

void registerSimulate(CLI::App& app, int& rc) {
  auto args = std::make_shared<SimulateArgs>();
  auto* cmd = app.add_subcommand("simulate", "render scene bundles of a simulated cell, with cell.yaml and stereo.yaml");
  cmd->add_option("--out", args->out, "output directory (created; must not hold scene_* of this run)")->required();
  cmd->add_option("--scenes", args->scenes, "number of scenes")->check(CLI::Range(0, 1000000))->capture_default_str();
  cmd->add_option("--seed", args->seed, "random seed; the same seed gives the same files")->capture_default_str();
  cmd->add_option("--models", args->models, "box models, comma-separated: box600, box400, box300 or NAME:LxWxH (mm)")
      ->delimiter(',');
  cmd->add_option("--empty-ratio", args->emptyRatio, "share of empty pallets")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--max-layers", args->maxLayers, "most layers on a pallet")->check(CLI::Range(1, 6))->capture_default_str();
  cmd->add_option("--width", args->width, "image width in pixels (the field of view stays)")
      ->check(CLI::Range(160, 8192))
      ->capture_default_str();
  cmd->add_option("--height", args->height, "image height in pixels (default: 4/5 of the width)")
      ->check(CLI::Range(128, 8192));
  cmd->callback([args, &rc] { rc = runSimulate(*args); });
}

}  // namespace pv::cli
