// pickvisiond pipeline benchmark (not part of ctest). Prints figures:
//   1. trigger-to-poses latency and per-stage times with the real stages on a cell's scenes;
//   2. the robot's wait at GET when it moves T ms between TRIGGER and GET, against a daemon
//      without the overlap (TRIGGER answered after the poses: the robot waits the whole
//      computation), as a ratio;
//   3. scenes per second with TRIGGERs back to back (pipelined stages);
//   4. CPU time and RSS growth over many scenes with light stages on small images, so that
//      10,000 scenes fit in a minute (the runtime is what is measured there, not recognition);
//   5. with --real-memory-scenes N: RSS every N/10 scenes while the REAL stages of the cell run
//      N scenes back to back (the replay loops over the cell's scenes; a cell rendered with
//      `pickvision simulate --width 640` keeps 10,000 scenes within about 20 minutes).
//
// Usage: bench_daemon --config CELL.yaml --scenes DIR [--n 20] [--motion-ms 0,500,1500,3000]
//                     [--memory-scenes 10000] [--real-memory-scenes 10000] [--only-real-memory]
#include <sys/resource.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "config/cell_config.h"
#include "drivers/io/projector.h"
#include "pipeline/runtime/pipeline.h"
#include "tests/unit/runtime/scenes_fixture.h"

namespace {

using namespace pv;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

long rssKb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e6;
}

struct Rig {
  Rig(const std::filesystem::path& scenes, cv::Size size, int pool = 6) {
    CameraConfig c;
    c.driver = "replay";
    c.id = scenes.string();
    PipelineOptions o;
    o.poolSize = pool;
    o.imageSize = size;
    o.settleOnMs = 0;
    o.settleOffMs = 0;
    o.checkPairSkew = false;
    o.slotWait = 120s;  // back-to-back TRIGGERs wait for a slot rather than fail
    pipeline = std::make_unique<Pipeline>(std::move(*createCamera("left", c)), std::move(*createCamera("right", c)),
                                          *projector, results, o);
  }
  std::unique_ptr<Projector> projector = createVirtualProjector();
  ResultStore results;
  std::unique_ptr<Pipeline> pipeline;

  // One TRIGGER; returns its id and how long TRIGGER took.
  std::pair<std::uint64_t, double> trigger(const std::shared_ptr<SceneStages>& s) {
    const auto t0 = Clock::now();
    auto id = pipeline->capture(s);
    if (!id) throw std::runtime_error("capture: " + id.error().message);
    return {*id, ms(Clock::now() - t0)};
  }
  double waitFor(std::uint64_t id) {
    const auto t0 = Clock::now();
    auto r = results.waitFor(id, Clock::now() + 120s);
    if (!r || r->sceneId != id) throw std::runtime_error("no result");
    return ms(Clock::now() - t0);
  }
};

void printStage(const char* name, const LatencyStats& l) {
  std::printf("  %-9s mean %8.2f ms  max %8.2f ms  (%llu)\n", name, l.meanMs, l.maxMs,
              static_cast<unsigned long long>(l.count));
}

