#include "config/camera_config.h"

#include "config/yaml_reader.h"

namespace pv {

CameraConfig parseCamera(const MapReader& m) {
  CameraConfig c;
  c.driver = m.choice("driver", {"aravis", "v4l2", "replay"}, "aravis");
  c.id = m.string("id");
  c.pixelFormat = m.choice("pixel_format", {"Mono8", "Mono10", "Mono12", "Mono16", "BayerRG8", "BayerGR8",
                                            "BayerBG8", "BayerGB8", "GREY", "Y16", "YUYV", "MJPG"},
                           c.pixelFormat);
  c.exposureUs = m.number("exposure_us", c.exposureUs, 0.0, 10e6);
  c.gain = m.number("gain", c.gain, -1.0, 100.0);
  c.trigger = m.choice("trigger", {"software", "line0", "line1", "line2", "line3", "free"}, c.trigger);
  c.frameTimeoutMs = m.integer("frame_timeout_ms", c.frameTimeoutMs, 10, 60000);
  c.bufferCount = m.integer("buffers", c.bufferCount, 2, 64);
  if (m.has("roi")) {
    const auto roi = m.numbers("roi", 4, 0, 65535);
    for (double v : roi)
      if (v != static_cast<int>(v)) m.error("roi", "must be 4 whole numbers [x, y, width, height]");
    c.roiX = static_cast<int>(roi[0]);
    c.roiY = static_cast<int>(roi[1]);
    c.roiWidth = static_cast<int>(roi[2]);
    c.roiHeight = static_cast<int>(roi[3]);
    if (c.roiWidth == 0 || c.roiHeight == 0) m.error("roi", "width and height must be > 0");
  } else {
    m.allow("roi");
  }
  c.frameRate = m.number("frame_rate", c.frameRate, 0.0, 10000.0);
  c.lostAfterTimeouts = m.integer("lost_after_timeouts", c.lostAfterTimeouts, 1, 1000);
  c.packetSize = m.integer("packet_size", c.packetSize, 0, 16384);
  if (c.packetSize != 0 && c.packetSize < 576) m.error("packet_size", "must be 0 (negotiate) or 576..16384 bytes");
  c.packetResend = m.boolean("packet_resend", c.packetResend);
  c.packetTimeoutMs = m.integer("packet_timeout_ms", c.packetTimeoutMs, 0, 10000);
  c.frameRetentionMs = m.integer("frame_retention_ms", c.frameRetentionMs, 0, 60000);
  c.socketBufferBytes = m.integer("socket_buffer_bytes", c.socketBufferBytes, 0, 1 << 30);
  m.finish();
  return c;
}

CameraPairConfig parseCameraPair(const MapReader& m) {
  CameraPairConfig p;
  if (!m.has("left"))
    m.error("left", "is required (a single-camera cell lists only 'left'; a stereo cell 'left' and 'right')");
  p.left = parseCamera(m.map("left"));
  if (m.has("right")) {
    p.right = parseCamera(m.map("right"));
  } else {
    m.allow("right");
    p.single = true;
  }
  p.pairToleranceUs = m.integer("pair_tolerance_us", p.pairToleranceUs, 0, 10000000);
  m.finish();
  return p;
}

}  // namespace pv
