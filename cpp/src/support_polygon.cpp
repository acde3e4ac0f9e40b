#include "legstiff/support_polygon.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "legstiff/error.hpp"

namespace legstiff {

SupportPolygon support_polygon(const Model& model, const Stance& stance, double margin) {
  check_same_model(model, stance.model_tag(), "support polygon: the stance");
  if (!(margin >= 0.0) || !std::isfinite(margin))
    throw Error("support polygon: margin must be finite and >= 0, got " + std::to_string(margin));
  if (stance.size() == 0) throw Error("support polygon: the stance has no feet");
  const Vector3 g = model.gravity().norm() > 0 ? Vector3(model.gravity().normalized()) : Vector3(-default_up(model));
  SupportPolygon out;
  if (stance.dim() == 2) {
    const Vector3 e1(-g.y(), g.x(), 0.0);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& f : stance.feet()) {
      lo = std::min(lo, e1.dot(f.anchor));
      hi = std::max(hi, e1.dot(f.anchor));
    }
    out.normals.resize(2, 3);
    out.normals.row(0) = e1.transpose();
    out.normals.row(1) = -e1.transpose();
    out.offsets.resize(2);
    out.offsets << hi - margin, -lo - margin;
    return out;
  }
  // Convex hull of the anchors projected on the plane perpendicular to gravity (Andrew's monotone chain).
  Eigen::Index k;
  g.cwiseAbs().minCoeff(&k);
  const Vector3 e1 = g.cross(Vector3::Unit(k)).normalized(), e2 = g.cross(e1);
  std::vector<Eigen::Vector2d> p;
  for (const auto& f : stance.feet()) p.emplace_back(e1.dot(f.anchor), e2.dot(f.anchor));
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> hull(2 * p.size());
  std::size_t h = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (h >= 2 && cross(hull[h - 2], hull[h - 1], p[i]) <= 1e-12) --h;
    hull[h++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = h + 1; i-- > 0;) {
    while (h >= t && cross(hull[h - 2], hull[h - 1], p[i]) <= 1e-12) --h;
    hull[h++] = p[i];
  }
  hull.resize(h > 0 ? h - 1 : 0);
  if (hull.size() < 3)
    throw Error("static stability needs at least three feet that are not collinear; set static_stability = false");
  // The hull runs counter-clockwise in (e1, e2); the outward normal of edge a -> b is (dy, -dx).
  out.normals.resize(static_cast<int>(hull.size()), 3);
  out.offsets.resize(static_cast<int>(hull.size()));
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d a = hull[i], b = hull[(i + 1) % hull.size()];
    const Eigen::Vector2d nrm = Eigen::Vector2d(b.y() - a.y(), a.x() - b.x()).normalized();
    out.normals.row(static_cast<int>(i)) = (nrm.x() * e1 + nrm.y() * e2).transpose();
    out.offsets[static_cast<int>(i)] = nrm.dot(a) - margin;
  }
  return out;
}

}  // namespace legstiff
