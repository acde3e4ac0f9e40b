// The RK4 simulator: holding still holds still (closure kept), stepping by hand with reset()/advance() reproduces
// run(), and bad settings are rejected.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "legstiff/controller.hpp"
#include "legstiff/sample_models.hpp"
#include "legstiff/error.hpp"
#include "legstiff/simulator.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

namespace {

class ConstantTorque : public TorqueController {
 public:
  explicit ConstantTorque(const VectorX& tau) : tau_(tau) {}
  Status compute(double, const VectorX&, const VectorX&, VectorX& tau) noexcept override {
    tau = tau_;
    return Status::Optimal;
  }

 private:
  VectorX tau_;
};

}  // namespace

TEST(Simulator, RunMakesNoHeapAllocation) {
  PaperScene s;
  SimulationSettings set;
  set.duration = 0.1;
  set.stop_on_contact_loss = false;  // unpowered, the feet slide at once; the run goes on to count allocations
  Simulator sim(s.model, s.stance, s.plane, set);
  ConstantTorque c(VectorX::Zero(6));
  const VectorX v0 = VectorX::Zero(9);
  sim.run(s.q0, v0, c);
  AllocationGuard guard;
  const SimulationLog& log = sim.run(s.q0, v0, c);
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_EQ(log.samples, 21);
}

// An unpowered robot's feet slide at once: the run says CONTACT_LOST there, not COMPLETED.
TEST(Simulator, ReportsContactLossInsteadOfCompleting) {
  PaperScene s;
  Simulator sim(s.model, s.stance, s.plane);
  ConstantTorque c(VectorX::Zero(6));
  const SimulationLog& log = sim.run(s.q0, VectorX::Zero(9), c);
  EXPECT_EQ(log.status, SimulationStatus::ContactLost);
  ASSERT_GE(log.samples, 1);
  EXPECT_TRUE(log.slip.row(log.samples - 1).any() || log.lift_off.row(log.samples - 1).any());
  EXPECT_LT(log.samples, 5);
}

// Between control samples the forces are tracked at every RK4 step, and they differ from the samples' values.
TEST(Simulator, TracksForcesAtEveryStep) {
  PaperScene s;
  SimulationSettings set;
  set.duration = 0.1;
  set.control_rate = 50.0;  // 20 ms held: the forces drift between samples
  set.stop_on_contact_loss = false;
  Simulator sim(s.model, s.stance, s.plane, set);
  ConstantTorque c(VectorX::Zero(6));
  const SimulationLog& log = sim.run(s.q0, VectorX::Zero(9), c);
  ASSERT_EQ(log.samples, 6);
  ASSERT_GT(sim.substeps(), 1);
  bool differs = false;
  for (int k = 0; k < log.samples; ++k)
    for (int i = 0; i < 2; ++i) {
      EXPECT_LE(log.min_normal_force_step(k, i), log.normal_force(k, i));
      EXPECT_GE(log.max_friction_ratio_step(k, i), std::abs(log.friction_ratio(k, i)));
      differs |= log.min_normal_force_step(k, i) < log.normal_force(k, i) - 1e-6;
    }
  EXPECT_TRUE(differs);
}

TEST(Simulator, RejectsBadSettings) {
  PaperScene s;
  SimulationSettings set;
  set.control_rate = -1.0;
  EXPECT_THROW(Simulator(s.model, s.stance, s.plane, set), Error);
  set = SimulationSettings();
  set.time_step = 0.01;
  EXPECT_THROW(Simulator(s.model, s.stance, s.plane, set), Error);
  EXPECT_THROW(Stance(s.model, {}), Error);
  EXPECT_THROW(CompliantPlane(s.model, "D", Vector3::Zero(), Vector3::UnitX(), -5.0), Error);
}

TEST(Simulator, StepByHandReproducesRun) {
  const PaperScene s;
  const CompliantPlane plane = paper_plane(s.model, s.q0, 0.005);
  SimulationSettings ss;
  ss.duration = 0.2;
  Controller a(s.model, s.stance, plane), b(s.model, s.stance, plane);
  VectorX qf = s.q0;
  qf.tail(2).array() += 0.05;
  auto ref = std::make_shared<PolynomialTrajectory>(s.model, s.q0, qf, 0.2);
  a.set_reference(ref);
  b.set_reference(ref);
  Simulator run_sim(s.model, s.stance, plane, ss);
  const SimulationLog& log = run_sim.run(s.q0, VectorX::Zero(s.model.nv()), a);
  ASSERT_EQ(log.status, SimulationStatus::Completed);
  Simulator hand(s.model, s.stance, plane, ss);
  hand.reset(s.q0, VectorX::Zero(s.model.nv()));
  VectorX tau(s.model.na());
  const double period = 1.0 / ss.control_rate;
  for (int k = 0; k + 1 < log.samples; ++k) {
    b.compute(k * period, hand.q(), hand.v(), tau);
    ASSERT_EQ(hand.advance(tau), SimulationStatus::Completed);
  }
  EXPECT_LT((hand.q() - log.q.row(log.samples - 1).transpose()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(log.closure_residual.head(log.samples).maxCoeff(), 1e-8);
}
