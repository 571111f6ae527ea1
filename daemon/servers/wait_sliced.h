#pragma once
// Waiting on the cell in slices, so that a stopping server can answer a waiting client
// instead of letting it wait out its timeout.

#include <algorithm>
#include <chrono>
#include <functional>

#include "common/error.h"

namespace pv {

inline constexpr std::chrono::milliseconds kWaitSlice{100};

// Calls call(slice) until it returns anything but kTimeout, the timeout is spent, or
// stopping() turns true (then the last kTimeout is returned; the caller tells it apart by
// asking stopping() again). The cell's waits consume nothing when they time out, so the
// slices add up to one wait of `timeout`.
template <class Call>
auto waitSliced(std::chrono::milliseconds timeout, const std::function<bool()>& stopping,
                Call&& call) -> decltype(call(timeout)) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    auto r = call(std::clamp(left, std::chrono::milliseconds(0), kWaitSlice));
    if (r || r.error().code != Errc::kTimeout || left <= kWaitSlice) return r;
    if (stopping && stopping()) return r;
  }
}

}  // namespace pv
