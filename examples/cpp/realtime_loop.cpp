// A fixed-rate 1 kHz control loop to copy into a robot driver.
//
//   realtime_loop [--duration S] [--rate HZ] [--realtime] [--overreach] [--starve]
//
// Each tick, on an absolute deadline (clock_nanosleep, CLOCK_MONOTONIC): read the state from the plant,
// Controller::update(), act on its Status, write the torques. The C++ simulator stands in for the robot behind
// the Plant interface below; a driver implements the same two calls. A second thread hands the loop a new
// reference halfway through (Controller::set_reference is safe against the running loop), started at the loop's
// time of the handoff (TimeShiftedReference), so the arm moves on from where it is.
// --realtime asks for mlockall and SCHED_FIFO and says so when they are not permitted.
// --overreach hands over a reference that asks more of the arm than its torque limits give (as a hasty planner
// would): the controller answers RELAXED, the best torques within the limits, and the loop goes on.
// A StatusWatchdog stops the loop after 50 ms of FAILED or INVALID_INPUT ticks in a row, or when they make up a
// quarter of the last 200 ms (a driver would switch to its own safe mode there). --starve limits every joint to
// 0.3 N m, too little to hold the robot up, so that every tick is FAILED and the watchdog stops the loop.
// At the end it prints JSON: per status, update latency p50, p99, p99.9 and max; deadline misses; wake-up jitter;
// whether and why the watchdog stopped it. Exit status 0: every tick OPTIMAL (or RELAXED, with --overreach), no
// plant fault and no stop.
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "legstiff/controller.hpp"
#include "legstiff/status_watchdog.hpp"
#include "legstiff/sample_models.hpp"
#include "legstiff/simulator.hpp"

namespace {

using namespace legstiff;

// What the loop needs from a robot: a state to read and torques to write. Both must be real-time safe.
class Plant {
 public:
  virtual ~Plant() = default;
  virtual bool read_state(VectorX& q, VectorX& v) noexcept = 0;  // false: no fresh state this tick
  virtual bool write_torques(const VectorX& tau) noexcept = 0;    // false: the actuators refused
};

// The simulator as the robot: each write holds the torques for one control period.
class SimulatedPlant final : public Plant {
 public:
  SimulatedPlant(Simulator& sim) : sim_(sim) {}
  bool read_state(VectorX& q, VectorX& v) noexcept override {
    q = sim_.q();
    v = sim_.v();
    return true;
  }
  bool write_torques(const VectorX& tau) noexcept override {
    return sim_.advance(tau) == SimulationStatus::Completed;
  }

 private:
  Simulator& sim_;
};

double seconds(const timespec& a, const timespec& b) { return (b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec); }

void add_ns(timespec& t, long ns) {
  t.tv_nsec += ns;
  while (t.tv_nsec >= 1000000000L) t.tv_nsec -= 1000000000L, ++t.tv_sec;
}

// Latencies are stored in preallocated buffers, one per status; sorted only after the loop.
struct Samples {
  std::vector<double> us;
  std::size_t n = 0;
  void add(double x) {
    if (n < us.size()) us[n++] = x;
  }
  std::string json() {
    std::sort(us.begin(), us.begin() + n);
    auto q = [&](double p) { return n ? us[static_cast<std::size_t>(p * (n - 1))] : 0.0; };
    char buf[256];
    std::snprintf(buf, sizeof buf, "{\"count\": %zu, \"p50_us\": %.2f, \"p99_us\": %.2f, \"p999_us\": %.2f, \"max_us\": %.2f}",
                  n, q(0.5), q(0.99), q(0.999), n ? us[n - 1] : 0.0);
    return buf;
  }
};

void try_realtime() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    std::fprintf(stderr, "realtime_loop: mlockall not permitted (%s); memory may page\n", std::strerror(errno));
  sched_param p{};
  p.sched_priority = 80;
  if (sched_setscheduler(0, SCHED_FIFO, &p) != 0)
    std::fprintf(stderr, "realtime_loop: SCHED_FIFO not permitted (%s); running at normal priority\n",
                 std::strerror(errno));
}

}  // namespace

