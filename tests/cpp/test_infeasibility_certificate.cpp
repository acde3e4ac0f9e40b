#include "legstiff/infeasibility_certificate.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "legstiff/controller.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

namespace {

// {tau : B tau = r, C tau + c >= 0, lo <= tau <= hi}, small and random.
struct Problem {
  MatrixX B, C;
  VectorX r, c, lo, hi;
};

Problem random_problem(std::mt19937& rng, int n, int m, int p, double reach) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  auto rand = [&](int rows, int cols) { return MatrixX(MatrixX::NullaryExpr(rows, cols, [&] { return unit(rng); })); };
  Problem pr{rand(m, n), rand(p, n), rand(m, 1), rand(p, 1), VectorX::Constant(n, -1.0), VectorX::Constant(n, 1.0)};
  pr.r *= reach;  // 3 is often past what the box reaches
  pr.c.array() -= 0.1;
  return pr;
}

// The rows of C and the box, as the solvers take them (ci0 + CI x >= 0), into qp's inequalities.
void set_inequalities(const Problem& pr, DenseQP& qp) {
  const int n = static_cast<int>(pr.B.cols());
  qp.CI << pr.C, MatrixX::Identity(n, n), -MatrixX::Identity(n, n);
  qp.ci0 << pr.c, -pr.lo, pr.hi;
}

// Whether the set has a point: a cold eiquadprog, min |tau|^2 over its rows (the box as rows).
bool feasible(const Problem& pr) {
  const int n = static_cast<int>(pr.B.cols()), p = static_cast<int>(pr.C.rows());
  DenseQP qp;
  qp.resize(n, static_cast<int>(pr.B.rows()), p + 2 * n);
  qp.H.setIdentity();
  qp.CE = pr.B;
  qp.ce0 = -pr.r;
  set_inequalities(pr, qp);
  auto s = make_eiquadprog_solver();
  s->reserve(qp.n(), qp.n_eq(), qp.n_in());
  VectorX x = VectorX::Zero(n);
  return s->solve(qp, x) == QPStatus::Optimal;
}

// The relaxed problem, min |tau|^2 / 2 + w |B tau - r|^2 / 2 over the rows of C and the box, solved by a cold
// eiquadprog; the certificate is taken from its optimum and multipliers. False when it has no point.
bool certificate_from_relaxed(const Problem& pr, double w, InfeasibilityCertificate& cert) {
  const int n = static_cast<int>(pr.B.cols()), p = static_cast<int>(pr.C.rows());
  DenseQP qp;
  qp.resize(n, 0, p + 2 * n);
  qp.H = MatrixX::Identity(n, n) + w * pr.B.transpose() * pr.B;
  qp.g = -w * pr.B.transpose() * pr.r;
  set_inequalities(pr, qp);
  auto s = make_eiquadprog_solver();
  s->reserve(qp.n(), qp.n_eq(), qp.n_in());
  VectorX tau = VectorX::Zero(n);
  if (s->solve(qp, tau) != QPStatus::Optimal) return false;
  return cert.set_from_relaxed(pr.B, pr.r, tau, *s, 0, w);
}

}  // namespace

// On random problems, against a cold eiquadprog: every problem the certificate proves empty has no point; the
// certificate of an infeasible problem proves it so on most, and on most slight perturbations of it; a feasible
// problem, its own certificate or another's, is never proven empty, and there V is not below its threshold.
TEST(InfeasibilityCertificate, ProvesEmptyOnlySetsWithNoPoint) {
  std::mt19937 rng(61);
  std::normal_distribution<double> noise(0.0, 1e-3);
  InfeasibilityCertificate cert, other;
  const int n = 6, m = 3, p = 5;
  cert.resize(m, p, n);
  other.resize(m, p, n);
  int infeasible = 0, proven = 0, proven_perturbed = 0, feasible_checked = 0, crossed = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Problem pr = random_problem(rng, n, m, p, trial % 2 ? 3.0 : 0.1);
    if (!certificate_from_relaxed(pr, 1e6, cert)) continue;  // the rows of C alone have no point in the box
    const bool has_point = feasible(pr);
    const bool says_empty = cert.proves_empty(pr.B, pr.r, pr.C, pr.c, pr.lo, pr.hi, 1e-6);
    if (has_point) {
      ++feasible_checked;
      EXPECT_FALSE(says_empty) << trial;
      EXPECT_GE(cert.last_value(), -cert.last_threshold()) << trial;
      if (other.valid()) {  // the last infeasible problem's certificate, on this feasible one
        ++crossed;
        EXPECT_FALSE(other.proves_empty(pr.B, pr.r, pr.C, pr.c, pr.lo, pr.hi, 1e-6)) << trial;
        EXPECT_GE(other.last_value(), -other.last_threshold()) << trial;
      }
      continue;
    }
    ++infeasible;
    proven += says_empty;
    Problem near = pr;
    for (double* x : {near.B.data(), near.C.data(), near.r.data(), near.c.data()}) x[0] += noise(rng);
    if (cert.proves_empty(near.B, near.r, near.C, near.c, near.lo, near.hi, 1e-6)) {
      ++proven_perturbed;
      EXPECT_FALSE(feasible(near)) << trial;
    }
    other = cert;
  }
  std::printf("%d infeasible: %d proven, %d perturbed proven; %d feasible checked, %d with another's certificate\n",
              infeasible, proven, proven_perturbed, feasible_checked, crossed);
  EXPECT_GE(infeasible, 50);
  EXPECT_GE(feasible_checked, 50);
  EXPECT_GE(crossed, 40);
  EXPECT_GE(proven, infeasible * 8 / 10) << "the relaxed optimum certifies most infeasible problems";
  EXPECT_GE(proven_perturbed, infeasible * 7 / 10);
}

