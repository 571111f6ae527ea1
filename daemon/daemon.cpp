#include "daemon/daemon.h"

#include <poll.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>

#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>

#include "config/calibration.h"
#include "config/cell_config.h"
#include "daemon/live_cell.h"
#include "daemon/servers/http_server.h"
#include "daemon/servers/plc_server.h"
#include "daemon/servers/robot_server.h"
#include "drivers/io/projector.h"
#include "pipeline/match2d/sort2d_stages.h"
#include "pipeline/runtime/pipeline.h"

namespace pv {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Everything a configuration yields that the running daemon can swap on SIGHUP.
struct Loaded {
  CellConfig cell;
  StereoCalibration calib;
  JobSet jobs;
};

// The daemon has a right camera, or every job of `cell` runs on the left one alone. Needed
// beyond the config's own check when the cameras come from --replay, and on reload (the
// cameras of the running daemon change only with a restart).
Expected<void> checkCameraCount(const CellConfig& cell, bool haveRight) {
  if (haveRight) return {};
  for (const auto& job : cell.jobs)
    if (job.mode != JobMode::kSort2d)
      return fail(Errc::kConfig, cell.file.string() + ": job '" + job.name +
                                     "': 'mode' is depalletize, which needs a stereo pair, but the daemon runs a "
                                     "single camera (a single-camera cell runs sort2d jobs only; its cameras change "
                                     "only with a restart)");
  return {};
}

// haveRight: the running daemon's cameras (on reload), checked before anything is built.
Expected<Loaded> loadAll(const DaemonArgs& args, std::optional<bool> haveRight = std::nullopt) {
  auto cell = loadCellConfig(args.config);
  if (!cell) return std::unexpected(cell.error());
  if (haveRight)
    if (auto ok = checkCameraCount(*cell, *haveRight); !ok) return std::unexpected(ok.error());
  if (args.tcpPort) cell->daemon.tcpPort = *args.tcpPort;
  if (args.modbusPort) cell->daemon.modbusPort = *args.modbusPort;
  if (args.httpPort) cell->daemon.httpPort = *args.httpPort;
  // A cell of sort2d jobs only may have no stereo calibration (config/cell_config.h).
  StereoCalibration calibration;
  if (!cell->calibrationPath.empty()) {
    auto calib = loadCalibration(cell->calibrationPath);
    if (!calib) return std::unexpected(calib.error());
    calibration = std::move(*calib);
  }
  Loaded l{std::move(*cell), std::move(calibration), {}};
  for (const auto& m : l.cell.models) l.jobs.models.push_back(m.name);
  for (const auto& job : l.cell.jobs) {
    auto stages = job.mode == JobMode::kSort2d ? createSort2dStages(job) : createDepalletizeStages(l.cell, l.calib, job);
    if (!stages) return fail(stages.error().code, "job '" + job.name + "': " + stages.error().message);
    l.jobs.names.push_back(job.name);
    l.jobs.stages.push_back(std::move(*stages));
    l.jobs.modes.push_back(job.mode);
  }
  return l;
}

struct CameraConfigs {
  CameraConfig left;
  std::optional<CameraConfig> right;  // none: a single-camera cell
};

fs::path snapshotDir(const DaemonConfig& d) {
  if (!d.snapshotDir.empty()) return d.snapshotDir;
  // systemd's StateDirectory= (several directories are separated by ':'; the first is ours).
  if (const char* state = std::getenv("STATE_DIRECTORY")) {
    std::string first(state);
    first = first.substr(0, first.find(':'));
    if (!first.empty()) return fs::path(first) / "snapshots";
  }
  std::error_code ec;
  if (fs::is_directory("/var/lib/pickvision", ec) && ::access("/var/lib/pickvision", W_OK) == 0)
    return "/var/lib/pickvision/snapshots";
  return fs::temp_directory_path() / ("pickvision-snapshots-" + std::to_string(::getuid()));
}

// With --replay the cell has one camera when its `cameras:` lists one, or, without
// `cameras:`, when every job is sort2d.
Expected<CameraConfigs> cameraConfigs(const Loaded& l, const DaemonArgs& args) {
  if (args.replay) {
    CameraConfig c;
    c.driver = "replay";
    c.id = args.replay->string();
    const bool single = l.cell.cameras ? l.cell.cameras->single : !l.cell.needsStereo();
    return CameraConfigs{c, single ? std::nullopt : std::optional<CameraConfig>(c)};
  }
  if (!l.cell.cameras)
    return fail(Errc::kConfig, l.cell.file.string() + ": 'cameras' is required unless pickvisiond runs with --replay");
  const CameraPairConfig& c = *l.cell.cameras;
  return CameraConfigs{c.left, c.single ? std::nullopt : std::optional<CameraConfig>(c.right)};
}

PipelineOptions pipelineOptions(const Loaded& l, bool replay) {
  PipelineOptions o;
  o.checkPairSkew = !replay;
  o.poolSize = l.cell.daemon.framePool;
  o.imageSize = l.calib.imageSize;
  o.settleOnMs = l.cell.projector.settleOnMs;
  o.settleOffMs = l.cell.projector.settleOffMs;
  if (l.cell.cameras) {
    o.pairToleranceUs = l.cell.cameras->pairToleranceUs;
    const auto& c = *l.cell.cameras;
    o.frameTimeout = std::chrono::milliseconds(c.single ? c.left.frameTimeoutMs
                                                        : std::max(c.left.frameTimeoutMs, c.right.frameTimeoutMs));
  }
  o.slotWait = std::chrono::milliseconds(l.cell.daemon.slotWaitMs);
  return o;
}

// Logs what a reload cannot change without a restart.
void noteRestartOnly(const Loaded& before, const Loaded& after) {
  const DaemonConfig &a = before.cell.daemon, &b = after.cell.daemon;
  if (a.tcpPort != b.tcpPort || a.modbusPort != b.modbusPort || a.httpPort != b.httpPort ||
      a.allowClients != b.allowClients || a.idleTimeoutS != b.idleTimeoutS || a.floatWordOrder != b.floatWordOrder ||
      a.framePool != b.framePool)
    spdlog::warn("reload: server ports, allow-list, timeouts, word order and frame_pool take effect after a restart");
  const ProjectorConfig &p = before.cell.projector, &q = after.cell.projector;
  if (p.enabled != q.enabled || p.host != q.host || p.port != q.port || p.unit != q.unit || p.coil != q.coil)
    spdlog::warn("reload: the projector I/O module address takes effect after a restart");
  if (before.cell.cameras.has_value() != after.cell.cameras.has_value() ||
      (before.cell.cameras && (before.cell.cameras->left.id != after.cell.cameras->left.id ||
                               before.cell.cameras->single != after.cell.cameras->single ||
                               before.cell.cameras->right.id != after.cell.cameras->right.id)))
    spdlog::warn("reload: camera changes take effect after a restart");
}

class SignalFd {
 public:
  SignalFd() {
    sigemptyset(&set_);
    for (int s : {SIGTERM, SIGINT, SIGHUP}) sigaddset(&set_, s);
    // Blocked before any thread starts, so every thread inherits the mask and only the
    // signalfd sees these signals.
    pthread_sigmask(SIG_BLOCK, &set_, nullptr);
    std::signal(SIGPIPE, SIG_IGN);
    fd_ = signalfd(-1, &set_, SFD_CLOEXEC | SFD_NONBLOCK);
  }
  ~SignalFd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int fd() const { return fd_; }
  int read() const {  // 0 when none is pending
    signalfd_siginfo info{};
    return ::read(fd_, &info, sizeof info) == static_cast<ssize_t>(sizeof info) ? static_cast<int>(info.ssi_signo) : 0;
  }

