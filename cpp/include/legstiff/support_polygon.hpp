// The support polygon of a stance: where the centre of mass, projected along gravity, keeps the robot statically
// stable. It is the convex hull of the feet's anchors, given as half-planes a_i^T c <= b_i.
#pragma once

#include "legstiff/model.hpp"
#include "legstiff/stance.hpp"

namespace legstiff {

struct SupportPolygon {
  MatrixX normals;  // k x 3: the outward unit normals a_i of the edges, world frame, perpendicular to gravity
  VectorX offsets;  // k: b_i (m), with the margin already taken off

  // b - A c: how far the point c is inside each edge, the margin taken off (m); all >= 0 inside.
  VectorX distances(const Vector3& c) const { return offsets - normals * c; }
};

// The hull of the stance's anchors, shrunk by margin (m) on every edge. A planar stance gives the interval
// between its outermost anchors along the ground line. Gravity gives "down" (or the model's default up when it is
// zero). Throws Error for another model's stance, a negative margin, or a spatial stance with fewer than three
// anchors off one line.
SupportPolygon support_polygon(const Model& model, const Stance& stance, double margin);

}  // namespace legstiff
