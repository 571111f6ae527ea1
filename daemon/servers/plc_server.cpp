#include "daemon/servers/plc_server.h"

#include <modbus/modbus.h>
#include <poll.h>
#include <sys/socket.h>

#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>

#include "daemon/servers/metrics_text.h"
#include "daemon/servers/net.h"
#include "daemon/servers/wait_sliced.h"

namespace pv {
namespace {

using Clock = std::chrono::steady_clock;

void count(std::atomic<std::uint64_t>& c) { c.fetch_add(1, std::memory_order_relaxed); }

int requestSlot(std::uint8_t fc) {
  switch (fc) {
    case 3: return 0;
    case 4: return 1;
    case 6: return 2;
    case 16: return 3;
    default: return 4;
  }
}

int commandSlot(std::uint16_t cmd) {
  switch (cmd) {
    case plc::kCmdTrigger: return 0;
    case plc::kCmdNext: return 1;
    case plc::kCmdJob: return 2;
    case plc::kCmdReset: return 3;
    default: return 4;
  }
}

struct ModbusContextDeleter {
  void operator()(modbus_t* ctx) const { modbus_free(ctx); }
};
struct ModbusMappingDeleter {
  void operator()(modbus_mapping_t* m) const { modbus_mapping_free(m); }
};

}  // namespace

PlcServerOptions PlcServerOptions::fromConfig(const DaemonConfig& d) {
  PlcServerOptions o;
  o.address = d.modbusAddress;
  o.port = d.modbusPort;
  o.allowClients = d.allowClients;
  o.maxClients = d.modbusMaxClients;
  o.indicationTimeout = std::chrono::milliseconds(d.modbusIndicationTimeoutMs);
  o.idleTimeout = std::chrono::seconds(d.idleTimeoutS);
  o.resultTimeout = std::chrono::milliseconds(d.plcResultTimeoutMs);
  o.wordOrder = parseWordOrder(d.floatWordOrder).value_or(WordOrder::kABCD);
  return o;
}

struct PlcServer::Impl {
  struct Client {
    UniqueFd fd;
    Clock::time_point lastActivity;
  };

  Impl(CellService& c, PlcServerOptions o)
      : cell(c), options(std::move(o)), map(options.wordOrder, Clock::now()) {}

  void loop();
  bool acceptOne();  // false: out of fds or memory, back off
  bool serveRequest(int fd);  // false: close the connection
  bool drain(int fd, std::size_t bytes);
  void submit(const PlcCommand& cmd);
  void workerLoop();
  void run(const PlcCommand& cmd);
  void publishNext(std::uint16_t requestId, const Expected<NextObject>& r);

  CellService& cell;
  PlcServerOptions options;
  SharedAllowList allow;
  UniqueFd listenFd;
  int boundPortValue = -1;
  WakeEvent wake;
  std::atomic<bool> stopping{false};
  std::function<bool()> isStopping = [this] { return stopping.load(); };
  std::unique_ptr<modbus_t, ModbusContextDeleter> ctx;
  std::unique_ptr<modbus_mapping_t, ModbusMappingDeleter> mapping;
  std::vector<Client> clients;  // loop thread only
  Clock::time_point acceptResume{};  // loop thread only
  std::thread loopThread, workerThread;

  mutable std::mutex mapMutex;  // guards map
  PlcMap map;

  std::mutex workMutex;  // guards pending
  std::condition_variable workCv;
  std::optional<PlcCommand> pending;  // one deep: a newer request id replaces it