 private:
  sigset_t set_;
  int fd_ = -1;
};

int startupError(const char* what, const Error& e, int code) {
  std::fprintf(stderr, "pickvisiond: %s: %s\n", what, e.message.c_str());
  spdlog::critical("{}: {}", what, e.describe());
  sd_notifyf(0, "STATUS=failed: %s", e.message.c_str());
  return code;
}

}  // namespace

int runDaemon(const DaemonArgs& args) {
  SignalFd signals;
  if (signals.fd() < 0) return startupError("signals", Error{Errc::kInternal, "signalfd failed"}, 1);

  // 1. configuration, calibration, jobs
  auto loaded = loadAll(args);
  if (!loaded) return startupError("configuration", loaded.error(), 2);
  Loaded current = std::move(*loaded);
  const DaemonConfig& dc = current.cell.daemon;

  // 2. devices
  auto cams = cameraConfigs(current, args);
  if (!cams) return startupError("configuration", cams.error(), 2);
  if (auto ok = checkCameraCount(current.cell, cams->right.has_value()); !ok)
    return startupError("configuration", ok.error(), 2);
  auto left = createCamera("left", cams->left);
  if (!left) return startupError("left camera", left.error(), 1);
  std::unique_ptr<Camera> rightCamera;
  if (cams->right) {
    auto right = createCamera("right", *cams->right);
    if (!right) return startupError("right camera", right.error(), 1);
    rightCamera = std::move(*right);
  } else {
    spdlog::info("one camera (left): the cell runs sort2d jobs only");
  }
  std::unique_ptr<Projector> projector = current.cell.projector.enabled
                                             ? createModbusProjector(current.cell.projector)
                                             : createVirtualProjector();
  spdlog::info("projector: {}", projector->describe());

  // 3. pipeline and the cell service
  ResultStore results;
  Pipeline pipeline(std::move(*left), std::move(rightCamera), *projector, results, pipelineOptions(current, args.replay.has_value()));
  if (auto ok = pipeline.start(); !ok) return startupError("cameras", ok.error(), 1);
  SnapshotStore snapshots(snapshotDir(dc), dc.snapshotMaxCount, static_cast<std::uint64_t>(dc.snapshotMaxMb) << 20);
  spdlog::info("snapshots: {}", snapshots.dir().string());
  LiveCell cell(pipeline, results, snapshots, current.jobs, dc.autoSnapshot);

  // 4. servers
  RobotServer robot(cell, RobotServerOptions::fromConfig(dc));
  PlcServer plc(cell, PlcServerOptions::fromConfig(dc));
  HttpServerOptions httpOptions = HttpServerOptions::fromConfig(dc);
  httpOptions.metrics = {[&cell] { return cell.metricsText(); }, [&robot] { return robot.metricsText(); },
                         [&plc] { return plc.metricsText(); }};
  HttpServer http(cell, std::move(httpOptions));
  auto tcpPort = robot.start();
  if (!tcpPort) return startupError("robot server", tcpPort.error(), 1);
  auto modbusPort = plc.start();
  if (!modbusPort) return startupError("PLC server", modbusPort.error(), 1);
  auto httpPort = http.start();
  if (!httpPort) return startupError("HTTP server", httpPort.error(), 1);
  spdlog::info("serving: robot TCP {}, PLC Modbus {}, HTTP {}", *tcpPort, *modbusPort, *httpPort);

  // 5. ready
  sd_notifyf(0, "READY=1\nSTATUS=%s", cell.statusLine().c_str());
  if (dc.tcpPort == 0 || dc.modbusPort == 0 || dc.httpPort == 0) {
    std::printf("{\"tcp\": %d, \"modbus\": %d, \"http\": %d}\n", *tcpPort, *modbusPort, *httpPort);
    std::fflush(stdout);
  }

  // 6. loop
  std::uint64_t watchdogUs = 0;
  const bool watchdog = sd_watchdog_enabled(0, &watchdogUs) > 0 && watchdogUs > 0;
  const auto pingEvery = std::chrono::microseconds(watchdog ? watchdogUs / 2 : 1000000);
  // A camera thread may legitimately sit in grab() for a whole frame timeout.
  const auto healthWindow = std::max(std::chrono::duration_cast<std::chrono::milliseconds>(pingEvery),
                                     pipelineOptions(current, args.replay.has_value()).frameTimeout + std::chrono::seconds(1));
  auto nextPing = Clock::now();
  auto nextStatus = Clock::now();
  std::string stallLogged;  // the stalled threads last logged; empty while all are well
  for (bool run = true; run;) {
    pollfd p{signals.fd(), POLLIN, 0};
    ::poll(&p, 1, 250);
    for (int sig; (sig = signals.read()) != 0;) {
      if (sig == SIGHUP) {
        sd_notify(0, "RELOADING=1");
        spdlog::info("SIGHUP: reloading {}", args.config.string());
        auto next = loadAll(args, pipeline.hasRightCamera());
        if (!next) {
          spdlog::error("reload: keeping the running configuration: {}", next.error().describe());
        } else {
          noteRestartOnly(current, *next);
          cell.replaceJobs(next->jobs, next->cell.daemon.autoSnapshot);
          pipeline.setSettleTimes(next->cell.projector.settleOnMs, next->cell.projector.settleOffMs);
          snapshots.setLimits(next->cell.daemon.snapshotMaxCount,
                              static_cast<std::uint64_t>(next->cell.daemon.snapshotMaxMb) << 20);
          current = std::move(*next);
          spdlog::info("reload: {} jobs active", current.jobs.names.size());
        }
        sd_notifyf(0, "READY=1\nSTATUS=%s", cell.statusLine().c_str());
      } else {
        spdlog::info("signal {}: stopping", sig);
        run = false;
      }
    }
    const auto now = Clock::now();
    const std::string stalled = pipeline.stalledThreads(healthWindow);
    if (watchdog && now >= nextPing) {
      if (stalled.empty()) {
        sd_notify(0, "WATCHDOG=1");
        if (!stallLogged.empty()) spdlog::info("every pipeline thread is back: watchdog pings again");
        stallLogged.clear();
      } else if (stalled != stallLogged) {
        const bool one = stalled.find(',') == std::string::npos;
        spdlog::error("pipeline {} {} {} not come back for {} ms: no watchdog ping", one ? "thread" : "threads",
                      stalled, one ? "has" : "have", healthWindow.count());
        stallLogged = stalled;
      }
      nextPing = now + pingEvery;
    }
    if (now >= nextStatus) {
      sd_notifyf(0, "STATUS=%s%s%s", cell.statusLine().c_str(), stalled.empty() ? "" : ", stalled: ",
                 stalled.c_str());
      nextStatus = now + std::chrono::seconds(2);
    }
  }

  // 7. teardown, in reverse
  sd_notify(0, "STOPPING=1");
  cell.shutdown(std::chrono::milliseconds(current.cell.daemon.shutdownWaitMs));
  http.stop();
  plc.stop();
  robot.stop();
  pipeline.stop();
  if (current.cell.projector.enabled) (void)projector->set(false);
  spdlog::info("stopped");
  return 0;
}

}  // namespace pv
