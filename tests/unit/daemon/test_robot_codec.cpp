// Robot protocol codec, byte for byte: framing, parsing (text, JSON), replies (text, UR, JSON).
#include <locale>
#include <sstream>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "daemon/servers/robot_codec.h"

namespace pv {
namespace {

std::vector<LineFramer::Event> frame(LineFramer& f, std::string_view data) {
  std::vector<LineFramer::Event> out;
  f.feed(data, out);
  return out;
}

std::vector<std::string> lines(std::string_view data) {
  LineFramer f;
  std::vector<std::string> out;
  for (auto& e : frame(f, data)) out.push_back(e.tooLong ? "<too long>" : e.line);
  return out;
}

Detection box(double x, double y, double z, double rz, double score) {
  Detection d;
  d.model = "box";
  d.x = x, d.y = y, d.z = z, d.rz = rz, d.score = score;
  return d;
}

TEST(LineFramer, AcceptsLfCrLfAndCr) {
  EXPECT_EQ(lines("PING\nSTATUS\r\nGET\rGET_ALL\n"),
            (std::vector<std::string>{"PING", "STATUS", "GET", "GET_ALL"}));
}

TEST(LineFramer, CrLfSplitAcrossReadsIsOneTerminator) {
  LineFramer f;
  EXPECT_EQ(frame(f, "PING\r").size(), 1u);
  EXPECT_TRUE(frame(f, "\n").empty());
  auto e = frame(f, "GET\n");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].line, "GET");
}

TEST(LineFramer, DropsEmptyLinesAndKeepsPartialLine) {
  LineFramer f;
  EXPECT_TRUE(frame(f, "\n\r\n\r\rPI").empty());
  EXPECT_EQ(f.pending(), 2u);
  auto e = frame(f, "NG\n");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].line, "PING");
}

TEST(LineFramer, LineOfExactlyTheLimitPasses) {
  const std::string l(kMaxRobotLine, 'A');
  EXPECT_EQ(lines(l + "\n"), std::vector<std::string>{l});
}

TEST(LineFramer, OverlongLineGivesOneEventAndIsDiscardedToItsEnd) {
  LineFramer f;
  auto e = frame(f, std::string(kMaxRobotLine + 1, 'A'));
  ASSERT_EQ(e.size(), 1u);
  EXPECT_TRUE(e[0].tooLong);
  EXPECT_TRUE(frame(f, std::string(10000, 'B')).empty());  // still the same line
  e = frame(f, "tail\nPING\n");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].line, "PING");
}

TEST(ParseRobotLine, TextCommands) {
  auto r = parseRobotLine("TRIGGER,boxes");
  ASSERT_TRUE(r && !r->error);
  EXPECT_EQ(r->command, RobotCommand::kTrigger);
  EXPECT_EQ(r->argument, "boxes");
  r = parseRobotLine(" get , 250 ");
  ASSERT_TRUE(r && !r->error);
  EXPECT_EQ(r->command, RobotCommand::kGet);
  EXPECT_EQ(r->timeoutMs, 250);
  r = parseRobotLine("GET_ALL");
  ASSERT_TRUE(r && !r->error);
  EXPECT_FALSE(r->timeoutMs);
  EXPECT_FALSE(parseRobotLine("   \t "));
}

TEST(ParseRobotLine, Errors) {
  auto code = [](std::string_view l) {
    auto r = parseRobotLine(l);
    return r && r->error ? static_cast<int>(r->error->code) : 0;
  };
  EXPECT_EQ(code("FLY"), static_cast<int>(ProtoCode::kUnknownCommand));
  EXPECT_EQ(code(std::string("PI\0NG", 5)), static_cast<int>(ProtoCode::kUnknownCommand));
  EXPECT_EQ(code(std::string("GET,\x01\xff", 6)), static_cast<int>(ProtoCode::kBadArgument));
  EXPECT_EQ(code("GET,abc"), static_cast<int>(ProtoCode::kBadArgument));
  EXPECT_EQ(code("GET,-1"), static_cast<int>(ProtoCode::kBadArgument));
  EXPECT_EQ(code("GET,600001"), static_cast<int>(ProtoCode::kBadArgument));
  EXPECT_EQ(code("PING,1"), static_cast<int>(ProtoCode::kBadArgument));
  EXPECT_EQ(code("JOB"), static_cast<int>(ProtoCode::kBadArgument));
  EXPECT_EQ(code("SNAPSHOT,../etc"), static_cast<int>(ProtoCode::kBadArgument));
  EXPECT_EQ(code("FORMAT,XML"), static_cast<int>(ProtoCode::kBadArgument));
  EXPECT_EQ(code("TRIGGER,a,b"), static_cast<int>(ProtoCode::kBadArgument));
}