  std::atomic<std::uint64_t> accepted{0}, active{0}, refused{0}, rejectedFull{0}, idleClosed{0},
      badFrames{0}, otherUnit{0}, superseded{0};
  std::array<std::atomic<std::uint64_t>, 5> requests{};
  std::array<std::atomic<std::uint64_t>, 12> exceptions{};
  std::array<std::atomic<std::uint64_t>, 5> commands{};
  std::mutex stopMutex;
  bool started = false, stopped = false;
};

PlcServer::PlcServer(CellService& cell, PlcServerOptions options)
    : impl_(std::make_unique<Impl>(cell, std::move(options))) {}

PlcServer::~PlcServer() { stop(); }

Expected<int> PlcServer::start() {
  Impl& s = *impl_;
  if (s.started) return fail(Errc::kState, "PLC server already started");
  auto allow = AllowList::parse(s.options.allowClients);
  if (!allow) return std::unexpected(allow.error());
  s.allow.replace(std::move(*allow));
  // The context only frames and answers requests on sockets we accept ourselves.
  s.ctx.reset(modbus_new_tcp("127.0.0.1", 1502));
  s.mapping.reset(modbus_mapping_new_start_address(0, 0, 0, 0, 0, kPlcRegisterCount, 0,
                                                   kPlcRegisterCount));
  if (!s.ctx || !s.mapping) return fail(Errc::kIo, "libmodbus: cannot create context");
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(s.options.indicationTimeout);
  // The indication timeout bounds the wait for a request's first byte, the byte timeout the
  // gaps inside it: together they bound how long one PLC's half-sent frame holds the loop.
  const auto sec = static_cast<std::uint32_t>(us.count() / 1000000);
  const auto usec = static_cast<std::uint32_t>(us.count() % 1000000);
  modbus_set_indication_timeout(s.ctx.get(), sec, usec);
  modbus_set_byte_timeout(s.ctx.get(), sec, usec);
  auto fd = listenTcp(s.options.address, s.options.port, 16);
  if (!fd) return std::unexpected(Error{fd.error().code, "PLC server (daemon.modbus_address, modbus_port): " + fd.error().message});
  s.listenFd = std::move(*fd);
  s.boundPortValue = boundPort(s.listenFd.get());
  s.started = true;
  s.workerThread = std::thread([&s] { s.workerLoop(); });
  s.loopThread = std::thread([&s] { s.loop(); });
  return s.boundPortValue;
}

int PlcServer::port() const { return impl_->boundPortValue; }

void PlcServer::stop() {
  Impl& s = *impl_;
  std::lock_guard lock(s.stopMutex);
  if (!s.started || s.stopped) return;
  s.stopped = true;
  {
    std::lock_guard work(s.workMutex);
    s.stopping = true;
  }
  s.workCv.notify_all();
  s.wake.signal();
  if (s.loopThread.joinable()) s.loopThread.join();
  if (s.workerThread.joinable()) s.workerThread.join();
  s.clients.clear();
  s.listenFd.reset();
}

void PlcServer::Impl::loop() {
  std::vector<pollfd> fds;
  for (;;) {
    const auto now = Clock::now();
    int timeoutMs = -1;
    for (auto it = clients.begin(); it != clients.end();) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          it->lastActivity + options.idleTimeout - now);
      if (left.count() <= 0) {
        count(idleClosed);
        it = clients.erase(it);
        active.fetch_sub(1);
        continue;
      }
      if (timeoutMs < 0 || left.count() + 1 < timeoutMs) timeoutMs = static_cast<int>(left.count()) + 1;
      ++it;
    }
    // While accept() lacks fds, leave the listening socket out for a while instead of spinning.
    const bool backingOff = now < acceptResume;
    if (backingOff && (timeoutMs < 0 || timeoutMs > kAcceptBackoff.count()))
      timeoutMs = static_cast<int>(kAcceptBackoff.count());
    fds.assign({{wake.fd(), POLLIN, 0}, {backingOff ? -1 : listenFd.get(), POLLIN, 0}});
    for (const Client& c : clients) fds.push_back({c.fd.get(), POLLIN, 0});
    const int rc = ::poll(fds.data(), fds.size(), timeoutMs);
    if (rc < 0 && errno != EINTR) return;
    if (stopping || (fds[0].revents & POLLIN)) return;
    if (rc <= 0) continue;
    // Serve the clients polled this round before accepting, so indices still match.
    for (std::size_t i = clients.size(); i-- > 0;) {
      if (!(fds[i + 2].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      clients[i].lastActivity = Clock::now();
      if (!serveRequest(clients[i].fd.get())) {
        clients.erase(clients.begin() + static_cast<std::ptrdiff_t>(i));
        active.fetch_sub(1);
      }
    }
    if ((fds[1].revents & POLLIN) && !acceptOne()) acceptResume = Clock::now() + kAcceptBackoff;
  }
}

bool PlcServer::Impl::acceptOne() {
  sockaddr_storage peer{};
  socklen_t len = sizeof peer;
  UniqueFd fd(::accept4(listenFd.get(), reinterpret_cast<sockaddr*>(&peer), &len, SOCK_CLOEXEC));
  if (!fd) return !acceptExhausted(errno);
  if (!allow.allows(peer)) {
    count(refused);
    return true;
  }
  if (clients.size() >= static_cast<std::size_t>(options.maxClients)) {
    count(rejectedFull);
    return true;
  }
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(options.indicationTimeout);
  timeval tv{static_cast<time_t>(us.count() / 1000000), static_cast<suseconds_t>(us.count() % 1000000)};
  ::setsockopt(fd.get(), SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  count(accepted);
  active.fetch_add(1);
  clients.push_back(Client{std::move(fd), Clock::now()});
  return true;
}

// Reads and discards what libmodbus left of a frame whose MBAP length announced more bytes
// than the function code implies (unknown function codes), so the next frame starts clean.
bool PlcServer::Impl::drain(int fd, std::size_t bytes) {
  std::uint8_t junk[MODBUS_TCP_MAX_ADU_LENGTH];
  while (bytes > 0) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(options.indicationTimeout.count())) <= 0) return false;
    const ssize_t n = ::recv(fd, junk, std::min(bytes, sizeof junk), 0);
    if (n <= 0) return false;
    bytes -= static_cast<std::size_t>(n);
  }
  return true;
}

