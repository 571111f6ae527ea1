#include "common/error.h"

namespace pv {

std::string_view errcName(Errc code) {
  switch (code) {
    case Errc::kOk: return "OK";
    case Errc::kInvalidArgument: return "BAD_ARGUMENT";
    case Errc::kNotFound: return "NOT_FOUND";
    case Errc::kIo: return "IO";
    case Errc::kParse: return "PARSE";
    case Errc::kConfig: return "CONFIG";
    case Errc::kCalibration: return "CALIBRATION";
    case Errc::kCamera: return "CAMERA";
    case Errc::kProjector: return "PROJECTOR";
    case Errc::kTimeout: return "TIMEOUT";
    case Errc::kBusy: return "BUSY";
    case Errc::kState: return "STATE";
    case Errc::kJob: return "JOB";
    case Errc::kInternal: return "INTERNAL";
    case Errc::kShutdown: return "SHUTDOWN";
  }
  return "INTERNAL";
}

std::string Error::describe() const {
  std::string out(errcName(code));
  out += ": ";
  out += message;
  return out;
}

}  // namespace pv
