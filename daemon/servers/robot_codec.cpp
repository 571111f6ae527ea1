#include "daemon/servers/robot_codec.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>

#include <nlohmann/json.hpp>

namespace pv {
namespace {

using nlohmann::json;

constexpr int kMaxTimeoutMs = 600000;

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

bool printable(std::string_view s) {
  return std::all_of(s.begin(), s.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return u >= 0x20 && u < 0x7f;
  });
}

std::optional<RobotCommand> commandFromName(std::string_view name) {
  for (int i = 1; i < kRobotCommandCount; ++i) {
    const auto c = static_cast<RobotCommand>(i);
    if (robotCommandName(c) == name) return c;
  }
  return std::nullopt;
}

ProtocolError badArgument(RobotCommand c, std::string_view what) {
  std::string text(robotCommandName(c));
  text += ": ";
  text += what;
  return {ProtoCode::kBadArgument, sanitizeForReply(text, 200)};
}

// A snapshot tag becomes part of a directory name: keep it to a safe alphabet.
bool validTag(std::string_view tag) {
  if (tag.size() > 64 || (!tag.empty() && tag.front() == '.')) return false;
  return std::all_of(tag.begin(), tag.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
           c == '_' || c == '-' || c == '.';
  });
}

// Checks the argument of a parsed request; fills req.error when it does not fit.
void validate(RobotRequest& req, bool hasArgument) {
  const RobotCommand c = req.command;
  switch (c) {
    case RobotCommand::kPing:
    case RobotCommand::kStatus:
    case RobotCommand::kReset:
      if (hasArgument) req.error = badArgument(c, "takes no argument");
      break;
    case RobotCommand::kTrigger:
      if (req.argument.size() > 128) req.error = badArgument(c, "job name too long");
      break;
    case RobotCommand::kJob:
      if (req.argument.empty()) req.error = badArgument(c, "needs a job name");
      else if (req.argument.size() > 128) req.error = badArgument(c, "job name too long");
      break;
    case RobotCommand::kSnapshot:
    case RobotCommand::kFailed:
      if (!validTag(req.argument))
        req.error = badArgument(c, "tag must be at most 64 of A-Z a-z 0-9 _ - . (no leading .)");
      break;
    case RobotCommand::kFormat:
      if (req.argument != "UR" && req.argument != "TEXT")
        req.error = badArgument(c, "format must be UR or TEXT");
      break;
    case RobotCommand::kGet:
    case RobotCommand::kGetAll:
    case RobotCommand::kUnknown:
      break;
  }
}

std::optional<int> parseTimeout(std::string_view s) {
  int v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || v < 0 || v > kMaxTimeoutMs)
    return std::nullopt;
  return v;
}

RobotRequest parseText(std::string_view line) {
  RobotRequest req;
  const std::size_t comma = line.find(',');
  std::string name(trim(line.substr(0, comma)));
  std::transform(name.begin(), name.end(), name.begin(),
                 [](char c) { return c >= 'a' && c <= 'z' ? char(c - 'a' + 'A') : c; });
  const auto cmd = commandFromName(name);
  if (!cmd) {
    req.error = ProtocolError{ProtoCode::kUnknownCommand,
                              "unknown command " + sanitizeForReply(name, 32)};
    return req;
  }
  req.command = *cmd;
  const bool hasArgument = comma != std::string_view::npos;
  const std::string_view rest = hasArgument ? line.substr(comma + 1) : std::string_view();
  if (!printable(rest)) {
    req.error = badArgument(req.command, "argument holds control or non-ASCII bytes");
    return req;
  }
  const std::string_view arg = trim(rest);
  if (req.command == RobotCommand::kGet || req.command == RobotCommand::kGetAll) {
    if (!arg.empty()) {
      req.timeoutMs = parseTimeout(arg);
      if (!req.timeoutMs) req.error = badArgument(req.command, "timeout_ms must be 0..600000");
    }
    return req;
  }
  if (req.command != RobotCommand::kSnapshot && req.command != RobotCommand::kFailed &&
      arg.find(',') != std::string_view::npos) {
    req.error = badArgument(req.command, "too many fields");
    return req;
  }
  req.argument = std::string(arg);
  if (req.command == RobotCommand::kFormat)
    std::transform(req.argument.begin(), req.argument.end(), req.argument.begin(),
                   [](char c) { return c >= 'a' && c <= 'z' ? char(c - 'a' + 'A') : c; });
  validate(req, hasArgument);
  return req;
}

