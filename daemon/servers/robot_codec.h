#pragma once
// Socket-free codec of the robot TCP protocol (DESIGN.md §7, docs/protocols.md): line
// framing, request parsing (text and JSON) and reply formatting, byte for byte. Nothing here
// blocks, allocates per byte, or depends on the locale.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/cell_service.h"
#include "daemon/servers/protocol_codes.h"

namespace pv {

inline constexpr std::size_t kMaxRobotLine = 256;  // bytes, without the terminator

// Splits a byte stream into lines ended by "\n", "\r\n" or "\r". Empty lines are dropped. A
// line longer than the limit yields one kTooLong event as soon as the limit is passed; the
// rest of that line, up to its terminator, is discarded.
class LineFramer {
 public:
  struct Event {
    bool tooLong = false;
    std::string line;  // without terminator; empty when tooLong
  };

  explicit LineFramer(std::size_t maxLine = kMaxRobotLine) : maxLine_(maxLine) {}
  // Appends the events completed by `data` to `out`.
  void feed(std::string_view data, std::vector<Event>& out);
  std::size_t pending() const { return buf_.size(); }

 private:
  std::size_t maxLine_;
  std::string buf_;
  bool discarding_ = false;
  bool skipLf_ = false;  // the previous byte was '\r': a following '\n' belongs to it
};

enum class RobotCommand : int {
  kUnknown = 0, kPing, kTrigger, kGet, kGetAll, kStatus, kJob, kSnapshot, kFailed, kFormat,
  kReset,
};
inline constexpr int kRobotCommandCount = 11;
std::string_view robotCommandName(RobotCommand c);  // "GET_ALL"; "UNKNOWN" for kUnknown

struct RobotRequest {
  bool json = false;                   // the line was a JSON object: reply in JSON
  std::string jsonId;                  // JSON "id" of the request, dumped; echoed in the reply
  RobotCommand command = RobotCommand::kUnknown;
  std::string argument;                // TRIGGER/JOB: job, SNAPSHOT/FAILED: tag, FORMAT: UR|TEXT
  std::optional<int> timeoutMs;        // GET, GET_ALL
  std::optional<ProtocolError> error;  // set: not a valid request; answer with this error
};

// Parses one framed line. Never fails: a malformed line comes back with `error` set. Returns
// nullopt for a line that holds only blanks (no request, no reply).
std::optional<RobotRequest> parseRobotLine(std::string_view line);

// How replies on a connection look: plain text, or UR mode (GET as a URScript float tuple).
// A JSON request always gets a JSON reply.
struct ReplyStyle {
  bool json = false;
  bool ur = false;
  std::string jsonId;
};

// Every formatter returns exactly one line ending in "\r\n".
std::string formatError(const ProtocolError& e, RobotCommand c, const ReplyStyle& s);
std::string formatPong(const ReplyStyle& s);
std::string formatTriggered(std::uint64_t sceneId, const ReplyStyle& s);
std::string formatNext(const NextObject& n, const ReplyStyle& s);  // object or EMPTY
std::string formatAll(const SceneObjects& all, const ReplyStyle& s);
std::string formatStatus(const CellStatus& st, const ReplyStyle& s);
std::string formatJob(const std::string& job, const ReplyStyle& s);
std::string formatSnapshot(RobotCommand c, const std::string& path, const ReplyStyle& s);
std::string formatFormat(bool ur, const ReplyStyle& s);
std::string formatReset(const ReplyStyle& s);

// Fixed-point decimal with a dot whatever the locale; -0 prints as 0.
std::string formatFixed(double v, int decimals = 3);
std::string_view cellStateName(CellState s);  // "IDLE", "BUSY", "DONE", "EMPTY", "ERROR"

// UR tool orientation for a top pick: tool z axis pointing down (-z of the base), turned by
// rz about the base z axis, i.e. R = Rz(rz) * Rx(pi). Its rotation vector is
// pi * (cos(rz/2), sin(rz/2), 0), the representative with rx >= 0 for |rz| <= 180 degrees.
struct RotationVector {
  double rx = 0, ry = 0, rz = 0;
};
RotationVector urRotationVector(double rzDeg);

}  // namespace pv
