#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include <vfkit/polytope.h>
#include <vfkit/sdk/errors.h>

namespace vfkit {
namespace {

TEST(PolygonNormals, AreUnitAndTheFarthestVertexIsAtOneOverCosPiOverN) {
  for (int n = 3; n <= 64; ++n) {
    const auto normals = polygon_normals(n);
    ASSERT_EQ(static_cast<int>(normals.size()), n);
    for (const auto& normal : normals) EXPECT_NEAR(normal.norm(), 1.0, 1e-15);
    EXPECT_NEAR(circumradius(normals), 1.0 / std::cos(std::numbers::pi / n), 1e-12) << n;
  }
}

TEST(SphereNormals, RegularSolidsHaveTheirKnownCircumradius) {
  // Inradius 1: the circumradius is the ratio R/r of each regular solid.
  EXPECT_NEAR(circumradius(sphere_normals(4)), 3.0, 1e-9);
  EXPECT_NEAR(circumradius(sphere_normals(6)), std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(circumradius(sphere_normals(8)), std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(circumradius(sphere_normals(12)), 1.2584085723648189, 1e-9);
  EXPECT_NEAR(circumradius(sphere_normals(20)), 1.2584085723648189, 1e-9);
}

TEST(SphereNormals, EveryCountGivesABoundedPolyhedronThatShrinksTowardTheSphere) {
  double previous_large = 10.0;
  for (int n = 4; n <= 64; ++n) {
    const auto normals = sphere_normals(n);
    ASSERT_EQ(static_cast<int>(normals.size()), n);
    for (const auto& normal : normals) EXPECT_NEAR(normal.norm(), 1.0, 1e-12);
    const double r = circumradius(normals);
    EXPECT_TRUE(std::isfinite(r)) << n;
    EXPECT_GT(r, 1.0);
    if (n >= 16 && n % 8 == 0) {
      EXPECT_LT(r, previous_large) << n;
      previous_large = r;
    }
  }
  EXPECT_LT(circumradius(sphere_normals(64)), 1.2);
}

TEST(SphereNormals, ThePolyhedronContainsTheBallAndTouchesItOnEveryFace) {
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss;
  for (int n : {4, 7, 16, 32}) {
    const auto normals = sphere_normals(n);
    // Touching: the tangent point of face k lies on face k and inside every other face.
    for (const Vector3& nk : normals) {
      for (const Vector3& nj : normals) EXPECT_LE(nj.dot(nk), 1.0 + 1e-12);
    }
    // Containing: random points of the unit ball satisfy every face.
    for (int s = 0; s < 200; ++s) {
      Vector3 p(gauss(rng), gauss(rng), gauss(rng));
      p = p.normalized() * std::cbrt(std::uniform_real_distribution<double>(0, 1)(rng));
      for (const Vector3& nk : normals) EXPECT_LE(nk.dot(p), 1.0 + 1e-12);
    }
  }
}

TEST(Polytope, TooFewFacesIsAnError) {
  EXPECT_THROW(polygon_normals(2), InputError);
  EXPECT_THROW(sphere_normals(3), InputError);
}

}  // namespace
}  // namespace vfkit
