#include "drivers/io/io_module_sim.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <vector>

#include <modbus/modbus.h>

namespace pv {

struct IoModuleSim::Impl {
  IoModuleOptions options;
  modbus_t* ctx = nullptr;
  modbus_mapping_t* map = nullptr;
  int listenFd = -1;
  std::vector<int> clients;

  ~Impl() {
    for (int fd : clients) ::close(fd);
    if (listenFd >= 0) ::close(listenFd);
    if (map) modbus_mapping_free(map);
    if (ctx) modbus_free(ctx);
  }
};

IoModuleSim::IoModuleSim(std::unique_ptr<Impl> impl, int port) : impl_(std::move(impl)), port_(port) {}
IoModuleSim::~IoModuleSim() = default;

Expected<std::unique_ptr<IoModuleSim>> IoModuleSim::listen(const IoModuleOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  // The listening socket is ours (libmodbus' modbus_tcp_listen cannot report a port 0 bind).
  impl->listenFd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (impl->listenFd < 0) return fail(Errc::kIo, std::string("socket: ") + std::strerror(errno));
  int yes = 1;
  ::setsockopt(impl->listenFd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(options.port));
  if (::inet_pton(AF_INET, options.host.c_str(), &addr.sin_addr) != 1)
    return fail(Errc::kInvalidArgument, "iosim: bad IPv4 address '" + options.host + "'");
  if (::bind(impl->listenFd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      ::listen(impl->listenFd, 16) != 0)
    return fail(Errc::kIo, "iosim: cannot listen on " + options.host + ":" + std::to_string(options.port) + ": " +
                               std::strerror(errno));
  socklen_t len = sizeof addr;
  ::getsockname(impl->listenFd, reinterpret_cast<sockaddr*>(&addr), &len);
  impl->ctx = modbus_new_tcp(options.host.c_str(), ntohs(addr.sin_port));
  impl->map = modbus_mapping_new(options.coils, 0, options.registers, 0);
  if (!impl->ctx || !impl->map) return fail(Errc::kInternal, "iosim: libmodbus allocation failed");
  const int port = ntohs(addr.sin_port);
  return std::unique_ptr<IoModuleSim>(new IoModuleSim(std::move(impl), port));
}

Expected<void> IoModuleSim::run(const std::atomic<bool>& stop, const std::function<void(int, bool)>& onCoil) {
  Impl& s = *impl_;
  std::vector<std::uint8_t> before(static_cast<size_t>(s.options.coils));
  std::uint8_t query[MODBUS_TCP_MAX_ADU_LENGTH];
  while (!stop.load()) {
    fd_set fds;
    FD_ZERO(&fds);
    FD_SET(s.listenFd, &fds);
    int maxFd = s.listenFd;
    for (int fd : s.clients) FD_SET(fd, &fds), maxFd = std::max(maxFd, fd);
    timeval tv{0, 100 * 1000};
    const int n = ::select(maxFd + 1, &fds, nullptr, nullptr, &tv);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail(Errc::kIo, std::string("iosim: select: ") + std::strerror(errno));
    }
    if (n == 0) continue;
    if (FD_ISSET(s.listenFd, &fds)) {
      const int fd = ::accept4(s.listenFd, nullptr, nullptr, SOCK_CLOEXEC);
      if (fd >= 0) s.clients.push_back(fd);
    }
    for (size_t i = 0; i < s.clients.size();) {
      const int fd = s.clients[i];
      if (!FD_ISSET(fd, &fds)) {
        ++i;
        continue;
      }
      modbus_set_socket(s.ctx, fd);
      const int len = modbus_receive(s.ctx, query);
      if (len <= 0) {  // closed by the peer, or a malformed frame: drop the connection
        ::close(fd);
        s.clients.erase(s.clients.begin() + static_cast<long>(i));
        continue;
      }
      const int unit = query[modbus_get_header_length(s.ctx) - 1];
      if (s.options.unit >= 0 && unit != s.options.unit) {
        modbus_reply_exception(s.ctx, query, MODBUS_EXCEPTION_GATEWAY_TARGET);
      } else {
        std::copy(s.map->tab_bits, s.map->tab_bits + s.options.coils, before.begin());
        modbus_reply(s.ctx, query, len, s.map);
        for (int c = 0; c < s.options.coils; ++c)
          if (before[static_cast<size_t>(c)] != s.map->tab_bits[c] && onCoil) onCoil(c, s.map->tab_bits[c] != 0);
      }
      ++i;
    }
  }
  return {};
}

}  // namespace pv
