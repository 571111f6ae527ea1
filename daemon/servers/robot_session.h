#pragma once
// One robot connection's request handling, socket-free: a framed line in, one reply line out.
// The server owns one RobotSession per connection and calls it from that connection's thread.

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "daemon/cell_service.h"
#include "daemon/servers/robot_codec.h"

namespace pv {

// Counters shared by every session of a server; relaxed atomics, read for metrics.
struct RobotCounters {
  std::array<std::atomic<std::uint64_t>, kRobotCommandCount> requests{};  // by RobotCommand
  std::array<std::atomic<std::uint64_t>, kProtoCodeCount> errors{};       // by ProtoCode
};

struct RobotSessionOptions {
  std::chrono::milliseconds defaultGetTimeout{5000};  // GET / GET_ALL without a timeout
  bool urFormat = false;                               // start in UR mode (the UR listener)
};

class RobotSession {
 public:
  // `stopping` is polled while a GET waits, so that a stopping server answers waiting
  // clients with SHUTTING_DOWN instead of letting them wait out their timeout. Borrowed
  // references must outlive the session.
  RobotSession(CellService& cell, RobotSessionOptions options, RobotCounters& counters,
               std::function<bool()> stopping);

  // Handles one framed line; returns the reply line ("\r\n" included), or "" for a blank line.
  // May block for the GET / GET_ALL timeout.
  std::string handleLine(std::string_view line);
  // The reply to a line that exceeded kMaxRobotLine.
  std::string handleTooLong();
  bool urFormat() const { return ur_; }

 private:
  std::string execute(const RobotRequest& req, const ReplyStyle& style);
  std::string error(const ProtocolError& e, RobotCommand c, const ReplyStyle& style);

  CellService& cell_;
  RobotSessionOptions options_;
  RobotCounters& counters_;
  std::function<bool()> stopping_;
  bool ur_;
};

}  // namespace pv
