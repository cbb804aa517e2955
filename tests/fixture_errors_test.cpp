// FixtureErrors, the true-error evaluator of `vfkit run` and the soak test, against closed-form
// geometry on a planar 2-link arm: the distance to a point, to a line, the depth below a
// plane; the boundary each form enforces; NaN where nothing can be measured.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <vfkit/fixture_errors.h>

#include "allocation_counter.h"

namespace vfkit {
namespace {

constexpr double kL1 = 0.3, kL2 = 0.2;

Vector3 tip(double q1, double q2) {
  return {kL1 * std::cos(q1) + kL2 * std::cos(q1 + q2),
          kL1 * std::sin(q1) + kL2 * std::sin(q1 + q2), 0.0};
}

// The arm with four fixtures: a hard point (nonlinear), a soft line (linear, 8 faces), a plane
// (linear) and the user's input (no constraint).
Assembly assembly() {
  const Json doc = {
      {"robot", {{"plugin", "planar_nlink"}, {"params", {{"links", {kL1, kL2}}}}}},
      {"frames", {{{"name", "tip"}, {"link", "tip"}}}},
      {"fixtures",
       {{{"name", "point"},
         {"primitive", "stay_on_point"},
         {"frame", "tip"},
         {"params", {{"point", {0.35, 0.1, 0.0}}}},
         {"constraint", {{"form", "nonlinear"}, {"preferred", 0.2}}}},
        {{"name", "line"},
         {"primitive", "move_along_line"},
         {"frame", "tip"},
         {"params", {{"point", {0.0, 0.05, 0.0}}, {"direction", {1.0, 0.0, 0.0}}}},
         {"constraint",
          {{"form", "linear"},
           {"hyperplanes", 8},
           {"preferred", 0.1},
           {"limit", 0.3},
           {"slack_weight", 1.0}}}},
        {{"name", "plane"},
         {"primitive", "stay_above_plane"},
         {"frame", "tip"},
         {"params", {{"point", {0.0, -0.2, 0.0}}, {"normal", {0.0, 1.0, 0.0}}}},
         {"constraint", {{"form", "linear"}, {"preferred", 0.01}}}},
        {{"name", "hand"}, {"primitive", "follow_input"}, {"frame", "tip"}}}},
      {"solver", {{"plugin", "qp"}}},
  };
  return parse_assembly(doc, ".", "test.json");
}

TEST(FixtureErrors, MeasuresTheClosedFormDistancesOnTheForwardKinematics) {
  PluginRegistry registry;
  FixtureErrors truth(assembly(), registry);
  ASSERT_EQ(truth.size(), 4);
  std::vector<double> errors(4);
  for (const auto& [q1, q2] : {std::pair{0.4, -0.7}, std::pair{-0.2, 1.1}, std::pair{1.0, 0.3}}) {
    ASSERT_TRUE(truth.evaluate(Eigen::Vector2d(q1, q2), errors));
    const Vector3 p = tip(q1, q2);
    EXPECT_NEAR(errors[0], (p - Vector3(0.35, 0.1, 0.0)).norm(), 1e-14);
    EXPECT_NEAR(errors[1], std::abs(p.y() - 0.05), 1e-14);  // the line is y = 0.05 in z = 0
    EXPECT_NEAR(errors[2], -(p.y() + 0.2), 1e-14);  // depth below the plane y = -0.2: <= 0 holds
    EXPECT_TRUE(std::isnan(errors[3]));
    EXPECT_NEAR((truth.frame_state(0).p_base - p).norm(), 0.0, 1e-14);
  }
}

TEST(FixtureErrors, EnforcedBoundaryIsTheLimitOrTheCircumscribedPolytopesCircumradius) {
  PluginRegistry registry;
  Assembly inscribed = assembly();
  FixtureErrors by_default(inscribed, registry);
  EXPECT_DOUBLE_EQ(by_default.enforced(1), 0.3) << "the inscribed 8-gon never passes the limit";
  Assembly circumscribed = assembly();
  circumscribed.fixtures[1].constraint->polytope = PolytopeFit::circumscribed;
  FixtureErrors truth(circumscribed, registry);
  EXPECT_TRUE(truth.constrained(0) && truth.constrained(1) && truth.constrained(2));
  EXPECT_FALSE(truth.constrained(3));
  EXPECT_EQ(truth.shape(1), ErrorShape::polygon);
  EXPECT_EQ(truth.shape(3), ErrorShape::none);
  EXPECT_DOUBLE_EQ(truth.enforced(0), 0.2);  // nonlinear: the ball itself
  // An 8-gon circumscribing the circle of the limit 0.3 reaches 0.3 / cos(pi / 8).
  EXPECT_NEAR(truth.enforced(1), 0.3 / std::cos(std::numbers::pi / 8.0), 1e-15);
  EXPECT_DOUBLE_EQ(truth.enforced(2), 0.01);  // a half-space is its own linear form
  EXPECT_EQ(truth.enforced(3), 0.0);
}

TEST(FixtureErrors, ANonFiniteConfigurationGivesFalseAndOnlyNaN) {
  PluginRegistry registry;
  FixtureErrors truth(assembly(), registry);
  std::vector<double> errors(4, 1.0);
  EXPECT_FALSE(
      truth.evaluate(Eigen::Vector2d(0.1, std::numeric_limits<double>::quiet_NaN()), errors));
  for (double e : errors) EXPECT_TRUE(std::isnan(e));
  EXPECT_TRUE(truth.evaluate(Eigen::Vector2d(0.1, 0.2), errors));  // and it recovers
  EXPECT_FALSE(std::isnan(errors[0]));
}

TEST(FixtureErrors, EvaluateAllocatesNothing) {
  PluginRegistry registry;
  FixtureErrors truth(assembly(), registry);
  std::vector<double> errors(4);
  ASSERT_TRUE(truth.evaluate(Eigen::Vector2d(0.4, -0.7), errors));
  testing::AllocationScope scope;
  for (int k = 0; k < 100; ++k) (void)truth.evaluate(Eigen::Vector2d(0.4 + 1e-3 * k, -0.7), errors);
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
}  // namespace vfkit
