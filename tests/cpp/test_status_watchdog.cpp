// The status watchdog: each rule trips on exactly the tick it names, the window forgets what slid out of it, and
// step() never allocates.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "alloc_counter.hpp"
#include "legstiff/error.hpp"
#include "legstiff/status_watchdog.hpp"

using namespace legstiff;
using legstiff_test::AllocationGuard;

namespace {

// The reference: both rules recounted from the whole history, with no ring buffer.
WatchdogTrip recount(const std::vector<bool>& unsafe, const StatusWatchdogSettings& s) {
  int run = 0;
  for (size_t k = 0; k < unsafe.size(); ++k) {
    run = unsafe[k] ? run + 1 : 0;
    int in_window = 0;
    for (size_t j = k + 1 > static_cast<size_t>(s.window) ? k + 1 - s.window : 0; j <= k; ++j) in_window += unsafe[j];
    if (run >= s.max_unsafe_run) return WatchdogTrip::UnsafeRun;
    if (in_window >= s.max_unsafe_in_window) return WatchdogTrip::UnsafeShare;
  }
  return WatchdogTrip::None;
}

}  // namespace

TEST(StatusWatchdog, AnUnsafeRunTripsOnItsLastTick) {
  StatusWatchdog w;  // 50 in a row, or 50 of the last 200
  for (int k = 0; k < 49; ++k) EXPECT_FALSE(w.step(k % 2 ? Status::Failed : Status::InvalidInput)) << k;
  EXPECT_EQ(w.unsafe_run(), 49);
  EXPECT_FALSE(w.step(Status::Optimal));
  EXPECT_EQ(w.unsafe_run(), 0);
  EXPECT_EQ(w.unsafe_in_window(), 49);
  w.reset();
  EXPECT_EQ(w.unsafe_in_window(), 0);
  for (int k = 0; k < 49; ++k) EXPECT_FALSE(w.step(Status::Failed));
  EXPECT_TRUE(w.step(Status::Failed));
  EXPECT_EQ(w.trip(), WatchdogTrip::UnsafeRun);
  EXPECT_TRUE(w.step(Status::Optimal)) << "it stays tripped until reset";
  EXPECT_EQ(w.trip(), WatchdogTrip::UnsafeRun);
  w.reset();
  EXPECT_FALSE(w.tripped());
  EXPECT_STREQ(to_string(WatchdogTrip::UnsafeRun), "unsafe_run");
}

TEST(StatusWatchdog, UnsafeTicksInterleavedWithRelaxedOnesTripTheShare) {
  // FAILED, RELAXED, FAILED, ...: no run is longer than one tick, and the 50th FAILED is tick 98 (from 0).
  StatusWatchdog w;
  int k = 0;
  for (; k < 1000 && !w.step(k % 2 ? Status::Relaxed : Status::Failed); ++k) {
  }
  EXPECT_EQ(k, 98);
  EXPECT_EQ(w.trip(), WatchdogTrip::UnsafeShare);
  EXPECT_EQ(w.unsafe_in_window(), 50);
  EXPECT_STREQ(to_string(WatchdogTrip::UnsafeShare), "unsafe_share");
}

TEST(StatusWatchdog, TheWindowForgetsWhatSlidOutOfIt) {
  // One unsafe tick in five is 40 per window: never tripped over 10,000 ticks, although 2,000 were unsafe.
  StatusWatchdog w;
  int unsafe = 0;
  for (int k = 0; k < 10000; ++k) {
    const bool bad = k % 5 == 0;
    unsafe += bad;
    ASSERT_FALSE(w.step(bad ? Status::Failed : Status::Unconstrained)) << k;
    ASSERT_LE(w.unsafe_in_window(), 40);
  }
  EXPECT_EQ(unsafe, 2000);
  EXPECT_EQ(w.unsafe_in_window(), 40);
}

TEST(StatusWatchdog, RandomHistoriesTripWhereARecountFromScratchDoes) {
  std::mt19937 rng(17);
  int tripped[3] = {0, 0, 0};
  for (int trial = 0; trial < 300; ++trial) {
    StatusWatchdogSettings s;
    s.max_unsafe_run = 1 + static_cast<int>(rng() % 12);
    s.window = 1 + static_cast<int>(rng() % 40);
    s.max_unsafe_in_window = 1 + static_cast<int>(rng() % s.window);
    const double p_unsafe = 0.05 + 0.6 * (rng() % 100) / 100.0;
    StatusWatchdog w(s);
    std::vector<bool> history;
    WatchdogTrip first = WatchdogTrip::None;
    int first_tick = -1;
    for (int k = 0; k < 120; ++k) {
      const bool bad = std::uniform_real_distribution<double>(0.0, 1.0)(rng) < p_unsafe;
      history.push_back(bad);
      const bool now = w.step(bad ? Status::Failed : Status::Relaxed);
      if (now && first_tick < 0) first_tick = k, first = w.trip();
      const WatchdogTrip ref = recount(history, s);
      ASSERT_EQ(now, ref != WatchdogTrip::None) << trial << " " << k;
      if (first_tick == k) ASSERT_EQ(first, ref) << trial << " " << k;
    }
    ++tripped[static_cast<int>(w.trip())];
  }
  // Both rules, and no trip at all, were reached.
  EXPECT_GT(tripped[0], 10);
  EXPECT_GT(tripped[1], 10);
  EXPECT_GT(tripped[2], 10);
}

TEST(StatusWatchdog, StepDoesNotAllocate) {
  StatusWatchdog w;
  AllocationGuard guard;
  for (int k = 0; k < 1000; ++k) w.step(static_cast<Status>(k % 5));
  w.reset();
  EXPECT_EQ(guard.count(), 0u);
}

TEST(StatusWatchdog, BadSettingsNameTheirField) {
  auto message = [](StatusWatchdogSettings s) {
    try {
      StatusWatchdog w(s);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  StatusWatchdogSettings s;
  s.max_unsafe_run = 0;
  EXPECT_NE(message(s).find("max_unsafe_run"), std::string::npos);
  s = {};
  s.window = 0;
  EXPECT_NE(message(s).find("window"), std::string::npos);
  s = {};
  s.max_unsafe_in_window = 201;
  EXPECT_NE(message(s).find("max_unsafe_in_window"), std::string::npos);
}
