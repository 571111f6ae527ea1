// The CellService semantics the servers rely on, on the real pipeline and replay camera.
#include <gtest/gtest.h>

#include <thread>

#include "daemon/live_cell.h"
#include "drivers/io/projector.h"
#include "tests/unit/runtime/scenes_fixture.h"

namespace pv {
namespace {

using namespace std::chrono_literals;

// Position stage that only finishes when the test opens the gate, so "still computing" is
// a state the test controls rather than a race.
class GatedStages final : public SceneStages {
 public:
  explicit GatedStages(std::string job) : SceneStages(std::move(job)) {}
  Expected<void> range(SceneSlot& s) override { return marker_.range(s); }
  Expected<void> extract(SceneSlot& s) override { return marker_.extract(s); }
  Expected<void> position(SceneSlot& s) override {
    std::unique_lock lock(m_);
    cv_.wait(lock, [&] { return open_; });
    auto ok = marker_.position(s);
    s.objects.push_back(s.objects.front());  // two objects per scene
    s.objects.back().x += 1000;
    return ok;
  }
  void open() {
    {
      std::lock_guard lock(m_);
      open_ = true;
    }
    cv_.notify_all();
  }

 private:
  test::MarkerStages marker_;
  std::mutex m_;
  std::condition_variable cv_;
  bool open_ = false;
};

struct CellRig {
  CellRig() {
    dir = test::makeScenes("pv_cell", 2);
    auto l = createCamera("left", test::replayConfig(dir));
    auto r = createCamera("right", test::replayConfig(dir));
    PipelineOptions o;
    o.settleOnMs = o.settleOffMs = 0;
    o.checkPairSkew = false;
    // Bounds, not timing: a loaded machine may leave a camera thread unscheduled for seconds.
    o.frameTimeout = 30s;
    o.slotWait = 30s;
    pipeline = std::make_unique<Pipeline>(std::move(*l), std::move(*r), *projector, results, o);
    snapshots = std::make_unique<SnapshotStore>(dir / "snapshots", 3, 1u << 30);
    gate = std::make_shared<GatedStages>("gated");
    JobSet jobs;
    jobs.names = {"default", "gated"};
    jobs.stages = {std::make_shared<test::MarkerStages>("default"), gate};
    jobs.models = {"box", "marker"};
    cell = std::make_unique<LiveCell>(*pipeline, results, *snapshots, jobs, true);
    started = bool(pipeline->start());
  }
  ~CellRig() {
    gate->open();
    cell->shutdown(1s);
    pipeline->stop();
    cell.reset();
    std::filesystem::remove_all(dir);
  }
  std::filesystem::path dir;
  std::unique_ptr<Projector> projector = createVirtualProjector();
  ResultStore results;
  std::unique_ptr<Pipeline> pipeline;
  std::unique_ptr<SnapshotStore> snapshots;
  std::shared_ptr<GatedStages> gate;
  std::unique_ptr<LiveCell> cell;
  bool started = false;
};

}  // namespace

TEST(LiveCell, GetBeforeAnyTriggerIsNotTriggered) {
  CellRig rig;
  ASSERT_TRUE(rig.started);
  auto n = rig.cell->next(10ms);
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().code, Errc::kState);
  EXPECT_EQ(rig.cell->status().state, CellState::kIdle);
}

TEST(LiveCell, NextHandsOutEachObjectOnceThenEmptyAndAllDoesNotConsume) {
  CellRig rig;
  ASSERT_TRUE(rig.started);
  ASSERT_TRUE(rig.cell->setJob("gated"));
  auto id = rig.cell->trigger("");
  ASSERT_TRUE(id) << id.error().message;
  EXPECT_EQ(rig.cell->status().state, CellState::kBusy) << "images in, poses not yet";
  auto early = rig.cell->next(20ms);
  ASSERT_FALSE(early);
  EXPECT_EQ(early.error().code, Errc::kTimeout);
  rig.gate->open();
  auto all = rig.cell->allObjects(10s);
  ASSERT_TRUE(all) << all.error().message;
  EXPECT_EQ(all->sceneId, *id);
  ASSERT_EQ(all->objects.size(), 2u);
  EXPECT_EQ(all->objects[0].modelIndex, 1) << "HR16 indexes the cell's models by name";
  auto a = rig.cell->next(1s);
  auto b = rig.cell->next(1s);
  auto c = rig.cell->next(1s);
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->remaining, 1);
  EXPECT_EQ(b->remaining, 0);
  EXPECT_DOUBLE_EQ(b->object->x, a->object->x + 1000);
  EXPECT_FALSE(c->object.has_value()) << "EMPTY once every object was handed out";
  EXPECT_EQ(rig.cell->status().state, CellState::kEmpty);
  EXPECT_EQ(rig.cell->allObjects(1s)->objects.size(), 2u);
}

