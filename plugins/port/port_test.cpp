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

class PortTest : public ::testing::Test {
 protected:
  vfkit::PluginPtr<vfkit::Primitive> make(const Json& params) {
    return registry_.create_primitive("port", params, {});
  }
  vfkit::PluginRegistry registry_;
};

TEST_F(PortTest, LoadsAsPolygonWithTwoRows) {
  auto p = make({{"port", {0, 0, 0.03}}});
  EXPECT_EQ(p->shape(), ErrorShape::polygon);
  EXPECT_EQ(p->objective_rows(), 2);
}

TEST_F(PortTest, NominalErrorIsDistanceFromPortToShaftLine) {
  std::mt19937 rng(61);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector3 port = vt::random_vector(rng, 0.05);
    auto p = make({{"port", as_json(port)}});
    const vfkit::FrameState frame = vt::random_frame(rng, 0.05);
    ASSERT_TRUE(p->update(frame, {}));
    EXPECT_NEAR(p->nominal_error(), (frame.p_base - port).cross(frame.R_base.col(2)).norm(), 1e-15);
  }
}

TEST_F(PortTest, SlidingAlongTheShaftLeavesErrorUnchanged) {
  std::mt19937 rng(62);
  auto p = make({{"port", as_json(vt::random_vector(rng, 0.05))}});
  const vfkit::FrameState frame = vt::random_frame(rng, 0.05);
  ASSERT_TRUE(p->update(frame, {}));
  ErrorValue at_zero, slid;
  p->error(Vector6::Zero(), at_zero);
  Vector6 dx;
  dx << 0.02 * frame.R_base.col(2), Vector3::Zero();
  p->error(dx, slid);
  EXPECT_LT((slid.e - at_zero.e).norm(), 1e-15);
}

TEST_F(PortTest, PivotingAboutThePortKeepsZeroError) {
  const Vector3 port(0.01, 0.02, 0.03);
  auto p = make({{"port", as_json(port)}});
  vfkit::FrameState frame;
  frame.p_base = port;  // the shaft passes through the port
  std::mt19937 rng(63);
  frame.R_base = vt::random_rotation(rng);
  ASSERT_TRUE(p->update(frame, {}));
  Vector6 dx;
  dx << Vector3::Zero(), vt::random_vector(rng, 0.2);
  ErrorValue value;
  p->error(dx, value);
  EXPECT_LT(value.e.norm(), 1e-15);
}

TEST_F(PortTest, ErrorNormIsTheDistanceToTheLinearisedShaft) {
  std::mt19937 rng(64);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector3 port = vt::random_vector(rng, 0.05);
    auto p = make({{"port", as_json(port)}});
    const vfkit::FrameState frame = vt::random_frame(rng, 0.05);
    ASSERT_TRUE(p->update(frame, {}));
    const Vector6 dx = vt::random_dx(rng, 0.005, 0.02);
    const Vector3 l = frame.R_base.col(2) + dx.tail<3>().cross(frame.R_base.col(2));
    const double distance = (frame.p_base + dx.head<3>() - port).cross(l.normalized()).norm();
    ErrorValue value;
    p->error(dx, value);
    // e drops the offset's component along the un-rotated axis: O(|dw|) relative.
    EXPECT_LE(value.e.head<2>().norm(), distance + 1e-15);
    EXPECT_GT(value.e.head<2>().norm(), (1.0 - 0.1) * distance);
  }
}

TEST_F(PortTest, DerivativeAndGradientMatchFiniteDifferences) {
  std::mt19937 rng(65);
  for (int trial = 0; trial < 100; ++trial) {
    auto p = make({{"port", as_json(vt::random_vector(rng, 0.05))}});
    ASSERT_TRUE(p->update(vt::random_frame(rng, 0.05), {}));
    const Vector6 dx = vt::random_dx(rng, 0.01, 0.3);
    EXPECT_LT(vt::derivative_error(*p, dx), 1e-6) << "trial " << trial;
    EXPECT_LT(vt::gradient_error(*p, dx), 1e-6) << "trial " << trial;
  }
}

TEST_F(PortTest, ObjectiveAsksForNoLateralMotionOrAPullBack) {
  const Vector3 port(0.0, 0.0, 0.0);
  auto p = make({{"port", as_json(port)}, {"return_gain", 0.5}});
  vfkit::FrameState frame;
  frame.p_base = Vector3(0.002, -0.004, 0.01);  // l_t = z: lateral offset (0.002, -0.004)
  ASSERT_TRUE(p->update(frame, {}));
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(2, 6), vfkit::VectorX::Zero(2)};
  p->objective(block);
  const Vector3 asked = block.rows.leftCols<3>().transpose() * block.target;
  EXPECT_LT((asked - Vector3(-0.001, 0.002, 0.0)).norm(), 1e-15);
  EXPECT_LT((block.rows.leftCols<3>() * Vector3::UnitZ()).norm(), 1e-15);
  EXPECT_EQ(block.rows.rightCols<3>(), (Eigen::Matrix<double, 2, 3>::Zero()));
}

TEST_F(PortTest, RealTimeCallsDoNotAllocate) {
  auto p = make({{"port", {0, 0, 0.03}}});
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(2, 6), vfkit::VectorX::Zero(2)};
  ErrorValue value;
  vt::AllocationScope scope;
  ASSERT_TRUE(p->update(vfkit::FrameState{}, {}));
  p->objective(block);
  p->error(Vector6::Constant(1e-3), value);
  (void)p->nominal_error();
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST_F(PortTest, BadParametersAreNamed) {
  EXPECT_EQ(vt::creation_error(registry_, "port", Json::object()), "port: required key is missing");
  EXPECT_EQ(vt::creation_error(registry_, "port", {{"port", {0, 0, 0}}, {"return_gain", 3}}),
            "return_gain: expected a number in [0, 1], got 3");
}

}  // namespace