// Hand-made: tau in [-1, 1] with tau = 2 is empty, with y = 1 (V = 1 - 2 = -1); tau = 0.5 is not. An infinite
// bound that g enters gives no certificate, one it does not enter changes nothing; sizes that do not match give
// none, and nothing is read out of range.
TEST(InfeasibilityCertificate, ClosedFormCasesAndBadSizes) {
  const MatrixX B = MatrixX::Ones(1, 1), C(0, 1);
  const VectorX c(0), lo = VectorX::Constant(1, -1.0), hi = VectorX::Constant(1, 1.0);
  InfeasibilityCertificate cert;
  cert.resize(1, 0, 1);
  // The relaxed optimum of min tau^2/2 + w (tau - 2)^2 / 2 on [-1, 1] is tau = 1, so y = 2 - 1 = 1.
  struct Bound final : DenseQPSolver {  // a solver that reports only the box row as active
    void reserve(int, int, int) override {}
    QPStatus solve(const DenseQP&, VectorX&) noexcept override { return QPStatus::Optimal; }
    int iterations() const noexcept override { return 0; }
    int active_set_size() const noexcept override { return 1; }
    int active_inequality(int) const noexcept override { return 0; }  // past C's zero rows: skipped
    double active_multiplier(int) const noexcept override { return 1e6; }
    const char* name() const noexcept override { return "bound"; }
  } box_only;
  ASSERT_TRUE(cert.set_from_relaxed(B, VectorX::Constant(1, 2.0), VectorX::Constant(1, 1.0), box_only, 0, 1e6));
  EXPECT_DOUBLE_EQ(cert.equation_weights()[0], 1.0);
  EXPECT_TRUE(cert.proves_empty(B, VectorX::Constant(1, 2.0), C, c, lo, hi, 1e-6));
  EXPECT_DOUBLE_EQ(cert.last_value(), -1.0);  // max over [-1, 1] of tau, minus y r = 2
  EXPECT_FALSE(cert.proves_empty(B, VectorX::Constant(1, 0.5), C, c, lo, hi, 1e-6));
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(cert.proves_empty(B, VectorX::Constant(1, 2.0), C, c, lo, VectorX::Constant(1, inf), 1e-6));
  // A bound that g does not enter may be infinite: tau <= 1 alone still excludes tau = 2.
  EXPECT_TRUE(cert.proves_empty(B, VectorX::Constant(1, 2.0), C, c, VectorX::Constant(1, -inf), hi, 1e-6));
  EXPECT_DOUBLE_EQ(cert.last_value(), -1.0);
  EXPECT_LT(cert.last_threshold(), 1e-4);
  EXPECT_FALSE(cert.proves_empty(MatrixX::Ones(2, 1), VectorX::Constant(2, 2.0), C, c, lo, hi, 1e-6));
  EXPECT_FALSE(cert.set_from_relaxed(MatrixX::Ones(1, 2), VectorX::Constant(1, 2.0), VectorX::Ones(2), box_only, 0,
                                     1e6));
  EXPECT_FALSE(cert.valid());
  EXPECT_FALSE(cert.proves_empty(B, VectorX::Constant(1, 2.0), C, c, lo, hi, 1e-6)) << "invalid after a failed set";
}

// The check in two steps (V from C^T u and u^T c, then the threshold from C) gives the one-step check's V, threshold
// and verdict, on random feasible and infeasible problems; and a V >= 0 from the first step is never proven.
TEST(InfeasibilityCertificate, TheTwoStepCheckIsTheOneStepCheck) {
  std::mt19937 rng(63);
  InfeasibilityCertificate cert, other;
  const int n = 6, m = 3, p = 5;
  cert.resize(m, p, n);
  other.resize(m, p, n);
  int proven = 0, refused = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Problem pr = random_problem(rng, n, m, p, trial % 2 ? 3.0 : 0.1);
    if (!certificate_from_relaxed(pr, 1e6, cert)) continue;
    for (InfeasibilityCertificate* c : {&cert, &other}) {
      if (!c->valid()) continue;
      const bool one_step = c->proves_empty(pr.B, pr.r, pr.C, pr.c, pr.lo, pr.hi, 1e-6);
      const double value = c->last_value(), threshold = c->last_threshold();
      const VectorX Ct_u = pr.C.transpose() * c->inequality_weights();
      const double first = c->value_from_combined(pr.B, pr.r, Ct_u, c->inequality_weights().dot(pr.c), pr.lo, pr.hi);
      EXPECT_NEAR(first, value, 1e-12 * (1.0 + threshold / 1e-6)) << trial;
      const bool two_step = c->value_clears_threshold(pr.B, pr.r, pr.C, pr.c, pr.lo, pr.hi, 1e-6);
      EXPECT_EQ(two_step, one_step) << trial;
      EXPECT_DOUBLE_EQ(c->last_threshold(), threshold) << trial;
      if (first >= 0.0) EXPECT_FALSE(two_step) << trial;
      proven += two_step;
      refused += first >= 0.0;
    }
    other = cert;
  }
  EXPECT_GE(proven, 20);
  EXPECT_GE(refused, 20);
}

