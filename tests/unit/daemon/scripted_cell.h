#pragma once
// A CellService whose results the test releases by hand, so that waiting, TIMEOUT,
// NOT_TRIGGERED, EMPTY and BUSY are deterministic. Waits block on a condition variable; a
// test learns that a server thread is waiting through waitForWaiters(), never by sleeping.

#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "daemon/cell_service.h"

namespace pv::test {

class ScriptedCell : public CellService {
 public:
  using Clock = std::chrono::steady_clock;

  // --- test side ---
  // Makes the latest scene's result ready with these objects (pick order).
  void publish(std::vector<Detection> objects) {
    std::lock_guard lock(m_);
    objects_ = std::move(objects);
    cursor_ = 0;
    ready_ = true;
    sceneError_.reset();
    status_.state = objects_.empty() ? CellState::kEmpty : CellState::kDone;
    status_.lastCycleMs = 42.5;
    cv_.notify_all();
  }
  // The latest scene's computation failed with this error.
  void failScene(Errc code, std::string text) {
    std::lock_guard lock(m_);
    ready_ = true;
    sceneError_ = Error{code, std::move(text)};
    status_.state = CellState::kError;
    status_.lastError = code;
    status_.lastErrorText = sceneError_->message;
    cv_.notify_all();
  }
  // The next trigger() fails with this error (once).
  void failNextTrigger(Errc code) {
    std::lock_guard lock(m_);
    triggerError_ = code;
  }
  // Waits until at least n calls are blocked in next()/allObjects(); false at the deadline.
  bool waitForWaiters(int n, std::chrono::milliseconds limit = std::chrono::seconds(10)) {
    std::unique_lock lock(m_);
    return cv_.wait_for(lock, limit, [&] { return waiters_ >= n; });
  }
  // Waits until trigger() has been called n times in total.
  bool waitForTriggers(int n, std::chrono::milliseconds limit = std::chrono::seconds(10)) {
    std::unique_lock lock(m_);
    return cv_.wait_for(lock, limit, [&] { return triggers_ >= n; });
  }
  int triggers() const {
    std::lock_guard lock(m_);
    return triggers_;
  }
  std::vector<std::string> snapshots() const {
    std::lock_guard lock(m_);
    return snapshots_;
  }
  int resets() const {
    std::lock_guard lock(m_);
    return resets_;
  }

  // --- CellService ---
  Expected<std::uint64_t> trigger(const std::string& job) override {
    std::lock_guard lock(m_);
    ++triggers_;
    cv_.notify_all();
    if (triggerError_) {
      const Errc e = *triggerError_;
      triggerError_.reset();
      return fail(e, "scripted trigger failure");
    }
    if (!job.empty() && !knownJob(job)) return fail(Errc::kJob, "unknown job " + job);
    if (!job.empty()) status_.job = job;
    ++sceneId_;
    ready_ = false;
    objects_.clear();
    cursor_ = 0;
    capturedAt_ = Clock::now();
    status_.state = CellState::kBusy;
    status_.lastSceneId = sceneId_;
    return sceneId_;
  }

  Expected<NextObject> next(std::chrono::milliseconds timeout) override {
    std::unique_lock lock(m_);
    if (auto e = waitReady(lock, timeout); !e) return std::unexpected(e.error());
    NextObject n;
    n.sceneId = sceneId_;
    n.ageMs = std::chrono::duration<double, std::milli>(Clock::now() - capturedAt_).count();
    if (cursor_ < objects_.size()) {
      n.object = objects_[cursor_++];
      n.remaining = static_cast<int>(objects_.size() - cursor_);
    }
    return n;
  }

  Expected<SceneObjects> allObjects(std::chrono::milliseconds timeout) override {
    std::unique_lock lock(m_);
    if (auto e = waitReady(lock, timeout); !e) return std::unexpected(e.error());
    return SceneObjects{sceneId_, objects_};
  }

  CellStatus status() const override {
    std::lock_guard lock(m_);
    return status_;
  }

  Expected<std::string> setJob(const std::string& name) override {
    std::lock_guard lock(m_);
    if (!knownJob(name)) return fail(Errc::kJob, "unknown job " + name);
    status_.job = name;
    return name;
  }

  std::vector<std::string> jobNames() const override { return jobs_; }

  Expected<std::string> snapshot(const std::string& tag, bool failed) override {
    std::lock_guard lock(m_);
    if (sceneId_ == 0) return fail(Errc::kState, "no scene yet");
    snapshots_.push_back((failed ? "failed/" : "snap/") + std::to_string(sceneId_) + "-" + tag);
    return "/var/lib/pickvision/snapshots/" + snapshots_.back();
  }

  void resetError() override {
    std::lock_guard lock(m_);
    ++resets_;
    status_.lastError = Errc::kOk;
    status_.lastErrorText.clear();
  }

 private:
  bool knownJob(const std::string& name) const {
    for (const auto& j : jobs_)
      if (j == name) return true;
    return false;
  }

  Expected<void> waitReady(std::unique_lock<std::mutex>& lock, std::chrono::milliseconds timeout) {
    if (sceneId_ == 0) return fail(Errc::kState, "never triggered");
    ++waiters_;
    cv_.notify_all();
    const bool ok = cv_.wait_for(lock, timeout, [&] { return ready_; });
    --waiters_;
    if (!ok) return fail(Errc::kTimeout, "result not ready");
    if (sceneError_) return std::unexpected(*sceneError_);
    return {};
  }

  mutable std::mutex m_;
  std::condition_variable cv_;
  std::uint64_t sceneId_ = 0;
  bool ready_ = false;
  std::vector<Detection> objects_;
  std::size_t cursor_ = 0;
  Clock::time_point capturedAt_ = Clock::now();
  std::optional<Error> sceneError_;
  std::optional<Errc> triggerError_;
  CellStatus status_{CellState::kIdle, 0, 0, Errc::kOk, "", "boxes"};
  std::vector<std::string> jobs_{"boxes", "sacks"};
  std::vector<std::string> snapshots_;
  int waiters_ = 0, triggers_ = 0, resets_ = 0;
};

inline Detection object(const std::string& model, int index, double x, double y, double z,
                        double rz, double score) {
  Detection d;
  d.model = model;
  d.modelIndex = index;
  d.x = x, d.y = y, d.z = z, d.rz = rz, d.score = score;
  return d;
}

}  // namespace pv::test
