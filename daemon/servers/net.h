#pragma once
// Small POSIX socket helpers shared by the servers: an owning fd, a listening socket on an
// IPv4/IPv6 address (port 0 = any free port), and the client address allow-list.

#include <sys/socket.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "common/error.h"

namespace pv {

class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  UniqueFd(UniqueFd&& o) noexcept : fd_(o.release()) {}
  UniqueFd& operator=(UniqueFd&& o) noexcept;
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  ~UniqueFd() { reset(); }

  int get() const { return fd_; }
  explicit operator bool() const { return fd_ >= 0; }
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }
  void reset(int fd = -1);

 private:
  int fd_ = -1;
};

// socket + SO_REUSEADDR + bind + listen. `address` is a numeric IPv4 or IPv6 address
// ("0.0.0.0", "::" for dual stack, "127.0.0.1"). Errors: kInvalidArgument, kIo.
Expected<UniqueFd> listenTcp(const std::string& address, int port, int backlog = 64);
int boundPort(int fd);  // the local port of a bound socket, -1 on error

// "127.0.0.1:40022", "[::1]:40022"; IPv4-mapped IPv6 addresses print as IPv4.
std::string addressText(const sockaddr_storage& addr);

// Client addresses that may connect: IPv4/IPv6 addresses and CIDR blocks. Empty = everyone.
// An IPv4-mapped IPv6 peer (::ffff:a.b.c.d) is matched as the IPv4 address.
class AllowList {
 public:
  // Errors: kConfig naming the entry that is neither an address nor a CIDR block.
  static Expected<AllowList> parse(const std::vector<std::string>& entries);
  bool allows(const sockaddr_storage& peer) const;
  bool allows(const std::string& numericAddress) const;  // false if it is not an address
  bool empty() const { return entries_.empty(); }

 private:
  struct Entry {
    int family = 0;                      // AF_INET or AF_INET6
    std::array<std::uint8_t, 16> bytes{};
    int prefix = 0;                      // leading bits that must match
  };
  std::vector<Entry> entries_;
};

// An AllowList that a reload may replace while server threads consult it.
class SharedAllowList {
 public:
  void replace(AllowList list) {
    std::lock_guard lock(mutex_);
    list_ = std::move(list);
  }
  template <class Address>
  bool allows(const Address& a) const {
    std::lock_guard lock(mutex_);
    return list_.allows(a);
  }

 private:
  mutable std::mutex mutex_;
  AllowList list_;
};

bool setNonBlocking(int fd, bool on);
// accept() failed for lack of fds or memory: the connection stays queued, so a poll loop
// must wait a little instead of spinning on the still-readable listening socket.
inline bool acceptExhausted(int err) {
  return err == EMFILE || err == ENFILE || err == ENOBUFS || err == ENOMEM;
}
inline constexpr std::chrono::milliseconds kAcceptBackoff{100};
// Sends all of `data` (MSG_NOSIGNAL); false when the peer is gone or the send timed out.
bool sendAll(int fd, std::string_view data);

// An eventfd that stop() signals once; every server thread polls it beside its sockets.
class WakeEvent {
 public:
  WakeEvent();
  int fd() const { return fd_.get(); }
  void signal();

 private:
  UniqueFd fd_;
};

}  // namespace pv
