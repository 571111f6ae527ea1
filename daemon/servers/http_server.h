#pragma once
// HTTP status and metrics of pickvisiond on cpp-httplib: GET /status (JSON) and GET /metrics
// (Prometheus text). Read-only; clients outside the allow-list get 403.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/error.h"
#include "config/daemon_config.h"
#include "daemon/cell_service.h"

namespace pv {

struct HttpServerOptions {
  std::string address = "0.0.0.0";
  int port = 8080;                        // 0 = any free port
  std::vector<std::string> allowClients;  // empty = every address
  // Each returns Prometheus text appended to /metrics (RobotServer::metricsText,
  // PlcServer::metricsText, the pipeline's statistics). Called on HTTP threads.
  std::vector<std::function<std::string()>> metrics;

  static HttpServerOptions fromConfig(const DaemonConfig& d);
};

// The /status body: {"state", "state_code", "last_scene_id", "last_cycle_ms", "error":
// {"code", "name", "text"}, "job"}.
std::string statusJson(const CellStatus& st);

class HttpServer {
 public:
  HttpServer(CellService& cell, HttpServerOptions options);
  ~HttpServer();  // stop()
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds and starts serving; returns the bound port. Call once.
  // Errors: kConfig (allow-list), kIo (bind).
  Expected<int> start();
  int port() const;
  void stop();  // idempotent
  // Replaces the allow-list (SIGHUP reload) without touching open connections; new
  // connections are checked against it. Errors: kConfig naming the bad entry (the old list stays).
  Expected<void> setAllowClients(const std::vector<std::string>& entries);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pv
