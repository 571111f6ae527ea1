// The Aravis back-end against two pickvision-gvsim cameras over real GVCP/GVSP, inside a
// private network namespace (run_in_netns.sh gives lo the addresses 127.0.1.1 and 127.0.1.2).
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <random>
#include <thread>

#include <opencv2/core.hpp>

#include "common/files.h"
#include "drivers/camera.h"
#include "drivers/pairing.h"
#include "pipeline/scene_bundle.h"
#include "tests/integration/gige/modbus_server.h"
#include "tests/integration/gige/process.h"
#include <modbus/modbus.h>

namespace pv {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr const char* kLeftIp = "127.0.1.1";
constexpr const char* kRightIp = "127.0.1.2";

// Scene bundles of random texture, each image distinct, so a frame identifies its file.
std::vector<SceneBundle> writeScenes(const fs::path& dir, int n, cv::Size size) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<SceneBundle> scenes;
  cv::RNG rng(1234);
  for (int i = 0; i < n; ++i) {
    SceneBundle b;
    for (cv::Mat* m : {&b.left, &b.right, &b.gray}) {
      *m = cv::Mat(size, CV_8UC1);
      rng.fill(*m, cv::RNG::UNIFORM, 0, 256);
    }
    char name[32];
    std::snprintf(name, sizeof name, "scene_%03d", i);
    EXPECT_TRUE(saveSceneBundle(dir / name, b));
    scenes.push_back(b);
  }
  return scenes;
}

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

class Gvsim {
 public:
  Gvsim(const fs::path& scenes, const std::string& role, const std::string& ip, std::vector<std::string> extra = {}) {
    std::vector<std::string> argv{PV_GVSIM, "--scenes", scenes.string(), "--role", role, "--address", ip};
    argv.insert(argv.end(), extra.begin(), extra.end());
    proc_ = std::make_unique<test::Process>(argv);
    ready_ = proc_->readLine(10s).has_value();  // the JSON line: the camera answers GVCP
  }
  bool ready() const { return ready_; }
  int kill() { return proc_->stop(SIGKILL); }
  void freeze(bool on) { proc_->signal(on ? SIGSTOP : SIGCONT); }

 private:
  std::unique_ptr<test::Process> proc_;
  bool ready_ = false;
};

CameraConfig aravisConfig(const std::string& id) {
  CameraConfig c;
  c.driver = "aravis";
  c.id = id;
  c.frameTimeoutMs = 1000;
  return c;
}

std::unique_ptr<Camera> openCamera(const std::string& role, const CameraConfig& config) {
  auto cam = createCamera(role, config);
  EXPECT_TRUE(cam) << cam.error().describe();
  if (!cam) return nullptr;
  auto ok = (*cam)->open();
  EXPECT_TRUE(ok) << ok.error().describe();
  if (!ok) return nullptr;
  ok = (*cam)->start();
  EXPECT_TRUE(ok) << ok.error().describe();
  return ok ? std::move(*cam) : nullptr;
}

// Triggers until one complete frame arrives (a lossy link fails some); copies it out.
Expected<Frame> triggerAndGrab(Camera& cam, std::uint64_t& triggerId, int attempts) {
  Error last{Errc::kTimeout, "no attempt"};
  for (int i = 0; i < attempts; ++i) {
    if (auto ok = cam.trigger(++triggerId, true); !ok) return std::unexpected(ok.error());
    auto f = cam.grab(1000ms);
    if (f) {
      f->image = f->image.clone();
      return f;
    }
    if (f.error().code == Errc::kCamera) return f;
    last = f.error();
  }
  return std::unexpected(last);
}

class Gige : public ::testing::Test {
 protected:
  fs::path dir_ = fs::path(PV_BINARY_DIR) / "tests" / "gige-scenes" / ::testing::UnitTest::GetInstance()->current_test_info()->name();
};

TEST_F(Gige, TwoCamerasDeliverTheScenesPairedByTrigger) {
  const auto scenes = writeScenes(dir_, 3, {320, 240});
  Gvsim left(dir_, "left", kLeftIp), right(dir_, "right", kRightIp);
  ASSERT_TRUE(left.ready() && right.ready());
  auto l = openCamera("left", aravisConfig(kLeftIp));
  auto r = openCamera("right", aravisConfig("GVSIM-R"));  // by serial number
  ASSERT_TRUE(l && r);
  // Functional, not a timing test: the build machine is loaded, so the tolerance is wide;
  // bench/gige measures the skew.
  FramePairer pairer(500'000'000);
  std::uint64_t trigger = 0;
  for (int k = 0; k < 4; ++k) {  // one round past the last scene: the simulator loops
    ++trigger;
    ASSERT_TRUE(l->trigger(trigger, true));
    ASSERT_TRUE(r->trigger(trigger, true));
    auto fl = l->grab(2000ms);
    ASSERT_TRUE(fl) << fl.error().describe();
    EXPECT_TRUE(same(fl->image, scenes[k % 3].left)) << "left frame " << k;
    EXPECT_EQ(fl->triggerId, trigger);
    EXPECT_FALSE(pairer.offer(Side::kLeft, {fl->triggerId, fl->timestampNs, fl->sequence, 0}));
    auto fr = r->grab(2000ms);
    ASSERT_TRUE(fr) << fr.error().describe();
    EXPECT_TRUE(same(fr->image, scenes[k % 3].right)) << "right frame " << k;
    auto pair = pairer.offer(Side::kRight, {fr->triggerId, fr->timestampNs, fr->sequence, 1});
    ASSERT_TRUE(pair) << "skew " << fr->timestampNs - fl->timestampNs << " ns";
    EXPECT_EQ(pair->left.triggerId, pair->right.triggerId);
  }
  EXPECT_EQ(l->stats().completed, 4u);
  EXPECT_EQ(l->stats().dropped, 0u) << "the camera exposed frames nobody triggered";
  EXPECT_EQ(l->stats().failed, 0u);
  l->close();
  r->close();
}

