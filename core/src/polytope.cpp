#include "vfkit/polytope.h"

#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/LU>

#include "vfkit/sdk/errors.h"

namespace vfkit {

std::vector<Eigen::Vector2d> polygon_normals(int n) {
  if (n < 3) throw InputError("", "a polygon needs at least 3 edges, got " + std::to_string(n));
  std::vector<Eigen::Vector2d> normals(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / n;
    normals[static_cast<std::size_t>(k)] = Eigen::Vector2d(std::cos(angle), std::sin(angle));
  }
  return normals;
}

namespace {

std::vector<Vector3> normalised(std::vector<Vector3> v) {
  for (Vector3& n : v) n.normalize();
  return v;
}

// Face normals of the regular solids are the vertices of their duals.
std::vector<Vector3> regular_solid(int n) {
  const double phi = std::numbers::phi;
  switch (n) {
    case 4:
      return normalised({{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}});
    case 6:
      return {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    case 8: {
      std::vector<Vector3> v;
      for (int s = 0; s < 8; ++s) v.emplace_back(s & 1 ? -1 : 1, s & 2 ? -1 : 1, s & 4 ? -1 : 1);
      return normalised(v);
    }
    case 12: {  // dodecahedron: normals at the icosahedron's vertices
      std::vector<Vector3> v;
      for (double a : {-1.0, 1.0}) {
        for (double b : {-phi, phi}) {
          v.emplace_back(0, a, b);
          v.emplace_back(a, b, 0);
          v.emplace_back(b, 0, a);
        }
      }
      return normalised(v);
    }
    case 20: {  // icosahedron: normals at the dodecahedron's vertices
      std::vector<Vector3> v;
      for (int s = 0; s < 8; ++s) v.emplace_back(s & 1 ? -1 : 1, s & 2 ? -1 : 1, s & 4 ? -1 : 1);
      for (double a : {-1.0 / phi, 1.0 / phi}) {
        for (double b : {-phi, phi}) {
          v.emplace_back(0, a, b);
          v.emplace_back(a, b, 0);
          v.emplace_back(b, 0, a);
        }
      }
      return normalised(v);
    }
    default:
      return {};
  }
}

}  // namespace

std::vector<Vector3> sphere_normals(int n) {
  if (n < 4) {
    throw InputError("", "a polyhedron needs at least 4 faces, got " + std::to_string(n));
  }
  std::vector<Vector3> normals = regular_solid(n);
  if (!normals.empty()) return normals;
  // Fibonacci spiral: equal-area bands in z, golden-angle steps in azimuth.
  const double golden_angle = std::numbers::pi * (3.0 - std::sqrt(5.0));
  normals.resize(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double z = 1.0 - (2.0 * k + 1.0) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double azimuth = golden_angle * k;
    normals[static_cast<std::size_t>(k)] = Vector3(r * std::cos(azimuth), r * std::sin(azimuth), z);
  }
  return normals;
}

double circumradius(const std::vector<Vector3>& normals) {
  // Vertices are the feasible intersections of three planes n_k' e = 1 (brute force: this
  // runs at configuration and in tests, N <= a few hundred).
  const std::size_t n = normals.size();
  double farthest = 0.0;
  bool any = false;
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      for (std::size_t c = b + 1; c < n; ++c) {
        Matrix3 m;
        m.row(0) = normals[a];
        m.row(1) = normals[b];
        m.row(2) = normals[c];
        if (std::abs(m.determinant()) < 1e-12) continue;
        const Vector3 vertex = m.inverse() * Vector3::Ones();
        if (vertex.norm() <= farthest) continue;  // cannot raise the maximum
        bool feasible = true;
        for (std::size_t k = 0; k < n && feasible; ++k)
          feasible = normals[k].dot(vertex) <= 1 + 1e-9;
        if (feasible) {
          farthest = std::max(farthest, vertex.norm());
          any = true;
        }
      }
    }
  }
  // Unbounded if some direction escapes every face: probe many directions.
  for (const Vector3& d : sphere_normals(200)) {
    double best = -1.0;
    for (const Vector3& normal : normals) best = std::max(best, normal.dot(d));
    if (best <= 1e-12) return std::numeric_limits<double>::infinity();
  }
  return any ? farthest : std::numeric_limits<double>::infinity();
}

double circumradius(const std::vector<Eigen::Vector2d>& normals) {
  double farthest = 0.0;
  bool any = false;
  for (std::size_t a = 0; a < normals.size(); ++a) {
    for (std::size_t b = a + 1; b < normals.size(); ++b) {
      Eigen::Matrix2d m;
      m.row(0) = normals[a];
      m.row(1) = normals[b];
      if (std::abs(m.determinant()) < 1e-12) continue;
      const Eigen::Vector2d vertex = m.inverse() * Eigen::Vector2d::Ones();
      bool feasible = true;
      for (const auto& normal : normals) feasible = feasible && normal.dot(vertex) <= 1 + 1e-9;
      if (feasible) {
        farthest = std::max(farthest, vertex.norm());
        any = true;
      }
    }
  }
  return any ? farthest : std::numeric_limits<double>::infinity();
}

}  // namespace vfkit
