#include "daemon/servers/plc_map.h"

#include <algorithm>
#include <bit>

namespace pv {
namespace {

std::uint16_t swapBytes(std::uint16_t w) { return static_cast<std::uint16_t>((w << 8) | (w >> 8)); }

int be16(std::span<const std::uint8_t> p, std::size_t at) { return (p[at] << 8) | p[at + 1]; }

ModbusRequest withException(ModbusRequest r, ModbusException e) {
  r.exception = e;
  return r;
}

}  // namespace

std::optional<WordOrder> parseWordOrder(const std::string& name) {
  if (name == "ABCD") return WordOrder::kABCD;
  if (name == "CDAB") return WordOrder::kCDAB;
  if (name == "BADC") return WordOrder::kBADC;
  if (name == "DCBA") return WordOrder::kDCBA;
  return std::nullopt;
}

std::array<std::uint16_t, 2> encodeFloat(float v, WordOrder order) {
  const auto bits = std::bit_cast<std::uint32_t>(v);
  const auto hi = static_cast<std::uint16_t>(bits >> 16);  // bytes A B
  const auto lo = static_cast<std::uint16_t>(bits & 0xffff);  // bytes C D
  switch (order) {
    case WordOrder::kABCD: return {hi, lo};
    case WordOrder::kCDAB: return {lo, hi};
    case WordOrder::kBADC: return {swapBytes(hi), swapBytes(lo)};
    case WordOrder::kDCBA: return {swapBytes(lo), swapBytes(hi)};
  }
  return {hi, lo};
}

float decodeFloat(std::array<std::uint16_t, 2> r, WordOrder order) {
  std::uint16_t hi = r[0], lo = r[1];
  switch (order) {
    case WordOrder::kABCD: break;
    case WordOrder::kCDAB: std::swap(hi, lo); break;
    case WordOrder::kBADC: hi = swapBytes(r[0]); lo = swapBytes(r[1]); break;
    case WordOrder::kDCBA: hi = swapBytes(r[1]); lo = swapBytes(r[0]); break;
  }
  return std::bit_cast<float>((static_cast<std::uint32_t>(hi) << 16) | lo);
}

// Checks follow the Modbus application protocol's order: function code, then quantity and
// framing (ILLEGAL DATA VALUE), then the address range (ILLEGAL DATA ADDRESS).
ModbusRequest checkModbusRequest(std::span<const std::uint8_t> pdu) {
  ModbusRequest r;
  if (pdu.empty()) return withException(r, ModbusException::kIllegalFunction);
  r.function = pdu[0];
  switch (r.function) {
    case 3:
    case 4: {
      if (pdu.size() < 5) return withException(r, ModbusException::kIllegalDataValue);
      r.address = be16(pdu, 1);
      r.count = be16(pdu, 3);
      if (r.count < 1 || r.count > 125) return withException(r, ModbusException::kIllegalDataValue);
      if (r.address + r.count > kPlcRegisterCount)
        return withException(r, ModbusException::kIllegalDataAddress);
      return r;
    }
    case 6: {
      if (pdu.size() < 5) return withException(r, ModbusException::kIllegalDataValue);
      r.address = be16(pdu, 1);
      r.count = 1;
      r.values = {static_cast<std::uint16_t>(be16(pdu, 3))};
      if (r.address >= kPlcWritableCount)
        return withException(r, ModbusException::kIllegalDataAddress);
      return r;
    }
    case 16: {
      if (pdu.size() < 6) return withException(r, ModbusException::kIllegalDataValue);
      r.address = be16(pdu, 1);
      r.count = be16(pdu, 3);
      const std::size_t bytes = pdu[5];
      if (r.count < 1 || r.count > 123 || bytes != 2u * static_cast<std::size_t>(r.count) ||
          pdu.size() < 6 + bytes)
        return withException(r, ModbusException::kIllegalDataValue);
      if (r.address + r.count > kPlcWritableCount)
        return withException(r, ModbusException::kIllegalDataAddress);
      for (int i = 0; i < r.count; ++i)
        r.values.push_back(static_cast<std::uint16_t>(be16(pdu, 6 + 2 * static_cast<std::size_t>(i))));
      return r;
    }
    default:
      return withException(r, ModbusException::kIllegalFunction);
  }
}

PlcMap::PlcMap(WordOrder order, Clock::time_point start) : order_(order), start_(start) {}

std::optional<PlcCommand> PlcMap::applyWrite(int address, std::span<const std::uint16_t> values) {
  if (address < 0 || address + static_cast<int>(values.size()) > kPlcWritableCount) return std::nullopt;
  std::copy(values.begin(), values.end(), regs_.begin() + address);
  if (regs_[plc::kRequestId] == lastRequestId_) return std::nullopt;
  lastRequestId_ = regs_[plc::kRequestId];
  regs_[plc::kState] = static_cast<std::uint16_t>(CellState::kBusy);
  return PlcCommand{lastRequestId_, regs_[plc::kCommand], regs_[plc::kArgument]};
}

void PlcMap::markBusy() { regs_[plc::kState] = static_cast<std::uint16_t>(CellState::kBusy); }

void PlcMap::setFloat(int index, float v) {
  const auto w = encodeFloat(v, order_);
  regs_[plc::kFloats + 2 * index] = w[0];
  regs_[plc::kFloats + 2 * index + 1] = w[1];
}

void PlcMap::clearPose() {
  for (int r = plc::kSceneId; r < kPlcRegisterCount; ++r) regs_[r] = 0;
  capturedAt_.reset();
}

void PlcMap::publishObject(std::uint16_t requestId, const NextObject& next, Clock::time_point now) {
  clearPose();
  regs_[plc::kError] = 0;
  regs_[plc::kSceneId] = static_cast<std::uint16_t>(next.sceneId & 0xffff);
  if (next.object) {
    const Detection& d = *next.object;
    regs_[plc::kState] = static_cast<std::uint16_t>(CellState::kDone);
    regs_[plc::kRemaining] = static_cast<std::uint16_t>(std::clamp(next.remaining, 0, 65535));
    regs_[plc::kModelIndex] = static_cast<std::uint16_t>(std::clamp(d.modelIndex, 0, 65535));
    const double values[5] = {d.x, d.y, d.z, d.rz, d.score};
    for (int i = 0; i < 5; ++i) setFloat(i, static_cast<float>(values[i]));
    capturedAt_ = now - std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double, std::milli>(next.ageMs));
    setFloat(5, static_cast<float>(next.ageMs));
  } else {
    regs_[plc::kState] = static_cast<std::uint16_t>(CellState::kEmpty);
  }
  regs_[plc::kAck] = requestId;
}

void PlcMap::publishDone(std::uint16_t requestId) {
  clearPose();
  regs_[plc::kState] = static_cast<std::uint16_t>(CellState::kIdle);
  regs_[plc::kError] = 0;
  regs_[plc::kAck] = requestId;
}

void PlcMap::publishError(std::uint16_t requestId, ProtoCode code) {
  clearPose();
  regs_[plc::kState] = static_cast<std::uint16_t>(CellState::kError);
  regs_[plc::kError] = static_cast<std::uint16_t>(code);
  regs_[plc::kAck] = requestId;
}

void PlcMap::refresh(Clock::time_point now) {
  const auto s = std::chrono::duration_cast<std::chrono::seconds>(now - start_).count();
  regs_[plc::kHeartbeat] = static_cast<std::uint16_t>(static_cast<std::uint64_t>(std::max<long long>(s, 0)) & 0xffff);
  if (capturedAt_)
    setFloat(5, static_cast<float>(std::chrono::duration<double, std::milli>(now - *capturedAt_).count()));
}

}  // namespace pv