bool PlcServer::Impl::serveRequest(int fd) {
  std::uint8_t req[MODBUS_TCP_MAX_ADU_LENGTH];
  modbus_set_socket(ctx.get(), fd);
  const int rc = modbus_receive(ctx.get(), req);
  if (rc < 0) {
    if (errno != ECONNRESET) count(badFrames);  // ECONNRESET: the PLC closed the connection
    return false;
  }
  if (rc < 8) return rc == 0;
  const std::size_t announced = (static_cast<std::size_t>(req[4]) << 8) | req[5];
  const std::size_t got = static_cast<std::size_t>(rc) - 6;  // unit id + PDU
  if (req[2] != 0 || req[3] != 0 || announced > MODBUS_TCP_MAX_ADU_LENGTH - 6 || announced < 2) {
    count(badFrames);  // not Modbus: a protocol id other than 0 or an impossible length
    return false;
  }
  if (announced > got && !drain(fd, announced - got)) {
    count(badFrames);
    return false;
  }
  const std::uint8_t unit = req[6];
  if (unit != 1 && unit != 255) {
    count(otherUnit);
    return modbus_reply_exception(ctx.get(), req, MODBUS_EXCEPTION_GATEWAY_TARGET) >= 0;
  }
  const ModbusRequest check =
      checkModbusRequest(std::span<const std::uint8_t>(req + 7, static_cast<std::size_t>(rc) - 7));
  count(requests[requestSlot(check.function)]);
  if (check.exception != ModbusException::kNone) {
    const auto code = static_cast<unsigned>(check.exception);
    count(exceptions[std::min<std::size_t>(code, exceptions.size() - 1)]);
    return modbus_reply_exception(ctx.get(), req, code) >= 0;
  }
  std::optional<PlcCommand> cmd;
  {
    std::lock_guard lock(mapMutex);
    if (check.function == 6 || check.function == 16)
      cmd = map.applyWrite(check.address, check.values);
    map.refresh(Clock::now());
    const auto& regs = map.registers();
    std::copy(regs.begin(), regs.end(), mapping->tab_registers);
    std::copy(regs.begin(), regs.end(), mapping->tab_input_registers);
  }
  if (cmd) submit(*cmd);
  return modbus_reply(ctx.get(), req, rc, mapping.get()) >= 0;
}

void PlcServer::Impl::submit(const PlcCommand& cmd) {
  {
    std::lock_guard lock(workMutex);
    if (pending) count(superseded);
    pending = cmd;
  }
  workCv.notify_one();
}

void PlcServer::Impl::workerLoop() {
  for (;;) {
    PlcCommand cmd;
    {
      std::unique_lock lock(workMutex);
      workCv.wait(lock, [&] { return stopping.load() || pending.has_value(); });
      if (stopping) return;
      cmd = *pending;
      pending.reset();
    }
    run(cmd);
  }
}

void PlcServer::Impl::publishNext(std::uint16_t requestId, const Expected<NextObject>& r) {
  std::lock_guard lock(mapMutex);
  if (r) {
    map.publishObject(requestId, *r, Clock::now());
  } else if (r.error().code == Errc::kTimeout && stopping) {
    map.publishError(requestId, ProtoCode::kShuttingDown);
  } else {
    map.publishError(requestId, protoCode(r.error().code));
  }
}

