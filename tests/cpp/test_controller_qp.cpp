// Stage 3 of the controller (controller_qp.cpp): the reduced QP against the explicit form of (26).
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "legstiff/controller.hpp"
#include "legstiff/urdf.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

namespace {

using Case = ControllerCase;

std::vector<Case> cases() { return controller_cases(); }

}  // namespace

// The reduced QP (min |z|^2 over the rows alone, its rows from the reactions' response to z) against the explicit
// form of (26) that last_qp() reports, solved by a fresh eiquadprog: the same torques.
TEST(ControllerQP, ReducedQPGivesTheExplicitFormsSolution) {
  std::mt19937 rng(21);
  for (const Case& c : cases()) {
    int reduced = 0;
    for (double load_share : {0.75, 0.8, 0.85, 0.9}) {  // N_L as a share of the weight per foot: binds on a foot
      ControllerSettings s;
      s.friction_ratio = 0.5;
      s.min_normal_force = load_share * c.model.total_mass() * 9.81 / c.stance.size();
      if (c.model.name() == "paper_quadruped") s.min_normal_force = 10.0, s.friction_ratio = 0.15 + 0.1 * load_share;
      Controller ctrl(c.model, c.stance, c.plane, s);
      ControllerInput in(c.model);
      ControllerOutput out(c.model, c.stance);
      std::uniform_real_distribution<double> noise(-1.0, 1.0);
      for (int k = 0; k < 25; ++k) {
        in.q = c.q0;
        in.q_des = c.q0;
        for (int j = 0; j < c.model.nv(); ++j) in.v[j] = 0.01 * noise(rng), in.a_des[j] = 0.5 * noise(rng);
        const Status st = ctrl.update(in, out);
        const bool solved_qp = out.diagnostics.qp_iterations > 0 || out.diagnostics.warm_started;
        if (st != Status::Optimal || !solved_qp) continue;
        const DenseQP& qp = ctrl.last_qp();
        auto solver = make_eiquadprog_solver();
        solver->reserve(qp.n(), qp.n_eq(), qp.n_in());
        VectorX x = VectorX::Zero(qp.n());
        ASSERT_EQ(solver->solve(qp, x), QPStatus::Optimal) << c.model.name() << " " << k;
        EXPECT_LT((x - out.tau).norm(), 1e-7 * (1.0 + x.norm())) << c.model.name() << " " << k;
        EXPECT_LT((ctrl.last_qp_solution() - out.tau).norm(), 0.0 + 1e-300);
        if (reduced++ == 0) {  // the reduced path allocates nothing either
          AllocationGuard guard;
          const Status again = ctrl.update(in, out);
          EXPECT_EQ(guard.count(), 0u) << c.model.name();
          // The same input again: the last tick's active set answers it, as the warm start verifies.
          EXPECT_TRUE(again == Status::Optimal && out.diagnostics.warm_started);
          EXPECT_LT((ctrl.last_qp_solution() - x).norm(), 1e-7 * (1.0 + x.norm()));
        }
      }
    }
    EXPECT_GE(reduced, 5) << c.model.name();  // the reduced QP was reached, not only the candidate
  }
}
