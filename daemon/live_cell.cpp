#include "daemon/live_cell.h"

#include <sstream>

#include <spdlog/spdlog.h>

namespace pv {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

nlohmann::json detectionsJson(const std::vector<Detection>& objects) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& d : objects)
    a.push_back({{"model", d.model}, {"x", d.x}, {"y", d.y}, {"z", d.z}, {"rz", d.rz}, {"score", d.score},
                 {"u", d.u}, {"v", d.v}, {"image_angle", d.imageAngle}});
  return a;
}

nlohmann::json recordMeta(const SceneRecord& r) {
  nlohmann::json m;
  m["job"] = r.job;
  m["captured_unix_ns"] = r.captureWallNs;
  m["ok"] = r.ok;
  if (!r.ok) m["error"] = {{"code", std::string(errcName(r.error.code))}, {"message", r.error.message}};
  m["objects"] = detectionsJson(r.objects);
  m["timing_ms"] = {{"range", r.timing.rangeMs}, {"extract", r.timing.extractMs},
                    {"position", r.timing.positionMs}, {"total", r.timing.totalMs}};
  m["projector"] = "left/right.png on, gray.png off";
  return m;
}

}  // namespace

LiveCell::LiveCell(Pipeline& pipeline, ResultStore& results, SnapshotStore& snapshots, JobSet jobs, bool autoSnapshot)
    : pipeline_(pipeline), results_(results), snapshots_(snapshots), jobs_(std::move(jobs)),
      autoSnapshot_(autoSnapshot) {
  writer_ = std::thread([this] { writerLoop(); });
  pipeline_.setFailedSceneHook([this](const SceneSlot& s) { onFailedScene(s); });
}

LiveCell::~LiveCell() {
  pipeline_.setFailedSceneHook({});
  {
    std::lock_guard lock(writerMutex_);
    writerStop_ = true;
  }
  writerWake_.notify_all();
  if (writer_.joinable()) writer_.join();
}

void LiveCell::replaceJobs(JobSet jobs, bool autoSnapshot) {
  std::lock_guard lock(jobsMutex_);
  const std::string activeName = jobs_.names.empty() ? "" : jobs_.names[active_];
  jobs_ = std::move(jobs);
  active_ = 0;
  for (std::size_t i = 0; i < jobs_.names.size(); ++i)
    if (jobs_.names[i] == activeName) active_ = i;
  autoSnapshot_ = autoSnapshot;
}

void LiveCell::shutdown(std::chrono::milliseconds wait) {
  stopping_.store(true);
  const auto deadline = Clock::now() + wait;
  const std::uint64_t last = pipeline_.lastSceneId();
  while (last > 0 && Clock::now() < deadline) {
    auto r = results_.waitFor(last, deadline);
    if (r && r->sceneId >= last) break;
  }
  drained_.store(true);
  results_.wake();
}

// ---- trigger and results ---------------------------------------------------------------------

Expected<std::uint64_t> LiveCell::trigger(const std::string& job) {
  if (stopping_.load()) return fail(Errc::kShutdown, "the daemon is stopping");
  std::shared_ptr<SceneStages> stages;
  {
    std::lock_guard lock(jobsMutex_);
    if (!job.empty()) {
      auto it = std::find(jobs_.names.begin(), jobs_.names.end(), job);
      if (it == jobs_.names.end()) return fail(Errc::kJob, "unknown job '" + job + "'");
      active_ = static_cast<std::size_t>(it - jobs_.names.begin());
    }
    if (jobs_.stages.empty()) return fail(Errc::kJob, "no job is configured");
    stages = jobs_.stages[active_];
  }
  auto id = pipeline_.capture(std::move(stages));
  if (!id) noteError(id.error());
  return id;
}

