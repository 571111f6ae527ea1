#include <gtest/gtest.h>

#include <thread>

#include "common/files.h"
#include "drivers/io/projector.h"
#include "pipeline/runtime/pipeline.h"
#include "tests/unit/runtime/scenes_fixture.h"

namespace pv {
namespace {

using namespace std::chrono_literals;

struct Rig {
  explicit Rig(const std::filesystem::path& dir, int pool = 4) {
    auto l = createCamera("left", test::replayConfig(dir));
    auto r = createCamera("right", test::replayConfig(dir));
    PipelineOptions o;
    o.poolSize = pool;
    o.settleOnMs = 0;
    o.settleOffMs = 0;
    o.checkPairSkew = false;  // replay: one synchronous source
    o.frameTimeout = 500ms;
    pipeline = std::make_unique<Pipeline>(std::move(*l), std::move(*r), *projector, results, o);
  }
  std::unique_ptr<Projector> projector = createVirtualProjector();
  ResultStore results;
  std::unique_ptr<Pipeline> pipeline;
};

std::shared_ptr<const SceneRecord> waitScene(ResultStore& store, std::uint64_t id) {
  auto r = store.waitFor(id, std::chrono::steady_clock::now() + 10s);
  return r && r->sceneId == id ? r : nullptr;
}

}  // namespace

TEST(Pipeline, EveryResultComesFromItsOwnScene) {
  const auto dir = test::makeScenes("pv_pipe_order", 3);
  Rig rig(dir);
  ASSERT_TRUE(rig.pipeline->start());
  auto stages = std::make_shared<test::MarkerStages>();
  for (int k = 0; k < 12; ++k) {
    auto id = rig.pipeline->capture(stages);
    ASSERT_TRUE(id) << id.error().message;
    auto r = waitScene(rig.results, *id);
    ASSERT_TRUE(r) << "scene " << *id << " was not published";
    ASSERT_TRUE(r->ok) << r->error.message;
    ASSERT_EQ(r->objects.size(), 1u);
    const int scene = k % 3;  // the replay loops over its three bundles
    EXPECT_EQ(r->objects[0].x, 10 * scene + 1) << "left image of another scene";
    EXPECT_EQ(r->objects[0].y, 10 * scene + 2) << "right image of another scene";
    EXPECT_EQ(r->objects[0].z, 10 * scene + 3) << "gray image of another scene (projector state ignored?)";
  }
  const PipelineStats s = rig.pipeline->stats();
  EXPECT_EQ(s.completed, 12u);
  EXPECT_EQ(s.failed, 0u);
  EXPECT_EQ(s.dropped, 0u);
  EXPECT_EQ(s.range.count, 12u);
  EXPECT_EQ(s.projector.switches, 24u) << "one on and one off per scene";
  rig.pipeline->stop();
  std::filesystem::remove_all(dir);
}

TEST(Pipeline, BackToBackTriggersArePipelinedAndNeverMixed) {
  const auto dir = test::makeScenes("pv_pipe_burst", 4);
  Rig rig(dir, 3);
  ASSERT_TRUE(rig.pipeline->start());
  auto stages = std::make_shared<test::MarkerStages>();
  std::vector<std::uint64_t> ids;
  for (int k = 0; k < 20; ++k) {
    auto id = rig.pipeline->capture(stages);  // waits for a slot when three are in flight
    ASSERT_TRUE(id) << id.error().message;
    ids.push_back(*id);
  }
  auto last = waitScene(rig.results, ids.back());
  ASSERT_TRUE(last);
  EXPECT_EQ(last->objects[0].x, 10 * (19 % 4) + 1);
  rig.pipeline->stop();
  EXPECT_EQ(rig.pipeline->stats().completed + rig.pipeline->stats().failed, 20u);
  EXPECT_EQ(rig.pipeline->stats().failed, 0u);
  std::filesystem::remove_all(dir);
}

TEST(Pipeline, AStageErrorFailsOnlyItsSceneAndImagesAreHeldForSnapshots) {
  const auto dir = test::makeScenes("pv_pipe_err", 2);
  Rig rig(dir);
  std::atomic<int> hooked{0};
  rig.pipeline->setFailedSceneHook([&](const SceneSlot& s) {
    EXPECT_FALSE(s.gray.empty());
    hooked.fetch_add(1);
  });
  ASSERT_TRUE(rig.pipeline->start());
  class Failing final : public SceneStages {
   public:
    Failing() : SceneStages("bad") {}
    Expected<void> range(SceneSlot&) override { return fail(Errc::kCalibration, "image size differs"); }
    Expected<void> extract(SceneSlot&) override { return {}; }
    Expected<void> position(SceneSlot&) override { return {}; }
  };
  auto id = rig.pipeline->capture(std::make_shared<Failing>());
  ASSERT_TRUE(id) << "capture succeeds; the computation fails";
  auto r = waitScene(rig.results, *id);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->ok);
  EXPECT_EQ(r->error.code, Errc::kCalibration);
  EXPECT_EQ(r->job, "bad");
  EXPECT_EQ(hooked.load(), 1);
  auto images = rig.pipeline->imagesOf(*id);
  ASSERT_TRUE(images) << images.error().message;
  EXPECT_EQ(images->gray.at<uchar>(0, 0), 3);
  EXPECT_FALSE(rig.pipeline->imagesOf(*id + 1));
  auto ok = rig.pipeline->capture(std::make_shared<test::MarkerStages>());
  ASSERT_TRUE(ok);
  auto r2 = waitScene(rig.results, *ok);
  ASSERT_TRUE(r2);
  EXPECT_TRUE(r2->ok) << "the next scene is not affected";
  rig.pipeline->stop();
  std::filesystem::remove_all(dir);
}