TEST_F(Gige, RoiAndMono16AreServedAsConfigured) {
  const auto scenes = writeScenes(dir_, 1, {320, 240});
  Gvsim left(dir_, "left", kLeftIp);
  ASSERT_TRUE(left.ready());
  auto config = aravisConfig(kLeftIp);
  config.roiX = 16;
  config.roiY = 8;
  config.roiWidth = 128;
  config.roiHeight = 64;
  config.pixelFormat = "Mono16";
  auto cam = openCamera("left", config);
  ASSERT_TRUE(cam);
  std::uint64_t trigger = 0;
  auto f = triggerAndGrab(*cam, trigger, 3);
  ASSERT_TRUE(f) << f.error().describe();
  ASSERT_EQ(f->image.type(), CV_16UC1);
  cv::Mat expected;
  scenes[0].left(cv::Rect(16, 8, 128, 64)).convertTo(expected, CV_16UC1, 256.0);
  EXPECT_TRUE(same(f->image, expected));
}

TEST_F(Gige, FramesStillArriveWithPacketLoss) {
  const auto scenes = writeScenes(dir_, 1, {320, 240});
  Gvsim left(dir_, "left", kLeftIp, {"--lost-ratio", "20"});  // 2 % of the GVSP packets
  ASSERT_TRUE(left.ready());
  auto config = aravisConfig(kLeftIp);
  config.packetSize = 1500;  // ~55 packets per frame: most frames see a loss
  config.frameTimeoutMs = 500;
  config.lostAfterTimeouts = 100;
  auto cam = openCamera("left", config);
  ASSERT_TRUE(cam);
  // Trigger until three frames came through whole and at least one was spoilt by the loss.
  std::uint64_t trigger = 0;
  int good = 0;
  for (int i = 0; i < 100 && (good < 3 || cam->stats().failed == 0); ++i) {
    ASSERT_TRUE(cam->trigger(++trigger, true));
    auto f = cam->grab(1000ms);
    if (!f) {
      ASSERT_EQ(f.error().code, Errc::kTimeout) << f.error().describe();
      continue;
    }
    ++good;
    EXPECT_TRUE(same(f->image, scenes[0].left));
    EXPECT_EQ(f->triggerId, trigger);  // a spoilt frame never shifts the trigger tags
  }
  const CameraStats s = cam->stats();
  EXPECT_GE(good, 3);
  EXPECT_GT(s.failed, 0u) << "no frame was spoilt: the loss was not exercised";
  EXPECT_EQ(cam->state(), CameraState::kStreaming);
}

TEST_F(Gige, AKilledCameraIsLostAndReopenRestoresStreaming) {
  const auto scenes = writeScenes(dir_, 1, {320, 240});
  auto left = std::make_unique<Gvsim>(dir_, "left", kLeftIp);
  ASSERT_TRUE(left->ready());
  auto config = aravisConfig(kLeftIp);
  config.frameTimeoutMs = 300;
  auto cam = openCamera("left", config);
  ASSERT_TRUE(cam);
  std::uint64_t trigger = 0;
  ASSERT_TRUE(triggerAndGrab(*cam, trigger, 3));

  left->kill();
  left.reset();
  Error err;
  bool lost = false;
  for (int i = 0; i < 10 && !lost; ++i) {  // each wait ends with an error: timeout, then CAMERA
    auto f = triggerAndGrab(*cam, trigger, 1);
    ASSERT_FALSE(f);
    lost = f.error().code == Errc::kCamera;
    err = f.error();
  }
  ASSERT_TRUE(lost) << err.describe();
  EXPECT_EQ(cam->state(), CameraState::kLost);
  EXPECT_EQ(cam->grab(10ms).error().code, Errc::kCamera);
  EXPECT_FALSE(cam->reopen());  // nobody answers yet
  EXPECT_EQ(cam->state(), CameraState::kLost);

  left = std::make_unique<Gvsim>(dir_, "left", kLeftIp);
  ASSERT_TRUE(left->ready());
  Expected<void> back = fail(Errc::kCamera, "not tried");
  for (int i = 0; i < 5 && !back; ++i) back = cam->reopen();
  ASSERT_TRUE(back) << back.error().describe();
  EXPECT_EQ(cam->state(), CameraState::kStreaming);
  auto f = triggerAndGrab(*cam, trigger, 3);
  ASSERT_TRUE(f) << f.error().describe();
  EXPECT_TRUE(same(f->image, scenes[0].left));
  EXPECT_EQ(cam->stats().reconnects, 1u);
}

