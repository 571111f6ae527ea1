#pragma once
// Reads the projector coil of the Modbus TCP I/O module (libmodbus client). Reconnects after
// a failure; while the module does not answer, the last known state stands.

#include <memory>
#include <string>

#include <modbus/modbus.h>

#include "common/error.h"

namespace pv::gvsim {

struct ModbusFree {
  void operator()(modbus_t* m) const {
    if (!m) return;
    modbus_close(m);
    modbus_free(m);
  }
};

class CoilReader {
 public:
  // `hostPort` is "HOST:PORT"; Errc::kInvalidArgument when malformed.
  static Expected<CoilReader> create(const std::string& hostPort, int unit, int coil);
  // The coil's state now; the last known one (and false at first) when the module is silent.
  bool read();
  bool connected() const { return connected_; }

 private:
  CoilReader(std::string host, int port, int unit, int coil) : host_(std::move(host)), port_(port), unit_(unit), coil_(coil) {}
  bool connect();

  std::string host_;
  int port_, unit_, coil_;
  std::unique_ptr<modbus_t, ModbusFree> ctx_;
  bool connected_ = false;
  bool last_ = false;
};

}  // namespace pv::gvsim
