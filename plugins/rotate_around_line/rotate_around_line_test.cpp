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

class RotateAroundLineTest : public ::testing::Test {
 protected:
  vfkit::PluginPtr<vfkit::Primitive> make(const Json& params) {
    return registry_.create_primitive("rotate_around_line", params, {});
  }
  vfkit::PluginRegistry registry_;
};

TEST_F(RotateAroundLineTest, LoadsAsPolygonWithThreeRows) {
  auto p = make({{"direction", {0, 0, 1}}});
  EXPECT_EQ(p->shape(), ErrorShape::polygon);
  EXPECT_EQ(p->objective_rows(), 3);
}

// Table I, evaluated directly: delta = (q / |q|) x l_t with q = l_t - l_r (l_t . l_r); its norm
// is |sin(elevation of l_t over the plane normal to l_r)| = |l_t . l_r|.
TEST_F(RotateAroundLineTest, NominalErrorMatchesTableOne) {
  std::mt19937 rng(41);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector3 l_r = vt::random_unit(rng);
    auto p = make({{"direction", as_json(2.0 * l_r)}});
    const vfkit::FrameState frame = vt::random_frame(rng, 0.1);
    ASSERT_TRUE(p->update(frame, {}));
    const Vector3 l_t = frame.R_base.col(2);
    const Vector3 q = l_t - l_r * l_t.dot(l_r);
    const Vector3 delta = q.normalized().cross(l_t);
    const double elevation = std::asin(std::clamp(l_t.dot(l_r), -1.0, 1.0));
    EXPECT_NEAR(p->nominal_error(), delta.norm(), 1e-12);
    EXPECT_NEAR(p->nominal_error(), std::abs(std::sin(elevation)), 1e-12);
  }
}

TEST_F(RotateAroundLineTest, RotationAboutTheLineKeepsTheErrorNorm) {
  std::mt19937 rng(42);
  const Vector3 l_r = vt::random_unit(rng);
  auto p = make({{"direction", as_json(l_r)}});
  const vfkit::FrameState frame = vt::random_frame(rng, 0.1);
  ASSERT_TRUE(p->update(frame, {}));
  ErrorValue at_zero, turned, rolled;
  p->error(Vector6::Zero(), at_zero);
  Vector6 dx;
  dx << 0.01, 0.02, 0.03, 0.4 * l_r;
  p->error(dx, turned);
  EXPECT_NEAR(turned.e.head<2>().norm(), at_zero.e.head<2>().norm(), 1e-15);
  dx.tail<3>() = 0.4 * frame.R_base.col(2);  // roll about the tool axis: l' = l_t
  p->error(dx, rolled);
  EXPECT_LT((rolled.e - at_zero.e).norm(), 1e-15);
}

TEST_F(RotateAroundLineTest, DerivativeAndGradientMatchFiniteDifferences) {
  std::mt19937 rng(43);
  for (int trial = 0; trial < 100; ++trial) {
    auto p = make({{"direction", as_json(vt::random_unit(rng))}});
    ASSERT_TRUE(p->update(vt::random_frame(rng, 0.1), {}));
    const Vector6 dx = vt::random_dx(rng, 0.01, 0.3);
    EXPECT_LT(vt::derivative_error(*p, dx), 1e-6) << "trial " << trial;
    EXPECT_LT(vt::gradient_error(*p, dx), 1e-6) << "trial " << trial;
  }
}

TEST_F(RotateAroundLineTest, DerivativeMatchesNearThePreferredState) {
  // l_t almost perpendicular to l_r: the error is small and the polygon is active.
  auto p = make({{"direction", {0, 0, 1}}});
  vfkit::FrameState frame;
  frame.R_base = Eigen::AngleAxisd(M_PI / 2 - 1e-3, Vector3::UnitY()).toRotationMatrix();
  ASSERT_TRUE(p->update(frame, {}));
  EXPECT_NEAR(p->nominal_error(), std::sin(1e-3), 1e-12);
  std::mt19937 rng(44);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector6 dx = vt::random_dx(rng, 1e-3, 1e-3);
    EXPECT_LT(vt::derivative_error(*p, dx), 1e-6);
    EXPECT_LT(vt::gradient_error(*p, dx), 1e-6);
  }
}

TEST_F(RotateAroundLineTest, ObjectiveRotatesAboutTheLineWithTheUser) {
  const Vector3 l_r = Vector3(2, -1, 2) / 3.0;
  auto p = make({{"direction", as_json(l_r)}, {"gain", 0.8}, {"perpendicular_weight", 0.25}});
  Vector6 desired;
  desired << 1e-4, 2e-4, 3e-4, 0.01, 0.02, -0.03;
  ASSERT_TRUE(p->update(vfkit::FrameState{}, vt::command_with(desired)));
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  p->objective(block);
  EXPECT_LT((block.rows.row(0).tail<3>().transpose() - l_r).norm(), 1e-15);
  EXPECT_NEAR(block.target(0), 0.8 * l_r.dot(desired.tail<3>()), 1e-17);
  EXPECT_EQ(block.target(1), 0.0);
  EXPECT_EQ(block.target(2), 0.0);
  EXPECT_NEAR(block.rows.row(1).norm(), 0.5, 1e-15);
  EXPECT_NEAR(block.rows.row(2).norm(), 0.5, 1e-15);
  EXPECT_NEAR(block.rows.row(1).tail<3>().dot(l_r), 0.0, 1e-15);
  EXPECT_NEAR(block.rows.row(2).tail<3>().dot(l_r), 0.0, 1e-15);
  EXPECT_EQ(block.rows.leftCols<3>(), Eigen::Matrix3d::Zero());
}

TEST_F(RotateAroundLineTest, ToolAlongTheLineGivesTheLargestErrorWithoutNaN) {
  auto p = make({{"direction", {0, 0, 1}}});
  ASSERT_TRUE(p->update(vfkit::FrameState{}, {}));  // l_t = z = l_r
  ErrorValue value;
  p->error(Vector6::Zero(), value);
  EXPECT_TRUE(value.e.allFinite());
  EXPECT_TRUE(value.de_ddx.allFinite());
  EXPECT_NEAR(value.e.head<2>().norm(), 1.0, 1e-15);
}

TEST_F(RotateAroundLineTest, RealTimeCallsDoNotAllocate) {
  auto p = make({{"direction", {0, 1, 0}}});
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  ErrorValue value;
  vt::AllocationScope scope;
  ASSERT_TRUE(p->update(vfkit::FrameState{}, {}));
  p->objective(block);
  p->error(Vector6::Constant(1e-3), value);
  (void)p->nominal_error();
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST_F(RotateAroundLineTest, BadParametersAreNamed) {
  EXPECT_EQ(vt::creation_error(registry_, "rotate_around_line", {{"direction", {0, 0, 0}}}),
            "direction: expected a non-zero vector, got [0,0,0]");
  EXPECT_EQ(
      vt::creation_error(registry_, "rotate_around_line", {{"direction", {0, 0, 1}}, {"gain", -1}}),
      "gain: expected a number in [0, 1], got -1");
  EXPECT_EQ(vt::creation_error(registry_, "rotate_around_line",
                               {{"direction", {0, 0, 1}}, {"point", {0, 0, 0}}}),
            "point: unknown key (known: direction, gain, perpendicular_weight)");
}

}  // namespace
