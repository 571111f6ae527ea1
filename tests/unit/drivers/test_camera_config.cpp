// The camera keys of the cell config: defaults, the new stream keys, strict errors.
#include <gtest/gtest.h>

#include "config/cell_config.h"

namespace pv {
namespace {

std::string cell(const std::string& leftExtra) {
  return "calibration: stereo.yaml\n"
         "models:\n"
         "  - {name: box, type: box, size_mm: [600, 400, 150]}\n"
         "cameras:\n"
         "  left: {driver: aravis, id: \"192.168.10.11\"" + leftExtra + "}\n"
         "  right: {driver: aravis, id: \"192.168.10.12\"}\n"
         "  pair_tolerance_us: 800\n";
}

TEST(CameraConfig, DefaultsAndTheStreamKeys) {
  auto r = parseCellConfig(cell(", roi: [8, 16, 640, 480], packet_size: 8000, packet_resend: false, "
                                "packet_timeout_ms: 20, frame_retention_ms: 200, socket_buffer_bytes: 4000000, "
                                "trigger: line1, pixel_format: Mono12, lost_after_timeouts: 5"),
                           "cell.yaml");
  ASSERT_TRUE(r) << r.error().describe();
  const CameraConfig& l = r->cameras->left;
  EXPECT_EQ(l.roiX, 8);
  EXPECT_EQ(l.roiY, 16);
  EXPECT_EQ(l.roiWidth, 640);
  EXPECT_EQ(l.roiHeight, 480);
  EXPECT_EQ(l.packetSize, 8000);
  EXPECT_FALSE(l.packetResend);
  EXPECT_EQ(l.packetTimeoutMs, 20);
  EXPECT_EQ(l.frameRetentionMs, 200);
  EXPECT_EQ(l.socketBufferBytes, 4000000);
  EXPECT_EQ(l.trigger, "line1");
  EXPECT_EQ(l.pixelFormat, "Mono12");
  EXPECT_EQ(l.lostAfterTimeouts, 5);
  const CameraConfig& rc = r->cameras->right;
  EXPECT_EQ(rc.roiWidth, 0);
  EXPECT_EQ(rc.packetSize, 0);
  EXPECT_TRUE(rc.packetResend);
  EXPECT_EQ(rc.trigger, "software");
  EXPECT_EQ(r->cameras->pairToleranceUs, 800);
}

TEST(CameraConfig, BadValuesNameTheKey) {
  for (const std::string bad : {", roi: [0, 0, 0, 10]", ", roi: [1, 2, 3]", ", packet_size: 100",
                                ", trigger: line7", ", packet_resend: maybe", ", socket_buffer: 5"}) {
    auto r = parseCellConfig(cell(bad), "cell.yaml");
    ASSERT_FALSE(r) << bad;
    EXPECT_EQ(r.error().code, Errc::kConfig);
    const std::string key = bad.substr(2, bad.find(':') - 2);
    EXPECT_NE(r.error().message.find("cameras.left." + key), std::string::npos) << r.error().message;
  }
}

}  // namespace
}  // namespace pv
