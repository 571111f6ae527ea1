// libFuzzer target: arbitrary bytes through the robot line framer and session. Checks that
// every reply is exactly one line ending in "\r\n", that text replies are printable ASCII,
// and that JSON replies parse.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon/servers/robot_session.h"
#include "fuzz_cell.h"

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

void checkReply(const std::string& reply) {
  if (reply.empty()) return;
  check(reply.size() >= 2 && reply.compare(reply.size() - 2, 2, "\r\n") == 0);
  const std::string_view body(reply.data(), reply.size() - 2);
  check(body.find('\r') == std::string_view::npos && body.find('\n') == std::string_view::npos);
  if (!body.empty() && body.front() == '{') {
    check(!nlohmann::json::parse(body, nullptr, false).is_discarded());
    return;
  }
  for (char c : body) check(static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  // The first byte chooses the cell's answers and how the rest is split into reads.
  pv::fuzz::FuzzCell cell(data[0]);
  pv::RobotCounters counters;
  pv::RobotSession session(cell, pv::RobotSessionOptions{std::chrono::milliseconds(0), (data[0] & 16) != 0},
                           counters, [] { return false; });
  pv::LineFramer framer;
  std::vector<pv::LineFramer::Event> events;
  const std::string_view input(reinterpret_cast<const char*>(data + 1), size - 1);
  const std::size_t chunk = 1 + data[0] % 7;
  for (std::size_t at = 0; at < input.size(); at += chunk) {
    framer.feed(input.substr(at, chunk), events);
    for (const auto& e : events) {
      check(e.tooLong || (!e.line.empty() && e.line.size() <= pv::kMaxRobotLine));
      checkReply(e.tooLong ? session.handleTooLong() : session.handleLine(e.line));
    }
    events.clear();
  }
  return 0;
}
