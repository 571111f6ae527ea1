#pragma once
// Errors as values. Every fallible call on the real-time path returns pv::Expected<T>;
// exceptions are used only while starting up (config parsing) and are converted to an
// Error at the boundary.

#include <expected>
#include <string>
#include <string_view>

namespace pv {

// One list for the whole product. The robot protocol maps these to its documented codes
// (daemon/robot_codec.h), so keep the numbering stable and append only.
enum class Errc {
  kOk = 0,
  kInvalidArgument,  // a caller passed something out of range or malformed
  kNotFound,         // a file, key, model or device that does not exist
  kIo,               // reading or writing a file or socket failed
  kParse,            // a file exists but its content is malformed
  kConfig,           // the cell configuration is invalid
  kCalibration,      // the calibration is missing, invalid or does not fit the images
  kCamera,           // a camera is absent, lost or delivered no usable frame
  kProjector,        // the projector I/O module is absent or did not acknowledge
  kTimeout,          // a wait ran out
  kBusy,             // the resource is in use (a scene is being captured)
  kState,            // the call does not fit the current state (not triggered, not running)
  kJob,              // unknown job or a job that cannot run with this cell
  kInternal,         // a bug: an invariant did not hold
  kShutdown,         // the daemon is stopping; the request will not be served
};

std::string_view errcName(Errc code);

struct Error {
  Errc code = Errc::kInternal;
  std::string message;

  // "CAMERA: left camera 192.168.10.11 lost" style text for logs and CLI errors.
  std::string describe() const;
};

template <class T>
using Expected = std::expected<T, Error>;

inline std::unexpected<Error> fail(Errc code, std::string message) {
  return std::unexpected<Error>(Error{code, std::move(message)});
}

}  // namespace pv
