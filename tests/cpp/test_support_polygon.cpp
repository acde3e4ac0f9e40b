// The support polygon against closed forms: a rectangle of feet with one inside, a planar interval, the errors.
#include <gtest/gtest.h>

#include <random>

#include "legstiff/error.hpp"
#include "legstiff/support_polygon.hpp"
#include "test_support.hpp"

namespace legstiff {
namespace {

using legstiff_test::PaperScene;

Stance feet_at(const Model& model, const std::vector<std::pair<std::string, Vector3>>& anchors) {
  std::vector<Foot> feet;
  for (const auto& [frame, p] : anchors) feet.push_back({frame, p, Vector3::Zero(), 0.5});
  return Stance(model, feet);
}

TEST(SupportPolygon, RectangleOfFeetIsTheBoxShrunkByTheMargin) {
  const Model model = legstiff_test::large_legged_manipulator(1).model;  // gravity along -z
  // A 0.6 x 0.4 m rectangle, and a fifth foot inside it that must not add an edge.
  const Stance stance = feet_at(model, {{"fr_foot", {0.3, -0.2, 0.0}}, {"fl_foot", {0.3, 0.2, 0.01}},
                                        {"rr_foot", {-0.3, -0.2, -0.02}}, {"rl_foot", {-0.3, 0.2, 0.0}},
                                        {"fr_foot_alias", {0.1, 0.05, 0.0}}});
  const double margin = 0.03;
  const SupportPolygon poly = support_polygon(model, stance, margin);
  ASSERT_EQ(poly.normals.rows(), 4);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(poly.normals.row(i).norm(), 1.0, 1e-12);
    EXPECT_NEAR(poly.normals(i, 2), 0.0, 1e-12);  // perpendicular to gravity
  }
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  int inside = 0, outside = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vector3 c(u(rng), u(rng), u(rng));
    const bool expect = std::abs(c.x()) <= 0.3 - margin && std::abs(c.y()) <= 0.2 - margin;
    const VectorX dist = poly.distances(c);
    EXPECT_EQ(dist.minCoeff() >= 0.0, expect) << c.transpose();
    // Closed form of the smallest distance: to the nearest side of the shrunk box.
    EXPECT_NEAR(dist.minCoeff(), std::min(0.3 - margin - std::abs(c.x()), 0.2 - margin - std::abs(c.y())), 1e-12);
    (expect ? inside : outside)++;
  }
  EXPECT_GT(inside, 100);  // both sides of the boundary were sampled
  EXPECT_GT(outside, 100);
}

TEST(SupportPolygon, PlanarStanceIsTheIntervalBetweenItsFeet) {
  PaperScene s;
  const SupportPolygon poly = support_polygon(s.model, s.stance, 0.01);
  ASSERT_EQ(poly.normals.rows(), 2);
  const double a = s.stance.feet()[0].anchor.x(), b = s.stance.feet()[1].anchor.x();
  const double lo = std::min(a, b) + 0.01, hi = std::max(a, b) - 0.01;
  EXPECT_NEAR(poly.distances(Vector3(lo, 0.3, 0.0)).minCoeff(), 0.0, 1e-12);
  EXPECT_NEAR(poly.distances(Vector3(hi, -0.2, 0.0)).minCoeff(), 0.0, 1e-12);
  EXPECT_GT(poly.distances(Vector3(0.5 * (lo + hi), 0.0, 0.0)).minCoeff(), 0.0);
  EXPECT_LT(poly.distances(Vector3(hi + 1e-3, 0.0, 0.0)).minCoeff(), 0.0);
}

TEST(SupportPolygon, RejectsCollinearFeetAnotherModelsStanceAndANegativeMargin) {
  const Model model = legstiff_test::large_legged_manipulator(1).model;
  const Stance line = feet_at(model, {{"fr_foot", {0.3, 0.0, 0.0}}, {"fl_foot", {0.0, 0.0, 0.0}},
                                      {"rr_foot", {-0.3, 0.0, 0.0}}});
  EXPECT_THROW(support_polygon(model, line, 0.0), Error);
  PaperScene paper;
  EXPECT_THROW(support_polygon(model, paper.stance, 0.0), Error);
  EXPECT_THROW(support_polygon(paper.model, paper.stance, -0.01), Error);
}

}  // namespace
}  // namespace legstiff
