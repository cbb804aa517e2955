#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "allocation_counter.h"
#include "robot_checks.h"
#include "vfkit/plugin_registry.h"
#include "vfkit/sdk/errors.h"
#include "vfkit/sdk/kinematic_chain.h"

namespace {

using vfkit::Json;
using vfkit::Vector3;
constexpr double kPi = std::numbers::pi;

std::string error_of(const vfkit::PluginRegistry& registry, const Json& params) {
  try {
    registry.create_robot("dh_chain", params, {});
  } catch (const vfkit::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// A mixed chain (revolute and prismatic, twists, offsets, base and tool transforms), written
// once in the standard convention and once, equivalently, in the modified convention.
Json standard_rows() {
  return Json::array({
      {{"a", 0.1}, {"alpha", kPi / 2}, {"d", 0.3}, {"theta", 0.2}, {"lower", -2}, {"upper", 2}},
      {{"type", "prismatic"},
       {"a", 0.05},
       {"alpha", -kPi / 2},
       {"d", 0.1},
       {"theta", -0.4},
       {"lower", 0.0},
       {"upper", 0.2}},
      {{"a", 0.25}, {"alpha", 0.3}, {"d", -0.02}, {"theta", 0.0}, {"lower", -3}, {"upper", 3}},
      {{"a", 0.0}, {"alpha", kPi / 2}, {"d", 0.15}, {"theta", 1.0}, {"lower", -3}, {"upper", 3}},
  });
}
const Json kBase = {{"position", {0.1, -0.2, 0.05}}, {"rpy", {0.1, -0.3, 0.7}}};
const Json kTool = {{"position", {0.0, 0.02, 0.11}}, {"rpy", {0.0, kPi / 2, 0.0}}};

TEST(DhChain, StandardPlanarChainMatchesClosedForm) {
  vfkit::PluginRegistry registry;
  const std::vector<double> L = {0.3, 0.25, 0.2, 0.15, 0.1, 0.05};
  Json rows = Json::array();
  for (double l : L) rows.push_back({{"a", l}});
  auto robot = registry.create_robot("dh_chain", {{"joints", rows}}, {});
  ASSERT_EQ(robot->dof(), 6);
  EXPECT_EQ(robot->link_names().front(), "base");
  EXPECT_EQ(robot->link_names()[6], "link6");
  EXPECT_EQ(robot->link_names().back(), "tool");
  const int tool = robot->link_index("tool");
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  vfkit::Jacobian J(6, 6);
  for (int k = 0; k < 300; ++k) {
    Eigen::VectorXd q(6);
    for (int i = 0; i < 6; ++i) q[i] = angle(rng);
    ASSERT_TRUE(robot->set_configuration(q));
    // x = sum L_i cos(theta_i), theta_i = q_1 + ... + q_i; standard DH frame i ends link i.
    double theta = 0, x = 0, y = 0;
    Eigen::Matrix<double, 6, 1> xs, ys;
    for (int i = 0; i < 6; ++i) {
      theta += q[i];
      x += L[i] * std::cos(theta);
      y += L[i] * std::sin(theta);
      xs[i] = x;
      ys[i] = y;
      const Vector3 p_link =
          robot->link_pose(robot->link_index("link" + std::to_string(i + 1))).translation();
      EXPECT_LT((p_link - Vector3(x, y, 0)).norm(), 1e-14);
    }
    const vfkit::Isometry3& X = robot->link_pose(tool);
    EXPECT_LT((X.linear() - Eigen::AngleAxisd(theta, Vector3::UnitZ()).toRotationMatrix())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-14);
    robot->point_jacobian(tool, X.translation(), J);
    for (int i = 0; i < 6; ++i) {
      // Joint i sits at the end of link i-1 (the origin for i = 0).
      const double ox = i == 0 ? 0.0 : xs[i - 1], oy = i == 0 ? 0.0 : ys[i - 1];
      EXPECT_NEAR(J(0, i), -(y - oy), 1e-14);
      EXPECT_NEAR(J(1, i), x - ox, 1e-14);
      EXPECT_NEAR(J(5, i), 1.0, 1e-15);
      EXPECT_EQ(J.col(i).segment<3>(2).norm(), 0.0);
    }
  }
}

TEST(DhChain, CylindricalChainWithPrismaticJointsMatchesClosedForm) {
  vfkit::PluginRegistry registry;
  const double d1 = 0.4;
  auto robot = registry.create_robot(
      "dh_chain",
      {{"joints",
        {{{"d", d1}},
         {{"type", "prismatic"}, {"alpha", -kPi / 2}, {"lower", -0.1}, {"upper", 0.3}},
         {{"type", "prismatic"}, {"lower", 0.0}, {"upper", 0.5}}}}},
      {});
  const int tool = robot->link_index("tool");
  std::mt19937 rng(2);
  vfkit::Jacobian J(6, 3);
  for (int k = 0; k < 300; ++k) {
    const Eigen::VectorXd q = vfkit::testing::random_configuration(robot->joint_limits(), rng);
    ASSERT_TRUE(robot->set_configuration(q));
    const double c = std::cos(q[0]), s = std::sin(q[0]);
    const Vector3 p(-q[2] * s, q[2] * c, d1 + q[1]);
    EXPECT_LT((robot->link_pose(tool).translation() - p).norm(), 1e-15);
    robot->point_jacobian(tool, p, J);
    Eigen::Matrix<double, 6, 3> J_true = Eigen::Matrix<double, 6, 3>::Zero();
    J_true.col(0) << -q[2] * c, -q[2] * s, 0, 0, 0, 1;
    J_true.col(1) << 0, 0, 1, 0, 0, 0;
    J_true.col(2) << -s, c, 0, 0, 0, 0;
    EXPECT_LT((J - J_true).cwiseAbs().maxCoeff(), 1e-15);
  }
}

// Standard row i: Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i). Regrouping the product,
// modified row 1 is (0, 0, d_1, theta_1), row i > 1 is (a_{i-1}, alpha_{i-1}, d_i, theta_i),
// and the trailing Tx(a_n) Rx(alpha_n) goes into the tool.
TEST(DhChain, StandardAndModifiedConventionsAgree) {
  vfkit::PluginRegistry registry;
  const Json standard = standard_rows();
  Json modified = Json::array();
  for (std::size_t i = 0; i < standard.size(); ++i) {
    Json row = standard[i];
    row["a"] = i == 0 ? 0.0 : standard[i - 1]["a"].get<double>();
    row["alpha"] = i == 0 ? 0.0 : standard[i - 1]["alpha"].get<double>();
    modified.push_back(row);
  }
  // Tool of the modified chain: Tx(a_n) Rx(alpha_n) * tool.
  const double an = standard.back()["a"], alphan = standard.back()["alpha"];
  vfkit::Isometry3 X_tool = vfkit::Isometry3::Identity();
  X_tool.linear() = (Eigen::AngleAxisd(kPi / 2, Vector3::UnitY())).toRotationMatrix();
  X_tool.translation() = Vector3(0.0, 0.02, 0.11);
  vfkit::Isometry3 X_n = vfkit::Isometry3::Identity();
  X_n.translation() = Vector3(an, 0, 0);
  X_n.linear() = Eigen::AngleAxisd(alphan, Vector3::UnitX()).toRotationMatrix();
  const vfkit::Isometry3 X_tool_mod = X_n * X_tool;
  const Eigen::Vector3d rpy = X_tool_mod.linear().eulerAngles(2, 1, 0).reverse();
  const Json tool_mod = {
      {"position",
       {X_tool_mod.translation().x(), X_tool_mod.translation().y(), X_tool_mod.translation().z()}},
      {"rpy", {rpy.x(), rpy.y(), rpy.z()}}};

  auto a = registry.create_robot("dh_chain",
                                 {{"joints", standard}, {"base", kBase}, {"tool", kTool}}, {});
  auto b = registry.create_robot(
      "dh_chain",
      {{"convention", "modified"}, {"joints", modified}, {"base", kBase}, {"tool", tool_mod}}, {});
  const int tool_a = a->link_index("tool"), tool_b = b->link_index("tool");
  std::mt19937 rng(4);
  vfkit::Jacobian Ja(6, 4), Jb(6, 4);
  for (int k = 0; k < 300; ++k) {
    const Eigen::VectorXd q = vfkit::testing::random_configuration(a->joint_limits(), rng);
    ASSERT_TRUE(a->set_configuration(q));
    ASSERT_TRUE(b->set_configuration(q));
    EXPECT_LT((a->link_pose(tool_a).matrix() - b->link_pose(tool_b).matrix()).cwiseAbs().maxCoeff(),
              1e-14);
    const Vector3 p = a->link_pose(tool_a) * Vector3(0.01, 0.02, 0.03);
    a->point_jacobian(tool_a, p, Ja);
    b->point_jacobian(tool_b, p, Jb);
    EXPECT_LT((Ja - Jb).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(DhChain, JacobianMatchesFiniteDifferencesInBothConventions) {
  vfkit::PluginRegistry registry;
  for (const char* convention : {"standard", "modified"}) {
    auto robot = registry.create_robot(
        "dh_chain",
        {{"convention", convention}, {"joints", standard_rows()}, {"base", kBase}, {"tool", kTool}},
        {});
    const double worst =
        vfkit::testing::check_jacobians(*robot, 300, 9, Vector3(0.03, -0.01, 0.02));
    EXPECT_LT(worst, 1e-7) << convention;
  }
}

TEST(DhChain, LimitsAreReportedAndHugeMeansNone) {
  vfkit::PluginRegistry registry;
  auto robot = registry.create_robot(
      "dh_chain", {{"joints", {{{"lower", -1.0}, {"upper", 2.0}}, {{"a", 0.1}}}}}, {});
  EXPECT_EQ(robot->joint_limits().lower[0], -1.0);
  EXPECT_EQ(robot->joint_limits().upper[0], 2.0);
  EXPECT_TRUE(std::isinf(robot->joint_limits().lower[1]) && robot->joint_limits().lower[1] < 0);
  EXPECT_TRUE(std::isinf(robot->joint_limits().upper[1]) && robot->joint_limits().upper[1] > 0);
}

TEST(DhChain, RejectsBadParametersWithPathQualifiedMessages) {
  vfkit::PluginRegistry registry;
  EXPECT_EQ(error_of(registry, {{"joints", Json::array()}}),
            "joints: expected at least 1 element(s), got 0");
  EXPECT_EQ(error_of(registry, Json::object()), "joints: required key is missing");
  EXPECT_EQ(error_of(registry, {{"joints", {{{"a", 0.1}}, {{"type", "spherical"}}}}}),
            "joints[1].type: expected one of: revolute, prismatic; got \"spherical\"");
  EXPECT_EQ(error_of(registry, {{"joints", {{{"lower", 1.0}, {"upper", 0.5}}}}}),
            "joints[0].upper: expected a value >= lower = 1.0, got 0.5");
  EXPECT_EQ(error_of(registry, {{"convention", "craig"}, {"joints", {{{"a", 0.1}}}}}),
            "convention: expected one of: standard, modified; got \"craig\"");
  EXPECT_EQ(error_of(registry, {{"joints", {{{"a", 0.1}}}}, {"tool", {{"rpy", {0, 0}}}}}),
            "tool.rpy: expected an array of 3 numbers, got [0,0]");
  EXPECT_EQ(
      error_of(registry, {{"joints", {{{"alfa", 0.1}}}}}).rfind("joints[0].alfa: unknown key", 0),
      0u);
}

TEST(DhChain, SetConfigurationAndJacobianAllocateNothing) {
  vfkit::PluginRegistry registry;
  auto robot = registry.create_robot(
      "dh_chain", {{"joints", standard_rows()}, {"base", kBase}, {"tool", kTool}}, {});
  const int tool = robot->link_index("tool");
  vfkit::Jacobian J(6, 4);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(4, 0.1);
  vfkit::testing::AllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    q[k % 4] += 0.001;
    robot->set_configuration(q);
    robot->point_jacobian(tool, robot->link_pose(tool).translation(), J);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

// The chain itself, without a plugin: fixed frames hanging off an earlier link (a tree) get
// the Jacobian columns of their own ancestors only, and malformed joints are refused.
TEST(KinematicChain, BranchesGetTheirAncestorsColumnsOnly) {
  vfkit::KinematicChain chain("base");
  vfkit::ChainJoint j1;
  j1.name = "j1";
  j1.type = vfkit::JointType::revolute;
  j1.child = "a";
  const int a = chain.add(j1);
  vfkit::ChainJoint j2 = j1;
  j2.name = "j2";
  j2.child = "b";
  j2.X_parent_joint.translation() = Vector3(1, 0, 0);
  chain.add(j2);
  vfkit::ChainJoint side;
  side.name = "side";
  side.child = "c";
  side.parent = a;
  side.X_parent_joint.translation() = Vector3(0, 2, 0);
  const int c = chain.add(side);
  ASSERT_EQ(chain.dof(), 2);
  chain.compute(Eigen::Vector2d(kPi / 2, 0.3));
  EXPECT_LT((chain.link_pose(c).translation() - Vector3(-2, 0, 0)).norm(), 1e-15);
  vfkit::Jacobian J(6, 2);
  chain.point_jacobian(c, chain.link_pose(c).translation(), J);
  EXPECT_LT((J.col(0) - (Eigen::Matrix<double, 6, 1>() << 0, -2, 0, 0, 0, 1).finished()).norm(),
            1e-15);
  EXPECT_EQ(J.col(1).norm(), 0.0);

  vfkit::ChainJoint again = j1;  // child "a" exists
  EXPECT_THROW(chain.add(again), std::invalid_argument);
  vfkit::ChainJoint zero_axis = j1;
  zero_axis.child = "d";
  zero_axis.axis = Vector3::Zero();
  EXPECT_THROW(chain.add(zero_axis), std::invalid_argument);
  vfkit::ChainJoint bad_parent = side;
  bad_parent.child = "e";
  bad_parent.parent = 42;
  EXPECT_THROW(chain.add(bad_parent), std::invalid_argument);
}

}  // namespace
