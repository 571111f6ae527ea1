#include "daemon/servers/protocol_codes.h"

namespace pv {

std::string_view protoName(ProtoCode code) {
  switch (code) {
    case ProtoCode::kOk: return "OK";
    case ProtoCode::kUnknownCommand: return "UNKNOWN_COMMAND";
    case ProtoCode::kBadArgument: return "BAD_ARGUMENT";
    case ProtoCode::kLineTooLong: return "LINE_TOO_LONG";
    case ProtoCode::kBusy: return "BUSY";
    case ProtoCode::kTimeout: return "TIMEOUT";
    case ProtoCode::kNotTriggered: return "NOT_TRIGGERED";
    case ProtoCode::kCamera: return "CAMERA";
    case ProtoCode::kProjector: return "PROJECTOR";
    case ProtoCode::kCalibration: return "CALIBRATION";
    case ProtoCode::kJob: return "JOB";
    case ProtoCode::kInternal: return "INTERNAL";
    case ProtoCode::kShuttingDown: return "SHUTTING_DOWN";
    case ProtoCode::kTooManyClients: return "TOO_MANY_CLIENTS";
    case ProtoCode::kIo: return "IO";
    case ProtoCode::kNotFound: return "NOT_FOUND";
    case ProtoCode::kConfig: return "CONFIG";
  }
  return "INTERNAL";
}

ProtoCode protoCode(Errc code) {
  switch (code) {
    case Errc::kOk: return ProtoCode::kOk;
    case Errc::kInvalidArgument: return ProtoCode::kBadArgument;
    case Errc::kParse: return ProtoCode::kBadArgument;
    case Errc::kNotFound: return ProtoCode::kNotFound;
    case Errc::kIo: return ProtoCode::kIo;
    case Errc::kConfig: return ProtoCode::kConfig;
    case Errc::kCalibration: return ProtoCode::kCalibration;
    case Errc::kCamera: return ProtoCode::kCamera;
    case Errc::kProjector: return ProtoCode::kProjector;
    case Errc::kTimeout: return ProtoCode::kTimeout;
    case Errc::kBusy: return ProtoCode::kBusy;
    case Errc::kState: return ProtoCode::kNotTriggered;
    case Errc::kJob: return ProtoCode::kJob;
    case Errc::kInternal: return ProtoCode::kInternal;
  }
  return ProtoCode::kInternal;
}

std::string sanitizeForReply(std::string_view in, std::size_t maxLen) {
  std::string out;
  out.reserve(std::min(in.size(), maxLen));
  for (char c : in) {
    if (out.size() >= maxLen) break;
    const auto u = static_cast<unsigned char>(c);
    out.push_back(u >= 0x20 && u < 0x7f && c != ',' ? c : '_');
  }
  return out;
}

ProtocolError toProtocolError(const Error& e) {
  return ProtocolError{protoCode(e.code), sanitizeForReply(e.message, 200)};
}

}  // namespace pv
