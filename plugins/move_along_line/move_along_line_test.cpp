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

class MoveAlongLineTest : public ::testing::Test {
 protected:
  vfkit::PluginPtr<vfkit::Primitive> make(const Json& params) {
    return registry_.create_primitive("move_along_line", params, {});
  }
  vfkit::PluginRegistry registry_;
};

TEST_F(MoveAlongLineTest, LoadsAsPolygonWithThreeRows) {
  auto p = make({{"point", {0, 0, 0}}, {"direction", {1, 0, 0}}});
  EXPECT_EQ(p->shape(), ErrorShape::polygon);
  EXPECT_EQ(p->objective_rows(), 3);
}

TEST_F(MoveAlongLineTest, NominalErrorIsDistanceToLine) {
  std::mt19937 rng(31);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector3 x0 = vt::random_vector(rng, 0.1);
    const Vector3 l = vt::random_unit(rng);
    auto p = make({{"point", as_json(x0)}, {"direction", as_json(0.5 * l)}});
    const vfkit::FrameState frame = vt::random_frame(rng, 0.1);
    ASSERT_TRUE(p->update(frame, {}));
    EXPECT_NEAR(p->nominal_error(), (frame.p_base - x0).cross(l).norm(), 1e-15);
  }
}

TEST_F(MoveAlongLineTest, MotionAlongTheLineAndRotationLeaveErrorUnchanged) {
  std::mt19937 rng(32);
  const Vector3 l = vt::random_unit(rng);
  auto p = make({{"point", {0.01, 0.02, 0.03}}, {"direction", as_json(l)}});
  ASSERT_TRUE(p->update(vt::random_frame(rng, 0.1), {}));
  ErrorValue at_zero, moved;
  p->error(Vector6::Zero(), at_zero);
  Vector6 dx;
  dx << 0.05 * l, 0.3, -0.2, 0.1;
  p->error(dx, moved);
  EXPECT_LT((moved.e - at_zero.e).norm(), 1e-15);
}

TEST_F(MoveAlongLineTest, DerivativeAndGradientMatchFiniteDifferences) {
  std::mt19937 rng(33);
  for (int trial = 0; trial < 50; ++trial) {
    auto p = make({{"point", as_json(vt::random_vector(rng, 0.1))},
                   {"direction", as_json(vt::random_unit(rng))}});
    ASSERT_TRUE(p->update(vt::random_frame(rng, 0.1), {}));
    const Vector6 dx = vt::random_dx(rng, 0.01, 0.3);
    EXPECT_LT(vt::derivative_error(*p, dx), 1e-6);
    EXPECT_LT(vt::gradient_error(*p, dx), 1e-6);
  }
}

TEST_F(MoveAlongLineTest, ObjectiveMovesAlongTheLineWithTheUser) {
  const Vector3 l = Vector3(1, 2, 2) / 3.0;
  auto p = make({{"point", {0, 0, 0}},
                 {"direction", as_json(l)},
                 {"gain", 0.5},
                 {"perpendicular_weight", 4.0}});
  Vector6 desired;
  desired << 3e-4, -1e-4, 2e-4, 0.01, 0.02, 0.03;
  ASSERT_TRUE(p->update(vfkit::FrameState{}, vt::command_with(desired)));
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  p->objective(block);
  EXPECT_LT((block.rows.row(0).head<3>().transpose() - l).norm(), 1e-15);
  EXPECT_NEAR(block.target(0), 0.5 * l.dot(desired.head<3>()), 1e-18);
  EXPECT_EQ(block.target(1), 0.0);
  EXPECT_EQ(block.target(2), 0.0);
  // Perpendicular rows: normal to l, to each other, of norm sqrt(4) = 2; no rotation columns.
  EXPECT_NEAR(block.rows.row(1).head<3>().dot(l), 0.0, 1e-15);
  EXPECT_NEAR(block.rows.row(2).head<3>().dot(l), 0.0, 1e-15);
  EXPECT_NEAR(block.rows.row(1).dot(block.rows.row(2)), 0.0, 1e-15);
  EXPECT_NEAR(block.rows.row(1).norm(), 2.0, 1e-15);
  EXPECT_NEAR(block.rows.row(2).norm(), 2.0, 1e-15);
  EXPECT_EQ(block.rows.rightCols<3>(), Eigen::Matrix3d::Zero());
}

TEST_F(MoveAlongLineTest, RealTimeCallsDoNotAllocate) {
  auto p = make({{"point", {0, 0, 0}}, {"direction", {0, 1, 0}}});
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  ErrorValue value;
  vt::AllocationScope scope;
  ASSERT_TRUE(p->update(vfkit::FrameState{}, {}));
  p->objective(block);
  p->error(Vector6::Constant(1e-3), value);
  (void)p->nominal_error();
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST_F(MoveAlongLineTest, BadParametersAreNamed) {
  EXPECT_EQ(vt::creation_error(registry_, "move_along_line",
                               {{"point", {0, 0, 0}}, {"direction", {0, 0, 0}}}),
            "direction: expected a non-zero vector, got [0,0,0]");
  EXPECT_EQ(vt::creation_error(registry_, "move_along_line", {{"direction", {0, 0, 1}}}),
            "point: required key is missing");
  EXPECT_EQ(vt::creation_error(registry_, "move_along_line",
                               {{"point", {0, 0, 0}}, {"direction", {0, 0, 1}}, {"gain", 2}}),
            "gain: expected a number in [0, 1], got 2");
  EXPECT_EQ(vt::creation_error(
                registry_, "move_along_line",
                {{"point", {0, 0, 0}}, {"direction", {0, 0, 1}}, {"perpendicular_weight", -1}}),
            "perpendicular_weight: expected a non-negative number, got -1");
}

}  // namespace
