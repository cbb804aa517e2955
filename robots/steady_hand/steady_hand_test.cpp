#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "allocation_counter.h"
#include "robot_checks.h"
#include "vfkit/plugin_registry.h"
#include "vfkit/sdk/errors.h"

namespace {

using vfkit::Json;
using vfkit::Matrix3;
using vfkit::Vector3;
using vfkit::VectorX;

std::string error_of(const vfkit::PluginRegistry& registry, const Json& params) {
  try {
    registry.create_robot("steady_hand", params, {});
  } catch (const vfkit::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

Matrix3 rot(double angle, const Vector3& axis) {
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

TEST(SteadyHand, HasSevenJointsAndTheTaskLinks) {
  vfkit::PluginRegistry registry;
  auto robot = registry.create_robot("steady_hand", Json::object(), {});
  EXPECT_EQ(robot->dof(), 7);
  EXPECT_EQ(robot->joint_names(),
            (std::vector<std::string>{"stage_x", "stage_y", "stage_z", "rcm_tilt_x", "rcm_tilt_y",
                                      "tool_roll", "tool_insertion"}));
  for (const char* name : {"base", "tool_holder", "handle", "tool_tip", "rcm_outer"}) {
    EXPECT_NO_THROW(robot->link_index(name)) << name;
  }
  EXPECT_DOUBLE_EQ(robot->joint_limits().lower[0], -0.05);
  EXPECT_DOUBLE_EQ(robot->joint_limits().upper[5], std::numbers::pi);
}

TEST(SteadyHand, TheHandleAndTheTipHangOffTheToolHolderAndMoveRigidlyWithIt) {
  vfkit::PluginRegistry registry;
  auto robot = registry.create_robot("steady_hand", Json::object(), {});
  const int holder = robot->link_index("tool_holder");
  const int n = static_cast<int>(robot->link_names().size());
  for (int link = 0; link < n; ++link) {
    const std::string& name = robot->link_names()[static_cast<std::size_t>(link)];
    const int expected = name == "handle" || name == "tool_tip" ? holder : link - 1;
    EXPECT_EQ(robot->link_parent(link), expected) << name;
  }
  // A fixed child keeps its pose in its parent's frame whatever q is.
  const auto in_parent = [&](int link) {
    return robot->link_pose(robot->link_parent(link)).inverse() * robot->link_pose(link);
  };
  const int handle = robot->link_index("handle"), tip = robot->link_index("tool_tip");
  EXPECT_TRUE(robot->set_configuration(VectorX::Zero(7)));
  const vfkit::Isometry3 handle0 = in_parent(handle), tip0 = in_parent(tip);
  VectorX q(7);
  q << 0.01, -0.02, 0.03, 0.3, -0.2, 1.0, 0.01;
  EXPECT_TRUE(robot->set_configuration(q));
  EXPECT_TRUE(in_parent(handle).isApprox(handle0, 1e-12));
  EXPECT_TRUE(in_parent(tip).isApprox(tip0, 1e-12));
}

TEST(SteadyHand, ZeroConfigurationPutsTheTipAtTheOriginPointingDown) {
  vfkit::PluginRegistry registry;
  auto robot = registry.create_robot("steady_hand", Json::object(), {});
  ASSERT_TRUE(robot->set_configuration(Eigen::VectorXd::Zero(7)));
  const vfkit::Isometry3& X_tip = robot->link_pose(robot->link_index("tool_tip"));
  EXPECT_LT(X_tip.translation().norm(), 1e-15);
  EXPECT_LT((X_tip.linear().col(2) - Vector3(0, 0, -1)).norm(), 1e-15);  // shaft points down
  EXPECT_LT((robot->link_pose(robot->link_index("tool_holder")).translation() - Vector3(0, 0, 0.10))
                .norm(),
            1e-15);
  EXPECT_LT(
      (robot->link_pose(robot->link_index("handle")).translation() - Vector3(0, 0, 0.14)).norm(),
      1e-15);
}

// Independent closed form: p_tip = s + c + R (0, 0, L - h + d) with
// R = Rx(pi) Rx(a) Ry(b) Rz(r), s = stage positions, c = RCM position.
TEST(SteadyHand, MatchesClosedFormAndKeepsTheShaftOnTheRcmPoint) {
  vfkit::PluginRegistry registry;
  const double L = 0.12, h = 0.04;
  const Vector3 c(0.01, -0.02, 0.06), handle(0.01, 0.0, -0.03);
  auto robot = registry.create_robot("steady_hand",
                                     {{"tool_length", L},
                                      {"tool_holder_offset", h},
                                      {"rcm_position", {c.x(), c.y(), c.z()}},
                                      {"handle_offset", {handle.x(), handle.y(), handle.z()}}},
                                     {});
  const int tip = robot->link_index("tool_tip");
  const int holder = robot->link_index("tool_holder");
  const int handle_link = robot->link_index("handle");
  std::mt19937 rng(3);
  for (int k = 0; k < 300; ++k) {
    const Eigen::VectorXd q = vfkit::testing::random_configuration(robot->joint_limits(), rng);
    ASSERT_TRUE(robot->set_configuration(q));
    const Vector3 s = q.head<3>();
    const Matrix3 R = rot(std::numbers::pi, Vector3::UnitX()) * rot(q[3], Vector3::UnitX()) *
                      rot(q[4], Vector3::UnitY()) * rot(q[5], Vector3::UnitZ());
    const Vector3 p_holder = s + c + R * Vector3(0, 0, q[6] - h);
    EXPECT_LT((robot->link_pose(holder).translation() - p_holder).norm(), 1e-15);
    EXPECT_LT((robot->link_pose(tip).translation() - (p_holder + R * Vector3(0, 0, L))).norm(),
              1e-15);
    EXPECT_LT((robot->link_pose(tip).linear() - R).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((robot->link_pose(handle_link).translation() - (p_holder + R * handle)).norm(),
              1e-15);
    // The remote centre (moved by the stages) stays on the shaft line.
    const Vector3 axis = R.col(2);
    const Vector3 d = s + c - p_holder;
    EXPECT_LT((d - d.dot(axis) * axis).norm(), 1e-15);
  }
}

TEST(SteadyHand, JacobianMatchesFiniteDifferences) {
  vfkit::PluginRegistry registry;
  auto robot = registry.create_robot("steady_hand", Json::object(), {});
  const double worst = vfkit::testing::check_jacobians(*robot, 300, 5, Vector3(0.01, -0.02, 0.03));
  EXPECT_LT(worst, 1e-7);
}

TEST(SteadyHand, RejectsBadParametersWithPathQualifiedMessages) {
  vfkit::PluginRegistry registry;
  EXPECT_EQ(error_of(registry, {{"tool_length", 0.0}}),
            "tool_length: expected a positive number, got 0.0");
  EXPECT_EQ(error_of(registry, {{"joint_lower", {0.0, 0.0}}}),
            "joint_lower: expected at least 7 element(s), got 2");
  EXPECT_EQ(error_of(registry, {{"joint_upper", {0.05, 0.05, -0.06, 0.5, 0.5, 3.0, 0.02}}}),
            "joint_upper[2]: expected a value above joint_lower[2] = -0.05, got -0.06");
  EXPECT_EQ(error_of(registry, {{"tool_lenght", 0.1}}).rfind("tool_lenght: unknown key", 0), 0u);
}

TEST(SteadyHand, SetConfigurationAndJacobianAllocateNothing) {
  vfkit::PluginRegistry registry;
  auto robot = registry.create_robot("steady_hand", Json::object(), {});
  const int tip = robot->link_index("tool_tip");
  vfkit::Jacobian J(6, 7);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(7, 0.01);
  vfkit::testing::AllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    q[k % 7] += 0.001;
    robot->set_configuration(q);
    robot->point_jacobian(tip, robot->link_pose(tip).translation(), J);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
