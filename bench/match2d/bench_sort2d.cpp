// Classification of the 2-D sorting job as in the seed's experiment: 6 parts per scene (two
// of each: crank, bracket, spacer), 50 scenes = 300 recognitions; confusion matrix, success
// rate and CPU time per scene (one thread).
//
// Usage: bench_sort2d [scenes (default 50)]
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>

#include <opencv2/core/utility.hpp>

#include "common/files.h"
#include "pipeline/match2d/sort2d_job.h"
#include "tests/unit/match2d/parts_sim.h"

using namespace pv::match2d;

static double cpuMs() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  char* end = nullptr;
  const long parsed = argc > 1 ? std::strtol(argv[1], &end, 10) : 50;
  if (argc > 2 || (argc > 1 && (end == argv[1] || *end != '\0')) || parsed <= 0 || parsed > 100000) {
    std::fprintf(stderr, "usage: bench_sort2d [SCENES (50)]: a positive count\n");
    return 2;
  }
  const int scenes = static_cast<int>(parsed);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "pv_bench_sort2d";
  std::filesystem::create_directories(dir);
  Sort2dJobSpec spec;
  for (const std::string& name : test::partNames()) {
    const auto sc = test::makePartScene({name}, 99);
    const auto& t = sc.parts[0];
    auto tm = teachFromImage(sc.image, {cvRound(t.u) - 60, cvRound(t.v) - 60, 121, 121}, spec.segmentation).value();
    (void)pv::writeImageAtomic(dir / (name + ".png"), tm.templ);
    (void)pv::writeImageAtomic(dir / (name + "_mask.png"), tm.mask);
    PartModel m;
    m.name = name;
    m.templatePath = name + ".png";
    m.maskPath = name + "_mask.png";
    m.cog = tm.cog;
    spec.models.push_back(m);
  }
  auto job = Sort2dJob::fromSpec(spec, dir).value();
  const std::vector<std::string> cols{"crank", "bracket", "spacer", "none"};
  std::map<std::string, std::map<std::string, int>> cm;
  double ms = 0, minTrue = 1, maxOther = -1;
  int correct = 0, total = 0;
  for (int s = 0; s < scenes; ++s) {
    const auto sc = test::makePartScene({"crank", "bracket", "spacer", "spacer", "bracket", "crank"}, 20000 + s);
    const double t0 = cpuMs();
    const auto parts = job.analyze(sc.image).value();
    ms += cpuMs() - t0;
    for (const auto& t : sc.parts) {
      std::string got = "none";
      for (const auto& p : parts)
        if (std::hypot(p.blob.centroid.x - t.u, p.blob.centroid.y - t.v) < 10) {
          if (p.model >= 0) got = spec.models[p.model].name;
          if (got == t.model) minTrue = std::min(minTrue, p.score);
        }
      ++cm[t.model][got];
      ++total;
      correct += got == t.model;
    }
  }
  std::printf("2-D sorting: %d scenes x 6 parts, 840x600, 3 models, NCC over 360 deg in 2 deg steps, 1 thread\n",
              scenes);
  std::printf("%-10s %8s %8s %8s %15s\n", "true", "crank", "bracket", "spacer", "not recognized");
  for (const char* r : {"crank", "bracket", "spacer"}) {
    std::printf("%-10s", r);
    for (const auto& c : cols) std::printf(" %8d", cm[r][c]);
    std::printf("\n");
  }
  std::printf("success rate %.2f %% (%d of %d), lowest correct score %.3f, %.1f ms CPU per scene\n",
              100.0 * correct / total, correct, total, minTrue, ms / scenes);
  (void)maxOther;
  return 0;
}
