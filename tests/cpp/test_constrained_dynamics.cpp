#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "legstiff/constrained_dynamics.hpp"
#include "legstiff/error.hpp"
#include "legstiff/sample_models.hpp"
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

TEST(ConstrainedDynamics, MultipliersSatisfyTheConstraintAndDynamics) {
  PaperScene s;
  Data d(s.model);
  ContactData cd(s.model, s.stance);
  std::mt19937 rng(7);
  VectorX q, v;
  for (int i = 0; i < 10; ++i) {
    random_state(s.model, rng, s.q0, q, v, 0.2);
    const VectorX tau = VectorX::Random(6);
    ASSERT_TRUE(forward_dynamics(s.model, d, s.stance, &s.plane, cd, q, v, tau, Baumgarte{false, 0, 0}));
    // A qdd + dA v = 0 and M qdd + h_k = B tau + A^T lambda.
    EXPECT_LT((cd.A * cd.ddq + cd.dA_v).norm(), 1e-9);
    VectorX Btau = VectorX::Zero(9);
    Btau.tail(6) = tau;
    EXPECT_LT((d.M * cd.ddq + cd.h_k - Btau - cd.A.transpose() * cd.lambda).norm(), 1e-9);
    ASSERT_TRUE(compute_contact_maps(s.model, d, s.stance, cd));
    EXPECT_LT((cd.B1 * tau + cd.B2 - cd.lambda).norm(), 1e-9);
  }
}

TEST(ConstrainedDynamics, ForwardDynamicsMakesNoHeapAllocation) {
  PaperScene s;
  Data d(s.model);
  ContactData cd(s.model, s.stance);
  const VectorX v = VectorX::Constant(9, 0.1), tau = VectorX::Constant(6, 0.5);
  forward_dynamics(s.model, d, s.stance, &s.plane, cd, s.q0, v, tau);
  compute_contact_maps(s.model, d, s.stance, cd);
  AllocationGuard guard;
  forward_dynamics(s.model, d, s.stance, &s.plane, cd, s.q0, v, tau);
  compute_contact_maps(s.model, d, s.stance, cd);
  EXPECT_EQ(guard.count(), 0u);
}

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
