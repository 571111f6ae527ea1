#include "drivers/camera.h"

namespace pv {

Expected<std::unique_ptr<Camera>> createAravisCamera(const std::string& name, const CameraConfig& config) {
  return fail(Errc::kCamera, name + " camera " + config.id + ": the aravis back-end is not built yet");
}

}  // namespace pv
