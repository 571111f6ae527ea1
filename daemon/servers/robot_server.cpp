#include "daemon/servers/robot_server.h"

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>

#include <atomic>
#include <cerrno>
#include <list>
#include <mutex>
#include <system_error>
#include <thread>

#include "daemon/servers/metrics_text.h"
#include "daemon/servers/net.h"
#include "daemon/servers/robot_session.h"

namespace pv {
namespace {

using Clock = std::chrono::steady_clock;

void count(std::atomic<std::uint64_t>& c) { c.fetch_add(1, std::memory_order_relaxed); }

}  // namespace

RobotServerOptions RobotServerOptions::fromConfig(const DaemonConfig& d) {
  RobotServerOptions o;
  o.address = d.tcpAddress;
  o.port = d.tcpPort;
  o.urPort = d.urPort;
  o.allowClients = d.allowClients;
  o.maxClients = d.maxClients;
  o.idleTimeout = std::chrono::seconds(d.idleTimeoutS);
  o.defaultGetTimeout = std::chrono::milliseconds(d.getTimeoutMs);
  return o;
}

struct RobotServer::Impl {
  struct Connection {
    UniqueFd fd;
    bool ur = false;
    std::thread thread;
    std::atomic<bool> finished{false};
  };

  Impl(CellService& c, RobotServerOptions o) : cell(c), options(std::move(o)) {}

  void acceptLoop();
  bool acceptOne(int listenFd, bool ur);  // false: out of fds or memory, back off
  void serve(Connection& c);
  void reapFinished();

  CellService& cell;
  RobotServerOptions options;
  SharedAllowList allow;
  UniqueFd textListen, urListen;
  int textPort = -1, urPortBound = -1;
  WakeEvent wake;
  std::atomic<bool> stopping{false};
  std::thread acceptor;
  std::list<Connection> connections;  // accept thread only (and stop() after joining it)