RobotRequest parseJson(std::string_view line) {
  RobotRequest req;
  req.json = true;
  const json j = json::parse(line.begin(), line.end(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    req.error = ProtocolError{ProtoCode::kBadArgument, "malformed JSON request"};
    return req;
  }
  if (auto it = j.find("id"); it != j.end())
    req.jsonId = it->dump(-1, ' ', false, json::error_handler_t::replace);
  auto cmdIt = j.find("cmd");
  if (cmdIt == j.end() || !cmdIt->is_string()) {
    req.error = ProtocolError{ProtoCode::kBadArgument, "JSON request needs a string \"cmd\""};
    return req;
  }
  const auto cmd = commandFromName(cmdIt->get<std::string>());
  if (!cmd) {
    req.error = ProtocolError{ProtoCode::kUnknownCommand,
                              "unknown command " + sanitizeForReply(cmdIt->get<std::string>(), 32)};
    return req;
  }
  req.command = *cmd;
  bool hasArgument = false;
  for (const auto& [key, value] : j.items()) {
    if (key == "cmd" || key == "id") continue;
    const bool stringKey = key == "job" || key == "name" || key == "tag" || key == "format";
    if (key == "timeout_ms" &&
        (req.command == RobotCommand::kGet || req.command == RobotCommand::kGetAll)) {
      if (!value.is_number_integer() || value.get<long long>() < 0 ||
          value.get<long long>() > kMaxTimeoutMs) {
        req.error = badArgument(req.command, "timeout_ms must be an integer 0..600000");
        return req;
      }
      req.timeoutMs = value.get<int>();
    } else if (stringKey && value.is_string()) {
      req.argument = value.get<std::string>();
      if (!printable(req.argument)) {
        req.error = badArgument(req.command, "argument holds control or non-ASCII bytes");
        return req;
      }
      hasArgument = true;
    } else {
      req.error = badArgument(req.command, "unexpected key " + sanitizeForReply(key, 32));
      return req;
    }
  }
  validate(req, hasArgument);
  return req;
}

// ---- reply helpers ---------------------------------------------------------------------

std::string line(std::string s) {
  s += "\r\n";
  return s;
}

json jsonBase(const ReplyStyle& s, RobotCommand c, std::string_view status) {
  json j = json::object();
  j["status"] = status;
  j["cmd"] = robotCommandName(c);
  if (!s.jsonId.empty()) {
    json id = json::parse(s.jsonId, nullptr, false);
    if (!id.is_discarded()) j["id"] = std::move(id);
  }
  return j;
}

std::string jsonLine(const json& j) {
  return line(j.dump(-1, ' ', false, json::error_handler_t::replace));
}

double rounded(double v) {
  if (!std::isfinite(v)) return 0;
  const double r = std::round(v * 1000.0) / 1000.0;
  return r == 0 ? 0.0 : r;
}

json jsonObject(const Detection& d) {
  return json{{"model", d.model}, {"model_index", d.modelIndex}, {"x", rounded(d.x)},
              {"y", rounded(d.y)}, {"z", rounded(d.z)}, {"rz", rounded(d.rz)},
              {"score", rounded(d.score)}};
}

void appendObjectFields(std::string& out, const Detection& d) {
  out += ',';
  out += sanitizeForReply(d.model, 64);
  for (double v : {d.x, d.y, d.z, d.rz, d.score}) {
    out += ',';
    out += formatFixed(v);
  }
}

std::string formatUr(int status, double a, double b, double c, double d, double e, double f) {
  std::string out = "(" + std::to_string(status);
  for (double v : {a, b, c, d, e, f}) {
    out += ',';
    out += formatFixed(v, 6);
  }
  out += ')';
  return line(std::move(out));
}

}  // namespace

