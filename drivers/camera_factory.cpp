// Back-end registry. Each back-end provides a create function; a driver that is not built
// yet answers with a clear error instead of a crash.
#include "drivers/camera.h"

namespace pv {

Expected<std::unique_ptr<Camera>> createCamera(const std::string& name, const CameraConfig& config) {
  return fail(Errc::kCamera, name + " camera: driver '" + config.driver + "' is not available in this build");
}

}  // namespace pv
