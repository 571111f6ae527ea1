#pragma once
// A minimal Modbus TCP server (libmodbus) on 127.0.0.1 and a free port, standing in for the
// projector I/O module: it serves coils and registers from one mapping on its own thread.

#include <atomic>
#include <memory>
#include <thread>

namespace pv::test {

class ModbusServer {
 public:
  ModbusServer();  // binds and starts serving; port() == 0 when that failed
  ~ModbusServer();
  ModbusServer(const ModbusServer&) = delete;
  ModbusServer& operator=(const ModbusServer&) = delete;

  int port() const { return port_; }

 private:
  void serve();

  struct State;
  std::unique_ptr<State> state_;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace pv::test
