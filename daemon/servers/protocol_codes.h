#pragma once
// The numeric error codes of the robot protocol (ERR,<code>,<NAME>,...) and of the PLC map's
// HR12. One table for both; pv::Errc maps onto it here and nowhere else. Append only: robot
// and PLC programs compare these numbers.

#include <cstdint>
#include <string>
#include <string_view>

#include "common/error.h"

namespace pv {

enum class ProtoCode : int {
  kOk = 0,
  kUnknownCommand = 1,
  kBadArgument = 2,
  kLineTooLong = 3,
  kBusy = 4,
  kTimeout = 5,
  kNotTriggered = 6,
  kCamera = 7,
  kProjector = 8,
  kCalibration = 9,
  kJob = 10,
  kInternal = 11,
  kShuttingDown = 12,    // the server stops; a waiting request is answered with this
  kTooManyClients = 13,  // the connection limit is reached; the connection is closed
  kIo = 14,
  kNotFound = 15,
  kConfig = 16,
};
inline constexpr int kProtoCodeCount = 17;

std::string_view protoName(ProtoCode code);  // "LINE_TOO_LONG"
ProtoCode protoCode(Errc code);              // the single Errc -> protocol mapping

// An error as the protocols report it. `text` is plain printable ASCII without commas.
struct ProtocolError {
  ProtoCode code = ProtoCode::kInternal;
  std::string text;
};

ProtocolError toProtocolError(const Error& e);

// Printable ASCII only, commas and control bytes replaced by '_', at most maxLen bytes: safe
// to echo client input inside a reply line.
std::string sanitizeForReply(std::string_view in, std::size_t maxLen = 48);

}  // namespace pv