TEST(ParseRobotLine, UnknownCommandReplyDoesNotEchoBinary) {
  auto r = parseRobotLine(std::string("\x01\x02,\x03", 4));
  ASSERT_TRUE(r && r->error);
  const std::string reply = formatError(*r->error, r->command, ReplyStyle{});
  for (char c : reply.substr(0, reply.size() - 2))
    EXPECT_TRUE(static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f);
  EXPECT_EQ(reply, "ERR,1,UNKNOWN_COMMAND,unknown command __\r\n");
}

TEST(ParseRobotLine, Json) {
  auto r = parseRobotLine(R"({"cmd": "GET", "timeout_ms": 100, "id": 7})");
  ASSERT_TRUE(r && !r->error);
  EXPECT_TRUE(r->json);
  EXPECT_EQ(r->command, RobotCommand::kGet);
  EXPECT_EQ(r->timeoutMs, 100);
  EXPECT_EQ(r->jsonId, "7");
  r = parseRobotLine(R"({"cmd":"JOB","job":"boxes"})");
  ASSERT_TRUE(r && !r->error);
  EXPECT_EQ(r->argument, "boxes");
  for (const char* bad : {R"({"cmd":"GET")", R"({"cmd":1})", R"({"cmd":"GET","timeout_ms":"x"})",
                          R"({"cmd":"GET","bogus":1})", R"({1})", R"({"timeout_ms":1})"}) {
    r = parseRobotLine(bad);
    ASSERT_TRUE(r && r->error) << bad;
    EXPECT_TRUE(r->json);
    EXPECT_EQ(r->error->code, ProtoCode::kBadArgument) << bad;
  }
  r = parseRobotLine(R"({"cmd":"DANCE"})");
  ASSERT_TRUE(r && r->error);
  EXPECT_EQ(r->error->code, ProtoCode::kUnknownCommand);
}

TEST(FormatReply, TextByteForByte) {
  const ReplyStyle t;
  EXPECT_EQ(formatPong(t), "OK,PONG\r\n");
  EXPECT_EQ(formatTriggered(17, t), "OK,17\r\n");
  NextObject n{17, box(12.5, -30, 450.0004, 12, 0.91234), 2, 5};
  EXPECT_EQ(formatNext(n, t), "OK,17,2,box,12.500,-30.000,450.000,12.000,0.912\r\n");
  EXPECT_EQ(formatNext(NextObject{17, std::nullopt, 0, 0}, t), "EMPTY,17\r\n");
  SceneObjects all{18, {box(1, 2, 3, 4, 0.5), box(-0.0001, 0, 0, -89.9996, 1)}};
  EXPECT_EQ(formatAll(all, t),
            "OK,18,2,box,1.000,2.000,3.000,4.000,0.500,box,0.000,0.000,0.000,-90.000,1.000\r\n");
  EXPECT_EQ(formatAll(SceneObjects{19, {}}, t), "OK,19,0\r\n");
  CellStatus st;
  st.state = CellState::kDone;
  st.lastSceneId = 18;
  st.lastCycleMs = 48.25;
  st.lastError = Errc::kCamera;
  EXPECT_EQ(formatStatus(st, t), "OK,DONE,18,48.250,7\r\n");
  EXPECT_EQ(formatJob("boxes", t), "OK,boxes\r\n");
  EXPECT_EQ(formatError({ProtoCode::kTimeout, "no result within 100 ms"}, RobotCommand::kGet, t),
            "ERR,5,TIMEOUT,no result within 100 ms\r\n");
}