Expected<LiveCell::RecordPtr> LiveCell::awaitLatest(std::chrono::milliseconds timeout) const {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    const std::uint64_t id = pipeline_.lastSceneId();
    if (id == 0) return fail(Errc::kState, "no scene has been triggered yet");
    RecordPtr r = results_.latest();
    if (r && r->sceneId >= id) return r;
    if (Clock::now() >= deadline)
      return fail(Errc::kTimeout, "scene " + std::to_string(id) + " is still being computed");
    if (drained_.load())
      return fail(Errc::kShutdown, "the daemon is stopping; scene " + std::to_string(id) + " was not finished");
    results_.waitFor(id, deadline);
  }
}

void LiveCell::fixModelIndex(Detection& d, const std::string& job) const {
  std::lock_guard lock(jobsMutex_);
  for (std::size_t i = 0; i < jobs_.names.size() && i < jobs_.modes.size(); ++i)
    if (jobs_.names[i] == job && jobs_.modes[i] == JobMode::kSort2d) return;
  for (std::size_t i = 0; i < jobs_.models.size(); ++i)
    if (jobs_.models[i] == d.model) d.modelIndex = static_cast<int>(i);
}

Expected<LiveCell::RecordPtr> LiveCell::awaitSucceeded(std::chrono::milliseconds timeout) {
  auto rec = awaitLatest(timeout);
  if (rec && !(*rec)->ok) {
    noteError((*rec)->error);
    return std::unexpected((*rec)->error);
  }
  return rec;
}

Expected<NextObject> LiveCell::next(std::chrono::milliseconds timeout) {
  auto rec = awaitSucceeded(timeout);
  if (!rec) return std::unexpected(rec.error());
  const SceneRecord& r = **rec;
  NextObject out;
  out.sceneId = r.sceneId;
  out.ageMs = msSince(r.captured);
  std::lock_guard lock(cursorMutex_);
  if (cursorScene_ != r.sceneId) cursorScene_ = r.sceneId, cursor_ = 0;
  if (cursor_ < r.objects.size()) {
    out.object = r.objects[cursor_++];
    fixModelIndex(*out.object, r.job);
  }
  out.remaining = static_cast<int>(r.objects.size() - cursor_);
  return out;
}

Expected<SceneObjects> LiveCell::allObjects(std::chrono::milliseconds timeout) {
  auto rec = awaitSucceeded(timeout);
  if (!rec) return std::unexpected(rec.error());
  const SceneRecord& r = **rec;
  SceneObjects out{r.sceneId, r.objects};
  for (auto& d : out.objects) fixModelIndex(d, r.job);
  return out;
}

void LiveCell::noteError(const Error& e) const {
  std::lock_guard lock(errorMutex_);
  lastError_ = e;
}

CellStatus LiveCell::status() const {
  CellStatus s;
  s.lastSceneId = pipeline_.lastSceneId();
  {
    std::lock_guard lock(jobsMutex_);
    if (!jobs_.names.empty()) s.job = jobs_.names[active_];
  }
  const RecordPtr r = results_.latest();
  {
    std::lock_guard lock(errorMutex_);
    if (r && !r->ok && r->sceneId > errorSeenScene_) {
      lastError_ = r->error;
      errorSeenScene_ = r->sceneId;
    }
    s.lastError = lastError_.code;
    s.lastErrorText = lastError_.message;
  }
  if (r) s.lastCycleMs = std::chrono::duration<double, std::milli>(r->done - r->triggered).count();
  if (s.lastError != Errc::kOk) s.state = CellState::kError;
  else if (s.lastSceneId == 0) s.state = CellState::kIdle;
  else if (pipeline_.capturing() || !r || r->sceneId < s.lastSceneId) s.state = CellState::kBusy;
  else {
    std::size_t used = 0;
    {
      std::lock_guard lock(cursorMutex_);
      if (cursorScene_ == r->sceneId) used = cursor_;
    }
    s.state = used < r->objects.size() ? CellState::kDone : CellState::kEmpty;
  }
  return s;
}

void LiveCell::resetError() {
  std::lock_guard lock(errorMutex_);
  lastError_ = Error{Errc::kOk, {}};
  if (auto r = results_.latest()) errorSeenScene_ = r->sceneId;
}

