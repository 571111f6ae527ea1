#pragma once
// `cameras:` of the cell config: the stereo pair the daemon grabs from, or the one camera of a
// 2-D sorting cell (only `left:`). docs/cameras.md lists every key, its default and which
// back-end it applies to; docs/configuration.md the single-camera cell.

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
  std::string trigger = "software";  // software | line0..line3 | free
  int frameTimeoutMs = 2000;
  int bufferCount = 4;
  // Region of interest; width/height 0 = the camera's full sensor (or its current setting).
  int roiX = 0, roiY = 0, roiWidth = 0, roiHeight = 0;
  double frameRate = 0;            // free run: frames per second, 0 = leave the camera's
  int lostAfterTimeouts = 3;       // consecutive frame timeouts after which a camera is lost
  // GigE Vision stream (aravis back-end on GigE devices only).
  int packetSize = 0;              // bytes, 0 = negotiate the largest that passes
  bool packetResend = true;        // ask the camera to resend missing packets
  int packetTimeoutMs = 0;         // wait before a resend request, 0 = Aravis default
  int frameRetentionMs = 0;        // give up on an incomplete frame after, 0 = Aravis default
  int socketBufferBytes = 0;       // receive socket buffer, 0 = sized to the frame (auto)
};

struct CameraPairConfig {
  CameraConfig left, right;    // right: unset (driver empty) on a single-camera cell
  bool single = false;         // only `left:` is given: one camera, sort2d jobs only
  int pairToleranceUs = 5000;  // frames of one trigger must be this close in time
};

CameraConfig parseCamera(const MapReader& m);
// `left:` is required; without `right:` the cell has a single camera (single = true).
CameraPairConfig parseCameraPair(const MapReader& m);

}  // namespace pv
