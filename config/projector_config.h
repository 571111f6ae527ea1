#pragma once
// `projector:` of the cell config: the Modbus TCP I/O module that switches the pattern
// projector. Absent = no projector I/O (replay cells, or a projector that is always on).

#include <string>

namespace pv {

class MapReader;

struct ProjectorConfig {
  bool enabled = false;
  std::string host;
  int port = 502;
  int unit = 1;
  int coil = 0;
  int settleOnMs = 20;    // wait after switching on before exposing
  int settleOffMs = 10;   // wait after switching off before the gray exposure
  int timeoutMs = 500;    // Modbus connect and response timeout
  int reconnectMinMs = 200;   // first retry after a failed connection ...
  int reconnectMaxMs = 5000;  // ... doubling up to this
};

ProjectorConfig parseProjector(const MapReader& m);

}  // namespace pv
