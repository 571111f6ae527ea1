// Proves that the live pipeline allocates nothing per scene in the steady state: every heap
// allocation of the process (malloc and friends, which operator new and cv::Mat use; see
// alloc_counter.h) is counted while N replayed scenes run through capture, pairing, the three
// stage threads and the result store, after a warm-up that lets every buffer reach its size.
// The runtime alone, with stages that allocate nothing; test_no_allocation_real.cpp runs the
// real depalletizing stages.
#include <gtest/gtest.h>

#include <cstdlib>

#include "drivers/io/projector.h"
#include "pipeline/runtime/pipeline.h"
#include "tests/unit/runtime/alloc_counter.h"
#include "tests/unit/runtime/scenes_fixture.h"

namespace pv {

TEST(NoAllocation, SteadyStateScenesAllocateNothing) {
  using namespace std::chrono_literals;
  const auto dir = test::makeScenes("pv_noalloc", 3, {320, 240});
  auto l = createCamera("left", test::replayConfig(dir));
  auto r = createCamera("right", test::replayConfig(dir));
  auto projector = createVirtualProjector();
  ResultStore results;
  PipelineOptions o;
  o.poolSize = 4;
  o.imageSize = {320, 240};
  o.settleOnMs = 0;
  o.settleOffMs = 0;
  o.checkPairSkew = false;  // replay: one synchronous source
  Pipeline p(std::move(*l), std::move(*r), *projector, results, o);
  ASSERT_TRUE(p.start());
  auto stages = std::make_shared<test::MarkerStages>();
  std::string why;
  auto runScenes = [&](int n) {
    for (int k = 0; k < n; ++k) {
      auto id = p.capture(stages);
      if (!id) {
        why = id.error().message;
        return false;
      }
      auto rec = results.waitFor(*id, std::chrono::steady_clock::now() + 10s);
      if (!rec || rec->sceneId != *id || !rec->ok) {
        why = rec ? "scene " + std::to_string(rec->sceneId) + ": " + rec->error.message : "no record";
        return false;
      }
    }
    return true;
  };
  ASSERT_TRUE(runScenes(30)) << "warm-up: " << why;
  test::alloc::start();
  const bool ok = runScenes(200);
  const long n = test::alloc::stop();
  ASSERT_TRUE(ok) << why;
  EXPECT_EQ(n, 0) << "heap allocations during 200 steady-state scenes: " << test::alloc::describe();
  // The counter works: an allocation while counting is seen.
  test::alloc::start();
  void* (*volatile mallocFn)(size_t) = std::malloc;  // not elided with its free()
  void* probe = mallocFn(64);
  test::alloc::stop();
  std::free(probe);
  EXPECT_EQ(test::alloc::total(), 1);
  p.stop();
  std::filesystem::remove_all(dir);
}

}  // namespace pv
