// pickvision detect: the depalletizing recognition on scene bundles (DESIGN.md §6), one JSON
// line per scene on stdout. docs/recognition.md describes the output and the exit codes.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/detector.h"
#include "pipeline/scene_bundle.h"
#include "tools/pickvision/commands.h"

namespace pv::cli {
namespace {

struct DetectArgs {
  std::string config;
  std::vector<std::string> scenes;
};

double round3(double v) { return std::round(v * 1000.0) / 1000.0; }

nlohmann::json sceneJson(const std::string& scene, const SceneResult& r) {
  nlohmann::json objs = nlohmann::json::array();
  for (const Detection& d : r.objects)
    objs.push_back({{"model", d.model}, {"x", round3(d.x)}, {"y", round3(d.y)}, {"z", round3(d.z)},
                    {"rz", round3(d.rz)}, {"score", round3(d.score)}, {"u", round3(d.u)}, {"v", round3(d.v)},
                    {"image_angle", round3(d.imageAngle)}});
  return {{"scene", scene},
          {"ok", true},
          {"objects", objs},
          {"candidates", r.candidates},
          {"timing_ms",
           {{"total", round3(r.timing.totalMs)},
            {"range", round3(r.timing.rangeMs)},
            {"extract", round3(r.timing.extractMs)},
            {"position", round3(r.timing.positionMs)}}}};
}

int runDetect(const DetectArgs& a) {
  auto loaded = loadDetector(a.config);
  if (!loaded) {
    std::fprintf(stderr, "pickvision detect: %s\n", loaded.error().describe().c_str());
    return 2;
  }
  int failed = 0;
  for (const std::string& scene : a.scenes) {
    Expected<SceneResult> result = [&]() -> Expected<SceneResult> {
      auto bundle = loadSceneBundle(scene);
      if (!bundle) return std::unexpected(bundle.error());
      return loaded->detector->detect(bundle->left, bundle->right, bundle->gray);
    }();
    nlohmann::json line;
    if (result) {
      line = sceneJson(scene, *result);
    } else {
      ++failed;
      line = {{"scene", scene}, {"ok", false}, {"error", result.error().describe()}};
      std::fprintf(stderr, "pickvision detect: %s\n", result.error().describe().c_str());
    }
    std::printf("%s\n", line.dump().c_str());
    std::fflush(stdout);
  }
  return failed ? 1 : 0;
}

}  // namespace

void registerDetect(CLI::App& app, int& rc) {
  auto args = std::make_shared<DetectArgs>();
  auto* cmd = app.add_subcommand("detect", "detect the pickable boxes of scene bundles; one JSON line per scene");
  cmd->add_option("--config", args->config, "cell configuration (cell.yaml)")->required();
  cmd->add_option("scenes", args->scenes, "scene bundle directories")->required();
  cmd->callback([args, &rc] { rc = runDetect(*args); });
}

}  // namespace pv::cli
