#include "tests/integration/gige/modbus_server.h"

#include <arpa/inet.h>
#include <modbus/modbus.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <vector>

namespace pv::test {

struct ModbusServer::State {
  modbus_t* ctx = nullptr;
  modbus_mapping_t* map = nullptr;
  int listenFd = -1;
};

ModbusServer::ModbusServer() : state_(std::make_unique<State>()) {
  state_->ctx = modbus_new_tcp("127.0.0.1", 0);
  state_->map = modbus_mapping_new(64, 64, 64, 64);
  if (!state_->ctx || !state_->map) return;
  state_->listenFd = modbus_tcp_listen(state_->ctx, 4);
  if (state_->listenFd < 0) return;
  sockaddr_in a{};
  socklen_t len = sizeof a;
  if (getsockname(state_->listenFd, reinterpret_cast<sockaddr*>(&a), &len) != 0) return;
  port_ = ntohs(a.sin_port);
  thread_ = std::thread([this] { serve(); });
}

ModbusServer::~ModbusServer() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
  if (state_->listenFd >= 0) ::close(state_->listenFd);
  if (state_->map) modbus_mapping_free(state_->map);
  if (state_->ctx) modbus_free(state_->ctx);
}

void ModbusServer::serve() {
  std::vector<pollfd> fds{{state_->listenFd, POLLIN, 0}};
  std::uint8_t query[MODBUS_TCP_MAX_ADU_LENGTH];
  while (!stop_.load()) {
    if (poll(fds.data(), fds.size(), 50) <= 0) continue;
    for (std::size_t i = fds.size(); i-- > 0;) {
      if (!(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      if (i == 0) {
        const int c = accept(state_->listenFd, nullptr, nullptr);
        if (c >= 0) fds.push_back({c, POLLIN, 0});
        continue;
      }
      modbus_set_socket(state_->ctx, fds[i].fd);
      const int n = modbus_receive(state_->ctx, query);
      if (n > 0) {
        modbus_reply(state_->ctx, query, n, state_->map);
      } else if (n < 0) {
        ::close(fds[i].fd);
        fds.erase(fds.begin() + static_cast<std::ptrdiff_t>(i));
      }
    }
  }
  for (std::size_t i = 1; i < fds.size(); ++i) ::close(fds[i].fd);
}

}  // namespace pv::test
