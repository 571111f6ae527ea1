#include "daemon/servers/net.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <sys/eventfd.h>
#include <netinet/in.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace pv {

UniqueFd& UniqueFd::operator=(UniqueFd&& o) noexcept {
  if (this != &o) reset(o.release());
  return *this;
}

void UniqueFd::reset(int fd) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
}

Expected<UniqueFd> listenTcp(const std::string& address, int port, int backlog) {
  if (port < 0 || port > 65535)
    return fail(Errc::kInvalidArgument, "port " + std::to_string(port) + " is not 0..65535");
  sockaddr_storage ss{};
  socklen_t len = 0;
  auto* v4 = reinterpret_cast<sockaddr_in*>(&ss);
  auto* v6 = reinterpret_cast<sockaddr_in6*>(&ss);
  if (inet_pton(AF_INET, address.c_str(), &v4->sin_addr) == 1) {
    v4->sin_family = AF_INET;
    v4->sin_port = htons(static_cast<std::uint16_t>(port));
    len = sizeof *v4;
  } else if (inet_pton(AF_INET6, address.c_str(), &v6->sin6_addr) == 1) {
    v6->sin6_family = AF_INET6;
    v6->sin6_port = htons(static_cast<std::uint16_t>(port));
    len = sizeof *v6;
  } else {
    return fail(Errc::kInvalidArgument,
                "listen address '" + address + "' is not a numeric IPv4 or IPv6 address");
  }
  UniqueFd fd(::socket(ss.ss_family, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (!fd) return fail(Errc::kIo, std::string("socket: ") + std::strerror(errno));
  const int one = 1;
  ::setsockopt(fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (ss.ss_family == AF_INET6) {
    const int zero = 0;  // "::" serves IPv4 clients too
    ::setsockopt(fd.get(), IPPROTO_IPV6, IPV6_V6ONLY, &zero, sizeof zero);
  }
  if (::bind(fd.get(), reinterpret_cast<sockaddr*>(&ss), len) != 0)
    return fail(Errc::kIo, "bind " + address + ":" + std::to_string(port) + ": " +
                               std::strerror(errno));
  if (::listen(fd.get(), backlog) != 0)
    return fail(Errc::kIo, std::string("listen: ") + std::strerror(errno));
  return fd;
}

int boundPort(int fd) {
  sockaddr_storage ss{};
  socklen_t len = sizeof ss;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&ss), &len) != 0) return -1;
  if (ss.ss_family == AF_INET) return ntohs(reinterpret_cast<sockaddr_in*>(&ss)->sin_port);
  if (ss.ss_family == AF_INET6) return ntohs(reinterpret_cast<sockaddr_in6*>(&ss)->sin6_port);
  return -1;
}

namespace {

// Reduces a peer to (family, 16 address bytes); IPv4-mapped IPv6 becomes IPv4.
int canonical(const sockaddr_storage& peer, std::array<std::uint8_t, 16>& bytes) {
  bytes.fill(0);
  if (peer.ss_family == AF_INET) {
    const auto* v4 = reinterpret_cast<const sockaddr_in*>(&peer);
    std::memcpy(bytes.data(), &v4->sin_addr, 4);
    return AF_INET;
  }
  if (peer.ss_family == AF_INET6) {
    const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&peer);
    if (IN6_IS_ADDR_V4MAPPED(&v6->sin6_addr)) {
      std::memcpy(bytes.data(), v6->sin6_addr.s6_addr + 12, 4);
      return AF_INET;
    }
    std::memcpy(bytes.data(), v6->sin6_addr.s6_addr, 16);
    return AF_INET6;
  }
  return 0;
}

}  // namespace

std::string addressText(const sockaddr_storage& addr) {
  std::array<std::uint8_t, 16> bytes{};
  const int family = canonical(addr, bytes);
  char buf[INET6_ADDRSTRLEN] = "?";
  int port = 0;
  if (addr.ss_family == AF_INET) port = ntohs(reinterpret_cast<const sockaddr_in*>(&addr)->sin_port);
  if (addr.ss_family == AF_INET6)
    port = ntohs(reinterpret_cast<const sockaddr_in6*>(&addr)->sin6_port);
  if (family == 0) return "?";
  inet_ntop(family, bytes.data(), buf, sizeof buf);
  return family == AF_INET6 ? "[" + std::string(buf) + "]:" + std::to_string(port)
                            : std::string(buf) + ":" + std::to_string(port);
}

