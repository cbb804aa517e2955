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

class StayOnPointTest : public ::testing::Test {
 protected:
  vfkit::PluginPtr<vfkit::Primitive> make(const Json& params) {
    return registry_.create_primitive("stay_on_point", params, {});
  }
  vfkit::PluginRegistry registry_;
};

TEST_F(StayOnPointTest, LoadsAsSphereWithThreeRows) {
  auto p = make({{"point", {0.1, 0.2, 0.3}}});
  EXPECT_EQ(p->shape(), ErrorShape::sphere);
  EXPECT_EQ(p->objective_rows(), 3);
}

TEST_F(StayOnPointTest, NominalErrorIsDistanceToPoint) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector3 x0 = vt::random_vector(rng, 0.1);
    auto p = make({{"point", {x0.x(), x0.y(), x0.z()}}});
    const vfkit::FrameState frame = vt::random_frame(rng, 0.1);
    ASSERT_TRUE(p->update(frame, {}));
    EXPECT_NEAR(p->nominal_error(), (frame.p_base - x0).norm(), 1e-15);
    ErrorValue value;
    p->error(Vector6::Zero(), value);
    EXPECT_LT((value.e - (frame.p_base - x0)).norm(), 1e-15);
  }
}

TEST_F(StayOnPointTest, ErrorFollowsTranslationOnly) {
  auto p = make({{"point", {0.0, 0.0, 0.0}}});
  vfkit::FrameState frame;
  frame.p_base = Vector3(0.01, -0.02, 0.03);
  ASSERT_TRUE(p->update(frame, {}));
  Vector6 dx;
  dx << 0.001, 0.002, -0.003, 0.5, -0.4, 0.3;
  ErrorValue value;
  p->error(dx, value);
  EXPECT_LT((value.e - Vector3(0.011, -0.018, 0.027)).norm(), 1e-15);
}

TEST_F(StayOnPointTest, DerivativeAndGradientMatchFiniteDifferences) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector3 x0 = vt::random_vector(rng, 0.1);
    auto p = make({{"point", {x0.x(), x0.y(), x0.z()}}});
    ASSERT_TRUE(p->update(vt::random_frame(rng, 0.1), {}));
    const Vector6 dx = vt::random_dx(rng, 0.01, 0.1);
    EXPECT_LT(vt::derivative_error(*p, dx), 1e-6);
    EXPECT_LT(vt::gradient_error(*p, dx), 1e-6);
  }
}

TEST_F(StayOnPointTest, ObjectiveHoldsStillByDefault) {
  auto p = make({{"point", {0.0, 0.0, 0.0}}});
  vfkit::FrameState frame;
  frame.p_base = Vector3(0.01, 0.0, 0.0);
  Vector6 desired;
  desired << 1e-4, 2e-4, 3e-4, 0.01, 0.0, 0.0;
  ASSERT_TRUE(p->update(frame, vt::command_with(desired)));
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  p->objective(block);
  Eigen::Matrix<double, 3, 6> expected = Eigen::Matrix<double, 3, 6>::Zero();
  expected.leftCols<3>().setIdentity();
  EXPECT_EQ(block.rows, expected);
  EXPECT_EQ(block.target, Vector3::Zero());
}

TEST_F(StayOnPointTest, ObjectiveFollowsUserAndPullsBack) {
  auto p = make({{"point", {0.0, 0.0, 0.0}}, {"follow_user", true}, {"return_gain", 0.25}});
  vfkit::FrameState frame;
  frame.p_base = Vector3(0.004, -0.008, 0.0);
  Vector6 desired;
  desired << 1e-4, 2e-4, 3e-4, 0.01, 0.0, 0.0;
  ASSERT_TRUE(p->update(frame, vt::command_with(desired)));
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  p->objective(block);
  EXPECT_LT((block.target - Vector3(1e-4 - 0.001, 2e-4 + 0.002, 3e-4)).norm(), 1e-15);
}

TEST_F(StayOnPointTest, RejectsNonFiniteState) {
  auto p = make({{"point", {0.0, 0.0, 0.0}}});
  vfkit::FrameState frame;
  frame.p_base.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(p->update(frame, {}));
}

TEST_F(StayOnPointTest, RealTimeCallsDoNotAllocate) {
  auto p = make({{"point", {0.0, 0.0, 0.0}}, {"follow_user", true}});
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  ErrorValue value;
  const vfkit::FrameState frame;
  vt::AllocationScope scope;
  ASSERT_TRUE(p->update(frame, {}));
  p->objective(block);
  p->error(Vector6::Constant(1e-3), value);
  (void)p->nominal_error();
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST_F(StayOnPointTest, BadParametersAreNamed) {
  EXPECT_EQ(vt::creation_error(registry_, "stay_on_point", Json::object()),
            "point: required key is missing");
  EXPECT_EQ(
      vt::creation_error(registry_, "stay_on_point", {{"point", {0, 0, 0}}, {"return_gain", 1.5}}),
      "return_gain: expected a number in [0, 1], got 1.5");
  EXPECT_EQ(vt::creation_error(registry_, "stay_on_point", {{"point", {0, 0}}}),
            "point: expected an array of 3 numbers, got [0,0]");
  EXPECT_EQ(vt::creation_error(registry_, "stay_on_point", {{"point", {0, 0, 0}}, {"radius", 1}}),
            "radius: unknown key (known: point, follow_user, return_gain)");
}

}  // namespace
