#include "daemon/servers/http_server.h"

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "daemon/servers/metrics_text.h"
#include "daemon/servers/net.h"
#include "daemon/servers/protocol_codes.h"
#include "daemon/servers/robot_codec.h"

namespace pv {

HttpServerOptions HttpServerOptions::fromConfig(const DaemonConfig& d) {
  HttpServerOptions o;
  o.address = d.httpAddress;
  o.port = d.httpPort;
  o.allowClients = d.allowClients;
  return o;
}

std::string statusJson(const CellStatus& st) {
  const ProtoCode code = protoCode(st.lastError);
  nlohmann::json j = {
      {"state", cellStateName(st.state)},
      {"state_code", static_cast<int>(st.state)},
      {"last_scene_id", st.lastSceneId},
      {"last_cycle_ms", st.lastCycleMs},
      {"error", {{"code", static_cast<int>(code)}, {"name", protoName(code)}, {"text", st.lastErrorText}}},
      {"job", st.job},
  };
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

struct HttpServer::Impl {
  Impl(CellService& c, HttpServerOptions o) : cell(c), options(std::move(o)) {}

  CellService& cell;
  HttpServerOptions options;
  SharedAllowList allow;
  httplib::Server server;
  std::thread thread;
  int port = -1;
  std::atomic<std::uint64_t> statusRequests{0}, metricsRequests{0}, refused{0};
  std::mutex stopMutex;
  bool started = false, stopped = false;
};

HttpServer::HttpServer(CellService& cell, HttpServerOptions options)
    : impl_(std::make_unique<Impl>(cell, std::move(options))) {}

HttpServer::~HttpServer() { stop(); }

Expected<int> HttpServer::start() {
  Impl& s = *impl_;
  if (s.started) return fail(Errc::kState, "HTTP server already started");
  auto allow = AllowList::parse(s.options.allowClients);
  if (!allow) return std::unexpected(allow.error());
  s.allow.replace(std::move(*allow));
  s.server.set_tcp_nodelay(true);  // small replies: do not wait for the client's delayed ACK
  s.server.set_pre_routing_handler([&s](const httplib::Request& req, httplib::Response& res) {
    if (s.allow.allows(req.remote_addr)) return httplib::Server::HandlerResponse::Unhandled;
    s.refused.fetch_add(1, std::memory_order_relaxed);
    res.status = 403;
    res.set_content("forbidden\n", "text/plain");
    return httplib::Server::HandlerResponse::Handled;
  });
  s.server.Get("/status", [&s](const httplib::Request&, httplib::Response& res) {
    s.statusRequests.fetch_add(1, std::memory_order_relaxed);
    res.set_content(statusJson(s.cell.status()), "application/json");
  });
  s.server.Get("/metrics", [&s](const httplib::Request&, httplib::Response& res) {
    s.metricsRequests.fetch_add(1, std::memory_order_relaxed);
    std::string out;
    appendMetric(out, "pickvision_http_requests_total", "counter", "HTTP requests by path.",
                 {{"path=\"/status\"", double(s.statusRequests.load())},
                  {"path=\"/metrics\"", double(s.metricsRequests.load())}});
    appendMetric(out, "pickvision_http_refused_total", "counter",
                 "HTTP requests refused by the allow-list.", {{"", double(s.refused.load())}});
    for (const auto& source : s.options.metrics)
      if (source) out += source();
    res.set_content(out, "text/plain; version=0.0.4");
  });
  if (s.options.port == 0) {
    s.port = s.server.bind_to_any_port(s.options.address);
  } else if (s.server.bind_to_port(s.options.address, s.options.port)) {
    s.port = s.options.port;
  }
  if (s.port <= 0)
    return fail(Errc::kIo, "HTTP server (daemon.http_address, http_port): cannot bind " + s.options.address + ":" + std::to_string(s.options.port));
  s.started = true;
  s.thread = std::thread([&s] { s.server.listen_after_bind(); });
  // stop() only reaches a server whose loop is running: wait for it, so that a stop() right
  // after start() cannot be lost.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!s.server.is_running() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  return s.port;
}

int HttpServer::port() const { return impl_->port; }

void HttpServer::stop() {
  Impl& s = *impl_;
  std::lock_guard lock(s.stopMutex);
  if (!s.started || s.stopped) return;
  s.stopped = true;
  s.server.stop();
  if (s.thread.joinable()) s.thread.join();
}

Expected<void> HttpServer::setAllowClients(const std::vector<std::string>& entries) {
  auto list = AllowList::parse(entries);
  if (!list) return std::unexpected(list.error());
  impl_->allow.replace(std::move(*list));
  return {};
}

}  // namespace pv