// ---- jobs --------------------------------------------------------------------------------------

Expected<std::string> LiveCell::setJob(const std::string& name) {
  std::lock_guard lock(jobsMutex_);
  auto it = std::find(jobs_.names.begin(), jobs_.names.end(), name);
  if (it == jobs_.names.end()) {
    std::string known;
    for (const auto& n : jobs_.names) known += (known.empty() ? "" : ", ") + n;
    return fail(Errc::kJob, "unknown job '" + name + "' (jobs: " + known + ")");
  }
  active_ = static_cast<std::size_t>(it - jobs_.names.begin());
  return name;
}

std::vector<std::string> LiveCell::jobNames() const {
  std::lock_guard lock(jobsMutex_);
  return jobs_.names;
}

// ---- snapshots -----------------------------------------------------------------------------

Expected<std::string> LiveCell::snapshot(const std::string& tag, bool failed) {
  auto rec = awaitLatest(std::chrono::seconds(5));
  if (!rec) return std::unexpected(rec.error());
  auto images = pipeline_.imagesOf((*rec)->sceneId);
  if (!images) return std::unexpected(images.error());
  nlohmann::json meta = recordMeta(**rec);
  if (images->left.empty()) meta["projector"] = "off, gray.png only (one camera)";
  auto path = snapshots_.save(std::move(*images), (*rec)->sceneId, failed ? "failed" : "snapshot", tag,
                              std::move(meta));
  if (!path) return std::unexpected(path.error());
  spdlog::info("snapshot of scene {} saved to {}", (*rec)->sceneId, path->string());
  return path->string();
}

void LiveCell::onFailedScene(const SceneSlot& s) {
  {
    std::lock_guard lock(jobsMutex_);
    if (!autoSnapshot_) return;
  }
  // A stereo job without its pair failed before any grab: the slot holds an older scene.
  if (s.gray.empty() || (s.stages && s.stages->needsStereo() && (!s.pair || s.left.empty()))) return;
  PendingSnapshot p;
  if (s.pair) {
    p.bundle.left = s.left.clone();
    p.bundle.right = s.right.clone();
  }
  p.bundle.gray = s.gray.clone();
  p.sceneId = s.sceneId;
  p.meta = {{"job", s.stages ? s.stages->job() : ""},
            {"captured_unix_ns", s.captureWallNs},
            {"ok", false},
            {"error", {{"code", std::string(errcName(s.error.code))}, {"message", s.error.message}}},
            {"objects", detectionsJson(s.objects)}};
  {
    std::lock_guard lock(writerMutex_);
    if (pending_.size() >= 4) {  // the disk is slower than the failures: keep the pipeline going
      snapshotsDropped_.fetch_add(1);
      return;
    }
    pending_.push_back(std::move(p));
  }
  writerWake_.notify_one();
}

void LiveCell::writerLoop() {
  std::unique_lock lock(writerMutex_);
  for (;;) {
    writerWake_.wait(lock, [&] { return writerStop_ || !pending_.empty(); });
    if (pending_.empty()) return;  // stopping with nothing left to write
    PendingSnapshot p = std::move(pending_.front());
    pending_.pop_front();
    lock.unlock();
    const std::string why = p.meta["error"]["message"].get<std::string>();
    auto path = snapshots_.save(std::move(p.bundle), p.sceneId, "error", "", std::move(p.meta));
    if (path) {
      snapshotsSaved_.fetch_add(1);
      spdlog::warn("scene {} failed ({}); saved to {}", p.sceneId, why, path->string());
    } else {
      spdlog::error("scene {} failed; saving its snapshot failed too: {}", p.sceneId, path.error().message);
    }
    lock.lock();
  }
}

// ---- statistics ------------------------------------------------------------------------------

