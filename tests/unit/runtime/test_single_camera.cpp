// A single-camera cell (2-D sorting): the replay camera serves a directory of single images
// (and gray-only bundles), and the pipeline grabs only the left camera's gray image for a
// job that needs no stereo pair, with the projector left off and nothing to pair.
#include <gtest/gtest.h>

#include "common/files.h"
#include "daemon/live_cell.h"
#include "drivers/io/projector.h"
#include "pipeline/runtime/pipeline.h"
#include "tests/unit/runtime/scenes_fixture.h"

namespace pv {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

// image_000.png .. : constant images 10k + 3, like the gray images of makeScenes.
fs::path makeImages(const std::string& name, int count) {
  const auto dir = fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (int k = 0; k < count; ++k) {
    char file[32];
    std::snprintf(file, sizeof file, "image_%03d.png", k);
    if (!writeImageAtomic(dir / file, cv::Mat(48, 64, CV_8UC1, cv::Scalar(10 * k + 3)))) return {};
  }
  return dir;
}

// The gray pixel as the detection's z; needs no stereo pair. Its one part is model "box",
// index 2 in its own job file (as a sort2d job reports it).
class GrayStages final : public SceneStages {
 public:
  explicit GrayStages(std::string job = "gray") : SceneStages(std::move(job)) {}
  bool needsStereo() const override { return false; }
  Expected<void> range(SceneSlot&) override { return {}; }
  Expected<void> extract(SceneSlot&) override { return {}; }
  Expected<void> position(SceneSlot& s) override {
    s.objects.clear();
    Detection d;
    d.model = "box";
    d.modelIndex = 2;
    d.z = s.gray.at<std::uint8_t>(0, 0);
    s.objects.push_back(d);
    return {};
  }
};

std::shared_ptr<const SceneRecord> waitScene(ResultStore& store, std::uint64_t id) {
  auto r = store.waitFor(id, std::chrono::steady_clock::now() + 10s);
  return r && r->sceneId == id ? r : nullptr;
}

PipelineOptions options() {
  PipelineOptions o;
  o.poolSize = 3;
  o.settleOnMs = 0;
  o.settleOffMs = 0;
  o.checkPairSkew = false;
  o.frameTimeout = 500ms;
  return o;
}

}  // namespace

TEST(ReplayCamera, ADirectoryOfSingleImagesServesOneImagePerTriggerLooping) {
  const auto dir = makeImages("pv_replay_images", 3);
  auto cam = createCamera("left", test::replayConfig(dir));
  ASSERT_TRUE(cam);
  ASSERT_TRUE((*cam)->open());
  ASSERT_TRUE((*cam)->start());
  for (int k = 0; k < 7; ++k) {
    ASSERT_TRUE((*cam)->trigger(k + 1, false));
    auto f = (*cam)->grab(100ms);
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ(f->image.at<uchar>(0, 0), 10 * (k % 3) + 3) << "every projector-off trigger is a new scene";
  }
  ASSERT_TRUE((*cam)->trigger(8, true));
  auto on = (*cam)->grab(100ms);
  ASSERT_FALSE(on) << "a single image has no pattern image";
  EXPECT_EQ(on.error().code, Errc::kCamera);
  (*cam)->close();
  auto right = createCamera("right", test::replayConfig(dir));
  ASSERT_TRUE(right);
  auto opened = (*right)->open();
  ASSERT_FALSE(opened) << "single images have no right image";
  EXPECT_NE(opened.error().message.find("gray image only"), std::string::npos) << opened.error().message;
  fs::remove_all(dir);
}

TEST(ReplayCamera, BundlesServedGrayOnlyStepOneSceneAtATime) {
  const auto dir = test::makeScenes("pv_replay_grayonly", 2);
  auto cam = createCamera("left", test::replayConfig(dir));
  ASSERT_TRUE(cam && (*cam)->open() && (*cam)->start());
  for (int k = 0; k < 4; ++k) {
    ASSERT_TRUE((*cam)->trigger(k + 1, false));
    auto f = (*cam)->grab(100ms);
    ASSERT_TRUE(f);
    EXPECT_EQ(f->image.at<uchar>(0, 0), 10 * (k % 2) + 3);
  }
  (*cam)->close();
  fs::remove_all(dir);
}

TEST(ReplayCamera, LooseImagesBesideBundlesAreNotScenes) {
  const auto dir = test::makeScenes("pv_replay_loose", 2);
  ASSERT_TRUE(writeImageAtomic(dir / "preview.png", cv::Mat(48, 64, CV_8UC1, cv::Scalar(99))));
  auto right = createCamera("right", test::replayConfig(dir));
  ASSERT_TRUE(right);
  ASSERT_TRUE((*right)->open()) << "the bundles are the scenes; preview.png is not one";
  ASSERT_TRUE((*right)->start());
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE((*right)->trigger(k + 1, true));
    auto f = (*right)->grab(100ms);
    ASSERT_TRUE(f);
    EXPECT_EQ(f->image.at<uchar>(0, 0), 10 * (k % 2) + 2);
  }
  (*right)->close();
  fs::remove_all(dir);
}