// A pulled cable: the camera stops answering without a word. In free run no trigger write
// fails, so only the frame timeout and the register probe behind it can notice.
TEST_F(Gige, AFrozenCameraInFreeRunIsLostByItsFrameTimeout) {
  const auto scenes = writeScenes(dir_, 1, {160, 120});
  Gvsim left(dir_, "left", kLeftIp);
  ASSERT_TRUE(left.ready());
  auto config = aravisConfig(kLeftIp);
  config.trigger = "free";
  config.frameTimeoutMs = 300;
  auto cam = openCamera("left", config);
  ASSERT_TRUE(cam);
  auto f = cam->grab(2000ms);
  ASSERT_TRUE(f) << f.error().describe();
  EXPECT_EQ(f->triggerId, 0u);
  EXPECT_TRUE(same(f->image, scenes[0].left));

  left.freeze(true);
  Error err;
  for (int i = 0; i < 30 && cam->state() != CameraState::kLost; ++i) {
    auto g = cam->grab(300ms);
    if (!g) err = g.error();
  }
  EXPECT_EQ(cam->state(), CameraState::kLost);
  EXPECT_EQ(err.code, Errc::kCamera) << err.describe();

  left.freeze(false);
  // Right after it resumes, the simulator may still expire the control of the session it
  // lost and take the first reopened one with it. As the pipeline does, a camera that is lost
  // again is reopened again.
  Expected<Frame> h = fail(Errc::kTimeout, "not tried");
  int rounds = 0;  // reopens
  for (; rounds < 5 && !h; ++rounds) {
    for (int i = 0; i < 30 && rounds > 0 && cam->state() != CameraState::kLost && !h; ++i) h = cam->grab(300ms);
    if (h) break;
    Expected<void> back = fail(Errc::kCamera, "not tried");
    for (int i = 0; i < 10 && !back; ++i) back = cam->reopen();
    ASSERT_TRUE(back) << back.error().describe();
    h = cam->grab(2000ms);
  }
  ASSERT_TRUE(h) << "no frame after " << rounds << " reopens: " << h.error().describe();
  EXPECT_TRUE(same(h->image, scenes[0].left));
}

// The projector sequence of one scene: coil on, stereo grab, coil off, gray grab; the
// simulators read the coil from the I/O module at every exposure.
TEST_F(Gige, TheProjectorCoilSwitchesBetweenPatternAndGray) {
  const auto scenes = writeScenes(dir_, 2, {160, 120});
  test::ModbusServer io;
  ASSERT_GT(io.port(), 0);
  const std::string ioArg = "127.0.0.1:" + std::to_string(io.port());
  const std::vector<std::string> extra{"--io", ioArg, "--unit", "1", "--coil", "3"};
  Gvsim left(dir_, "left", kLeftIp, extra), right(dir_, "right", kRightIp, extra);
  ASSERT_TRUE(left.ready() && right.ready());
  auto l = openCamera("left", aravisConfig(kLeftIp));
  auto r = openCamera("right", aravisConfig(kRightIp));
  ASSERT_TRUE(l && r);
  std::unique_ptr<modbus_t, void (*)(modbus_t*)> plc(modbus_new_tcp("127.0.0.1", io.port()), [](modbus_t* m) {
    modbus_close(m);
    modbus_free(m);
  });
  ASSERT_EQ(modbus_connect(plc.get()), 0);
  modbus_set_slave(plc.get(), 1);
  std::uint64_t trigger = 0;
  for (int scene = 0; scene < 3; ++scene) {
    ASSERT_EQ(modbus_write_bit(plc.get(), 3, 1), 1);
    auto fl = triggerAndGrab(*l, trigger, 3);
    auto fr = triggerAndGrab(*r, trigger, 3);
    ASSERT_TRUE(fl && fr);
    EXPECT_TRUE(same(fl->image, scenes[scene % 2].left)) << "scene " << scene;
    EXPECT_TRUE(same(fr->image, scenes[scene % 2].right)) << "scene " << scene;
    ASSERT_EQ(modbus_write_bit(plc.get(), 3, 0), 1);
    auto gray = triggerAndGrab(*l, trigger, 3);
    ASSERT_TRUE(gray);
    EXPECT_TRUE(same(gray->image, scenes[scene % 2].gray)) << "scene " << scene;
    // The right camera is not exposed while the coil is off: its simulator sees the off
    // period by polling the coil every 2 ms. A robot cycle keeps the projector off far
    // longer than one gray grab; so does this test, or a loaded machine misses the period.
    std::this_thread::sleep_for(100ms);
  }
}

}  // namespace
}  // namespace pv