// Along a sweep of desired accelerations that crosses the contact rows' limit both ways, a controller that reuses
// a recent RELAXED tick's multipliers and one that does not see the same inputs: every tick gives both the same
// status and torques; each tick the multipliers certify, a cold eiquadprog finds (26) infeasible, and it is within
// certificate_memory ticks of a RELAXED one (right after one, with a memory of 1); and a tick whose (26) has a point
// again right after a RELAXED one is not certified. Each kind of tick is reached, a certified one after an OPTIMAL
// tick among them.
TEST(InfeasibilityCertificate, TheLastTicksMultipliersChangeNoAnswerAndCertifyOnlyInfeasibleTicks) {
  std::mt19937 rng(62);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (const ControllerCase& c : controller_cases()) {
   for (const int memory : {1, 10}) {
    ControllerSettings s;
    s.friction_ratio = 0.5;
    s.bound_margin = 0.0;  // (26)'s rows are then the relaxed QP's, whatever its route
    s.min_normal_force = 0.7 * c.model.total_mass() * 9.81 / c.stance.size();
    s.certificate_memory = memory;
    Controller reusing(c.model, c.stance, c.plane, s);
    s.reuse_certificate = false;
    Controller solving(c.model, c.stance, c.plane, s);
    ControllerInput in(c.model);
    ControllerOutput out(c.model, c.stance), ref(c.model, c.stance);
    in.q = c.q0;
    in.q_des = c.q0;
    VectorX direction(c.model.nv());
    for (int j = 0; j < c.model.nv(); ++j) direction[j] = unit(rng);
    int certified = 0, certified_after_optimal = 0, relaxed_by_solver = 0, feasible_after_relaxed = 0;
    int since_relaxed = 1 << 20;  // ticks since the last RELAXED one
    Status last = Status::Optimal;
    std::string route;
    for (int k = 0; k < 80; ++k) {
      in.a_des = 8.0 * std::sin(2.0 * M_PI * k / 40.0) * direction;
      for (int j = 0; j < c.model.nv(); ++j) in.v[j] = 0.01 * unit(rng);
      const Status st = reusing.update(in, out), st_ref = solving.update(in, ref);
      ASSERT_EQ(st, st_ref) << c.model.name() << " " << k;
      EXPECT_LE((out.tau - ref.tau).norm(), 1e-6 * (1.0 + ref.tau.norm())) << c.model.name() << " " << k;
      const bool by_multipliers = out.diagnostics.certified_by_last_multipliers;
      route += st == Status::Optimal ? 'o' : by_multipliers ? 'm' : out.diagnostics.certified_infeasible ? 't'
                                                                   : st == Status::Relaxed ? 'r' : 'f';
      ++since_relaxed;
      if (by_multipliers) {
        ++certified;
        certified_after_optimal += last == Status::Optimal;
        EXPECT_LE(since_relaxed, memory) << c.model.name() << " " << k;
        EXPECT_FALSE(exact_qp_feasible(reusing)) << c.model.name() << " " << k;
      } else if (st == Status::Relaxed && !out.diagnostics.certified_infeasible) {
        ++relaxed_by_solver;
      }
      if (last == Status::Relaxed && exact_qp_feasible(reusing)) {
        ++feasible_after_relaxed;
        EXPECT_FALSE(by_multipliers) << c.model.name() << " " << k;
      }
      last = st;
      if (st == Status::Relaxed) since_relaxed = 0;
    }
    std::printf("%s, memory %d: %s\n  %d certified by recent multipliers (%d after an OPTIMAL tick), %d RELAXED by "
                "the solvers, %d feasible after RELAXED\n", c.model.name().c_str(), memory, route.c_str(), certified,
                certified_after_optimal, relaxed_by_solver, feasible_after_relaxed);
    EXPECT_GE(certified, 10) << c.model.name();
    EXPECT_GE(relaxed_by_solver, 2) << c.model.name();
    EXPECT_GE(feasible_after_relaxed, 2) << c.model.name();
    if (memory > 1) EXPECT_GE(certified_after_optimal, 1) << c.model.name();
   }
  }
}