// ---- framing ---------------------------------------------------------------------------

void LineFramer::feed(std::string_view data, std::vector<Event>& out) {
  for (char c : data) {
    if (skipLf_) {
      skipLf_ = false;
      if (c == '\n') continue;
    }
    if (c == '\n' || c == '\r') {
      skipLf_ = c == '\r';
      if (discarding_) {
        discarding_ = false;
      } else if (!buf_.empty()) {
        out.push_back(Event{false, std::move(buf_)});
        buf_.clear();
      }
      continue;
    }
    if (discarding_) continue;
    if (buf_.size() == maxLine_) {
      out.push_back(Event{true, {}});
      buf_.clear();
      discarding_ = true;
      continue;
    }
    buf_.push_back(c);
  }
}

// ---- requests --------------------------------------------------------------------------

std::string_view robotCommandName(RobotCommand c) {
  switch (c) {
    case RobotCommand::kUnknown: return "UNKNOWN";
    case RobotCommand::kPing: return "PING";
    case RobotCommand::kTrigger: return "TRIGGER";
    case RobotCommand::kGet: return "GET";
    case RobotCommand::kGetAll: return "GET_ALL";
    case RobotCommand::kStatus: return "STATUS";
    case RobotCommand::kJob: return "JOB";
    case RobotCommand::kSnapshot: return "SNAPSHOT";
    case RobotCommand::kFailed: return "FAILED";
    case RobotCommand::kFormat: return "FORMAT";
    case RobotCommand::kReset: return "RESET";
  }
  return "UNKNOWN";
}

std::optional<RobotRequest> parseRobotLine(std::string_view raw) {
  const std::string_view l = trim(raw);
  if (l.empty()) return std::nullopt;
  return l.front() == '{' ? parseJson(l) : parseText(l);
}

// ---- replies ---------------------------------------------------------------------------

