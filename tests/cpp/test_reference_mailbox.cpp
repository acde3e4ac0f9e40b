#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "alloc_counter.hpp"
#include "legstiff/controller.hpp"
#include "legstiff/reference_mailbox.hpp"
#include "test_support.hpp"

using namespace legstiff;
using namespace legstiff_test;

// A second thread publishes references while the loop samples: every sample is one whole reference, the loop
// never allocates, and it ends on the last one published.
TEST(ReferenceMailbox, HandoffUnderASecondThread) {
  const PaperScene sc;
  const int n_refs = 200;
  std::vector<std::shared_ptr<const Reference>> refs;
  for (int i = 0; i < n_refs; ++i) {
    VectorX q = sc.q0;
    q.tail(6).setConstant(0.001 * i);  // reference i holds its index in every joint
    refs.push_back(std::make_shared<ConstantReference>(sc.model, q));
  }
  ReferenceMailbox box;
  std::atomic<bool> done{false};
  std::thread publisher([&] {
    for (int i = 0; i < n_refs; ++i) {
      box.publish(refs[i]);
      std::this_thread::yield();
    }
    done = true;
  });
  VectorX q(sc.model.nq()), v(sc.model.nv()), a(sc.model.nv());
  long torn = 0, samples = 0, backwards = 0, allocations = 0;
  double last = -1.0;
  while (!done || samples < 10) {
    AllocationGuard guard;
    const Reference* r = box.current();
    if (r) r->sample(0.0, q, v, a);
    allocations += guard.count();
    if (!r) continue;
    ++samples;
    const double id = q.tail(6)[0];
    torn += !(q.tail(6).array() == id).all();
    backwards += id < last;
    last = id;
  }
  publisher.join();
  const Reference* r = box.current();
  ASSERT_NE(r, nullptr);
  r->sample(0.0, q, v, a);
  EXPECT_EQ(torn, 0);
  EXPECT_EQ(backwards, 0);  // references are taken in the order published
  EXPECT_EQ(allocations, 0);
  EXPECT_DOUBLE_EQ(q.tail(6)[0], 0.001 * (n_refs - 1));
}

// Controller::set_reference from another thread while compute() runs.
TEST(ReferenceMailbox, ControllerSetReferenceWhileComputing) {
  const PaperScene sc;
  Controller ctrl(sc.model, sc.stance, sc.plane);
  VectorX q_a = sc.q0, q_b = sc.q0;
  q_b[8] += 0.02;
  auto ref_a = std::make_shared<ConstantReference>(sc.model, q_a);
  auto ref_b = std::make_shared<ConstantReference>(sc.model, q_b);
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    for (int i = 0; !stop; ++i) ctrl.set_reference(i % 2 ? ref_b : ref_a);
  });
  VectorX tau(sc.model.na());
  const VectorX v = VectorX::Zero(sc.model.nv());
  int optimal = 0;
  for (int k = 0; k < 2000; ++k) optimal += ctrl.compute(0.0, sc.q0, v, tau) == Status::Optimal;
  stop = true;
  publisher.join();
  EXPECT_EQ(optimal, 2000);
  ctrl.set_reference(ref_b);
  ctrl.compute(0.0, sc.q0, v, tau);
  EXPECT_NEAR(ctrl.last_output().u[8], 300.0 * 0.02, 1e-9);  // kp (q_des - q) on the elbow: ref_b was taken
}
