#include "pipeline/runtime/pipeline.h"

#include <pthread.h>

#include <cstdio>
#include <ctime>

#include <spdlog/spdlog.h>

namespace pv {
namespace {

using Clock = std::chrono::steady_clock;

std::int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

double msBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

std::int64_t wallNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

constexpr auto kLoopTick = std::chrono::milliseconds(100);
enum Thread { kLeftThread, kRightThread, kRangeThread, kExtractThread, kPositionThread };
// Thread names (top -H, perf, the watchdog's log line); index = Thread.
constexpr const char* kThreadNames[5] = {"pv-acq-left", "pv-acq-right", "pv-range", "pv-extract", "pv-position"};

}  // namespace

// One writer per latency (the thread that measures it); readers take relaxed snapshots.
struct Pipeline::Latency {
  struct One {
    std::atomic<std::uint64_t> count{0};
    std::atomic<double> last{0}, sum{0}, max{0};
    void add(double ms) {
      count.fetch_add(1, std::memory_order_relaxed);
      last.store(ms, std::memory_order_relaxed);
      sum.store(sum.load(std::memory_order_relaxed) + ms, std::memory_order_relaxed);
      if (ms > max.load(std::memory_order_relaxed)) max.store(ms, std::memory_order_relaxed);
    }
    LatencyStats get() const {
      LatencyStats s;
      s.count = count.load(std::memory_order_relaxed);
      s.lastMs = last.load(std::memory_order_relaxed);
      s.maxMs = max.load(std::memory_order_relaxed);
      s.meanMs = s.count ? sum.load(std::memory_order_relaxed) / static_cast<double>(s.count) : 0;
      return s;
    }
  };
  One capture, range, extract, position, cycle;
};

struct Pipeline::Worker {
  Worker(std::unique_ptr<Camera> c) : camera(std::move(c)), commands(4, FullPolicy::kRejectNewest),
                                      replies(8, FullPolicy::kRejectNewest) {}
  std::unique_ptr<Camera> camera;
  SpscQueue<CameraCommand> commands;
  SpscQueue<CameraReply> replies;
  std::thread thread;
};

Pipeline::Pipeline(std::unique_ptr<Camera> left, std::unique_ptr<Camera> right, Projector& projector,
                   ResultStore& results, PipelineOptions options)
    : options_(options),
      projector_(projector),
      results_(results),
      pool_(options.poolSize, options.imageSize, options.imageType),
      pairer_(options.checkPairSkew ? std::int64_t{options.pairToleranceUs} * 1000 : std::int64_t{1} << 62),
      toRange_(static_cast<size_t>(options.poolSize), FullPolicy::kRejectNewest),
      toExtract_(static_cast<size_t>(options.poolSize), FullPolicy::kBlock, std::chrono::seconds(1)),
      toPosition_(static_cast<size_t>(options.poolSize), FullPolicy::kBlock, std::chrono::seconds(1)),
      settleOnMs_(options.settleOnMs),
      settleOffMs_(options.settleOffMs),
      latency_(std::make_unique<Latency>()) {
  workers_[0] = std::make_unique<Worker>(std::move(left));
  if (right) workers_[1] = std::make_unique<Worker>(std::move(right));
  for (auto& h : heartbeats_) h.store(nowNs());
}

Pipeline::~Pipeline() { stop(); }

Expected<void> Pipeline::start() {
  for (auto& w : workers_) {
    if (!w) continue;
    if (auto ok = w->camera->open(); !ok) return ok;
    if (auto ok = w->camera->start(); !ok) return ok;
  }
  running_.store(true);
  started_.store(true);
  for (auto& h : heartbeats_) h.store(nowNs());
  for (int i = 0; i < 2; ++i) {
    if (!workers_[i]) continue;
    workers_[i]->thread = std::thread([this, i] { cameraLoop(*workers_[i]); });
    pthread_setname_np(workers_[i]->thread.native_handle(), kThreadNames[i]);
  }
  for (int i = 0; i < 3; ++i) {
    stageThreads_[i] = std::thread([this, i] { stageLoop(i); });
    pthread_setname_np(stageThreads_[i].native_handle(), kThreadNames[2 + i]);
  }
  return {};
}

void Pipeline::stop() {
  stopping_.store(true);
  if (!started_.exchange(false)) return;
  { std::lock_guard wait(captureMutex_); }  // a capture under way completes first
  running_.store(false);  // the acquisition threads end
  // The sentinel follows the scenes in flight through every stage.
  while (!toRange_.push(nullptr)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  for (auto& t : stageThreads_)
    if (t.joinable()) t.join();
  for (auto& w : workers_)
    if (w && w->thread.joinable()) w->thread.join();
  for (auto& w : workers_)
    if (w) w->camera->close();
  std::lock_guard lock(retainMutex_);
  pool_.release(retained_);
  retained_ = nullptr;
  results_.wake();
}

void Pipeline::beat(int thread) { heartbeats_[thread].store(nowNs(), std::memory_order_relaxed); }

bool Pipeline::healthy(std::chrono::milliseconds window) const {
  return running_.load() && stalledThreads(window).empty();
}

std::string Pipeline::stalledThreads(std::chrono::milliseconds window) const {
  const std::int64_t oldest = nowNs() - std::chrono::duration_cast<std::chrono::nanoseconds>(window).count();
  std::string names;
  for (int i = 0; i < 5; ++i)
    if ((i != kRightThread || workers_[1]) && heartbeats_[i].load(std::memory_order_relaxed) < oldest)
      names += (names.empty() ? "" : ", ") + std::string(kThreadNames[i]);
  return names;
}

void Pipeline::setSettleTimes(int onMs, int offMs) {
  settleOnMs_.store(onMs);
  settleOffMs_.store(offMs);
}

void Pipeline::setFailedSceneHook(FailedSceneHook hook) {
  std::lock_guard lock(hookMutex_);
  failedHook_ = std::move(hook);
}

// ---- capture (caller's thread) -------------------------------------------------------------

Expected<std::uint64_t> Pipeline::capture(std::shared_ptr<SceneStages> stages) {
  std::unique_lock lock(captureMutex_, std::try_to_lock);
  if (!lock.owns_lock()) return fail(Errc::kBusy, "a scene is being captured");
  if (stopping_.load()) return fail(Errc::kState, "the daemon is stopping");
  SceneSlot* slot = pool_.acquire(options_.slotWait);
  if (!slot) return fail(Errc::kBusy, "every frame slot is in flight (the computation is behind)");
  capturing_.store(true, std::memory_order_release);
  const std::uint64_t id = lastSceneId_.load() + 1;
  slot->sceneId = id;
  slot->stages = std::move(stages);
  slot->triggered = Clock::now();
  lastSceneId_.store(id, std::memory_order_release);
  results_.wake();  // GET waiters of the previous scene now wait for this one
  auto ok = runSequence(*slot);
  slot->captured = Clock::now();
  slot->captureWallNs = wallNs();
  latency_->capture.add(msBetween(slot->triggered, slot->captured));
  if (ok) captured_.fetch_add(1, std::memory_order_relaxed);
  else {
    captureFailed_.fetch_add(1, std::memory_order_relaxed);
    slot->setError(ok.error());
  }
  const Error error = ok ? Error{} : ok.error();
  if (!toRange_.push(slot)) dropScene(*slot, "capture -> range");
  capturing_.store(false, std::memory_order_release);
  if (!ok) return std::unexpected(error);
  return id;
}

Expected<void> Pipeline::runSequence(SceneSlot& slot) {
  if (slot.stages && !slot.stages->needsStereo()) {
    // 2-D sorting: one image with the projector off. Every stereo scene ends by switching it
    // off, so the coil is written only while its state is unknown (start, a failed write).
    if (!projectorKnownOff_) {
      if (auto off = projector_.set(false); !off) return off;
      projectorKnownOff_ = true;
    }
    return exposeAndWait(++nextTriggerId_, false, false, slot);
  }
  if (!workers_[1])
    return fail(Errc::kJob, "job '" + (slot.stages ? slot.stages->job() : std::string()) +
                                "' needs a stereo pair, but this cell has a single camera");
  projectorKnownOff_ = false;
  if (auto ok = projector_.set(true); !ok) return ok;
  std::this_thread::sleep_for(std::chrono::milliseconds(settleOnMs_.load()));
  auto pair = exposeAndWait(++nextTriggerId_, true, true, slot);
  // Switch off even when the pair failed, so the projector is not left burning.
  auto off = projector_.set(false);
  projectorKnownOff_ = off.has_value();
  if (!pair) return pair;
  if (!off) return off;
  std::this_thread::sleep_for(std::chrono::milliseconds(settleOffMs_.load()));
  return exposeAndWait(++nextTriggerId_, false, false, slot);
}

Expected<void> Pipeline::exposeAndWait(std::uint64_t tid, bool projectorOn, bool withRight, SceneSlot& slot) {
  const int n = withRight ? 2 : 1;
  for (int i = 0; i < n; ++i)
    if (!workers_[i]->commands.push(CameraCommand{tid, projectorOn}))
      return fail(Errc::kCamera, workers_[i]->camera->name() + " camera: command queue full");
  // Each camera thread bounds its grab by frameTimeout and always replies.
  const auto deadline = Clock::now() + options_.frameTimeout + std::chrono::milliseconds(500);
  CameraReply reply[2];
  for (int i = 0; i < n; ++i) {
    Worker& w = *workers_[i];
    for (;;) {
      const auto left = deadline - Clock::now();
      if (left <= Clock::duration::zero() || !w.replies.pop(reply[i], left))
        return fail(Errc::kCamera, w.camera->name() + " camera " + w.camera->config().id + ": no frame in time");
      if (reply[i].triggerId == tid) break;
      stale_.fetch_add(1, std::memory_order_relaxed);  // a late frame of an earlier trigger
    }
    if (reply[i].code != Errc::kOk) return fail(Errc::kCamera, reply[i].message.data());
  }
  if (withRight) {
    // drivers/pairing.h decides: same trigger and timestamps within the tolerance.
    pairer_.offer(Side::kLeft, FrameTag{reply[0].triggerId, reply[0].timestampNs, 0, 0});
    const auto pair = pairer_.offer(Side::kRight, FrameTag{reply[1].triggerId, reply[1].timestampNs, 0, 1});
    FrameTag dropped;
    while (pairer_.popDiscarded(dropped)) {
    }
    {
      std::lock_guard lock(pairingMutex_);
      pairingStats_ = pairer_.stats();
    }
    const std::int64_t skewNs = std::abs(reply[0].timestampNs - reply[1].timestampNs);
    skewUs_.store(static_cast<std::uint64_t>(skewNs / 1000), std::memory_order_relaxed);
    if (!pair)
      return fail(Errc::kCamera, "stereo pair skew " + std::to_string(skewNs / 1000) + " us exceeds the tolerance of " +
                                     std::to_string(options_.pairToleranceUs) + " us");
    reply[0].image.copyTo(slot.left);  // same size and type as the slot: no allocation
    reply[1].image.copyTo(slot.right);
    slot.pair = true;
    slot.leftNs = reply[0].timestampNs;
    slot.rightNs = reply[1].timestampNs;
  } else {
    reply[0].image.copyTo(slot.gray);
    slot.grayNs = reply[0].timestampNs;
  }
  return {};
}

// ---- acquisition threads --------------------------------------------------------------------

void Pipeline::cameraLoop(Worker& w) {
  const int me = &w == workers_[0].get() ? kLeftThread : kRightThread;
  Camera& cam = *w.camera;
  auto retryAt = Clock::now();
  CameraCommand cmd;
  while (running_.load(std::memory_order_relaxed)) {
    beat(me);
    if (!w.commands.pop(cmd, kLoopTick)) continue;
    CameraReply r;
    r.triggerId = cmd.triggerId;
    auto answer = [&](Errc code, const std::string& text) {
      r.code = code;
      std::snprintf(r.message.data(), r.message.size(), "%s", text.c_str());
    };
    if (cam.state() == CameraState::kLost) {
      if (Clock::now() >= retryAt) {
        if (auto ok = cam.reopen(); ok) spdlog::info("{} camera {} is back", cam.name(), cam.config().id);
        else retryAt = Clock::now() + options_.reconnectBackoff;
      }
    }
    if (auto ok = cam.trigger(cmd.triggerId, cmd.projectorOn); !ok) {
      answer(Errc::kCamera, ok.error().message);
    } else if (auto f = cam.grab(options_.frameTimeout); !f) {
      answer(Errc::kCamera, f.error().message);
      if (cam.state() == CameraState::kLost) retryAt = Clock::now() + options_.reconnectBackoff;
    } else {
      r.image = f->image;
      r.timestampNs = f->timestampNs;
      r.triggerId = f->triggerId ? f->triggerId : cmd.triggerId;
    }
    w.replies.push(r);  // full: dropped; the capture then times out with CAMERA
  }
}

// ---- stage threads ---------------------------------------------------------------------------

void Pipeline::stageLoop(int stage) {
  SpscQueue<SceneSlot*>* in[3] = {&toRange_, &toExtract_, &toPosition_};
  SpscQueue<SceneSlot*>* out[3] = {&toExtract_, &toPosition_, nullptr};
  static constexpr const char* kEdge[3] = {"range -> extract", "extract -> position", ""};
  const int me = kRangeThread + stage;
  SceneSlot* slot = nullptr;
  for (;;) {
    beat(me);
    if (!in[stage]->pop(slot, kLoopTick)) continue;
    if (!slot) {  // sentinel: every scene before it is done
      if (out[stage]) while (!out[stage]->push(nullptr)) {}
      return;
    }
    if (!slot->failed && slot->stages) {
      const auto t0 = Clock::now();
      Expected<void> ok = stage == 0 ? slot->stages->range(*slot)
                          : stage == 1 ? slot->stages->extract(*slot)
                                       : slot->stages->position(*slot);
      const double ms = msBetween(t0, Clock::now());
      if (stage == 0) slot->timing.rangeMs = ms, latency_->range.add(ms);
      if (stage == 1) slot->timing.extractMs = ms, latency_->extract.add(ms);
      if (stage == 2) slot->timing.positionMs = ms, latency_->position.add(ms);
      if (!ok) slot->setError(ok.error());
    }
    beat(me);
    if (out[stage]) {
      if (!out[stage]->push(slot)) dropScene(*slot, kEdge[stage]);
    } else {
      finishScene(*slot);
    }
  }
}

void Pipeline::dropScene(SceneSlot& slot, const char* edge) {
  dropped_.fetch_add(1, std::memory_order_relaxed);
  failed_.fetch_add(1, std::memory_order_relaxed);
  slot.setError(Error{Errc::kBusy, std::string("scene dropped: queue ") + edge + " is full"});
  slot.done = Clock::now();
  publish(slot);
  pool_.release(&slot);
}

void Pipeline::publish(const SceneSlot& s) {
  std::lock_guard lock(publishMutex_);
  const auto cur = results_.latest();
  if (cur && cur->sceneId > s.sceneId) return;  // never let an older scene replace a newer one
  results_.publish([&](SceneRecord& r) {
    r.sceneId = s.sceneId;
    r.job.assign(s.stages ? s.stages->job() : std::string_view{});
    r.ok = !s.failed;
    r.error.code = s.error.code;
    r.error.message.assign(s.error.message);
    r.objects.assign(s.objects.begin(), s.objects.end());
    r.timing = s.timing;
    r.candidates = static_cast<int>(s.candidates.size());
    r.triggered = s.triggered;
    r.captured = s.captured;
    r.done = s.done;
    r.captureWallNs = s.captureWallNs;
  });
}

void Pipeline::finishScene(SceneSlot& slot) {
  slot.done = Clock::now();
  slot.timing.totalMs = slot.timing.rangeMs + slot.timing.extractMs + slot.timing.positionMs;
  latency_->cycle.add(msBetween(slot.triggered, slot.done));
  (slot.failed ? failed_ : completed_).fetch_add(1, std::memory_order_relaxed);
  // Retained before it is published, so a SNAPSHOT that sees the record finds its images.
  SceneSlot* previous = nullptr;
  {
    std::lock_guard lock(retainMutex_);
    previous = retained_;
    retained_ = &slot;
  }
  if (slot.failed && slot.error.code != Errc::kCamera && slot.error.code != Errc::kProjector) {
    std::lock_guard lock(hookMutex_);
    if (failedHook_) failedHook_(slot);
  }
  publish(slot);
  pool_.release(previous);
}

// ---- readers ---------------------------------------------------------------------------------

Expected<SceneBundle> Pipeline::imagesOf(std::uint64_t sceneId) const {
  std::lock_guard lock(retainMutex_);
  if (!retained_ || retained_->sceneId != sceneId)
    return fail(Errc::kNotFound, "the images of scene " + std::to_string(sceneId) + " are no longer held");
  const bool stereoJob = !retained_->stages || retained_->stages->needsStereo();
  if ((stereoJob && (!retained_->pair || retained_->left.empty())) || retained_->gray.empty())
    return fail(Errc::kNotFound, "scene " + std::to_string(sceneId) + " has no images (its capture failed)");
  SceneBundle b;
  if (retained_->pair) {
    b.left = retained_->left.clone();
    b.right = retained_->right.clone();
  }
  b.gray = retained_->gray.clone();
  return b;
}

PipelineStats Pipeline::stats() const {
  PipelineStats s;
  s.captured = captured_.load();
  s.captureFailed = captureFailed_.load();
  s.completed = completed_.load();
  s.failed = failed_.load();
  s.dropped = dropped_.load();
  s.staleFrames = stale_.load();
  s.lastPairSkewUs = skewUs_.load();
  {
    std::lock_guard lock(pairingMutex_);
    s.pairing = pairingStats_;
  }
  s.capture = latency_->capture.get();
  s.range = latency_->range.get();
  s.extract = latency_->extract.get();
  s.position = latency_->position.get();
  s.cycle = latency_->cycle.get();
  const Worker* right = workers_[1].get();
  s.queues = {{{"left_commands", workers_[0]->commands.stats()},
               {"left_frames", workers_[0]->replies.stats()},
               {"right_commands", right ? right->commands.stats() : QueueStats{}},
               {"right_frames", right ? right->replies.stats() : QueueStats{}},
               {"capture_to_range", toRange_.stats()},
               {"range_to_extract", toExtract_.stats()},
               {"extract_to_position", toPosition_.stats()}}};
  s.left = workers_[0]->camera->stats();
  if (right) s.right = right->camera->stats();
  s.projector = projector_.stats();
  s.freeSlots = pool_.freeCount();
  s.poolExhausted = pool_.exhausted();
  return s;
}

}  // namespace pv