// A global locale with a decimal comma (as de_DE installs) must not reach the replies.
struct CommaDecimal : std::numpunct<char> {
  char do_decimal_point() const override { return ','; }
};

TEST(FormatReply, NumbersUseADotInAnyLocale) {
  const std::locale saved = std::locale::global(std::locale(std::locale::classic(), new CommaDecimal));
  std::ostringstream probe;
  probe << 1.5;
  EXPECT_EQ(probe.str(), "1,5");  // the locale is in effect for iostreams
  EXPECT_EQ(formatFixed(1234.5678), "1234.568");
  EXPECT_EQ(formatNext(NextObject{1, box(1.5, 0, 0, 0, 0.25), 0, 0}, ReplyStyle{}),
            "OK,1,0,box,1.500,0.000,0.000,0.000,0.250\r\n");
  std::locale::global(saved);
}

TEST(FormatReply, ErrorCodesAreTheDocumentedNumbers) {
  const std::vector<std::pair<ProtoCode, std::string>> table = {
      {ProtoCode::kUnknownCommand, "ERR,1,UNKNOWN_COMMAND,x\r\n"},
      {ProtoCode::kBadArgument, "ERR,2,BAD_ARGUMENT,x\r\n"},
      {ProtoCode::kLineTooLong, "ERR,3,LINE_TOO_LONG,x\r\n"},
      {ProtoCode::kBusy, "ERR,4,BUSY,x\r\n"},
      {ProtoCode::kTimeout, "ERR,5,TIMEOUT,x\r\n"},
      {ProtoCode::kNotTriggered, "ERR,6,NOT_TRIGGERED,x\r\n"},
      {ProtoCode::kCamera, "ERR,7,CAMERA,x\r\n"},
      {ProtoCode::kProjector, "ERR,8,PROJECTOR,x\r\n"},
      {ProtoCode::kCalibration, "ERR,9,CALIBRATION,x\r\n"},
      {ProtoCode::kJob, "ERR,10,JOB,x\r\n"},
      {ProtoCode::kInternal, "ERR,11,INTERNAL,x\r\n"},
      {ProtoCode::kShuttingDown, "ERR,12,SHUTTING_DOWN,x\r\n"},
      {ProtoCode::kTooManyClients, "ERR,13,TOO_MANY_CLIENTS,x\r\n"},
  };
  for (const auto& [code, text] : table)
    EXPECT_EQ(formatError({code, "x"}, RobotCommand::kGet, ReplyStyle{}), text);
  EXPECT_EQ(protoCode(Errc::kState), ProtoCode::kNotTriggered);
  EXPECT_EQ(protoCode(Errc::kBusy), ProtoCode::kBusy);
  EXPECT_EQ(protoCode(Errc::kProjector), ProtoCode::kProjector);
}

TEST(FormatReply, JsonCarriesTheSameSemantics) {
  ReplyStyle js{true, false, "\"a1\""};
  NextObject n{17, box(12.5, -30, 450, 12, 0.9), 2, 5};
  auto j = nlohmann::json::parse(formatNext(n, js));
  EXPECT_EQ(j["status"], "OK");
  EXPECT_EQ(j["id"], "a1");
  EXPECT_EQ(j["scene_id"], 17);
  EXPECT_EQ(j["remaining"], 2);
  EXPECT_EQ(j["object"]["model"], "box");
  EXPECT_DOUBLE_EQ(j["object"]["x"].get<double>(), 12.5);
  EXPECT_DOUBLE_EQ(j["object"]["rz"].get<double>(), 12.0);
  j = nlohmann::json::parse(formatNext(NextObject{17, std::nullopt, 0, 0}, js));
  EXPECT_EQ(j["status"], "EMPTY");
  j = nlohmann::json::parse(
      formatError({ProtoCode::kNotTriggered, "never triggered"}, RobotCommand::kGet, js));
  EXPECT_EQ(j["status"], "ERR");
  EXPECT_EQ(j["error"]["code"], 6);
  EXPECT_EQ(j["error"]["name"], "NOT_TRIGGERED");
  const std::string line = formatPong(ReplyStyle{true, false, {}});
  EXPECT_EQ(line, "{\"cmd\":\"PING\",\"reply\":\"PONG\",\"status\":\"OK\"}\r\n");
}

