#include "config/daemon_config.h"

#include "config/yaml_reader.h"

namespace pv {

DaemonConfig parseDaemonConfig(const MapReader& m) {
  DaemonConfig d;
  d.tcpPort = m.integer("tcp_port", d.tcpPort, 0, 65535);
  d.modbusPort = m.integer("modbus_port", d.modbusPort, 0, 65535);
  d.httpPort = m.integer("http_port", d.httpPort, 0, 65535);
  d.autoSnapshot = m.boolean("auto_snapshot", d.autoSnapshot);
  d.framePool = m.integer("frame_pool", d.framePool, 3, 64);
  d.slotWaitMs = m.integer("slot_wait_ms", d.slotWaitMs, 0, 60000);
  d.shutdownWaitMs = m.integer("shutdown_wait_ms", d.shutdownWaitMs, 0, 600000);
  d.allowClients = m.strings("allow_clients");
  d.idleTimeoutS = m.integer("idle_timeout_s", d.idleTimeoutS, 1, 86400);
  d.floatWordOrder = m.choice("float_word_order", {"ABCD", "CDAB", "BADC", "DCBA"}, d.floatWordOrder);
  if (auto p = m.optionalPath("snapshot_dir")) d.snapshotDir = *p;
  d.snapshotMaxCount = m.integer("snapshot_max_count", d.snapshotMaxCount, 1, 1000000);
  d.snapshotMaxMb = m.integer("snapshot_max_mb", d.snapshotMaxMb, 1, 10000000);
  d.tcpAddress = m.string("tcp_address", d.tcpAddress);
  d.urPort = m.integer("ur_port", d.urPort, -1, 65535);
  d.maxClients = m.integer("max_clients", d.maxClients, 1, 1000);
  d.getTimeoutMs = m.integer("get_timeout_ms", d.getTimeoutMs, 0, 600000);
  d.modbusAddress = m.string("modbus_address", d.modbusAddress);
  d.modbusMaxClients = m.integer("modbus_max_clients", d.modbusMaxClients, 1, 64);
  d.modbusIndicationTimeoutMs =
      m.integer("modbus_indication_timeout_ms", d.modbusIndicationTimeoutMs, 10, 60000);
  d.plcResultTimeoutMs = m.integer("plc_result_timeout_ms", d.plcResultTimeoutMs, 0, 600000);
  d.httpAddress = m.string("http_address", d.httpAddress);
  m.finish();
  return d;
}

}  // namespace pv