std::string formatFixed(double v, int decimals) {
  if (!std::isfinite(v)) return "nan";
  char buf[64];
  auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  if (ec != std::errc()) return "nan";
  std::string s(buf, p);
  if (s.front() == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string_view cellStateName(CellState s) {
  switch (s) {
    case CellState::kIdle: return "IDLE";
    case CellState::kBusy: return "BUSY";
    case CellState::kDone: return "DONE";
    case CellState::kEmpty: return "EMPTY";
    case CellState::kError: return "ERROR";
  }
  return "ERROR";
}

RotationVector urRotationVector(double rzDeg) {
  const double half = rzDeg * std::numbers::pi / 360.0;
  return {std::numbers::pi * std::cos(half), std::numbers::pi * std::sin(half), 0.0};
}

std::string formatError(const ProtocolError& e, RobotCommand c, const ReplyStyle& s) {
  if (s.json) {
    json j = jsonBase(s, c, "ERR");
    j["error"] = json{{"code", static_cast<int>(e.code)}, {"name", protoName(e.code)},
                      {"text", e.text}};
    return jsonLine(j);
  }
  if (s.ur && c == RobotCommand::kGet)
    return formatUr(-1, static_cast<int>(e.code), 0, 0, 0, 0, 0);
  return line("ERR," + std::to_string(static_cast<int>(e.code)) + "," +
              std::string(protoName(e.code)) + "," + sanitizeForReply(e.text, 200));
}

std::string formatPong(const ReplyStyle& s) {
  if (!s.json) return line("OK,PONG");
  json j = jsonBase(s, RobotCommand::kPing, "OK");
  j["reply"] = "PONG";
  return jsonLine(j);
}

std::string formatTriggered(std::uint64_t sceneId, const ReplyStyle& s) {
  if (!s.json) return line("OK," + std::to_string(sceneId));
  json j = jsonBase(s, RobotCommand::kTrigger, "OK");
  j["scene_id"] = sceneId;
  return jsonLine(j);
}

std::string formatNext(const NextObject& n, const ReplyStyle& s) {
  if (s.json) {
    json j = jsonBase(s, RobotCommand::kGet, n.object ? "OK" : "EMPTY");
    j["scene_id"] = n.sceneId;
    if (n.object) {
      j["remaining"] = n.remaining;
      j["object"] = jsonObject(*n.object);
    }
    return jsonLine(j);
  }
  if (s.ur) {
    if (!n.object) return formatUr(0, 0, 0, 0, 0, 0, 0);
    const Detection& d = *n.object;
    const RotationVector r = urRotationVector(d.rz);
    return formatUr(1, d.x / 1000.0, d.y / 1000.0, d.z / 1000.0, r.rx, r.ry, r.rz);
  }
  if (!n.object) return line("EMPTY," + std::to_string(n.sceneId));
  std::string out = "OK," + std::to_string(n.sceneId) + "," + std::to_string(n.remaining);
  appendObjectFields(out, *n.object);
  return line(std::move(out));
}

std::string formatAll(const SceneObjects& all, const ReplyStyle& s) {
  if (s.json) {
    json j = jsonBase(s, RobotCommand::kGetAll, "OK");
    j["scene_id"] = all.sceneId;
    j["objects"] = json::array();
    for (const Detection& d : all.objects) j["objects"].push_back(jsonObject(d));
    return jsonLine(j);
  }
  std::string out = "OK," + std::to_string(all.sceneId) + "," + std::to_string(all.objects.size());
  for (const Detection& d : all.objects) appendObjectFields(out, d);
  return line(std::move(out));
}

std::string formatStatus(const CellStatus& st, const ReplyStyle& s) {
  const ProtoCode code = protoCode(st.lastError);
  if (s.json) {
    json j = jsonBase(s, RobotCommand::kStatus, "OK");
    j["state"] = cellStateName(st.state);
    j["state_code"] = static_cast<int>(st.state);
    j["last_scene_id"] = st.lastSceneId;
    j["last_cycle_ms"] = rounded(st.lastCycleMs);
    j["error_code"] = static_cast<int>(code);
    j["error_name"] = protoName(code);
    j["error_text"] = st.lastErrorText;
    j["job"] = st.job;
    return jsonLine(j);
  }
  return line("OK," + std::string(cellStateName(st.state)) + "," + std::to_string(st.lastSceneId) +
              "," + formatFixed(st.lastCycleMs) + "," + std::to_string(static_cast<int>(code)));
}

std::string formatJob(const std::string& job, const ReplyStyle& s) {
  if (!s.json) return line("OK," + sanitizeForReply(job, 128));
  json j = jsonBase(s, RobotCommand::kJob, "OK");
  j["job"] = job;
  return jsonLine(j);
}

std::string formatSnapshot(RobotCommand c, const std::string& path, const ReplyStyle& s) {
  if (!s.json) return line("OK," + sanitizeForReply(path, 200));
  json j = jsonBase(s, c, "OK");
  j["path"] = path;
  return jsonLine(j);
}

std::string formatFormat(bool ur, const ReplyStyle& s) {
  if (!s.json) return line(ur ? "OK,UR" : "OK,TEXT");
  json j = jsonBase(s, RobotCommand::kFormat, "OK");
  j["format"] = ur ? "UR" : "TEXT";
  return jsonLine(j);
}

std::string formatReset(const ReplyStyle& s) {
  if (!s.json) return line("OK,RESET");
  return jsonLine(jsonBase(s, RobotCommand::kReset, "OK"));
}

}  // namespace pv
