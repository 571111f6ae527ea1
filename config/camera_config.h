#pragma once
// `cameras:` of the cell config: the stereo pair the daemon grabs from.

#include <optional>
#include <string>

namespace pv {

class MapReader;

struct CameraConfig {
  std::string driver;  // "aravis", "v4l2" or "replay"
  std::string id;      // aravis: device id, serial or IP; v4l2: device path; replay: directory
  // Back-end options (drivers/<driver>/ documents which apply).
  std::string pixelFormat = "Mono8";
  double exposureUs = 0;   // 0 = leave the camera's setting
  double gain = -1;        // < 0 = leave the camera's setting
  std::string trigger = "software";  // software | line1 | free
  int frameTimeoutMs = 2000;
  int bufferCount = 4;
};

struct CameraPairConfig {
  CameraConfig left, right;
  int pairToleranceUs = 5000;  // frames of one trigger must be this close in time
};

CameraConfig parseCamera(const MapReader& m);
CameraPairConfig parseCameraPair(const MapReader& m);

}  // namespace pv
