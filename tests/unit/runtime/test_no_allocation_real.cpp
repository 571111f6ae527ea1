// Proves that the live pipeline with the REAL depalletizing stages (createDepalletizeStages:
// the daemon's range, extraction and positioning with the residual rounds) allocates nothing
// per scene in the steady state, on scenes of the cell simulator.
//
// What is counted: every heap allocation of every thread of the process (alloc_counter.h),
// each attributed to the pickvision function that made it or called into a library:
// the capturing thread (the test thread here, a server thread in the daemon), both
// acquisition threads, the range, extraction and positioning threads, the result store, and
// OpenCV's own worker threads at their default number. Warm-up: two passes over the scenes,
// so every buffer of the stages, the slots and the result records reaches the size of the
// largest scene. Then two more passes over the same scenes must allocate nothing in
// pickvision code; the few allocations inside OpenCV functions are listed below and printed.
//
// PV_ALLOC_BACKTRACE=1 in the environment prints the call stacks of the first counted
// allocations (resolve them with addr2line -Cfe on the test binary).
#include <gtest/gtest.h>

#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "config/calibration.h"
#include "config/cell_config.h"
#include "drivers/io/projector.h"
#include "pipeline/runtime/pipeline.h"
#include "tests/unit/runtime/alloc_counter.h"
#include "tests/unit/runtime/scenes_fixture.h"
#include "tools/sim/simulator.h"

// The slow variant of the binary builds it at 1280 px (the simulator's default size).
#ifndef PV_NOALLOC_WIDTH
#define PV_NOALLOC_WIDTH 640
#define PV_NOALLOC_SUITE NoAllocationRealStages
#else
#define PV_NOALLOC_SUITE NoAllocationRealStagesFullSize
#endif

namespace pv {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr int kScenes = 4;
constexpr int kPasses = 2;
constexpr int kPoolSize = 4;

// What a scene's record said, kept without allocating inside the counted window.
struct Seen {
  std::size_t objects = 0;
  double sum = 0;  // of x + y + z + rz over the objects
};

}  // namespace