// 5. RSS while the real stages run `count` scenes back to back (TRIGGERs wait for a free slot).
int realMemory(const std::filesystem::path& scenes, cv::Size size, const std::shared_ptr<SceneStages>& stages, int count) {
  try {
    Rig rig(scenes, size);
    if (auto ok = rig.pipeline->start(); !ok) return std::fprintf(stderr, "%s\n", ok.error().message.c_str()), 1;
    std::uint64_t last = 0;
    for (int k = 0; k < 50; ++k) last = rig.trigger(stages).first;  // warm-up: every slot, every scene
    rig.waitFor(last);
    const long rss0 = rssKb();
    const double cpu0 = cpuSeconds();
    const auto t0 = Clock::now();
    std::printf("\n5. %d scenes with the real stages, %dx%d, back to back\n  %8s %10s %10s %12s\n", count, size.width,
                size.height, "scenes", "RSS kB", "growth kB", "elapsed s");
    std::printf("  %8d %10ld %10ld %12.1f\n", 0, rss0, 0L, 0.0);
    long rssMax = rss0;
    const int every = std::max(1, count / 10);
    for (int k = 1; k <= count; ++k) {
      last = rig.trigger(stages).first;
      if (k % every == 0 || k == count) {
        rig.waitFor(last);
        const long rss = rssKb();
        rssMax = std::max(rssMax, rss);
        std::printf("  %8d %10ld %10ld %12.1f\n", k, rss, rss - rss0, ms(Clock::now() - t0) / 1000);
        std::fflush(stdout);
      }
    }
    const PipelineStats st = rig.pipeline->stats();
    std::printf("  completed %llu, failed %llu, dropped %llu; CPU %.1f ms per scene; RSS max growth %ld kB\n",
                static_cast<unsigned long long>(st.completed), static_cast<unsigned long long>(st.failed),
                static_cast<unsigned long long>(st.dropped), (cpuSeconds() - cpu0) * 1000 / count, rssMax - rss0);
    rig.pipeline->stop();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pickvisiond pipeline benchmark"};
  std::filesystem::path config, scenes;
  int n = 20, memoryScenes = 10000;
  std::vector<int> motions{0, 500, 1500, 3000};
  app.add_option("--config", config, "cell config whose job 'default' runs the real stages")->required();
  app.add_option("--scenes", scenes, "scene bundles to replay")->required();
  app.add_option("--n", n, "scenes per measurement");
  app.add_option("--motion-ms", motions, "robot motion times between TRIGGER and GET")->delimiter(',');
  app.add_option("--memory-scenes", memoryScenes, "scenes of the memory-growth run");
  int realMemoryScenes = 0;
  bool onlyRealMemory = false;
  app.add_option("--real-memory-scenes", realMemoryScenes, "scenes of the memory run with the real stages (0: none)");
  app.add_flag("--only-real-memory", onlyRealMemory, "run only the memory run with the real stages");
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);

  auto cell = loadCellConfig(config);
  if (!cell) return std::fprintf(stderr, "%s\n", cell.error().message.c_str()), 2;
  auto calib = loadCalibration(cell->calibrationPath);
  if (!calib) return std::fprintf(stderr, "%s\n", calib.error().message.c_str()), 2;
  auto stages = createDepalletizeStages(*cell, *calib, cell->jobs.front());
  if (!stages) return std::fprintf(stderr, "%s\n", stages.error().message.c_str()), 2;
  std::printf("pickvisiond pipeline benchmark, %u hardware threads, images %dx%d\n",
              std::thread::hardware_concurrency(), calib->imageSize.width, calib->imageSize.height);

  if (realMemoryScenes > 0 && realMemory(scenes, calib->imageSize, *stages, realMemoryScenes) != 0) return 1;
  if (onlyRealMemory) return 0;
  try {
    Rig rig(scenes, calib->imageSize);
    if (auto ok = rig.pipeline->start(); !ok) return std::fprintf(stderr, "%s\n", ok.error().message.c_str()), 1;
    for (int k = 0; k < 3; ++k) rig.waitFor(rig.trigger(*stages).first);  // warm-up

    // 1. latency, one scene at a time
    double trig = 0, total = 0;
    for (int k = 0; k < n; ++k) {
      const auto t0 = Clock::now();
      auto [id, t] = rig.trigger(*stages);
      rig.waitFor(id);
      trig += t;
      total += ms(Clock::now() - t0);
    }
    const double compute = total / n - trig / n;
    std::printf("\n1. one scene at a time (%d scenes)\n  TRIGGER answered after %.2f ms (capture)\n"
                "  trigger to poses %.2f ms (computation after TRIGGER %.2f ms)\n", n, trig / n, total / n, compute);
    const PipelineStats s = rig.pipeline->stats();
    printStage("capture", s.capture);
    printStage("range", s.range);
    printStage("extract", s.extract);
    printStage("position", s.position);

    // 2. the robot's wait at GET, moving T ms between TRIGGER and GET
    std::printf("\n2. robot wait at GET (mean of %d scenes); ratio = robot's wait per cycle (TRIGGER + GET)\n"
                "   without the overlap / with it\n  %9s %14s %16s %8s\n", n, "motion ms", "overlap ms",
                "no overlap ms", "ratio");
    for (int motion : motions) {
      double wait = 0, capture = 0;
      for (int k = 0; k < n; ++k) {
        auto [id, t] = rig.trigger(*stages);
        capture += t;
        std::this_thread::sleep_for(std::chrono::milliseconds(motion));  // the robot moves
        wait += rig.waitFor(id);
      }
      wait /= n;
      capture /= n;
      // Without the overlap TRIGGER returns after the poses, so the robot waits the whole
      // computation before it starts moving, whatever its motion time.
      std::printf("  %9d %14.3f %16.2f %8.1f%s\n", motion, wait, compute, (capture + compute) / (capture + wait),
                  motion > compute ? (wait <= 1.0 ? "  (motion > computation: wait <= 1 ms)" : "  (TARGET MISSED)") : "");
    }

    // 3. pipelined throughput
    const auto t0 = Clock::now();
    std::uint64_t last = 0;
    for (int k = 0; k < n; ++k) last = rig.trigger(*stages).first;
    rig.waitFor(last);
    const double secs = ms(Clock::now() - t0) / 1000;
    std::printf("\n3. pipelined: %d TRIGGERs back to back in %.2f s = %.2f scenes/s (sequential: %.2f scenes/s)\n", n,
                secs, n / secs, 1000.0 / (total / n));
    rig.pipeline->stop();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench: %s\n", e.what());
    return 1;
  }

  // 4. memory over many scenes, light stages on small images
  const auto small = test::makeScenes("pv_bench_mem", 4, {160, 120});
  Rig rig(small, {160, 120});
  if (!rig.pipeline->start()) return 1;
  auto light = std::make_shared<test::MarkerStages>();
  for (int k = 0; k < 100; ++k) rig.waitFor(rig.trigger(light).first);
  const long rss0 = rssKb();
  const double cpu0 = cpuSeconds();
  const auto m0 = Clock::now();
  long rssMid = 0;
  for (int k = 0; k < memoryScenes; ++k) {
    rig.waitFor(rig.trigger(light).first);
    if (k == memoryScenes / 2) rssMid = rssKb();
  }
  const double wall = ms(Clock::now() - m0) / 1000;
  const long rss1 = rssKb();
  std::printf("\n4. %d scenes, light stages, 160x120 images: %.1f s, %.0f scenes/s, CPU %.3f ms per scene\n"
              "  RSS %ld kB after warm-up, %ld kB at half, %ld kB at the end: growth %ld kB\n",
              memoryScenes, wall, memoryScenes / wall, (cpuSeconds() - cpu0) * 1000 / memoryScenes, rss0, rssMid, rss1,
              rss1 - rss0);
  rig.pipeline->stop();
  std::filesystem::remove_all(small);
  return 0;
}