TEST(Pipeline, ACameraThatCannotOpenIsReportedByName) {
  CameraConfig c = test::replayConfig("/nonexistent/pickvision/scenes");
  auto l = createCamera("left", c);
  auto r = createCamera("right", c);
  auto projector = createVirtualProjector();
  ResultStore results;
  Pipeline p(std::move(*l), std::move(*r), *projector, results, PipelineOptions{});
  auto ok = p.start();
  ASSERT_FALSE(ok);
  EXPECT_EQ(ok.error().code, Errc::kCamera);
  EXPECT_NE(ok.error().message.find("left"), std::string::npos) << ok.error().message;
}

TEST(Pipeline, ADeadProjectorFailsTheTriggerPromptlyWithProjector) {
  const auto dir = test::makeScenes("pv_pipe_proj", 1);
  ProjectorConfig pc;
  pc.enabled = true;
  pc.host = "127.0.0.1";
  pc.port = 1;  // nothing listens there
  pc.timeoutMs = 200;
  auto projector = createModbusProjector(pc);
  auto l = createCamera("left", test::replayConfig(dir));
  auto r = createCamera("right", test::replayConfig(dir));
  ResultStore results;
  Pipeline p(std::move(*l), std::move(*r), *projector, results, PipelineOptions{});
  ASSERT_TRUE(p.start());
  auto id = p.capture(std::make_shared<test::MarkerStages>());
  ASSERT_FALSE(id);
  EXPECT_EQ(id.error().code, Errc::kProjector) << id.error().message;
  auto rec = waitScene(results, p.lastSceneId());
  ASSERT_TRUE(rec) << "a failed capture still publishes its scene, so GET reports the error";
  EXPECT_EQ(rec->error.code, Errc::kProjector);
  p.stop();
  std::filesystem::remove_all(dir);
}

// The replay camera's STALL file hangs grab() the way a driver stuck in the kernel would; the
// watchdog's view of it is stalledThreads(): every thread past the window, by name.
TEST(Pipeline, EveryHungAcquisitionThreadIsNamedUntilItComesBack) {
  const auto dir = test::makeScenes("pv_pipe_stall", 2);
  const auto stall = dir / "STALL";
  Rig rig(dir);
  ASSERT_TRUE(rig.pipeline->start());
  auto stages = std::make_shared<test::MarkerStages>();
  auto id = rig.pipeline->capture(stages);
  ASSERT_TRUE(id) << id.error().message;
  ASSERT_TRUE(waitScene(rig.results, *id));
  constexpr auto kWindow = 300ms;
  auto waitFor = [&](const std::string& names) {
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    std::string now;
    while ((now = rig.pipeline->stalledThreads(kWindow)) != names && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(20ms);
    return now;
  };
  EXPECT_EQ(waitFor(""), "");

  ASSERT_TRUE(writeFileAtomic(stall, ""));  // empty: every replay camera hangs
  auto hung = rig.pipeline->capture(stages);
  ASSERT_FALSE(hung) << "a capture with both cameras hung";
  EXPECT_EQ(hung.error().code, Errc::kCamera) << hung.error().message;
  EXPECT_EQ(waitFor("pv-acq-left, pv-acq-right"), "pv-acq-left, pv-acq-right");
  EXPECT_FALSE(rig.pipeline->healthy(kWindow));

  ASSERT_TRUE(writeFileAtomic(stall, "left\n"));  // the right camera's grab returns
  EXPECT_EQ(waitFor("pv-acq-left"), "pv-acq-left");

  std::filesystem::remove(stall);
  EXPECT_EQ(waitFor(""), "");
  std::shared_ptr<const SceneRecord> back;
  for (int k = 0; k < 3 && !back; ++k)  // a frame that was in flight may still be served stale
    if (auto again = rig.pipeline->capture(stages); again) back = waitScene(rig.results, *again);
  ASSERT_TRUE(back) << "no scene after the cameras came back";
  EXPECT_TRUE(back->ok) << back->error.message;
  rig.pipeline->stop();
  std::filesystem::remove_all(dir);
}

}  // namespace pv