  RobotCounters counters;
  std::atomic<std::uint64_t> accepted{0}, active{0}, refused{0}, rejectedFull{0}, idleClosed{0};
  std::mutex stopMutex;
  bool started = false, stopped = false;
};

RobotServer::RobotServer(CellService& cell, RobotServerOptions options)
    : impl_(std::make_unique<Impl>(cell, std::move(options))) {}

RobotServer::~RobotServer() { stop(); }

Expected<int> RobotServer::start() {
  Impl& s = *impl_;
  if (s.started) return fail(Errc::kState, "robot server already started");
  auto allow = AllowList::parse(s.options.allowClients);
  if (!allow) return std::unexpected(allow.error());
  s.allow.replace(std::move(*allow));
  if (s.wake.fd() < 0) return fail(Errc::kIo, "eventfd failed");
  auto text = listenTcp(s.options.address, s.options.port);
  if (!text) return std::unexpected(Error{text.error().code, "robot server (daemon.tcp_address, tcp_port): " + text.error().message});
  s.textListen = std::move(*text);
  s.textPort = boundPort(s.textListen.get());
  if (s.options.urPort >= 0) {
    auto ur = listenTcp(s.options.address, s.options.urPort);
    if (!ur) return std::unexpected(Error{ur.error().code, "robot UR listener (daemon.tcp_address, ur_port): " + ur.error().message});
    s.urListen = std::move(*ur);
    s.urPortBound = boundPort(s.urListen.get());
  }
  s.started = true;
  s.acceptor = std::thread([&s] { s.acceptLoop(); });
  return s.textPort;
}

int RobotServer::port() const { return impl_->textPort; }
int RobotServer::urPort() const { return impl_->urPortBound; }

void RobotServer::stop() {
  Impl& s = *impl_;
  std::lock_guard lock(s.stopMutex);
  if (!s.started || s.stopped) return;
  s.stopped = true;
  s.stopping = true;
  s.wake.signal();
  if (s.acceptor.joinable()) s.acceptor.join();
  for (auto& c : s.connections)
    if (c.thread.joinable()) c.thread.join();
  s.connections.clear();
  s.textListen.reset();
  s.urListen.reset();
}

void RobotServer::Impl::acceptLoop() {
  for (;;) {
    pollfd fds[3] = {{wake.fd(), POLLIN, 0}, {textListen.get(), POLLIN, 0},
                     {urListen.get(), POLLIN, 0}};
    const nfds_t n = urListen ? 3 : 2;
    const int rc = ::poll(fds, n, -1);
    if (rc < 0 && errno != EINTR) return;
    if (stopping || (fds[0].revents & POLLIN)) return;
    reapFinished();
    bool ok = true;
    if (fds[1].revents & POLLIN) ok = acceptOne(textListen.get(), false) && ok;
    if (n == 3 && (fds[2].revents & POLLIN)) ok = acceptOne(urListen.get(), true) && ok;
    if (!ok) {  // the pending connection stays queued: do not spin on it
      pollfd w{wake.fd(), POLLIN, 0};
      ::poll(&w, 1, static_cast<int>(kAcceptBackoff.count()));
    }
  }
}

bool RobotServer::Impl::acceptOne(int listenFd, bool ur) {
  sockaddr_storage peer{};
  socklen_t len = sizeof peer;
  UniqueFd fd(::accept4(listenFd, reinterpret_cast<sockaddr*>(&peer), &len, SOCK_CLOEXEC));
  if (!fd) return !acceptExhausted(errno);
  if (!allow.allows(peer)) {
    count(refused);
    return true;  // closed at once, nothing sent: the peer learns nothing about the service
  }
  if (active.load() >= static_cast<std::uint64_t>(options.maxClients)) {
    count(rejectedFull);
    count(counters.errors[static_cast<int>(ProtoCode::kTooManyClients)]);
    sendAll(fd.get(), formatError({ProtoCode::kTooManyClients,
                                   "at most " + std::to_string(options.maxClients) + " clients"},
                                  RobotCommand::kUnknown, ReplyStyle{}));
    return true;
  }
  const auto sendTimeout = std::chrono::duration_cast<std::chrono::microseconds>(options.sendTimeout);
  timeval tv{static_cast<time_t>(sendTimeout.count() / 1000000),
             static_cast<suseconds_t>(sendTimeout.count() % 1000000)};
  ::setsockopt(fd.get(), SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  const int one = 1;
  ::setsockopt(fd.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  count(accepted);
  active.fetch_add(1);
  Connection& c = connections.emplace_back();
  c.fd = std::move(fd);
  c.ur = ur;
  try {
    c.thread = std::thread([this, &c] {
      serve(c);
      c.fd.reset();
      active.fetch_sub(1);
      c.finished = true;
    });
  } catch (const std::system_error&) {  // out of threads: refuse this one, keep serving
    count(counters.errors[static_cast<int>(ProtoCode::kInternal)]);
    sendAll(c.fd.get(), formatError({ProtoCode::kInternal, "cannot start a connection thread"},
                                    RobotCommand::kUnknown, ReplyStyle{}));
    c.fd.reset();
    active.fetch_sub(1);
    c.finished = true;
  }
  return true;
}

void RobotServer::Impl::reapFinished() {
  for (auto it = connections.begin(); it != connections.end();) {
    if (it->finished) {
      if (it->thread.joinable()) it->thread.join();
      it = connections.erase(it);
    } else {
      ++it;
    }
  }
}

void RobotServer::Impl::serve(Connection& c) {
  RobotSession session(cell, RobotSessionOptions{options.defaultGetTimeout, c.ur}, counters,
                       [this] { return stopping.load(std::memory_order_relaxed); });
  LineFramer framer;
  std::vector<LineFramer::Event> events;
  char buf[4096];
  auto lastActivity = Clock::now();
  while (!stopping) {
    const auto idleLeft = std::chrono::duration_cast<std::chrono::milliseconds>(
        lastActivity + options.idleTimeout - Clock::now());
    if (idleLeft.count() <= 0) {
      count(idleClosed);
      return;
    }
    pollfd fds[2] = {{c.fd.get(), POLLIN, 0}, {wake.fd(), POLLIN, 0}};
    const int rc = ::poll(fds, 2, static_cast<int>(idleLeft.count()) + 1);
    if (rc < 0 && errno == EINTR) continue;
    if (rc < 0 || (fds[1].revents & POLLIN)) return;
    if (rc == 0) continue;
    const ssize_t n = ::recv(c.fd.get(), buf, sizeof buf, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    framer.feed(std::string_view(buf, static_cast<std::size_t>(n)), events);
    for (const auto& ev : events) {
      const std::string reply = ev.tooLong ? session.handleTooLong() : session.handleLine(ev.line);
      if (!reply.empty() && !sendAll(c.fd.get(), reply)) return;
    }
    events.clear();
    lastActivity = Clock::now();
  }
}

RobotServerStats RobotServer::stats() const {
  const Impl& s = *impl_;
  RobotServerStats st;
  st.accepted = s.accepted.load();
  st.active = s.active.load();
  st.refused = s.refused.load();
  st.rejectedFull = s.rejectedFull.load();
  st.idleClosed = s.idleClosed.load();
  for (int i = 0; i < kRobotCommandCount; ++i) st.requests[i] = s.counters.requests[i].load();
  for (int i = 0; i < kProtoCodeCount; ++i) st.errors[i] = s.counters.errors[i].load();
  return st;
}

std::string RobotServer::metricsText() const {
  const RobotServerStats st = stats();
  std::string out;
  std::vector<std::pair<std::string, double>> req, err;
  for (int i = 0; i < kRobotCommandCount; ++i)
    req.emplace_back("command=\"" + std::string(robotCommandName(static_cast<RobotCommand>(i))) +
                         "\"",
                     static_cast<double>(st.requests[i]));
  for (int i = 1; i < kProtoCodeCount; ++i)
    err.emplace_back("code=\"" + std::to_string(i) + "\",name=\"" +
                         std::string(protoName(static_cast<ProtoCode>(i))) + "\"",
                     static_cast<double>(st.errors[i]));
  appendMetric(out, "pickvision_robot_requests_total", "counter",
               "Robot protocol requests by command (UNKNOWN: unparsable lines).", req);
  appendMetric(out, "pickvision_robot_errors_total", "counter",
               "Robot protocol error replies by code.", err);
  appendMetric(out, "pickvision_robot_connections_total", "counter",
               "Robot connections accepted.", {{"", double(st.accepted)}});
  appendMetric(out, "pickvision_robot_connections_active", "gauge", "Robot connections open.",
               {{"", double(st.active)}});
  appendMetric(out, "pickvision_robot_refused_total", "counter",
               "Robot connections closed at once.",
               {{"reason=\"allow_list\"", double(st.refused)},
                {"reason=\"max_clients\"", double(st.rejectedFull)}});
  appendMetric(out, "pickvision_robot_idle_closed_total", "counter",
               "Robot connections closed by the idle timeout.", {{"", double(st.idleClosed)}});
  return out;
}

Expected<void> RobotServer::setAllowClients(const std::vector<std::string>& entries) {
  auto list = AllowList::parse(entries);
  if (!list) return std::unexpected(list.error());
  impl_->allow.replace(std::move(*list));
  return {};
}

}  // namespace pv
