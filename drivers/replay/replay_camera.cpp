#include "drivers/camera.h"

namespace pv {

Expected<std::unique_ptr<Camera>> createReplayCamera(const std::string& name, const CameraConfig& config) {
  return fail(Errc::kCamera, name + " camera " + config.id + ": the replay back-end is not built yet");
}

}  // namespace pv
