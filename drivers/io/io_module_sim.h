#pragma once
// A Modbus TCP I/O module simulator (what `pickvision iosim` runs): coils and holding
// registers that any client may read and write, one poll loop for every connection.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "common/error.h"

namespace pv {

struct IoModuleOptions {
  std::string host = "127.0.0.1";
  int port = 502;       // 0 picks a free port (see IoModuleSim::port())
  int unit = -1;        // < 0: answer every unit id; else only this one (others get exception 0x0B)
  int coils = 64;
  int registers = 64;
};

class IoModuleSim {
 public:
  // Binds and listens. Errc::kIo when the address cannot be bound.
  static Expected<std::unique_ptr<IoModuleSim>> listen(const IoModuleOptions& options);
  ~IoModuleSim();

  int port() const { return port_; }
  // Serves until `stop` becomes true (checked at least every 100 ms). onCoil(address, on) is
  // called on this thread for every coil write that changes a coil.
  Expected<void> run(const std::atomic<bool>& stop, const std::function<void(int, bool)>& onCoil);

 private:
  struct Impl;
  explicit IoModuleSim(std::unique_ptr<Impl> impl, int port);
  std::unique_ptr<Impl> impl_;
  int port_ = 0;
};

}  // namespace pv