void PlcServer::Impl::run(const PlcCommand& cmd) {
  count(commands[commandSlot(cmd.command)]);
  {
    std::lock_guard lock(mapMutex);
    map.markBusy();
  }
  const auto next = [&] {
    return waitSliced(options.resultTimeout, isStopping,
                      [&](std::chrono::milliseconds t) { return cell.next(t); });
  };
  const auto publishError = [&](ProtoCode code) {
    std::lock_guard lock(mapMutex);
    map.publishError(cmd.requestId, code);
  };
  const auto publishDone = [&] {
    std::lock_guard lock(mapMutex);
    map.publishDone(cmd.requestId);
  };
  switch (cmd.command) {
    case plc::kCmdTrigger: {
      auto t = cell.trigger("");
      if (!t) return publishError(protoCode(t.error().code));
      return publishNext(cmd.requestId, next());
    }
    case plc::kCmdNext:
      return publishNext(cmd.requestId, next());
    case plc::kCmdJob: {
      const auto names = cell.jobNames();
      if (cmd.argument >= names.size()) return publishError(ProtoCode::kJob);
      auto r = cell.setJob(names[cmd.argument]);
      return r ? publishDone() : publishError(protoCode(r.error().code));
    }
    case plc::kCmdReset:
      cell.resetError();
      return publishDone();
    default:
      return publishError(ProtoCode::kUnknownCommand);
  }
}

PlcServerStats PlcServer::stats() const {
  const Impl& s = *impl_;
  PlcServerStats st;
  st.accepted = s.accepted.load();
  st.active = s.active.load();
  st.refused = s.refused.load();
  st.rejectedFull = s.rejectedFull.load();
  st.idleClosed = s.idleClosed.load();
  st.badFrames = s.badFrames.load();
  st.otherUnit = s.otherUnit.load();
  st.superseded = s.superseded.load();
  for (std::size_t i = 0; i < st.requests.size(); ++i) st.requests[i] = s.requests[i].load();
  for (std::size_t i = 0; i < st.exceptions.size(); ++i) st.exceptions[i] = s.exceptions[i].load();
  for (std::size_t i = 0; i < st.commands.size(); ++i) st.commands[i] = s.commands[i].load();
  return st;
}

std::array<std::uint16_t, kPlcRegisterCount> PlcServer::registers() const {
  std::lock_guard lock(impl_->mapMutex);
  impl_->map.refresh(Clock::now());
  return impl_->map.registers();
}

std::string PlcServer::metricsText() const {
  const PlcServerStats st = stats();
  std::string out;
  const char* fcs[5] = {"3", "4", "6", "16", "other"};
  const char* cmds[5] = {"TRIGGER", "NEXT", "JOB", "RESET", "unknown"};
  std::vector<std::pair<std::string, double>> req, exc, cmd;
  for (int i = 0; i < 5; ++i) req.emplace_back(std::string("function=\"") + fcs[i] + "\"", double(st.requests[i]));
  for (int code : {1, 2, 3})
    exc.emplace_back("code=\"" + std::to_string(code) + "\"", double(st.exceptions[code]));
  exc.emplace_back("code=\"11\"", double(st.otherUnit));
  for (int i = 0; i < 5; ++i) cmd.emplace_back(std::string("command=\"") + cmds[i] + "\"", double(st.commands[i]));
  appendMetric(out, "pickvision_plc_requests_total", "counter", "Modbus requests by function code.", req);
  appendMetric(out, "pickvision_plc_exceptions_total", "counter", "Modbus exception replies by code.", exc);
  appendMetric(out, "pickvision_plc_commands_total", "counter", "PLC commands started (new request ids).", cmd);
  appendMetric(out, "pickvision_plc_superseded_total", "counter",
               "PLC commands replaced by a newer request id before they ran.", {{"", double(st.superseded)}});
  appendMetric(out, "pickvision_plc_connections_total", "counter", "PLC connections accepted.", {{"", double(st.accepted)}});
  appendMetric(out, "pickvision_plc_connections_active", "gauge", "PLC connections open.", {{"", double(st.active)}});
  appendMetric(out, "pickvision_plc_refused_total", "counter", "PLC connections closed at once.",
               {{"reason=\"allow_list\"", double(st.refused)}, {"reason=\"max_clients\"", double(st.rejectedFull)}});
  appendMetric(out, "pickvision_plc_bad_frames_total", "counter",
               "PLC connections dropped for an incomplete or malformed frame.", {{"", double(st.badFrames)}});
  appendMetric(out, "pickvision_plc_idle_closed_total", "counter", "PLC connections closed by the idle timeout.",
               {{"", double(st.idleClosed)}});
  return out;
}

Expected<void> PlcServer::setAllowClients(const std::vector<std::string>& entries) {
  auto list = AllowList::parse(entries);
  if (!list) return std::unexpected(list.error());
  impl_->allow.replace(std::move(*list));
  return {};
}

}  // namespace pv
