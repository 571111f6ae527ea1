#include "drivers/camera.h"

namespace pv {

Expected<std::unique_ptr<Camera>> createV4l2Camera(const std::string& name, const CameraConfig& config) {
  return fail(Errc::kCamera, name + " camera " + config.id + ": the v4l2 back-end is not built yet");
}

}  // namespace pv
