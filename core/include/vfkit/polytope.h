#pragma once
/// @file polytope.h
/// Outward unit normals of the polygons and polyhedra that circumscribe a tolerance region
/// in the linear form (Figure 3 of the paper). A region of radius r becomes the rows
/// n_k' e <= r, k = 1..N: every face touches the circle/sphere of radius r.

#include <vector>

#include "vfkit/sdk/types.h"

namespace vfkit {

/// N >= 3 normals of a regular N-gon in the (e1, e2) plane, the first along +e1:
/// n_k = (cos 2 pi k/N, sin 2 pi k/N). Its farthest vertex is at r / cos(pi/N).
std::vector<Eigen::Vector2d> polygon_normals(int n);

/// N >= 4 normals spread evenly over the unit sphere, for an N-face polyhedron around a ball.
/// N = 4, 6, 8, 12, 20 give the regular solids (tetrahedron, cube, octahedron, dodecahedron,
/// icosahedron); other N use the Fibonacci (golden-angle) spiral, whose normals are within
/// a few percent of equal area and always positively span R^3 for N >= 4, so the polyhedron
/// is bounded.
std::vector<Vector3> sphere_normals(int n);

/// Distance from the centre to the farthest vertex of the polyhedron {e : n_k' e <= 1}
/// (infinity if unbounded). For a polygon this is 1 / cos(pi/N).
double circumradius(const std::vector<Vector3>& normals);
/// The same for a polygon {e : n_k' e <= 1} in the plane.
double circumradius(const std::vector<Eigen::Vector2d>& normals);

}  // namespace vfkit
