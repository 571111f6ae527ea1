#pragma once
// Socket-free PLC register map (DESIGN.md §8, docs/protocols.md): the holding registers
// HR0..HR31 as the daemon publishes them, the handshake on a PLC write, the check of a Modbus
// request before it is answered, and our own float32 word-order encoding (libmodbus 3.1.6's
// float helpers are not used: they are wrong on Debian 12).
//
// Not thread-safe: the PLC server guards one PlcMap with a mutex.

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "daemon/cell_service.h"
#include "daemon/servers/protocol_codes.h"

namespace pv {

inline constexpr int kPlcRegisterCount = 32;  // HR0..HR31
inline constexpr int kPlcWritableCount = 10;  // HR0..HR9

namespace plc {
// Register addresses (0-based protocol addresses; 40001 = 0).
enum : int {
  kCommand = 0, kRequestId = 1, kArgument = 2,
  kAck = 10, kState = 11, kError = 12, kHeartbeat = 13, kSceneId = 14, kRemaining = 15,
  kModelIndex = 16, kFloats = 20,  // x, y, z, rz, score, age ms: two registers each
};
// HR0 command values.
enum : std::uint16_t { kCmdTrigger = 1, kCmdNext = 2, kCmdJob = 3, kCmdReset = 9 };
}  // namespace plc

// Order of the four bytes of an IEEE-754 float32 (A = most significant) across two registers.
enum class WordOrder { kABCD, kCDAB, kBADC, kDCBA };
std::optional<WordOrder> parseWordOrder(const std::string& name);  // "ABCD", ...

std::array<std::uint16_t, 2> encodeFloat(float v, WordOrder order);
float decodeFloat(std::array<std::uint16_t, 2> regs, WordOrder order);

// Modbus exception codes the server answers with.
enum class ModbusException : std::uint8_t {
  kNone = 0, kIllegalFunction = 1, kIllegalDataAddress = 2, kIllegalDataValue = 3,
  kGatewayTargetFailed = 0x0B,
};

// What a checked request asks for. `exception` != kNone: answer with that exception.
struct ModbusRequest {
  std::uint8_t function = 0;
  int address = 0;
  int count = 0;
  std::vector<std::uint16_t> values;  // FC6 / FC16
  ModbusException exception = ModbusException::kNone;
};

// Checks a request PDU (function code onward, no MBAP header) against the map: FC 3 and 4
// read HR0..HR31 (count 1..125), FC 6 and 16 write HR0..HR9 only; every other function code
// is ILLEGAL FUNCTION. Never fails on malformed input.
ModbusRequest checkModbusRequest(std::span<const std::uint8_t> pdu);

// A command the PLC started by writing a new request id; the server runs it on its worker.
struct PlcCommand {
  std::uint16_t requestId = 0;
  std::uint16_t command = 0;
  std::uint16_t argument = 0;
};

class PlcMap {
 public:
  using Clock = std::chrono::steady_clock;
  PlcMap(WordOrder order, Clock::time_point start);

  // Applies a checked write to HR0..HR9. When it leaves HR1 different from the last request
  // id acted on, returns that command (once per new request id) and sets state BUSY.
  std::optional<PlcCommand> applyWrite(int address, std::span<const std::uint16_t> values);

  // The worker starts a command: state BUSY (the ack stays at the previous request).
  void markBusy();
  // Results of a finished command; each writes HR11..HR31 first and the ack HR10 last.
  void publishObject(std::uint16_t requestId, const NextObject& next, Clock::time_point now);
  void publishDone(std::uint16_t requestId);  // JOB, RESET: state IDLE, pose registers cleared
  void publishError(std::uint16_t requestId, ProtoCode code);

  // Heartbeat HR13 (whole seconds since start) and result age; call before every read.
  void refresh(Clock::time_point now);

  const std::array<std::uint16_t, kPlcRegisterCount>& registers() const { return regs_; }
  WordOrder wordOrder() const { return order_; }

 private:
  void setFloat(int index, float v);
  void clearPose();

  std::array<std::uint16_t, kPlcRegisterCount> regs_{};
  WordOrder order_;
  Clock::time_point start_;
  std::uint16_t lastRequestId_ = 0;  // request id 0 at start-up is not a command
  std::optional<Clock::time_point> capturedAt_;  // for the live result age HR30/31
};

}  // namespace pv
