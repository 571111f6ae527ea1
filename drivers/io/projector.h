#pragma once
// The projector switch of the scene sequence: one coil of a Modbus TCP I/O module, or a
// virtual coil when the cell has no I/O module (replay cells, a projector that is always on).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "common/error.h"
#include "config/projector_config.h"

namespace pv {

struct ProjectorStats {
  std::uint64_t switches = 0;    // successful coil writes
  std::uint64_t failures = 0;    // writes that failed (module absent, timeout, exception)
  std::uint64_t reconnects = 0;  // successful connections after the first
};

class Projector {
 public:
  virtual ~Projector() = default;
  // Switches the projector and returns once the module acknowledged (not settled: the
  // caller waits settleOnMs/settleOffMs). Errc::kProjector when the module is absent, dead
  // or refuses; bounded in time by the configured timeouts. Thread-safe.
  virtual Expected<void> set(bool on) = 0;
  virtual ProjectorStats stats() const = 0;
  virtual std::string describe() const = 0;
};

// A coil that only remembers its state: the replay camera reads the state from trigger().
std::unique_ptr<Projector> createVirtualProjector();

// Modbus TCP client (libmodbus) to the I/O module of `config`. Connects lazily; after a
// failure it reconnects with exponential backoff (reconnectMinMs .. reconnectMaxMs), and
// while the backoff runs set() fails at once instead of waiting for the network again.
std::unique_ptr<Projector> createModbusProjector(const ProjectorConfig& config);

}  // namespace pv
