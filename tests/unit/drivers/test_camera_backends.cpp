// Back-end creation and opening errors that need no hardware: missing devices, bad
// formats, and the Aravis back-end against Aravis's in-process fake camera ("Fake" interface).
#include <gtest/gtest.h>

#include <arv.h>

#include "drivers/aravis/pixel_format.h"
#include "drivers/camera.h"

namespace pv {
namespace {
using namespace std::chrono_literals;

CameraConfig config(const std::string& driver, const std::string& id, const std::string& format) {
  CameraConfig c;
  c.driver = driver;
  c.id = id;
  c.pixelFormat = format;
  c.frameTimeoutMs = 1000;
  return c;
}

TEST(V4l2Camera, AMissingDeviceIsAClearCameraError) {
  auto cam = createCamera("left", config("v4l2", "/dev/video-does-not-exist", "GREY"));
  ASSERT_TRUE(cam) << cam.error().describe();
  auto ok = (*cam)->open();
  ASSERT_FALSE(ok);
  EXPECT_EQ(ok.error().code, Errc::kCamera);
  EXPECT_NE(ok.error().message.find("/dev/video-does-not-exist"), std::string::npos) << ok.error().message;
  EXPECT_NE(ok.error().message.find("No such file"), std::string::npos) << ok.error().message;
  EXPECT_EQ((*cam)->state(), CameraState::kClosed);
}

TEST(V4l2Camera, AFileThatIsNoVideoDeviceIsRefused) {
  auto cam = createCamera("right", config("v4l2", "/dev/null", "YUYV"));
  ASSERT_TRUE(cam);
  auto ok = (*cam)->open();
  ASSERT_FALSE(ok);
  EXPECT_EQ(ok.error().code, Errc::kCamera);
  EXPECT_NE(ok.error().message.find("not a V4L2 device"), std::string::npos) << ok.error().message;
}

TEST(V4l2Camera, FormatsItCannotConvertAreConfigErrors) {
  auto cam = createCamera("left", config("v4l2", "/dev/video0", "BayerRG8"));
  ASSERT_FALSE(cam);
  EXPECT_EQ(cam.error().code, Errc::kConfig);
}

TEST(AravisCamera, FormatsItCannotConvertAreConfigErrors) {
  auto cam = createCamera("left", config("aravis", "192.168.10.11", "YUYV"));
  ASSERT_FALSE(cam);
  EXPECT_EQ(cam.error().code, Errc::kConfig);
  EXPECT_NE(cam.error().message.find("YUYV"), std::string::npos);
}

TEST(AravisCamera, AnAbsentCameraIsACameraError) {
  auto cam = createCamera("left", config("aravis", "no-such-camera-serial", "Mono8"));
  ASSERT_TRUE(cam);
  auto ok = (*cam)->open();
  ASSERT_FALSE(ok);
  EXPECT_EQ(ok.error().code, Errc::kCamera);
  EXPECT_NE(ok.error().message.find("no-such-camera-serial"), std::string::npos);
}

// Aravis's in-process fake device: the whole back-end path without a network.
class AravisFake : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { arv_enable_interface("Fake"); }
};

TEST_F(AravisFake, SoftwareTriggeredFramesCarryTheirTriggerIds) {
  auto c = config("aravis", "Fake_1", "Mono8");
  c.roiX = 0;
  c.roiY = 0;
  c.roiWidth = 64;
  c.roiHeight = 48;
  auto cam = createCamera("left", c);
  ASSERT_TRUE(cam);
  ASSERT_TRUE((*cam)->open());
  ASSERT_TRUE((*cam)->start());
  for (std::uint64_t t = 1; t <= 3; ++t) {
    ASSERT_TRUE((*cam)->trigger(t, t % 2 == 1));
    auto f = (*cam)->grab(2000ms);
    ASSERT_TRUE(f) << f.error().describe();
    EXPECT_EQ(f->image.size(), cv::Size(64, 48));
    EXPECT_EQ(f->image.type(), CV_8UC1);
    EXPECT_EQ(f->triggerId, t);
    EXPECT_EQ(f->projectorOn, t % 2 == 1);
    EXPECT_GT(f->timestampNs, 0);
  }
  EXPECT_EQ((*cam)->stats().completed, 3u);
  ASSERT_TRUE((*cam)->stop());
  (*cam)->close();
  EXPECT_EQ((*cam)->state(), CameraState::kClosed);
}

TEST_F(AravisFake, GrabWithoutTriggerTimesOutWithoutLosingTheCamera) {
  auto c = config("aravis", "Fake_1", "Mono8");
  c.lostAfterTimeouts = 1;
  auto cam = createCamera("left", c);
  ASSERT_TRUE(cam);
  ASSERT_TRUE((*cam)->open());
  ASSERT_TRUE((*cam)->start());
  auto f = (*cam)->grab(50ms);
  ASSERT_FALSE(f);
  EXPECT_EQ(f.error().code, Errc::kTimeout);
  EXPECT_EQ((*cam)->state(), CameraState::kStreaming);  // nothing was due: not lost
  EXPECT_EQ((*cam)->stats().timeouts, 1u);
}

TEST_F(AravisFake, BayerIsDeliveredAsGray) {
  auto cam = createCamera("left", config("aravis", "Fake_1", "BayerRG8"));
  ASSERT_TRUE(cam);
  ASSERT_TRUE((*cam)->open()) << "the fake camera offers BayerRG8";
  ASSERT_TRUE((*cam)->start());
  ASSERT_TRUE((*cam)->trigger(1, true));
  auto f = (*cam)->grab(2000ms);
  ASSERT_TRUE(f) << f.error().describe();
  EXPECT_EQ(f->image.type(), CV_8UC1);
}

TEST(PixelFormat, BayerGrayMatchesTheReferenceOnFlatColour) {
  for (const std::string name : {"BayerRG8", "BayerGR8", "BayerBG8", "BayerGB8"}) {
    auto layout = pixelLayout(name);
    ASSERT_TRUE(layout);
    // A flat colour field R=200, G=100, B=40 laid out in the named mosaic.
    const std::string p = name.substr(5, 2);
    cv::Mat raw(16, 16, CV_8UC1);
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) {
        const char c = (y % 2 == 0) ? p[x % 2] : (p == "RG" ? "GB" : p == "GR" ? "BG" : p == "GB" ? "RG" : "GR")[x % 2];
        raw.at<std::uint8_t>(y, x) = c == 'R' ? 200 : c == 'G' ? 100 : 40;
      }
    cv::Mat fast(16, 16, CV_8UC1), ref(16, 16, CV_8UC1);
    bayerToGray(raw, layout->bayerCode, fast);
    bayerToGrayReference(raw, name, ref);
    // Borders depend on the demosaicing's edge handling; the interior must agree.
    const cv::Rect inner(2, 2, 12, 12);
    EXPECT_LE(cv::norm(fast(inner), ref(inner), cv::NORM_INF), 1.0) << name;
    EXPECT_NEAR(ref.at<std::uint8_t>(8, 8), 0.299 * 200 + 0.587 * 100 + 0.114 * 40, 1.0);
  }
}

TEST(PixelFormat, MonoFormatsKeepTheirDepth) {
  EXPECT_EQ(pixelLayout("Mono8")->cvType, CV_8UC1);
  EXPECT_EQ(pixelLayout("Mono12")->cvType, CV_16UC1);
  EXPECT_EQ(pixelLayout("Mono12")->bits, 12);
  EXPECT_EQ(pixelLayout("Mono16")->cvType, CV_16UC1);
  EXPECT_EQ(pixelLayout("Mono8")->bayerCode, -1);
}

}  // namespace
}  // namespace pv
