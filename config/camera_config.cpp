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
  c.trigger = m.choice("trigger", {"software", "line1", "free"}, c.trigger);
  c.frameTimeoutMs = m.integer("frame_timeout_ms", c.frameTimeoutMs, 10, 60000);
  c.bufferCount = m.integer("buffers", c.bufferCount, 2, 64);
  m.finish();
  return c;
}

CameraPairConfig parseCameraPair(const MapReader& m) {
  CameraPairConfig p;
  p.left = parseCamera(m.map("left"));
  p.right = parseCamera(m.map("right"));
  p.pairToleranceUs = m.integer("pair_tolerance_us", p.pairToleranceUs, 0, 10000000);
  m.finish();
  return p;
}

}  // namespace pv
