#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "allocation_counter.h"
#include "primitive_checks.h"
#include "vfkit/plugin_registry.h"

namespace {

using vfkit::ErrorShape;
using vfkit::ErrorValue;
using vfkit::Json;
using vfkit::Vector3;
using vfkit::Vector6;
namespace vt = vfkit::testing;

using vfkit::testing::as_json;

class StayAbovePlaneTest : public ::testing::Test {
 protected:
  vfkit::PluginPtr<vfkit::Primitive> make(const Json& params) {
    return registry_.create_primitive("stay_above_plane", params, {});
  }
  vfkit::PluginRegistry registry_;
};

TEST_F(StayAbovePlaneTest, LoadsAsHalfspaceWithThreeRows) {
  auto p = make({{"point", {0, 0, 0}}, {"normal", {0, 0, 1}}});
  EXPECT_EQ(p->shape(), ErrorShape::halfspace);
  EXPECT_EQ(p->objective_rows(), 3);
}

// nominal_error() is the depth e(0) in metres, not Table I's cosine d'(p - x0)/|p - x0|: the
// controller compares it with the region radii (README.md).
TEST_F(StayAbovePlaneTest, ErrorAndNominalErrorAreTheDepthBelowThePlane) {
  std::mt19937 rng(51);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector3 x0 = vt::random_vector(rng, 0.1);
    const Vector3 d = vt::random_unit(rng);
    auto p = make({{"point", as_json(x0)}, {"normal", as_json(5.0 * d)}});
    const vfkit::FrameState frame = vt::random_frame(rng, 0.1);
    ASSERT_TRUE(p->update(frame, {}));
    // Signed height above the plane via the projection onto the plane (independent route).
    const Vector3 foot = frame.p_base - d * d.dot(frame.p_base - x0);
    const double height = (frame.p_base - foot).norm() * (d.dot(frame.p_base - x0) >= 0 ? 1 : -1);
    ErrorValue value;
    p->error(Vector6::Zero(), value);
    EXPECT_NEAR(value.e(0), -height, 1e-15);
    EXPECT_NEAR(p->nominal_error(), -height, 1e-15);
  }
}

TEST_F(StayAbovePlaneTest, DerivativeAndGradientMatchFiniteDifferences) {
  std::mt19937 rng(52);
  for (int trial = 0; trial < 50; ++trial) {
    auto p = make({{"point", as_json(vt::random_vector(rng, 0.1))},
                   {"normal", as_json(vt::random_unit(rng))}});
    ASSERT_TRUE(p->update(vt::random_frame(rng, 0.1), {}));
    const Vector6 dx = vt::random_dx(rng, 0.01, 0.3);
    EXPECT_LT(vt::derivative_error(*p, dx), 1e-6);
    EXPECT_LT(vt::gradient_error(*p, dx), 1e-6);
  }
}

TEST_F(StayAbovePlaneTest, ObjectiveFollowsTheUser) {
  auto p = make({{"point", {0, 0, 0}}, {"normal", {0, 0, 1}}, {"gain", 0.5}});
  Vector6 desired;
  desired << 1e-4, 2e-4, -3e-4, 0.01, 0.02, 0.03;
  ASSERT_TRUE(p->update(vfkit::FrameState{}, vt::command_with(desired)));
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  p->objective(block);
  Eigen::Matrix<double, 3, 6> expected = Eigen::Matrix<double, 3, 6>::Zero();
  expected.leftCols<3>().setIdentity();
  EXPECT_EQ(block.rows, expected);
  EXPECT_LT((block.target - 0.5 * desired.head<3>()).norm(), 1e-18);
}

TEST_F(StayAbovePlaneTest, RealTimeCallsDoNotAllocate) {
  auto p = make({{"point", {0, 0, 0}}, {"normal", {0, 1, 0}}});
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  ErrorValue value;
  vt::AllocationScope scope;
  ASSERT_TRUE(p->update(vfkit::FrameState{}, {}));
  p->objective(block);
  p->error(Vector6::Constant(1e-3), value);
  (void)p->nominal_error();
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST_F(StayAbovePlaneTest, BadParametersAreNamed) {
  EXPECT_EQ(vt::creation_error(registry_, "stay_above_plane",
                               {{"point", {0, 0, 0}}, {"normal", {0, 0, 0}}}),
            "normal: expected a non-zero vector, got [0,0,0]");
  EXPECT_EQ(vt::creation_error(registry_, "stay_above_plane", {{"point", {0, 0, 0}}}),
            "normal: required key is missing");
  EXPECT_EQ(vt::creation_error(registry_, "stay_above_plane",
                               {{"point", {0, 0, "a"}}, {"normal", {0, 0, 1}}}),
            "point[2]: expected a number, got \"a\"");
}

}  // namespace
