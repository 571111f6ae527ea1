#include "tools/gvsim/coil_reader.h"

#include <charconv>

namespace pv::gvsim {

Expected<CoilReader> CoilReader::create(const std::string& hostPort, int unit, int coil) {
  const auto colon = hostPort.rfind(':');
  int port = 0;
  if (colon == std::string::npos || colon == 0 ||
      std::from_chars(hostPort.data() + colon + 1, hostPort.data() + hostPort.size(), port).ec != std::errc() ||
      port <= 0 || port > 65535)
    return fail(Errc::kInvalidArgument, "--io '" + hostPort + "' must be HOST:PORT");
  if (unit < 0 || unit > 247) return fail(Errc::kInvalidArgument, "--unit must be 0..247");
  if (coil < 0 || coil > 65535) return fail(Errc::kInvalidArgument, "--coil must be 0..65535");
  return CoilReader(hostPort.substr(0, colon), port, unit, coil);
}

bool CoilReader::connect() {
  ctx_.reset(modbus_new_tcp(host_.c_str(), port_));
  if (!ctx_) return false;
  modbus_set_slave(ctx_.get(), unit_);
  modbus_set_response_timeout(ctx_.get(), 0, 200'000);
  connected_ = modbus_connect(ctx_.get()) == 0;
  if (!connected_) ctx_.reset();
  return connected_;
}

bool CoilReader::read() {
  if (!connected_ && !connect()) return last_;
  std::uint8_t bit = 0;
  if (modbus_read_bits(ctx_.get(), coil_, 1, &bit) != 1) {
    connected_ = false;
    ctx_.reset();
    return last_;
  }
  last_ = bit != 0;
  return last_;
}

}  // namespace pv::gvsim