TEST(PV_NOALLOC_SUITE, DepalletizingScenesAllocateNothingOnceWarm) {
  sim::SimulatorOptions so;
  so.seed = 3;
  so.rig.imageSize = cv::Size(PV_NOALLOC_WIDTH, PV_NOALLOC_WIDTH * 4 / 5);
  auto simulator = sim::CellSimulator::create(so);
  ASSERT_TRUE(simulator) << simulator.error().message;
  const fs::path dir = fs::temp_directory_path() / ("pv_noalloc_real_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ASSERT_TRUE(simulator->writeDataset(dir, kScenes));
  auto cell = loadCellConfig(dir / "cell.yaml");
  ASSERT_TRUE(cell) << cell.error().message;
  auto calib = loadCalibration(cell->calibrationPath);
  ASSERT_TRUE(calib) << calib.error().message;
  auto stages = createDepalletizeStages(*cell, *calib, cell->jobs.front());
  ASSERT_TRUE(stages) << stages.error().message;

  // PV_CV_THREADS=N runs OpenCV with N threads (cv::setNumThreads; 0 = in the calling thread)
  // instead of its default, to see what its thread pool adds.
  if (const char* t = std::getenv("PV_CV_THREADS")) cv::setNumThreads(std::atoi(t));
  auto l = createCamera("left", test::replayConfig(dir));
  auto r = createCamera("right", test::replayConfig(dir));
  auto projector = createVirtualProjector();
  ResultStore results;
  PipelineOptions o;
  o.poolSize = kPoolSize;
  o.imageSize = calib->imageSize;
  o.settleOnMs = 0;
  o.settleOffMs = 0;
  o.checkPairSkew = false;  // replay: one synchronous source
  o.frameTimeout = 10s;     // a loaded machine must not turn into a camera error
  Pipeline p(std::move(*l), std::move(*r), *projector, results, o);
  ASSERT_TRUE(p.start());

  std::array<Seen, kScenes * kPasses * 2> seen{};
  const char* why = nullptr;
  int done = 0;
  auto runPass = [&] {
    for (int k = 0; k < kScenes; ++k, ++done) {
      auto id = p.capture(*stages);
      if (!id) return why = "capture failed", false;
      auto rec = results.waitFor(*id, std::chrono::steady_clock::now() + 300s);
      if (!rec || rec->sceneId != *id) return why = "no record for the scene", false;
      if (!rec->ok) return why = "a scene failed in the stages", false;
      Seen& s = seen[static_cast<std::size_t>(done)];
      s.objects = rec->objects.size();
      for (const Detection& d : rec->objects) s.sum += d.x + d.y + d.z + d.rz;
    }
    return true;
  };
  for (int pass = 0; pass < kPasses; ++pass) ASSERT_TRUE(runPass()) << "warm-up: " << why;
  // Every slot of the pool once: scenes one at a time may keep cycling through a few of them,
  // and a slot's buffers are sized on its first scene. Back-to-back triggers take them all.
  {
    std::array<std::uint64_t, kPoolSize> ids{};
    for (auto& id : ids) {
      auto got = p.capture(*stages);
      ASSERT_TRUE(got) << "warm-up of the pool: capture failed";
      id = *got;
    }
    for (auto id : ids) ASSERT_TRUE(results.waitFor(id, std::chrono::steady_clock::now() + 300s));
  }

  const bool backtraces = std::getenv("PV_ALLOC_BACKTRACE") != nullptr;
  test::alloc::start(backtraces, true);
  bool ok = true;
  for (int pass = 0; pass < kPasses && ok; ++pass) ok = runPass();
  const long n = test::alloc::stop();
  ASSERT_TRUE(ok) << why;
  if (n > 0 && backtraces) test::alloc::printBacktraces();

  // Zero in pickvision's own code (stages, kernels, runtime, every thread). What is left is
  // inside OpenCV 4.6 functions that take scratch memory on every call and that the stages
  // cannot hand a buffer to: StereoBM's compute (its BufferBM), remap (per-stripe map
  // buffers), resize with INTER_AREA (its tables), fillConvexPoly (a copy of the points) and
  // the jobs of OpenCV's parallel_for threads. Those are counted and printed; any other
  // source fails.
  const double scenes = kScenes * kPasses;
  long inOpenCv = 0;
  const std::string allowed[] = {"pv::RectifiedMatcher::compute", "pv::RangeStage::rectify",
                                 "pv::PositionStage::makeView", "pv::ExtractStage::resolveLayer",
                                 "pv::ExtractStage::extractResidual"};
  std::printf("steady-state allocations per scene (%dx%d, %d scenes counted, %ld in all):\n", so.rig.imageSize.width,
              so.rig.imageSize.height, kScenes * kPasses, n);
  for (const auto& src : test::alloc::sources()) {
    const bool openCv = src.library.rfind("libopencv", 0) == 0;
    bool known = false;
    for (const auto& a : allowed) known |= src.caller.rfind(a, 0) == 0;
    known |= src.caller.empty();  // an OpenCV worker thread: no pickvision frame on its stack
    std::printf("  %7.2f  %s -> %s %s\n", src.count / scenes, src.caller.empty() ? "(OpenCV thread)" : src.caller.c_str(),
                src.library.empty() ? "(pickvision code)" : src.library.c_str(), src.symbol.c_str());
    EXPECT_TRUE(openCv && known) << src.count << " allocations by " << (src.caller.empty() ? "a library thread" : src.caller)
                                 << (src.library.empty() ? " itself" : " in " + src.library + " " + src.symbol);
    if (openCv && known) inOpenCv += src.count;
  }
  std::printf("  pickvision code: %ld; inside OpenCV: %.1f per scene\n", n - inOpenCv, inOpenCv / scenes);
  EXPECT_EQ(n - inOpenCv, 0) << "per thread: " << test::alloc::describe();

  // The stages really recognized boxes, and the counted passes computed what the warm-up did.
  std::size_t objects = 0;
  for (int i = 0; i < kScenes * kPasses; ++i) {
    const Seen &warm = seen[static_cast<std::size_t>(i % kScenes)], &counted = seen[static_cast<std::size_t>(i + kScenes * kPasses)];
    EXPECT_EQ(counted.objects, warm.objects) << "scene " << i % kScenes;
    EXPECT_DOUBLE_EQ(counted.sum, warm.sum) << "scene " << i % kScenes;
    objects += counted.objects;
  }
  EXPECT_GT(objects, static_cast<std::size_t>(kScenes * kPasses)) << "the scenes hold boxes the stages find";
  p.stop();
  fs::remove_all(dir);
}

}  // namespace pv
