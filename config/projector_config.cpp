#include "config/projector_config.h"

#include "config/yaml_reader.h"

namespace pv {

ProjectorConfig parseProjector(const MapReader& m) {
  ProjectorConfig p;
  const std::string addr = m.string("modbus");
  const auto colon = addr.rfind(':');
  p.host = colon == std::string::npos ? addr : addr.substr(0, colon);
  if (p.host.empty()) m.error("modbus", "must be HOST or HOST:PORT");
  if (colon != std::string::npos) {
    try {
      size_t used = 0;
      p.port = std::stoi(addr.substr(colon + 1), &used);
      if (used != addr.size() - colon - 1 || p.port < 1 || p.port > 65535) throw std::out_of_range("port");
    } catch (const std::exception&) {
      m.error("modbus", "has a bad port; expected HOST:PORT with PORT 1 to 65535");
    }
  }
  p.unit = m.integer("unit", p.unit, 0, 255);
  p.coil = m.integer("coil", p.coil, 0, 65535);
  p.settleOnMs = m.integer("settle_on_ms", p.settleOnMs, 0, 10000);
  p.settleOffMs = m.integer("settle_off_ms", p.settleOffMs, 0, 10000);
  p.timeoutMs = m.integer("timeout_ms", p.timeoutMs, 10, 60000);
  p.reconnectMinMs = m.integer("reconnect_min_ms", p.reconnectMinMs, 10, 600000);
  p.reconnectMaxMs = m.integer("reconnect_max_ms", p.reconnectMaxMs, 10, 600000);
  if (p.reconnectMaxMs < p.reconnectMinMs) m.error("reconnect_max_ms", "must not be below reconnect_min_ms");
  p.enabled = true;
  m.finish();
  return p;
}

}  // namespace pv
