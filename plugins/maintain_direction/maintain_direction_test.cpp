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

class MaintainDirectionTest : public ::testing::Test {
 protected:
  vfkit::PluginPtr<vfkit::Primitive> make(const Json& params) {
    return registry_.create_primitive("maintain_direction", params, {});
  }
  vfkit::PluginRegistry registry_;
};

TEST_F(MaintainDirectionTest, LoadsAsPolygonWithThreeRows) {
  auto p = make({{"direction", {0.0, 0.0, 2.0}}});
  EXPECT_EQ(p->shape(), ErrorShape::polygon);  // the error lies in the plane normal to l_r
  EXPECT_EQ(p->objective_rows(), 3);
}

TEST_F(MaintainDirectionTest, NominalErrorIsSineOfAngle) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector3 l_r = vt::random_unit(rng);
    auto p = make({{"direction", as_json(3.0 * l_r)}});  // not unit: normalised on load
    const vfkit::FrameState frame = vt::random_frame(rng, 0.1);
    ASSERT_TRUE(p->update(frame, {}));
    const double angle = std::acos(std::clamp(frame.R_base.col(2).dot(l_r), -1.0, 1.0));
    EXPECT_NEAR(p->nominal_error(), std::sin(angle), 1e-12);
    ErrorValue value;
    p->error(Vector6::Zero(), value);
    // The plane coordinates of l_t x l_r: the same length, the third entry unused.
    EXPECT_NEAR(value.e.head<2>().norm(), frame.R_base.col(2).cross(l_r).norm(), 1e-15);
    EXPECT_EQ(value.e[2], 0.0);
  }
}

TEST_F(MaintainDirectionTest, RollAboutToolAxisAndTranslationLeaveErrorUnchanged) {
  std::mt19937 rng(22);
  auto p = make({{"direction", as_json(vt::random_unit(rng))}});
  const vfkit::FrameState frame = vt::random_frame(rng, 0.1);
  ASSERT_TRUE(p->update(frame, {}));
  ErrorValue at_zero, moved;
  p->error(Vector6::Zero(), at_zero);
  Vector6 dx;
  dx << 0.01, -0.02, 0.03, 0.7 * frame.R_base.col(2);
  p->error(dx, moved);
  EXPECT_LT((moved.e - at_zero.e).norm(), 1e-15);
}

TEST_F(MaintainDirectionTest, DerivativeAndGradientMatchFiniteDifferences) {
  std::mt19937 rng(23);
  for (int trial = 0; trial < 100; ++trial) {
    auto p = make({{"direction", as_json(vt::random_unit(rng))}});
    ASSERT_TRUE(p->update(vt::random_frame(rng, 0.1), {}));
    const Vector6 dx = vt::random_dx(rng, 0.01, 0.3);
    EXPECT_LT(vt::derivative_error(*p, dx), 1e-6) << "trial " << trial;
    EXPECT_LT(vt::gradient_error(*p, dx), 1e-6) << "trial " << trial;
  }
}

// Table II gives delta_r' J_r for this primitive. With Table I's delta_r = l_t x l_r the exact
// gradient of 0.5 ||delta_r||^2 is delta_r' [l_r]x [l_t]x J_r, which near alignment is
// -delta_r' J_r: Table II's expression has the opposite sign (it is the gradient for
// delta_r = l_r x l_t) and drops the O(angle) terms.
TEST_F(MaintainDirectionTest, ExactGradientIsMinusTableTwoNearAlignment) {
  const Vector3 l_r = Vector3::UnitZ();
  auto p = make({{"direction", as_json(l_r)}});
  vfkit::FrameState frame;
  frame.R_base = Eigen::AngleAxisd(0.01, Vector3(1, 1, 0).normalized()).toRotationMatrix();
  ASSERT_TRUE(p->update(frame, {}));
  ErrorValue value;
  p->error(Vector6::Zero(), value);
  const Vector3 exact =
      (value.e.head<2>().transpose() * value.de_ddx.block<2, 3>(0, 3)).transpose();
  const Vector3 table_two = frame.R_base.col(2).cross(l_r);  // Table I's delta_r
  EXPECT_LT((exact + table_two).norm(), 0.02 * table_two.norm());
  EXPECT_GT((exact - table_two).norm(), 1.9 * table_two.norm());
}

TEST_F(MaintainDirectionTest, ReturnGainOneAsksForTheAligningRotation) {
  std::mt19937 rng(24);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector3 l_r = vt::random_unit(rng);
    auto p = make({{"direction", as_json(l_r)}, {"return_gain", 1.0}});
    const vfkit::FrameState frame = vt::random_frame(rng, 0.1);
    ASSERT_TRUE(p->update(frame, {}));
    vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
    p->objective(block);
    const Vector3 w = block.target;
    const Vector3 turned = Eigen::AngleAxisd(w.norm(), w.normalized()) * frame.R_base.col(2);
    EXPECT_LT((turned - l_r).norm(), 1e-12);
    EXPECT_NEAR(w.dot(frame.R_base.col(2)), 0.0, 1e-12);  // no roll asked for
    EXPECT_EQ(block.rows.leftCols<3>(), Eigen::Matrix3d::Zero());
    EXPECT_EQ(block.rows.rightCols<3>(), Eigen::Matrix3d::Identity());
  }
}

TEST_F(MaintainDirectionTest, FollowUserAsksForTheDesiredRotation) {
  auto p = make({{"direction", {0, 0, 1}}, {"follow_user", true}});
  Vector6 desired;
  desired << 1e-4, 0, 0, 0.01, -0.02, 0.005;
  ASSERT_TRUE(p->update(vfkit::FrameState{}, vt::command_with(desired)));
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  p->objective(block);
  EXPECT_LT((block.target - desired.tail<3>()).norm(), 1e-15);
}

TEST_F(MaintainDirectionTest, RejectsNonFiniteOrNonOrthonormalFrame) {
  auto p = make({{"direction", {0, 0, 1}}});
  vfkit::FrameState frame;
  frame.R_base(0, 2) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(p->update(frame, {}));
  frame.R_base = 2.0 * vfkit::Matrix3::Identity();
  EXPECT_FALSE(p->update(frame, {}));
}

TEST_F(MaintainDirectionTest, RealTimeCallsDoNotAllocate) {
  auto p = make({{"direction", {0, 1, 1}}, {"return_gain", 0.5}});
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

TEST_F(MaintainDirectionTest, BadParametersAreNamed) {
  EXPECT_EQ(vt::creation_error(registry_, "maintain_direction", {{"direction", {0, 0, 0}}}),
            "direction: expected a non-zero vector, got [0,0,0]");
  EXPECT_EQ(vt::creation_error(registry_, "maintain_direction", Json::object()),
            "direction: required key is missing");
  EXPECT_EQ(vt::creation_error(registry_, "maintain_direction",
                               {{"direction", {0, 0, 1}}, {"return_gain", -0.1}}),
            "return_gain: expected a number in [0, 1], got -0.1");
}

}  // namespace
