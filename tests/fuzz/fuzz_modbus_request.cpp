// libFuzzer target: arbitrary PDUs through the Modbus request check and the PLC map. Checks
// that an accepted request lies inside the map, that writes never touch HR10..HR31, and
// that float32 encoding round-trips for every word order.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "daemon/servers/plc_map.h"

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pv;
  const std::span<const std::uint8_t> pdu(data, size);
  const ModbusRequest r = checkModbusRequest(pdu);
  if (r.exception == ModbusException::kNone) {
    check(r.function == 3 || r.function == 4 || r.function == 6 || r.function == 16);
    check(r.count >= 1 && r.address >= 0);
    const bool write = r.function == 6 || r.function == 16;
    check(r.address + r.count <= (write ? kPlcWritableCount : kPlcRegisterCount));
    if (write) {
      check(static_cast<int>(r.values.size()) == r.count);
      PlcMap map(WordOrder::kABCD, PlcMap::Clock::now());
      const auto before = map.registers();
      const auto cmd = map.applyWrite(r.address, r.values);
      const auto& after = map.registers();
      for (int i = kPlcWritableCount; i < kPlcRegisterCount; ++i)
        check(after[i] == before[i] || (i == plc::kState && cmd));
      if (cmd) check(cmd->requestId == after[plc::kRequestId] && cmd->requestId != 0);
    }
  } else {
    check(r.exception == ModbusException::kIllegalFunction ||
          r.exception == ModbusException::kIllegalDataAddress ||
          r.exception == ModbusException::kIllegalDataValue);
  }
  if (size >= 4) {
    float v;
    std::memcpy(&v, data, 4);
    for (WordOrder o : {WordOrder::kABCD, WordOrder::kCDAB, WordOrder::kBADC, WordOrder::kDCBA}) {
      const float back = decodeFloat(encodeFloat(v, o), o);
      check(std::memcmp(&back, &v, 4) == 0);
    }
  }
  return 0;
}