TEST(LiveCell, AGetWaitingOnAnOldSceneAnswersWithTheNewOneNeverTheOld) {
  CellRig rig;
  ASSERT_TRUE(rig.started);
  auto first = rig.cell->trigger("gated");
  ASSERT_TRUE(first);
  Expected<NextObject> got = fail(Errc::kInternal, "not run");
  std::thread waiter([&] { got = rig.cell->next(10s); });
  auto second = rig.cell->trigger("default");  // a newer scene while the first is computed
  ASSERT_TRUE(second) << second.error().message;
  rig.gate->open();
  waiter.join();
  ASSERT_TRUE(got) << got.error().message;
  EXPECT_EQ(got->sceneId, *second);
  ASSERT_TRUE(got->object);
  EXPECT_EQ(got->object->x, 11) << "scene 2's left image: the objects come from the newest scene";
}

TEST(LiveCell, UnknownJobIsAJobError) {
  CellRig rig;
  ASSERT_TRUE(rig.started);
  auto t = rig.cell->trigger("nope");
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().code, Errc::kJob);
  EXPECT_EQ(rig.cell->jobNames(), (std::vector<std::string>{"default", "gated"}));
  EXPECT_FALSE(rig.cell->setJob("nope"));
}

TEST(LiveCell, SnapshotsAreReplayableBundlesWithinTheLimits) {
  CellRig rig;
  ASSERT_TRUE(rig.started);
  for (int k = 0; k < 5; ++k) {
    auto id = rig.cell->trigger("default");
    ASSERT_TRUE(id) << id.error().message;
    // SNAPSHOT waits at most 5 s for the scene it saves; here the scene is awaited first
    // (bounded), so a slow machine cannot turn that wait into a failure.
    auto rec = rig.results.waitFor(*id, std::chrono::steady_clock::now() + 60s);
    ASSERT_TRUE(rec && rec->sceneId == *id) << "scene " << *id << " was not computed within 60 s";
    auto path = rig.cell->snapshot("tag," + std::to_string(k), k % 2 == 1);
    ASSERT_TRUE(path) << path.error().message;
    auto b = loadSceneBundle(*path);
    ASSERT_TRUE(b) << b.error().message;
    EXPECT_EQ(b->gray.at<uchar>(0, 0), 10 * (k % 2) + 3);
    ASSERT_TRUE(b->meta);
    EXPECT_EQ((*b->meta)["scene_id"], k + 1);
    EXPECT_EQ((*b->meta)["tag"], "tag," + std::to_string(k));
    EXPECT_EQ((*b->meta)["kind"], k % 2 ? "failed" : "snapshot");
    EXPECT_EQ((*b->meta)["objects"].size(), 1u);
  }
  int count = 0;
  for (const auto& e : std::filesystem::directory_iterator(rig.dir / "snapshots")) count += e.is_directory();
  EXPECT_EQ(count, 3) << "snapshot_max_count keeps the newest three";
}

TEST(LiveCell, ShutdownAnswersWaitingClientsWithAnError) {
  CellRig rig;
  ASSERT_TRUE(rig.started);
  ASSERT_TRUE(rig.cell->trigger("gated"));
  Expected<SceneObjects> got = fail(Errc::kInternal, "not run");
  std::thread waiter([&] { got = rig.cell->allObjects(30s); });
  rig.cell->shutdown(20ms);  // the gate stays shut: the scene cannot finish in time
  waiter.join();
  ASSERT_FALSE(got);
  EXPECT_EQ(got.error().code, Errc::kShutdown) << got.error().message;
  EXPECT_FALSE(rig.cell->trigger(""));
}

}  // namespace pv