int main(int argc, char** argv) {
  double duration = 10.0, rate = 1000.0;
  bool realtime = false, overreach = false, starve = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--duration" && i + 1 < argc) duration = std::atof(argv[++i]);
    else if (a == "--rate" && i + 1 < argc) rate = std::atof(argv[++i]);
    else if (a == "--realtime") realtime = true;
    else if (a == "--overreach") overreach = true;
    else if (a == "--starve") starve = true;
    else {
      std::fprintf(stderr, "usage: realtime_loop [--duration S] [--rate HZ] [--realtime] [--overreach] [--starve]\n");
      return 2;
    }
  }
  if (!(duration > 0.0) || !(rate > 0.0)) {
    std::fprintf(stderr, "realtime_loop: --duration and --rate must be positive\n");
    return 2;
  }

  // Set-up: everything is built and allocated here, before the loop.
  // One robot, shared by the controller, the simulator and the references (none holds a copy).
  const ModelPtr robot = std::make_shared<const Model>(paper_quadruped());
  const Model& model = *robot;
  const VectorX q0 = paper_quadruped_q0();
  const Stance stance = Stance::at_configuration(model, q0, {"E", "F"});
  Data data(model);
  forward_kinematics(model, data, q0);
  const Vector3 n(-0.8660254037844387, -0.5, 0.0);
  const CompliantPlane plane(model, "D", get_frame_placement(model, data, model.frame_id("D")).p, n, 1000.0);
  ControllerSettings settings;
  if (starve) {
    settings.tau_min = VectorX::Constant(model.na(), -0.3);
    settings.tau_max = VectorX::Constant(model.na(), 0.3);
  }
  Controller controller(robot, stance, plane, settings);
  VectorX qf = q0;
  qf[8] += 0.05;
  controller.set_reference(std::make_shared<PolynomialTrajectory>(robot, q0, qf, 0.6));
  SimulationSettings sim_settings;
  sim_settings.control_rate = rate;
  sim_settings.time_step = std::min(1e-3, 1.0 / rate);
  Simulator sim(robot, stance, plane, sim_settings);
  sim.reset(q0, VectorX::Zero(model.nv()));
  SimulatedPlant plant(sim);

  const long ticks = static_cast<long>(duration * rate);
  const long period_ns = static_cast<long>(1e9 / rate);
  ControllerInput in(model);
  ControllerOutput out(model, stance);
  Samples by_status[5], jitter;
  for (Samples& s : by_status) s.us.assign(ticks, 0.0);
  jitter.us.assign(ticks, 0.0);
  long misses = 0, plant_faults = 0, counts[5] = {0, 0, 0, 0, 0};
  double t = 0.0;
  std::atomic<double> loop_time{0.0};  // t, for the planner thread

  // The reference handoff: another thread publishes a new target while the loop runs. The loop samples references
  // at its own time t, so the new one starts a tick after the handoff instead of at t = 0, long past.
  std::thread planner([&] {
    std::this_thread::sleep_for(std::chrono::duration<double>(duration / 2));
    VectorX q_back = qf;
    q_back[8] -= 0.03;
    if (overreach) q_back.tail(2).array() -= 0.1;  // in 0.1 s: 120 rad/s^2 at the start, beyond +-10 N m
    const auto back = std::make_shared<PolynomialTrajectory>(robot, qf, q_back, overreach ? 0.1 : 0.6);
    controller.set_reference(std::make_shared<TimeShiftedReference>(back, loop_time.load() + 1.0 / rate));
  });

  if (realtime) try_realtime();
  StatusWatchdogSettings watch;
  watch.max_unsafe_run = std::max(1, static_cast<int>(0.05 * rate));  // 50 ms in a row
  watch.window = std::max(1, static_cast<int>(0.2 * rate));            // or a quarter of 200 ms
  watch.max_unsafe_in_window = std::max(1, watch.window / 4);
  StatusWatchdog watchdog(watch);
  bool stopped = false;
  timespec next{}, now{}, t_start{}, t_end{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  for (long k = 0; k < ticks && !stopped; ++k) {
    add_ns(next, period_ns);
    clock_gettime(CLOCK_MONOTONIC, &t_start);
    if (plant.read_state(in.q, in.v)) {
      // The loop tracks the reference through compute(); update() is what compute() calls.
      const Status s = controller.compute(t, in.q, in.v, out.tau);
      clock_gettime(CLOCK_MONOTONIC, &t_end);
      by_status[static_cast<int>(s)].add(1e6 * seconds(t_start, t_end));
      ++counts[static_cast<int>(s)];
      // Act on the status. OPTIMAL and RELAXED torques are within the limits and keep the feet's rows (RELAXED
      // gives up tracking, not the contacts). FAILED and INVALID_INPUT carry the documented safe torques, which
      // are for a moment, not for good: the watchdog ends the loop when they last.
      if (watchdog.step(s)) {
        std::fprintf(stderr, "realtime_loop: watchdog (%s): %d unsafe ticks in a row, %d of the last %d; stopping "
                     "at t = %.3f s\n", to_string(watchdog.trip()), watchdog.unsafe_run(), watchdog.unsafe_in_window(),
                     watch.window, t);
        stopped = true;
      }
      if (!plant.write_torques(out.tau)) {
        std::fprintf(stderr, "realtime_loop: the plant refused the torques at t = %.3f s\n", t);
        ++plant_faults;
        stopped = true;
      }
    } else {
      ++plant_faults;  // no fresh state: nothing written, the actuators hold the last torques
    }
    t += 1.0 / rate;
    loop_time.store(t, std::memory_order_relaxed);
    clock_gettime(CLOCK_MONOTONIC, &now);
    if (seconds(next, now) > 0.0) {
      ++misses;  // late: skip the sleep, keep the absolute schedule
    } else {
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr) == EINTR) {
      }
    }
    clock_gettime(CLOCK_MONOTONIC, &now);
    jitter.add(1e6 * std::max(0.0, seconds(next, now)));
  }
  planner.join();

  std::printf("{\n  \"rate_hz\": %.1f,\n  \"ticks\": %ld,\n  \"deadline_misses\": %ld,\n  \"plant_faults\": %ld,\n",
              rate, ticks, misses, plant_faults);
  std::printf("  \"stopped_by_watchdog\": %s,\n  \"watchdog_trip\": \"%s\",\n", watchdog.tripped() ? "true" : "false",
              to_string(watchdog.trip()));
  std::printf("  \"wakeup_jitter\": %s,\n  \"update_latency\": {", jitter.json().c_str());
  bool first = true;
  for (int s = 0; s < 5; ++s) {
    if (!counts[s]) continue;
    std::printf("%s\n    \"%s\": %s", first ? "" : ",", to_string(static_cast<Status>(s)), by_status[s].json().c_str());
    first = false;
  }
  const double err = (sim.contact_data().r_D - plane.point()).norm();
  std::printf("\n  },\n  \"final_plane_force_N\": %.4f,\n  \"final_distance_from_plane_point_m\": %.6f\n}\n",
              sim.contact_data().plane_force, err);
  const long good = counts[static_cast<int>(Status::Optimal)] + (overreach ? counts[static_cast<int>(Status::Relaxed)] : 0);
  return !stopped && plant_faults == 0 && good == ticks ? 0 : 1;
}
