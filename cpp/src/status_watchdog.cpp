#include "legstiff/status_watchdog.hpp"

#include <algorithm>
#include <string>

#include "legstiff/error.hpp"

namespace legstiff {

const char* to_string(WatchdogTrip t) {
  switch (t) {
    case WatchdogTrip::None: return "none";
    case WatchdogTrip::UnsafeRun: return "unsafe_run";
    case WatchdogTrip::UnsafeShare: return "unsafe_share";
  }
  return "unknown";
}

StatusWatchdog::StatusWatchdog(const StatusWatchdogSettings& settings) : settings_(settings) {
  if (settings.max_unsafe_run < 1)
    throw Error("max_unsafe_run must be >= 1, got " + std::to_string(settings.max_unsafe_run));
  if (settings.window < 1) throw Error("window must be >= 1, got " + std::to_string(settings.window));
  if (settings.max_unsafe_in_window < 1 || settings.max_unsafe_in_window > settings.window)
    throw Error("max_unsafe_in_window must be in [1, window = " + std::to_string(settings.window) + "], got " +
                std::to_string(settings.max_unsafe_in_window));
  ring_.assign(settings.window, 0);
}

bool StatusWatchdog::step(Status status) noexcept {
  const unsigned char unsafe = holds_safe_torques(status);
  run_ = unsafe ? run_ + 1 : 0;
  in_window_ += unsafe - ring_[head_];
  ring_[head_] = unsafe;
  head_ = head_ + 1 == settings_.window ? 0 : head_ + 1;
  if (trip_ == WatchdogTrip::None) {
    if (run_ >= settings_.max_unsafe_run) trip_ = WatchdogTrip::UnsafeRun;
    else if (in_window_ >= settings_.max_unsafe_in_window) trip_ = WatchdogTrip::UnsafeShare;
  }
  return tripped();
}

void StatusWatchdog::reset() noexcept {
  std::fill(ring_.begin(), ring_.end(), 0);
  head_ = run_ = in_window_ = 0;
  trip_ = WatchdogTrip::None;
}

}  // namespace legstiff
