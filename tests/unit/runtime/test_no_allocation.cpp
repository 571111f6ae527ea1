// Proves that the live pipeline allocates nothing per scene in the steady state: every heap
// allocation of the process (malloc and friends, which operator new and cv::Mat use) is
// counted while N replayed scenes run through capture, pairing, the three stage threads
// and the result store, after a warm-up that lets every buffer reach its size.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>

#include "drivers/io/projector.h"
#include "pipeline/runtime/pipeline.h"
#include "tests/unit/runtime/scenes_fixture.h"

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace {
std::atomic<bool> gCounting{false};
std::atomic<long> gAllocations{0};
inline void count() {
  if (gCounting.load(std::memory_order_relaxed)) gAllocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* malloc(size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t m) {
  count();
  return __libc_calloc(n, m);
}
void* realloc(void* p, size_t n) {
  count();
  return __libc_realloc(p, n);
}
void* memalign(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  count();
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;  // ENOMEM
}
void free(void* p) { __libc_free(p); }
}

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
  gAllocations.store(0);
  gCounting.store(true);
  const bool ok = runScenes(200);
  gCounting.store(false);
  ASSERT_TRUE(ok) << why;
  EXPECT_EQ(gAllocations.load(), 0) << "heap allocations during 200 steady-state scenes";
  // The counter works: an allocation while counting is seen.
  gCounting.store(true);
  void* probe = std::malloc(64);
  gCounting.store(false);
  std::free(probe);
  EXPECT_EQ(gAllocations.load(), 1);
  p.stop();
  std::filesystem::remove_all(dir);
}

}  // namespace pv
