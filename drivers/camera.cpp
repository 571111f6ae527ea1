#include "drivers/camera.h"

namespace pv {
namespace {

const char* stateName(CameraState s) {
  switch (s) {
    case CameraState::kClosed: return "closed";
    case CameraState::kOpen: return "open";
    case CameraState::kStreaming: return "streaming";
    case CameraState::kLost: return "lost";
  }
  return "?";
}

}  // namespace

Expected<void> Camera::requireState(CameraState want, const char* call) const {
  const CameraState s = state();
  if (s == want) return {};
  if (s == CameraState::kLost)
    return fail(Errc::kCamera, name_ + " camera " + config_.id + " is lost");
  return fail(Errc::kState, std::string(call) + " on " + name_ + " camera in state " + stateName(s) +
                                " (needs " + stateName(want) + ")");
}

Expected<void> Camera::open() {
  if (auto ok = requireState(CameraState::kClosed, "open"); !ok) return ok;
  if (auto ok = doOpen(); !ok) return ok;
  state_.store(CameraState::kOpen, std::memory_order_release);
  return {};
}

Expected<void> Camera::start() {
  if (auto ok = requireState(CameraState::kOpen, "start"); !ok) return ok;
  if (auto ok = doStart(); !ok) return ok;
  state_.store(CameraState::kStreaming, std::memory_order_release);
  return {};
}

Expected<void> Camera::trigger(std::uint64_t triggerId, bool projectorOn) {
  if (auto ok = requireState(CameraState::kStreaming, "trigger"); !ok) return ok;
  if (triggerId == 0) return fail(Errc::kInvalidArgument, "trigger id must be > 0");
  auto ok = doTrigger(triggerId, projectorOn);
  if (!ok && ok.error().code == Errc::kCamera) markLost();
  return ok;
}

Expected<Frame> Camera::grab(std::chrono::milliseconds timeout) {
  if (auto ok = requireState(CameraState::kStreaming, "grab"); !ok) return std::unexpected(ok.error());
  auto frame = doGrab(timeout);
  if (frame) {
    completed_.fetch_add(1, std::memory_order_relaxed);
  } else if (frame.error().code == Errc::kTimeout) {
    timeouts_.fetch_add(1, std::memory_order_relaxed);
  } else if (frame.error().code == Errc::kCamera) {
    markLost();
  }
  return frame;
}

Expected<void> Camera::stop() {
  const CameraState s = state();
  if (s == CameraState::kOpen || s == CameraState::kClosed) return {};
  doStop();
  state_.store(CameraState::kOpen, std::memory_order_release);
  return {};
}

void Camera::close() {
  if (state() == CameraState::kClosed) return;
  if (state() == CameraState::kStreaming || state() == CameraState::kLost) doStop();
  doClose();
  state_.store(CameraState::kClosed, std::memory_order_release);
}

Expected<void> Camera::reopen() {
  if (auto ok = requireState(CameraState::kLost, "reopen"); !ok && state() != CameraState::kLost) return ok;
  doStop();
  doClose();
  state_.store(CameraState::kClosed, std::memory_order_release);
  if (auto ok = doOpen(); !ok) {
    markLost();
    return ok;
  }
  if (auto ok = doStart(); !ok) {
    doClose();
    markLost();
    return ok;
  }
  reconnects_.fetch_add(1, std::memory_order_relaxed);
  state_.store(CameraState::kStreaming, std::memory_order_release);
  return {};
}

CameraStats Camera::stats() const {
  CameraStats s;
  s.completed = completed_.load(std::memory_order_relaxed);
  s.failed = failed_.load(std::memory_order_relaxed);
  s.timeouts = timeouts_.load(std::memory_order_relaxed);
  s.dropped = dropped_.load(std::memory_order_relaxed);
  s.reconnects = reconnects_.load(std::memory_order_relaxed);
  s.resent = resent_.load(std::memory_order_relaxed);
  s.underruns = underruns_.load(std::memory_order_relaxed);
  s.missingPackets = missingPackets_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace pv
