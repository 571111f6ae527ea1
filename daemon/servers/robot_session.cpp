#include "daemon/servers/robot_session.h"

#include "daemon/servers/wait_sliced.h"

namespace pv {
namespace {

void count(std::atomic<std::uint64_t>& c) { c.fetch_add(1, std::memory_order_relaxed); }

}  // namespace

RobotSession::RobotSession(CellService& cell, RobotSessionOptions options,
                           RobotCounters& counters, std::function<bool()> stopping)
    : cell_(cell),
      options_(options),
      counters_(counters),
      stopping_(std::move(stopping)),
      ur_(options.urFormat) {}

std::string RobotSession::handleLine(std::string_view line) {
  const auto req = parseRobotLine(line);
  if (!req) return {};
  count(counters_.requests[static_cast<int>(req->command)]);
  const ReplyStyle style{req->json, ur_, req->jsonId};
  if (req->error) return error(*req->error, req->command, style);
  return execute(*req, style);
}

std::string RobotSession::handleTooLong() {
  count(counters_.requests[static_cast<int>(RobotCommand::kUnknown)]);
  return error({ProtoCode::kLineTooLong,
                "line longer than " + std::to_string(kMaxRobotLine) + " bytes discarded"},
               RobotCommand::kUnknown, ReplyStyle{false, false, {}});
}

std::string RobotSession::error(const ProtocolError& e, RobotCommand c, const ReplyStyle& style) {
  count(counters_.errors[static_cast<int>(e.code)]);
  return formatError(e, c, style);
}

std::string RobotSession::execute(const RobotRequest& req, const ReplyStyle& style) {
  const auto fromCell = [&](const Error& e) { return error(toProtocolError(e), req.command, style); };
  const auto stoppedWhileWaiting = [&](const Error& e) {
    if (e.code == Errc::kTimeout && stopping_ && stopping_())
      return error({ProtoCode::kShuttingDown, "server stopping"}, req.command, style);
    return fromCell(e);
  };
  const auto timeout = req.timeoutMs ? std::chrono::milliseconds(*req.timeoutMs)
                                     : options_.defaultGetTimeout;
  switch (req.command) {
    case RobotCommand::kPing:
      return formatPong(style);
    case RobotCommand::kTrigger: {
      auto r = cell_.trigger(req.argument);
      return r ? formatTriggered(*r, style) : fromCell(r.error());
    }
    case RobotCommand::kGet: {
      auto r = waitSliced(timeout, stopping_, [&](std::chrono::milliseconds t) { return cell_.next(t); });
      return r ? formatNext(*r, style) : stoppedWhileWaiting(r.error());
    }
    case RobotCommand::kGetAll: {
      auto r =
          waitSliced(timeout, stopping_, [&](std::chrono::milliseconds t) { return cell_.allObjects(t); });
      return r ? formatAll(*r, style) : stoppedWhileWaiting(r.error());
    }
    case RobotCommand::kStatus:
      return formatStatus(cell_.status(), style);
    case RobotCommand::kJob: {
      auto r = cell_.setJob(req.argument);
      return r ? formatJob(*r, style) : fromCell(r.error());
    }
    case RobotCommand::kSnapshot:
    case RobotCommand::kFailed: {
      auto r = cell_.snapshot(req.argument, req.command == RobotCommand::kFailed);
      return r ? formatSnapshot(req.command, *r, style) : fromCell(r.error());
    }
    case RobotCommand::kFormat:
      ur_ = req.argument == "UR";
      return formatFormat(ur_, style);
    case RobotCommand::kReset:
      cell_.resetError();
      return formatReset(style);
    case RobotCommand::kUnknown:
      break;
  }
  return error({ProtoCode::kInternal, "unhandled command"}, req.command, style);
}

}  // namespace pv