// What URScript's socket_read_ascii_float(n) accepts: "(f1,f2,...,fn)", floats separated by
// commas, optional blanks, C-locale numbers. Returns the values or an empty list.
std::vector<double> urReadAsciiFloat(const std::string& text, std::size_t n) {
  std::vector<double> out;
  std::size_t i = 0;
  while (i < text.size() && text[i] == ' ') ++i;
  if (i >= text.size() || text[i] != '(') return {};
  ++i;
  for (;;) {
    const char* start = text.c_str() + i;
    char* end = nullptr;
    const double v = std::strtod(start, &end);
    if (end == start) return {};
    out.push_back(v);
    i += static_cast<std::size_t>(end - start);
    while (i < text.size() && text[i] == ' ') ++i;
    if (i < text.size() && text[i] == ',') { ++i; continue; }
    if (i < text.size() && text[i] == ')') break;
    return {};
  }
  return out.size() == n ? out : std::vector<double>{};
}

TEST(FormatReply, UrModeIsReadBySocketReadAsciiFloat7) {
  ReplyStyle ur{false, true, {}};
  NextObject n{17, box(412.5, -30.25, 450, 90, 0.9), 2, 5};
  const std::string line = formatNext(n, ur);
  EXPECT_EQ(line, "(1,0.412500,-0.030250,0.450000,2.221441,2.221441,0.000000)\r\n");
  const auto v = urReadAsciiFloat(line, 7);
  ASSERT_EQ(v.size(), 7u);
  EXPECT_EQ(v[0], 1);
  EXPECT_NEAR(v[1], 0.4125, 1e-9);
  EXPECT_NEAR(v[3], 0.45, 1e-9);
  EXPECT_NEAR(std::hypot(v[4], v[5], v[6]), std::numbers::pi, 1e-5);  // a half turn
  EXPECT_EQ(urReadAsciiFloat(formatNext(NextObject{17, std::nullopt, 0, 0}, ur), 7),
            (std::vector<double>{0, 0, 0, 0, 0, 0, 0}));
  const auto e = urReadAsciiFloat(formatError({ProtoCode::kTimeout, "t"}, RobotCommand::kGet, ur), 7);
  ASSERT_EQ(e.size(), 7u);
  EXPECT_EQ(e[0], -1);
  EXPECT_EQ(e[1], 5);
  // Other commands keep their text reply in UR mode.
  EXPECT_EQ(formatTriggered(3, ur), "OK,3\r\n");
}

// The rotation vector must be the orientation Rz(rz) * Rx(pi): check by Rodrigues' formula.
TEST(UrRotationVector, IsToolDownTurnedByRz) {
  for (double deg : {0.0, 30.0, -45.0, 90.0, 179.0, -179.0}) {
    const RotationVector r = urRotationVector(deg);
    const double angle = std::hypot(r.rx, r.ry, r.rz);
    const double k[3] = {r.rx / angle, r.ry / angle, r.rz / angle};
    double R[3][3];
    const double c = std::cos(angle), s = std::sin(angle);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) R[i][j] = (i == j ? c : 0) + (1 - c) * k[i] * k[j];
    R[0][1] -= s * k[2]; R[0][2] += s * k[1];
    R[1][0] += s * k[2]; R[1][2] -= s * k[0];
    R[2][0] -= s * k[1]; R[2][1] += s * k[0];
    const double t = deg * std::numbers::pi / 180;
    const double want[3][3] = {{std::cos(t), std::sin(t), 0}, {std::sin(t), -std::cos(t), 0},
                               {0, 0, -1}};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(R[i][j], want[i][j], 1e-9) << deg;
    EXPECT_GE(r.rx, 0);
  }
}

}  // namespace
}  // namespace pv
