// pv_sort2d_scenes: writes generated 2-D sorting scenes for the daemon's black-box test, from
// the parts generator of the unit tests (tests/unit/match2d/parts_sim.h): one teaching image
// per part type (one part each), a directory of single camera images (a replay source of a
// single-camera cell) and manifest.json with the truth of every part.
//
//   pv_sort2d_scenes OUT_DIR SCENES SEED
//
// OUT_DIR/teach/<model>.png, OUT_DIR/scenes/scene_NNN.png, OUT_DIR/manifest.json:
//   {"size": [w, h], "teach": [{"model", "image", "roi": [x, y, w, h], "angle"}],
//    "scenes": [{"image", "parts": [{"model", "u", "v", "angle"}]}]}
// (u, v: centre of gravity in pixels; angle: degrees, getRotationMatrix2D sign.)
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "common/files.h"
#include "tests/unit/match2d/parts_sim.h"

namespace fs = std::filesystem;
using namespace pv::match2d::test;

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: pv_sort2d_scenes OUT_DIR SCENES SEED\n");
    return 2;
  }
  const fs::path out(argv[1]);
  const int scenes = std::atoi(argv[2]);
  const unsigned seed = static_cast<unsigned>(std::atoi(argv[3]));
  if (scenes < 1 || scenes > 999) {
    std::fprintf(stderr, "pv_sort2d_scenes: SCENES must be 1..999\n");
    return 2;
  }
  fs::create_directories(out / "teach");
  fs::create_directories(out / "scenes");
  nlohmann::json manifest{{"size", {840, 600}}, {"teach", nlohmann::json::array()}, {"scenes", nlohmann::json::array()}};
  auto write = [](const fs::path& p, const cv::Mat& img) {
    if (auto ok = pv::writeImageAtomic(p, img); !ok) {
      std::fprintf(stderr, "pv_sort2d_scenes: %s\n", ok.error().message.c_str());
      std::exit(1);
    }
  };
  for (const std::string& name : partNames()) {
    const PartScene sc = makePartScene({name}, 99);
    const PartTruth& t = sc.parts[0];
    const fs::path img = out / "teach" / (name + ".png");
    write(img, sc.image);
    manifest["teach"].push_back({{"model", name}, {"image", img.string()},
                                 {"roi", {cvRound(t.u) - 60, cvRound(t.v) - 60, 121, 121}}, {"angle", t.angle}});
  }
  for (int k = 0; k < scenes; ++k) {
    const PartScene sc = makePartScene({"crank", "bracket", "spacer", "bracket", "crank", "unknown"}, seed + k);
    char file[32];
    std::snprintf(file, sizeof file, "scene_%03d.png", k);
    const fs::path img = out / "scenes" / file;
    write(img, sc.image);
    nlohmann::json parts = nlohmann::json::array();
    for (const PartTruth& t : sc.parts) parts.push_back({{"model", t.model}, {"u", t.u}, {"v", t.v}, {"angle", t.angle}});
    manifest["scenes"].push_back({{"image", img.string()}, {"parts", parts}});
  }
  if (auto ok = pv::writeFileAtomic(out / "manifest.json", manifest.dump(1) + "\n"); !ok) {
    std::fprintf(stderr, "pv_sort2d_scenes: %s\n", ok.error().message.c_str());
    return 1;
  }
  return 0;
}