std::string LiveCell::metricsText() const {
  const PipelineStats s = pipeline_.stats();
  std::ostringstream o;
  auto counter = [&](const char* name, const char* help, std::uint64_t v) {
    o << "# HELP pickvision_" << name << ' ' << help << "\n# TYPE pickvision_" << name << " counter\npickvision_"
      << name << ' ' << v << '\n';
  };
  counter("scenes_captured_total", "Scenes whose images came in.", s.captured);
  counter("scenes_capture_failed_total", "Scenes failed while capturing (camera, projector).", s.captureFailed);
  counter("scenes_completed_total", "Scenes computed without error.", s.completed);
  counter("scenes_failed_total", "Scenes that ended with an error.", s.failed);
  counter("scenes_dropped_total", "Scenes dropped at a full queue.", s.dropped);
  counter("frames_stale_total", "Late frames of an earlier trigger discarded by pairing.", s.staleFrames);
  counter("snapshots_saved_total", "Automatic snapshots of failed scenes.", snapshotsSaved_.load());
  counter("snapshots_dropped_total", "Automatic snapshots skipped (writer behind).", snapshotsDropped_.load());
  o << "# HELP pickvision_stage_ms Stage latency in milliseconds.\n# TYPE pickvision_stage_ms gauge\n";
  for (auto [name, l] : {std::pair{"capture", s.capture}, {"range", s.range}, {"extract", s.extract},
                         {"position", s.position}, {"cycle", s.cycle}}) {
    o << "pickvision_stage_ms{stage=\"" << name << "\",stat=\"last\"} " << l.lastMs << '\n';
    o << "pickvision_stage_ms{stage=\"" << name << "\",stat=\"mean\"} " << l.meanMs << '\n';
    o << "pickvision_stage_ms{stage=\"" << name << "\",stat=\"max\"} " << l.maxMs << '\n';
  }
  o << "# TYPE pickvision_queue_rejected_total counter\n";
  for (const auto& [name, q] : s.queues) o << "pickvision_queue_rejected_total{queue=\"" << name << "\"} " << q.rejected << '\n';
  o << "# TYPE pickvision_queue_high_water gauge\n";
  for (const auto& [name, q] : s.queues) o << "pickvision_queue_high_water{queue=\"" << name << "\"} " << q.highWater << '\n';
  o << "# TYPE pickvision_camera_frames_total counter\n";
  for (auto [name, c] : {std::pair{"left", s.left}, {"right", s.right}}) {
    o << "pickvision_camera_frames_total{camera=\"" << name << "\",result=\"completed\"} " << c.completed << '\n';
    o << "pickvision_camera_frames_total{camera=\"" << name << "\",result=\"failed\"} " << c.failed << '\n';
    o << "pickvision_camera_frames_total{camera=\"" << name << "\",result=\"timeout\"} " << c.timeouts << '\n';
    o << "pickvision_camera_frames_total{camera=\"" << name << "\",result=\"dropped\"} " << c.dropped << '\n';
  }
  counter("projector_switches_total", "Projector coil writes acknowledged.", s.projector.switches);
  counter("projector_failures_total", "Projector coil writes that failed.", s.projector.failures);
  o << "# TYPE pickvision_pair_skew_us gauge\npickvision_pair_skew_us " << s.lastPairSkewUs << '\n';
  o << "# TYPE pickvision_pair_max_skew_us gauge\npickvision_pair_max_skew_us " << s.pairing.maxAbsSkewNs / 1000 << '\n';
  counter("pairs_total", "Stereo pairs made.", s.pairing.pairs);
  counter("pairs_out_of_tolerance_total", "Frames of one trigger too far apart in time.", s.pairing.outOfTolerance);
  o << "# TYPE pickvision_free_slots gauge\npickvision_free_slots " << s.freeSlots << '\n';
  return o.str();
}

std::string LiveCell::statusLine() const {
  const CellStatus st = status();
  const PipelineStats s = pipeline_.stats();
  std::ostringstream o;
  o << "job " << st.job << ", scene " << st.lastSceneId << ", " << s.completed << " ok, " << s.failed << " failed";
  if (st.lastError != Errc::kOk) o << ", error " << errcName(st.lastError) << ": " << st.lastErrorText;
  return o.str();
}

}  // namespace pv
