// A watchdog over the controller's statuses, for a fixed-rate loop. FAILED and INVALID_INPUT carry safe torques
// that are meant for a moment: it trips when such ticks last too long in a row, or when they make up too many of a
// sliding window. The second rule catches unsafe ticks interleaved with RELAXED ones, where no run lasts long in a
// row although the robot has not been tracking for a while. Allocation-free after construction.
#pragma once

#include <vector>

#include "legstiff/status.hpp"

namespace legstiff {

struct StatusWatchdogSettings {
  int max_unsafe_run = 50;        // unsafe ticks in a row that trip it (50 ms at 1 kHz), >= 1
  int window = 200;               // ticks in the sliding window (200 ms at 1 kHz), >= 1
  int max_unsafe_in_window = 50;  // unsafe ticks within the window that trip it, in [1, window]
};

enum class WatchdogTrip : int {
  None = 0,         // not tripped
  UnsafeRun = 1,    // max_unsafe_run unsafe ticks in a row
  UnsafeShare = 2,  // max_unsafe_in_window unsafe ticks in the last `window`
};

const char* to_string(WatchdogTrip t);

class StatusWatchdog {
 public:
  // Throws Error naming the field when a setting is out of range.
  explicit StatusWatchdog(const StatusWatchdogSettings& settings = {});

  // Records one tick's status. True once tripped, and from then on until reset(): the loop is to stop, or to hand
  // over to the driver's own safe mode. FAILED and INVALID_INPUT are unsafe; every other status is not.
  bool step(Status status) noexcept;
  void reset() noexcept;  // forgets every tick

  bool tripped() const noexcept { return trip_ != WatchdogTrip::None; }
  WatchdogTrip trip() const noexcept { return trip_; }              // the rule that tripped it first
  int unsafe_run() const noexcept { return run_; }                   // unsafe ticks in a row, up to the last
  int unsafe_in_window() const noexcept { return in_window_; }       // unsafe ticks among the last `window`
  const StatusWatchdogSettings& settings() const noexcept { return settings_; }

 private:
  StatusWatchdogSettings settings_;
  std::vector<unsigned char> ring_;  // per tick of the window: 1 when unsafe
  int head_ = 0, run_ = 0, in_window_ = 0;
  WatchdogTrip trip_ = WatchdogTrip::None;
};

}  // namespace legstiff
