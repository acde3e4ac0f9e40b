// Stage 3 of the controller (controller_qp.cpp): the reduced QP against the explicit form of (26).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>

#include "alloc_counter.hpp"
#include "legstiff/controller.hpp"
#include "legstiff/simulator.hpp"
#include "legstiff/trajectory.hpp"
#include "legstiff/urdf.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

namespace {

using Case = ControllerCase;

std::vector<Case> qp_cases() { return controller_cases(); }

}  // namespace

// The reduced QP (min |z|^2 over the rows alone, its rows from the reactions' response to z) against the explicit
// form of (26) that last_qp() reports, solved by a fresh eiquadprog: the same torques.
TEST(ControllerQP, ReducedQPGivesTheExplicitFormsSolution) {
  std::mt19937 rng(21);
  for (const Case& c : qp_cases()) {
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

// The reduced QP's rows form M^-1 A^T, and a tick that goes on to pose (26) reuses it for the maps of (15): along a
// moving state those are each tick's own, as a fresh compute_contact_maps at the tick's state gives them. Both
// orders are reached: reduced QP then (26) (OPTIMAL with the reduced QP solved, and RELAXED without a certificate),
// and (26) alone (the candidate answered, then last_qp() poses it).
TEST(ControllerQP, EachTicksReactionMapsAreItsOwnState) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> noise(-1.0, 1.0);
  for (const Case& c : qp_cases()) {
    int after_reduced = 0, relaxed_after_reduced = 0, alone = 0;
    const bool paper = c.model.name() == "paper_quadruped";
    for (int level = 0; level < 3; ++level) {  // rows slack, binding, and past what the stance can give
      ControllerSettings s;
      s.reuse_certificate = false;  // every RELAXED tick tries the reduced QP first
      s.friction_ratio = paper ? std::array<double, 3>{0.5, 0.2, 0.02}[level] : 0.5;
      const double load_share = paper ? 0.0 : std::array<double, 3>{0.3, 0.75, 1.2}[level];
      s.min_normal_force = paper ? 10.0 : load_share * c.model.total_mass() * 9.81 / c.stance.size();
      Controller ctrl(c.model, c.stance, c.plane, s);
      ControllerInput in(c.model);
      ControllerOutput out(c.model, c.stance);
      Data d(c.model);
      ContactData ref(c.model, c.stance);
      for (int k = 0; k < 30; ++k) {
        // Near the stance: the joints a few thousandths of a radian off q0 (on their manifold), small velocities.
        VectorX step(c.model.na());
        for (int j = 0; j < c.model.na(); ++j) step[j] = 0.005 * noise(rng);
        legstiff::detail::integrate_joints(c.model, c.q0.data(), step.data(), in.q.data());
        for (int j = 0; j < c.model.nv(); ++j) in.v[j] = 0.01 * noise(rng);
        in.q_des = c.q0;
        for (int j = 0; j < c.model.nv(); ++j) in.a_des[j] = 0.5 * noise(rng);
        const Status st = ctrl.update(in, out);
        const bool reduced = out.diagnostics.qp_iterations > 0 || out.diagnostics.warm_started;
        if (st == Status::Optimal && !reduced) ++alone;
        else if (st == Status::Optimal) ++after_reduced;
        else if (st == Status::Relaxed && !out.diagnostics.certified_infeasible) ++relaxed_after_reduced;
        else continue;
        const ContactData& cd = ctrl.contact_data();
        compute_all_terms(c.model, d, in.q, in.v);
        compute_constraint_terms(c.model, d, c.stance, &c.plane, ref);
        ASSERT_TRUE(compute_contact_maps(c.model, d, c.stance, ref));
        EXPECT_LT((cd.force_from_torque - ref.force_from_torque).norm(), 1e-9 * (1.0 + ref.force_from_torque.norm()))
            << c.model.name() << " " << k;
        EXPECT_LT((cd.force_bias - ref.force_bias).norm(), 1e-9 * (1.0 + ref.force_bias.norm()))
            << c.model.name() << " " << k;
      }
    }
    EXPECT_GE(after_reduced, 3) << c.model.name();
    EXPECT_GE(relaxed_after_reduced, 3) << c.model.name();
    EXPECT_GE(alone, 3) << c.model.name();
    std::printf("%s: %d after the reduced QP, %d RELAXED after it, %d candidate\n", c.model.name().c_str(),
                after_reduced, relaxed_after_reduced, alone);
  }
}

// The warm start changes how the answer is found, not the answer: along a moving state whose desired acceleration
// swings past what the limits allow, a warm-started controller and a cold one reach the same statuses, and the
// same torques when OPTIMAL. A RELAXED QP's tau is fixed only to about sqrt(2 eps objective) by its 1e6 slack
// weight, so there the warm answer must be feasible and its objective no worse than eiquadprog's.
TEST(ControllerQP, WarmStartGivesTheColdControllersAnswersAlongAMovingState) {
  for (const Case& c : qp_cases()) {
    ControllerSettings cold_settings;
    cold_settings.friction_ratio = 0.5;
    // N_L at 80% of each foot's share of the weight: rows bind and the OPTIMAL ticks solve a QP.
    cold_settings.min_normal_force = 0.8 * c.model.total_mass() * 9.81 / c.stance.size();
    if (c.model.name() == "paper_quadruped") cold_settings.min_normal_force = 10.0, cold_settings.friction_ratio = 0.2;
    cold_settings.warm_start = false;
    ControllerSettings warm_settings = cold_settings;
    warm_settings.warm_start = true;
    Controller warm(c.model, c.stance, c.plane, warm_settings), cold(c.model, c.stance, c.plane, cold_settings);
    ControllerInput in(c.model);
    ControllerOutput out_warm(c.model, c.stance), out_cold(c.model, c.stance);
    int warm_optimal = 0, warm_relaxed = 0, relaxed = 0, relaxed_tau_differs = 0;
    for (int k = 0; k < 400; ++k) {
      in.q = c.q0;
      in.q.tail(2).array() += 0.02 * std::sin(0.01 * k);  // the arm's last joints: the feet stay on their anchors
      in.q_des = c.q0;
      in.v.tail(2).setConstant(0.05 * std::cos(0.01 * k));
      // 0.1 to 2e3 on a log scale: OPTIMAL for the small part of the swing, RELAXED past what the limits allow.
      in.a_des.tail(c.model.na()).setConstant(std::pow(10.0, -1.0 + 2.15 * (1.0 - std::cos(0.02 * k))));
      const Status sw = warm.update(in, out_warm), sc = cold.update(in, out_cold);
      ASSERT_EQ(sw, sc) << c.model.name() << " tick " << k;
      EXPECT_FALSE(out_cold.diagnostics.warm_started);
      const bool same_tau = (out_warm.tau - out_cold.tau).norm() < 1e-6 * (1.0 + out_cold.tau.norm());
      if (sw == Status::Optimal) EXPECT_TRUE(same_tau) << c.model.name() << " " << k;
      if (sw == Status::Relaxed) {
        ++relaxed;
        relaxed_tau_differs += !same_tau;
        const DenseQP& qp = warm.last_qp();
        const VectorX& xw = warm.last_qp_solution();
        const VectorX& xc = cold.last_qp_solution();
        auto objective = [&](const VectorX& x) { return 0.5 * x.dot(qp.H * x) + qp.g.dot(x); };
        EXPECT_LE(objective(xw), objective(xc) + 1e-10 * std::abs(objective(xc))) << c.model.name() << " " << k;
        const double scale = 1.0 + out_warm.tau.lpNorm<Eigen::Infinity>();
        EXPECT_LT((qp.CE * xw + qp.ce0).lpNorm<Eigen::Infinity>(), 1e-8 * scale) << c.model.name() << " " << k;
        EXPECT_GT((qp.CI * xw + qp.ci0).minCoeff(), -1e-8 * scale) << c.model.name() << " " << k;
      }
      if (out_warm.diagnostics.warm_started) (sw == Status::Relaxed ? warm_relaxed : warm_optimal)++;
    }
    // Both paths were reached and answered warm (the OPTIMAL one only where a QP was solved, not the candidate).
    EXPECT_GT(relaxed, 50) << c.model.name();
    EXPECT_GT(warm_relaxed, relaxed / 2) << c.model.name();
    EXPECT_GT(warm_optimal, 0) << c.model.name();
    std::printf("%s: %d RELAXED, %d of them warm, %d with tau off eiquadprog's by > 1e-6; %d OPTIMAL QPs warm\n",
                c.model.name().c_str(), relaxed, warm_relaxed, relaxed_tau_differs, warm_optimal);
  }
}

// After a FAILED tick the controller tries the relaxed exact rows before anything else (one infeasible solve, not
// three, while it stays FAILED). Along speeds that go in and out of what the torque limits can hold, each tick must give
// what a fresh controller gives on that input alone: the same status, torques and margins_dropped.
TEST(ControllerQP, AfterAFailedTickTheAnswersAreAFreshControllers) {
  for (const Case& c : qp_cases()) for (const double margin : {0.02, 0.0}) {
    ControllerInput in(c.model);
    ControllerOutput out(c.model, c.stance), fresh_out(c.model, c.stance);
    in.q = c.q0;
    in.q_des = c.q0;
    Controller unlimited(c.model, c.stance, c.plane);
    unlimited.update(in, out);
    // Limits 20% above the standing torques: held at rest, not at 10 rad/s on every joint (Coriolis terms).
    ControllerSettings s;
    s.warm_start = false;  // the reordering alone: the same solver calls as a fresh controller's
    s.bound_margin = margin;
    const double hold = out.tau.lpNorm<Eigen::Infinity>();
    s.tau_min = VectorX::Constant(c.model.na(), -1.2 * hold);
    s.tau_max = VectorX::Constant(c.model.na(), 1.2 * hold);
    Controller ctrl(c.model, c.stance, c.plane, s);
    std::vector<Status> seen;
    int dropped = 0, by_bounds = 0;
    std::vector<double> speeds{0.0, 30.0, 0.0};
    for (double v = 3.0; v < 10.0; v += 0.25) speeds.insert(speeds.end(), {10.0, v});  // across the edge, from FAILED
    for (int k = 0; k < 3; ++k) speeds.insert(speeds.end(), {10.0, 0.0});              // and back to rest
    for (double speed : speeds) {
      in.v.setConstant(speed);
      const Status st = ctrl.update(in, out);
      Controller fresh(c.model, c.stance, c.plane, s);
      ASSERT_EQ(st, fresh.update(in, fresh_out)) << c.model.name() << " at " << speed;
      EXPECT_LT((out.tau - fresh_out.tau).norm(), 1e-12 * (1.0 + out.tau.norm())) << c.model.name() << " " << speed;
      EXPECT_EQ(out.diagnostics.margins_dropped, fresh_out.diagnostics.margins_dropped) << speed;
      EXPECT_EQ(ctrl.last_qp_relaxed(), fresh.last_qp_relaxed()) << c.model.name() << " " << speed;
      EXPECT_EQ(out.diagnostics.slack_norm, fresh_out.diagnostics.slack_norm) << c.model.name() << " " << speed;
      EXPECT_EQ(out.diagnostics.binding_family, fresh_out.diagnostics.binding_family) << speed;
      // Without margins, the exact relaxed QP solved first is the one a recovery ends with: solved once, so the
      // solves add up to a fresh controller's (who tries it last).
      if (margin == 0.0 && !seen.empty() && seen.back() == Status::Failed && st == Status::Relaxed)
        EXPECT_EQ(out.diagnostics.qp_iterations, fresh_out.diagnostics.qp_iterations) << c.model.name() << " " << speed;
      seen.push_back(st);
      dropped += out.diagnostics.margins_dropped;
      if (st == Status::Failed && out.diagnostics.qp_iterations == 0) {
        EXPECT_TRUE(out.diagnostics.certified_infeasible) << "no solve, so the certificate answered";
        ++by_bounds;
      }
    }
    int failed_twice = 0, recovered = 0, optimal_after = 0;
    for (std::size_t k = 1; k < seen.size(); ++k) {
      failed_twice += seen[k - 1] == Status::Failed && seen[k] == Status::Failed;
      recovered += seen[k - 1] == Status::Failed && seen[k] == Status::Relaxed;
      optimal_after += seen[k - 1] == Status::Failed && seen[k] == Status::Optimal;
    }
    EXPECT_GE(failed_twice, 10) << c.model.name();  // the shortcut was taken
    EXPECT_GE(recovered, 5) << c.model.name();      // and left, to RELAXED through the margined rows
    EXPECT_GE(optimal_after, 3) << c.model.name();  // and to OPTIMAL
    std::printf("%s, margin %.2f: %d FAILED after FAILED, %d FAILED ticks certified by the torque box alone, %d "
                "RELAXED and %d OPTIMAL after FAILED, %d with the margins dropped\n",
                c.model.name().c_str(), margin, failed_twice, by_bounds, recovered, optimal_after, dropped);
  }
}

// A stance no torque within the limits can hold (1 kN on every foot from +-1e-3 N m): after the first FAILED tick
// the bound propagation over the torque box answers FAILED with no QP solved. Its certificate is checked against
// eiquadprog, which must find that very QP infeasible, and the output is the safe one, as a fresh controller's.
TEST(ControllerQP, ContactRowsNoTorqueWithinTheLimitsMeetsGiveFailedWithoutASolve) {
  for (const Case& c : qp_cases()) {
    ControllerSettings s;
    s.min_normal_force = 1000.0;
    s.tau_min = VectorX::Constant(c.model.na(), -1e-3);
    s.tau_max = VectorX::Constant(c.model.na(), 1e-3);
    Controller ctrl(c.model, c.stance, c.plane, s), fresh(c.model, c.stance, c.plane, s);
    ControllerInput in(c.model);
    ControllerOutput out(c.model, c.stance), fresh_out(c.model, c.stance);
    in.q = c.q0;
    in.q_des = c.q0;
    ASSERT_EQ(ctrl.update(in, out), Status::Failed) << c.model.name();
    in.v.setConstant(0.01);
    ASSERT_EQ(ctrl.update(in, out), Status::Failed) << c.model.name();
    EXPECT_EQ(out.diagnostics.qp_iterations, 0) << c.model.name() << ": the certificate, not a solver, answered";
    ASSERT_TRUE(ctrl.last_qp_relaxed());
    const DenseQP qp = ctrl.last_qp();
    VectorX x(qp.n());
    auto cold = make_eiquadprog_solver();
    cold->reserve(qp.n(), qp.n_eq(), qp.n_in());
    EXPECT_NE(cold->solve(qp, x), QPStatus::Optimal) << c.model.name();
    ASSERT_EQ(fresh.update(in, fresh_out), Status::Failed);
    EXPECT_GT(fresh_out.diagnostics.qp_iterations, 0) << "a fresh controller solves the relaxed QP with margins first";
    EXPECT_EQ(out.tau, fresh_out.tau) << c.model.name();
    EXPECT_TRUE(out.tau.allFinite());
  }
}

namespace {

// The certificate, recomputed row by row: for each row of B^ tau = rhs, whether it misses rhs by more than `gap`
// (relative) for every tau within [lo, hi] on the bounded joints, and whether it enters a joint without limits
// (which reaches every value, so such a row is never out of reach).
struct TrackingReach {
  std::vector<bool> missed, enters_unbounded;
  bool certified() const {  // some row out of reach
    for (size_t i = 0; i < missed.size(); ++i)
      if (missed[i] && !enters_unbounded[i]) return true;
    return false;
  }
  bool saved_by_an_unbounded_joint() const {  // some row missed on the bounded joints, entering an unbounded one
    for (size_t i = 0; i < missed.size(); ++i)
      if (missed[i] && enters_unbounded[i]) return true;
    return false;
  }
};

TrackingReach tracking_reach(const MatrixX& B, const VectorX& rhs, const VectorX& lo, const VectorX& hi, double gap) {
  TrackingReach r{std::vector<bool>(B.rows()), std::vector<bool>(B.rows())};
  for (Eigen::Index i = 0; i < B.rows(); ++i) {
    double row_min = 0.0, row_max = 0.0, scale = 1.0 + std::abs(rhs[i]);
    for (Eigen::Index j = 0; j < B.cols(); ++j) {
      if (!std::isfinite(lo[j]) || !std::isfinite(hi[j])) {
        r.enters_unbounded[i] = r.enters_unbounded[i] || B(i, j) != 0.0;
        continue;  // 0 x inf is not taken
      }
      row_min += std::min(B(i, j) * lo[j], B(i, j) * hi[j]);
      row_max += std::max(B(i, j) * lo[j], B(i, j) * hi[j]);
      scale += std::abs(B(i, j)) * std::max(std::abs(lo[j]), std::abs(hi[j]));
    }
    r.missed[i] = rhs[i] > row_max + gap * scale || rhs[i] < row_min - gap * scale;
  }
  return r;
}

}  // namespace

// A tracking equality B^ tau = rhs that no tau within the limits meets makes (26) infeasible whatever the
// contacts, so the update goes straight to the relaxed QP. Along a sweep of desired accelerations, from what the
// limits allow to far past it: wherever the certificate answered, it is recomputed here, a cold eiquadprog finds
// (26) infeasible, and the torques are the relaxed QP's optimum as a cold eiquadprog finds it. RELAXED ticks the
// certificate leaves to the solvers (contact rows that bind) are reached too.
TEST(ControllerQP, TrackingOutOfTheTorqueLimitsGoesStraightToTheRelaxedQP) {
  std::mt19937 rng(33);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (const Case& c : qp_cases()) {
    int certified = 0, relaxed_by_solver = 0;
    for (double share : {0.0, 1.2}) {  // N_L per foot as a share of the weight per foot: 1.2 binds on the sum
      ControllerSettings s;
      s.friction_ratio = 0.5;
      if (share > 0.0) s.min_normal_force = share * c.model.total_mass() * 9.81 / c.stance.size();
      Controller ctrl(c.model, c.stance, c.plane, s);
      ControllerInput in(c.model);
      ControllerOutput out(c.model, c.stance);
      in.q = c.q0;
      in.q_des = c.q0;
      for (int k = 0; k < 24; ++k) {
        const double scale = std::pow(10.0, -1.0 + 5.0 * k / 23.0);  // 0.1 to 1e4 rad/s^2
        for (int j = 0; j < c.model.nv(); ++j) in.a_des[j] = scale * unit(rng), in.v[j] = 0.01 * unit(rng);
        const Status st = ctrl.update(in, out);
        ASSERT_TRUE(out.tau.allFinite());
        const bool out_of_reach =
            tracking_reach(ctrl.projected_actuation(), ctrl.projected_rhs(), ctrl.tau_min(), ctrl.tau_max(), 1e-6)
                .certified();
        if (!out.diagnostics.certified_infeasible || st != Status::Relaxed) {
          EXPECT_FALSE(out_of_reach && st == Status::Optimal) << c.model.name() << " " << k;
          relaxed_by_solver += st == Status::Relaxed;
          continue;
        }
        ++certified;
        EXPECT_TRUE(out_of_reach) << c.model.name() << " " << k;
        EXPECT_FALSE(exact_qp_feasible(ctrl)) << c.model.name() << " " << k;
        const DenseQP& qp = ctrl.last_qp();
        // Two cold references: eiquadprog (independent), and the controller's own cold solver without the warm
        // start. At a slack weight of 1e6 eiquadprog stops once its summed violation is below about
        // rows * eps * trace(H) * trace(H^-1/2) * 100 (1e-5 to 3e-4 on these QPs), short of the optimum by up to a few 1e-6 of the
        // objective: the torques are compared with whichever reference reached the lower objective.
        auto objective = [&](const VectorX& y) { return 0.5 * y.dot(qp.H * y) + qp.g.dot(y); };
        VectorX best;
        std::array<std::unique_ptr<DenseQPSolver>, 2> colds = {make_eiquadprog_solver(), make_diagonal_dual_solver()};
        for (auto& cold : colds) {
          cold->reserve(qp.n(), qp.n_eq(), qp.n_in());
          VectorX x = VectorX::Zero(qp.n());
          ASSERT_EQ(cold->solve(qp, x), QPStatus::Optimal) << cold->name() << " " << c.model.name() << " " << k;
          ASSERT_GT((qp.CI * x + qp.ci0).minCoeff(), -1e-7 * (1.0 + qp.ci0.lpNorm<Eigen::Infinity>()));
          if (best.size() == 0 || objective(x) < objective(best)) best = x;
        }
        // The slack weight fixes tau only to about sqrt(eps objective): compare objectives, and the torques loosely.
        const VectorX& mine = ctrl.last_qp_solution();
        EXPECT_LE(objective(mine), objective(best) + 1e-9 * (1.0 + std::abs(objective(best))))
            << c.model.name() << " " << k;
        EXPECT_LT((mine.head(c.model.na()) - out.tau).norm(), 1e-300);
        EXPECT_LT((best.head(c.model.na()) - out.tau).norm(), 1e-4 * (1.0 + best.head(c.model.na()).norm()))
            << c.model.name() << " " << k;
      }
    }
    std::printf("%s: %d RELAXED ticks certified by the torque box, %d RELAXED ticks left to the solvers\n",
                c.model.name().c_str(), certified, relaxed_by_solver);
    EXPECT_GE(certified, 5) << c.model.name();
    EXPECT_GE(relaxed_by_solver, 3) << c.model.name();
  }
}

// A joint without torque limits reaches every value on the rows it enters, so only rows it does not enter can be
// certified out of reach. Along the same sweep, with the first actuator unbounded, the certificate agrees on
// every tick with a row-by-row recomputation that skips the rows that actuator enters; both kinds of tick occur.
TEST(ControllerQP, AnUnboundedJointKeepsTheRowsItEntersReachable) {
  std::mt19937 rng(34);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (const Case& c : qp_cases()) {
    const int na = c.model.na();
    ControllerSettings s;
    s.friction_ratio = 0.5;
    s.tau_max = c.model.effort_limit().tail(na);
    s.tau_min = -s.tau_max;
    s.tau_min[0] = -std::numeric_limits<double>::infinity();
    s.tau_max[0] = std::numeric_limits<double>::infinity();
    Controller ctrl(c.model, c.stance, c.plane, s);
    ControllerInput in(c.model);
    ControllerOutput out(c.model, c.stance);
    in.q = c.q0;
    in.q_des = c.q0;
    int certified = 0, kept_reachable = 0;
    for (int k = 0; k < 24; ++k) {
      const double scale = std::pow(10.0, -1.0 + 5.0 * k / 23.0);
      for (int j = 0; j < c.model.nv(); ++j) in.a_des[j] = scale * unit(rng), in.v[j] = 0.01 * unit(rng);
      ctrl.update(in, out);
      ASSERT_TRUE(out.tau.allFinite());
      const TrackingReach reach =
          tracking_reach(ctrl.projected_actuation(), ctrl.projected_rhs(), s.tau_min, s.tau_max, 1e-6);
      const bool out_of_reach = reach.certified(), saved_by_the_free_joint = reach.saved_by_an_unbounded_joint();
      EXPECT_EQ(out.diagnostics.certified_infeasible, out_of_reach) << c.model.name() << " " << k;
      certified += out_of_reach;
      kept_reachable += saved_by_the_free_joint && !out_of_reach;
    }
    std::printf("%s: %d ticks certified, %d kept to the solvers by the unbounded joint\n", c.model.name().c_str(),
                certified, kept_reachable);
    EXPECT_GE(certified, 3) << c.model.name();
    EXPECT_GE(kept_reachable, 1) << c.model.name();
  }
}

// A reference past what the feet's friction holds (the paper's arm 0.3 rad into the wall): the relaxed QP prices
// its error in kinetic energy, so the light arm gives way and the stance holds. The run completes with every foot
// above N_L and inside its friction cone, and the body stays within 2 cm. With the torque-sized residual priced
// instead, this run lost a foot's contact at 0.62 s.
TEST(ControllerQP, AnUnreachablePressKeepsTheStance) {
  PaperScene s;
  VectorX qb = s.q0;
  qb[8] += 0.02;
  qb.tail(2).array() -= 0.3;
  Controller ctrl(s.model, s.stance, s.plane);
  ctrl.set_reference(std::make_shared<PolynomialTrajectory>(s.model, s.q0, qb, 0.6));
  SimulationSettings set;
  set.duration = 3.0;
  set.control_rate = 1000.0;
  Simulator sim(s.model, s.stance, s.plane, set);
  const SimulationLog& log = sim.run(s.q0, VectorX::Zero(9), ctrl);
  ASSERT_EQ(log.status, SimulationStatus::Completed);
  ASSERT_EQ(log.samples, 3001);
  int relaxed = 0, failed = 0;
  double drift = 0.0;
  for (int k = 0; k < log.samples; ++k) {
    relaxed += log.controller_status[k] == static_cast<int>(Status::Relaxed);
    failed += log.controller_status[k] == static_cast<int>(Status::Failed);
    drift = std::max(drift, (log.q.row(k).head(2) - s.q0.head(2).transpose()).cwiseAbs().maxCoeff());
    for (int i = 0; i < 2; ++i) {
      EXPECT_GE(log.normal_force(k, i), 10.0 - 1e-6) << k;
      EXPECT_LE(std::abs(log.tangential_force(k, i)), 0.2 * log.normal_force(k, i) + 1e-9) << k;
    }
  }
  std::printf("RELAXED %d of %d, body drift %.4f m, plane force max %.2f N\n", relaxed, log.samples, drift,
              log.plane_force.head(log.samples).maxCoeff());
  EXPECT_GT(relaxed, 1000) << "the press stayed out of reach: the case was reached";
  EXPECT_EQ(failed, 0);
  EXPECT_LT(drift, 0.02);
  EXPECT_LT(log.plane_force.head(log.samples).maxCoeff(), 30.0);
}
