// The region each constraint form enforces (fixture_layout.h), against sampling and closed
// forms: the inscribed polytope never reaches past the limit, for every N; the circumscribed
// one reproduces the paper's overshoot; exact regions are exact.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include <vfkit/fixture_layout.h>
#include <vfkit/sdk/errors.h>

namespace vfkit {
namespace {

ConstraintSpec linear(int hyperplanes, double preferred, double limit, PolytopeFit fit,
                      BandSlack band = BandSlack::per_face) {
  ConstraintSpec c;
  c.band = band;
  c.form = ConstraintForm::linear;
  c.hyperplanes = hyperplanes;
  c.preferred = preferred;
  c.limit = limit;
  c.slack_weight = limit > preferred ? 1.0 : 0.0;
  c.polytope = fit;
  return c;
}

// The farthest point of {e : n_k' e <= h} along direction d (unit), in the first `dim`
// coordinates: min over the faces that d approaches of h / (n_k' d).
double ray_to_boundary(const FixtureLayout& f, double h, const Vector3& d) {
  double t = kInfinity;
  for (int k = 0; k < f.rows; ++k) {
    const double a = f.normals.row(k).head(f.dim).dot(d.head(f.dim));
    if (a > 0.0) t = std::min(t, h / a);
  }
  return t;
}

// The largest |e| over 20000 random directions in the error space of `f`.
double sampled_reach(const FixtureLayout& f, double h, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  double reach = 0.0;
  for (int s = 0; s < 20000; ++s) {
    Vector3 d(n(rng), n(rng), f.dim == 3 ? n(rng) : 0.0);
    d.normalize();
    reach = std::max(reach, ray_to_boundary(f, h, d));
  }
  return reach;
}

TEST(FixtureLayout, TheInscribedPolytopeNeverReachesPastTheLimitForAnyN) {
  std::mt19937 rng(3);
  const double limit = 0.004, preferred = 0.001;
  for (ErrorShape shape : {ErrorShape::polygon, ErrorShape::sphere}) {
    for (int n = shape == ErrorShape::polygon ? 3 : 4; n <= 64; ++n) {
      const FixtureLayout f = make_fixture_layout(
          linear(n, preferred, limit, PolytopeFit::inscribed), shape, RegionUnit::length);
      ASSERT_EQ(f.faces, n);
      ASSERT_EQ(f.rows, n);
      ASSERT_EQ(f.slacks, n);  // the paper's slack per face
      const double h_limit = f.level(limit), h_preferred = f.level(preferred);
      const double reach = sampled_reach(f, h_limit, rng);
      EXPECT_LE(reach, limit * (1 + 1e-12)) << to_string(shape) << " N = " << n;
      EXPECT_LE(sampled_reach(f, h_preferred, rng), preferred * (1 + 1e-12)) << n;
      // It touches the limit at its vertices (sampling comes within a few percent of them).
      EXPECT_GT(reach, 0.9 * limit) << to_string(shape) << " N = " << n;
      EXPECT_DOUBLE_EQ(f.enforced_limit.outer, limit);
      EXPECT_DOUBLE_EQ(f.enforced_limit.inner, h_limit);
      EXPECT_DOUBLE_EQ(f.slack_bound(), h_limit - h_preferred);
      if (shape == ErrorShape::polygon) {
        // Closed form: a regular N-gon with its vertices on the circle has its edges at
        // r cos(pi/N).
        EXPECT_NEAR(h_limit, limit * std::cos(std::numbers::pi / n), 1e-15) << n;
      }
    }
  }
}

// A radial band: the faces hold the limit and one more row, tangent to the preferred ball along
// the cycle's error, carries the one slack; the preferred region is the ball itself.
TEST(FixtureLayout, ARadialBandAddsOneRowWithTheOneSlackAndKeepsThePreferredBall) {
  const double limit = 0.004, preferred = 0.001;
  for (ErrorShape shape : {ErrorShape::polygon, ErrorShape::sphere}) {
    for (int n : {4, 16, 64}) {
      const FixtureLayout f = make_fixture_layout(
          linear(n, preferred, limit, PolytopeFit::inscribed, BandSlack::radial), shape,
          RegionUnit::length);
      EXPECT_TRUE(f.radial_band);
      EXPECT_EQ(f.faces, n);
      EXPECT_EQ(f.rows, n + 1);
      EXPECT_EQ(f.slacks, 1);
      EXPECT_EQ(f.slack_row(0), n);
      EXPECT_EQ(f.row_slack(n), 0);
      EXPECT_EQ(f.row_slack(0), -1);
      EXPECT_EQ(f.row_slack(n - 1), -1);
      EXPECT_DOUBLE_EQ(f.preferred_level(), preferred);
      EXPECT_GE(f.slack_bound(), kInfinity);  // the faces bound it
      EXPECT_DOUBLE_EQ(f.enforced_preferred.inner, preferred);
      EXPECT_DOUBLE_EQ(f.enforced_preferred.outer, preferred);
      EXPECT_DOUBLE_EQ(f.enforced_limit.outer, limit);  // the faces, inscribed
    }
  }
  // A hard region and a half-space have no radial row.
  const FixtureLayout hard =
      make_fixture_layout(linear(16, limit, limit, PolytopeFit::inscribed, BandSlack::radial),
                          ErrorShape::polygon, RegionUnit::length);
  EXPECT_FALSE(hard.radial_band);
  EXPECT_EQ(hard.rows, 16);
  EXPECT_EQ(hard.slacks, 0);
  const FixtureLayout plane =
      make_fixture_layout(linear(16, -0.002, 0.0, PolytopeFit::inscribed, BandSlack::radial),
                          ErrorShape::halfspace, RegionUnit::length);
  EXPECT_FALSE(plane.radial_band);
  EXPECT_EQ(plane.rows, 1);
  EXPECT_EQ(plane.slacks, 1);
  EXPECT_EQ(plane.slack_row(0), 0);
}

TEST(FixtureLayout, TheCircumscribedPolytopeReproducesThePapersOvershoot) {
  std::mt19937 rng(4);
  const double limit = 0.004;
  for (int n = 3; n <= 64; ++n) {
    const FixtureLayout f = make_fixture_layout(linear(n, limit, limit, PolytopeFit::circumscribed),
                                                ErrorShape::polygon, RegionUnit::length);
    EXPECT_DOUBLE_EQ(f.level(limit), limit);  // every edge touches the circle
    EXPECT_NEAR(f.enforced_limit.outer, limit / std::cos(std::numbers::pi / n), 1e-15) << n;
    EXPECT_LE(sampled_reach(f, f.level(limit), rng), f.enforced_limit.outer * (1 + 1e-12));
    EXPECT_GT(sampled_reach(f, f.level(limit), rng), limit) << "corners past the limit, N = " << n;
  }
  // The 16-face ball: corners 29 % past the limit.
  const FixtureLayout ball = make_fixture_layout(
      linear(16, limit, limit, PolytopeFit::circumscribed), ErrorShape::sphere, RegionUnit::length);
  EXPECT_GT(ball.enforced_limit.outer, 1.25 * limit);
  EXPECT_LE(sampled_reach(ball, limit, rng), ball.enforced_limit.outer * (1 + 1e-12));
}

TEST(FixtureLayout, ExactRegionsAndHalfSpacesAreEnforcedAsWritten) {
  ConstraintSpec c = linear(16, -0.001, 0.002, PolytopeFit::inscribed);
  const FixtureLayout plane = make_fixture_layout(c, ErrorShape::halfspace, RegionUnit::length);
  EXPECT_EQ(plane.rows, 1);
  EXPECT_DOUBLE_EQ(plane.level(0.002), 0.002);
  EXPECT_DOUBLE_EQ(plane.enforced_limit.inner, 0.002);
  EXPECT_DOUBLE_EQ(plane.enforced_limit.outer, 0.002);
  c.form = ConstraintForm::nonlinear;
  c.preferred = 0.001;
  const FixtureLayout ball = make_fixture_layout(c, ErrorShape::sphere, RegionUnit::angle);
  EXPECT_EQ(ball.rows, 1);
  EXPECT_EQ(ball.slacks, 1);
  EXPECT_DOUBLE_EQ(ball.enforced_limit.outer, 0.002);
  EXPECT_DOUBLE_EQ(ball.slack_bound(), 0.001) << "the slack is in region units";
  EXPECT_DOUBLE_EQ(ball.tolerance, kDefaultAngleTolerance);
  c.tolerance = 1e-5;
  EXPECT_DOUBLE_EQ(make_fixture_layout(c, ErrorShape::sphere, RegionUnit::angle).tolerance, 1e-5);
}

TEST(FixtureLayout, AnObjectiveOnlyPrimitiveRefusesAConstraint) {
  EXPECT_THROW(make_fixture_layout(linear(16, 0.001, 0.001, PolytopeFit::inscribed),
                                   ErrorShape::none, RegionUnit::length),
               InputError);
  EXPECT_FALSE(
      make_fixture_layout(std::nullopt, ErrorShape::none, RegionUnit::length).constrained());
  ConstraintSpec disc = linear(16, -0.001, -0.001, PolytopeFit::inscribed);
  EXPECT_THROW(make_fixture_layout(disc, ErrorShape::polygon, RegionUnit::length), InputError)
      << "a negative radius is a margin only for a half-space";
  EXPECT_NO_THROW(make_fixture_layout(disc, ErrorShape::halfspace, RegionUnit::length));
}

}  // namespace
}  // namespace vfkit