TEST(Pipeline, ASingleCameraRunsGrayJobsWithoutProjectorOrPairing) {
  const auto dir = makeImages("pv_pipe_single", 3);
  auto left = createCamera("left", test::replayConfig(dir));
  ASSERT_TRUE(left);
  auto projector = createVirtualProjector();
  ResultStore results;
  Pipeline pipeline(std::move(*left), nullptr, *projector, results, options());
  ASSERT_FALSE(pipeline.hasRightCamera());
  ASSERT_TRUE(pipeline.start());
  auto stages = std::make_shared<GrayStages>();
  for (int k = 0; k < 5; ++k) {
    auto id = pipeline.capture(stages);
    ASSERT_TRUE(id) << id.error().message;
    auto r = waitScene(results, *id);
    ASSERT_TRUE(r && r->ok);
    ASSERT_EQ(r->objects.size(), 1u);
    EXPECT_EQ(r->objects[0].z, 10 * (k % 3) + 3) << "the image of another scene";
    auto images = pipeline.imagesOf(*id);
    ASSERT_TRUE(images) << images.error().message;
    EXPECT_TRUE(images->left.empty() && images->right.empty()) << "a gray-only scene has no pair";
    EXPECT_EQ(images->gray.at<uchar>(0, 0), 10 * (k % 3) + 3);
  }
  EXPECT_EQ(pipeline.stats().projector.switches, 1u) << "switched off once (its state was unknown), then left off";
  EXPECT_EQ(pipeline.stats().pairing.pairs, 0u);
  EXPECT_TRUE(pipeline.healthy(10s)) << "no right camera thread to wait for";
  // A stereo job cannot run on one camera: the scene fails with JOB, naming the job.
  auto stereo = std::make_shared<test::MarkerStages>("pallet");
  auto refused = pipeline.capture(stereo);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, Errc::kJob);
  EXPECT_NE(refused.error().message.find("pallet"), std::string::npos) << refused.error().message;
  pipeline.stop();
  fs::remove_all(dir);
}

TEST(Pipeline, AStereoCellRunsAGrayJobOnTheLeftCameraWithTheProjectorOff) {
  const auto dir = test::makeScenes("pv_pipe_mixed", 2);
  auto left = createCamera("left", test::replayConfig(dir));
  auto right = createCamera("right", test::replayConfig(dir));
  ASSERT_TRUE(left && right);
  auto projector = createVirtualProjector();
  ResultStore results;
  Pipeline pipeline(std::move(*left), std::move(*right), *projector, results, options());
  ASSERT_TRUE(pipeline.start());
  auto first = pipeline.capture(std::make_shared<test::MarkerStages>());  // a stereo scene: on, pair, off, gray
  ASSERT_TRUE(first && waitScene(results, *first));
  EXPECT_EQ(pipeline.stats().projector.switches, 2u);
  auto id = pipeline.capture(std::make_shared<GrayStages>());
  ASSERT_TRUE(id) << id.error().message;
  auto r = waitScene(results, *id);
  ASSERT_TRUE(r && r->ok);
  EXPECT_EQ(r->objects[0].z, 13) << "gray.png of the next bundle";
  EXPECT_EQ(pipeline.stats().projector.switches, 2u) << "the stereo scene left the projector off: no write";
  EXPECT_EQ(pipeline.stats().right.completed, 1u) << "the right camera is not triggered for the gray scene";
  pipeline.stop();
  fs::remove_all(dir);
}

TEST(LiveCell, ASort2dJobKeepsItsJobFileModelIndexAndSnapshotsGrayOnly) {
  const auto dir = makeImages("pv_cell_single", 2);
  auto left = createCamera("left", test::replayConfig(dir));
  ASSERT_TRUE(left);
  auto projector = createVirtualProjector();
  ResultStore results;
  Pipeline pipeline(std::move(*left), nullptr, *projector, results, options());
  ASSERT_TRUE(pipeline.start());
  SnapshotStore snapshots(dir / "snapshots", 3, 1u << 30);
  JobSet jobs;
  jobs.names = {"sort", "also_sort"};
  jobs.stages = {std::make_shared<GrayStages>("sort"), std::make_shared<GrayStages>("also_sort")};
  jobs.modes = {JobMode::kSort2d, JobMode::kDepalletize};  // the second as if it were depalletize
  jobs.models = {"box"};  // the cell's models: "box" is index 0 there
  LiveCell cell(pipeline, results, snapshots, jobs, true);
  ASSERT_TRUE(cell.trigger("sort"));
  auto next = cell.next(10s);
  ASSERT_TRUE(next && next->object) << (next ? "empty" : next.error().message);
  EXPECT_EQ(next->object->modelIndex, 2) << "HR16 of a sort2d job: the index in its job file";
  auto all = cell.allObjects(10s);
  ASSERT_TRUE(all);
  EXPECT_EQ(all->objects.at(0).modelIndex, 2);
  auto path = cell.snapshot("one", false);
  ASSERT_TRUE(path) << path.error().message;
  EXPECT_TRUE(fs::exists(fs::path(*path) / "gray.png"));
  EXPECT_FALSE(fs::exists(fs::path(*path) / "left.png")) << "no pair in a 2-D scene";
  ASSERT_TRUE(cell.trigger("also_sort"));
  next = cell.next(10s);
  ASSERT_TRUE(next && next->object);
  EXPECT_EQ(next->object->modelIndex, 0) << "a depalletize job: the index in the cell's models";
  cell.shutdown(1s);
  pipeline.stop();
  fs::remove_all(dir);
}

}  // namespace pv
