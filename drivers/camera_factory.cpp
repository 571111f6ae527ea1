// Back-end registry: the camera contract's factory. Each back-end lives in its own directory
// and provides one create function.
#include "drivers/camera.h"

namespace pv {

Expected<std::unique_ptr<Camera>> createAravisCamera(const std::string& name, const CameraConfig& config);
Expected<std::unique_ptr<Camera>> createV4l2Camera(const std::string& name, const CameraConfig& config);
Expected<std::unique_ptr<Camera>> createReplayCamera(const std::string& name, const CameraConfig& config);

Expected<std::unique_ptr<Camera>> createCamera(const std::string& name, const CameraConfig& config) {
  if (config.driver == "aravis") return createAravisCamera(name, config);
  if (config.driver == "v4l2") return createV4l2Camera(name, config);
  if (config.driver == "replay") return createReplayCamera(name, config);
  return fail(Errc::kConfig, name + " camera: unknown driver '" + config.driver + "'");
}

}  // namespace pv