Expected<AllowList> AllowList::parse(const std::vector<std::string>& entries) {
  AllowList list;
  for (const std::string& text : entries) {
    Entry e;
    const auto slash = text.find('/');
    const std::string addr = text.substr(0, slash);
    if (inet_pton(AF_INET, addr.c_str(), e.bytes.data()) == 1) {
      e.family = AF_INET;
      e.prefix = 32;
    } else if (inet_pton(AF_INET6, addr.c_str(), e.bytes.data()) == 1) {
      e.family = AF_INET6;
      e.prefix = 128;
      if (IN6_IS_ADDR_V4MAPPED(reinterpret_cast<const in6_addr*>(e.bytes.data()))) {
        std::memmove(e.bytes.data(), e.bytes.data() + 12, 4);
        std::memset(e.bytes.data() + 4, 0, 12);
        e.family = AF_INET;
        e.prefix = 32;
      }
    } else {
      return fail(Errc::kConfig, "daemon.allow_clients: '" + text +
                                     "' is not an IPv4/IPv6 address or CIDR block");
    }
    if (slash != std::string::npos) {
      const std::string bits = text.substr(slash + 1);
      const int max = e.family == AF_INET ? 32 : 128;
      char* end = nullptr;
      const long n = std::strtol(bits.c_str(), &end, 10);
      if (bits.empty() || *end != '\0' || n < 0 || n > max)
        return fail(Errc::kConfig, "daemon.allow_clients: '" + text + "' has a prefix length not in 0.." +
                                       std::to_string(max));
      e.prefix = static_cast<int>(n);
    }
    list.entries_.push_back(e);
  }
  return list;
}

bool AllowList::allows(const sockaddr_storage& peer) const {
  if (entries_.empty()) return true;
  std::array<std::uint8_t, 16> bytes{};
  const int family = canonical(peer, bytes);
  for (const Entry& e : entries_) {
    if (e.family != family) continue;
    const int full = e.prefix / 8, rest = e.prefix % 8;
    if (std::memcmp(bytes.data(), e.bytes.data(), full) != 0) continue;
    if (rest != 0) {
      const std::uint8_t mask = static_cast<std::uint8_t>(0xff << (8 - rest));
      if ((bytes[full] & mask) != (e.bytes[full] & mask)) continue;
    }
    return true;
  }
  return false;
}

bool AllowList::allows(const std::string& numericAddress) const {
  if (entries_.empty()) return true;
  sockaddr_storage ss{};
  auto* v4 = reinterpret_cast<sockaddr_in*>(&ss);
  auto* v6 = reinterpret_cast<sockaddr_in6*>(&ss);
  if (inet_pton(AF_INET, numericAddress.c_str(), &v4->sin_addr) == 1) {
    ss.ss_family = AF_INET;
  } else if (inet_pton(AF_INET6, numericAddress.c_str(), &v6->sin6_addr) == 1) {
    ss.ss_family = AF_INET6;
  } else {
    return false;
  }
  return allows(ss);
}

bool setNonBlocking(int fd, bool on) {
  const int flags = ::fcntl(fd, F_GETFL, 0);
  if (flags < 0) return false;
  return ::fcntl(fd, F_SETFL, on ? flags | O_NONBLOCK : flags & ~O_NONBLOCK) == 0;
}

bool sendAll(int fd, std::string_view data) {
  while (!data.empty()) {
    const ssize_t n = ::send(fd, data.data(), data.size(), MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

WakeEvent::WakeEvent() : fd_(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)) {}

void WakeEvent::signal() {
  const std::uint64_t one = 1;
  [[maybe_unused]] const auto n = ::write(fd_.get(), &one, sizeof one);
}

}  // namespace pv
