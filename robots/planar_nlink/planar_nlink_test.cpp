#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "allocation_counter.h"
#include "robot_checks.h"
#include "vfkit/plugin_registry.h"
#include "vfkit/sdk/errors.h"

namespace {

using vfkit::Json;
using vfkit::Vector3;

vfkit::PluginPtr<vfkit::Robot> make(const vfkit::PluginRegistry& registry, const Json& params) {
  return registry.create_robot("planar_nlink", params, {});
}

std::string error_of(const vfkit::PluginRegistry& registry, const Json& params) {
  try {
    make(registry, params);
  } catch (const vfkit::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(PlanarNLink, NamesLinksBaseLink1ToNAndTip) {
  vfkit::PluginRegistry registry;
  auto robot = make(registry, {{"links", {0.3, 0.2, 0.1}}});
  EXPECT_EQ(robot->dof(), 3);
  EXPECT_EQ(robot->link_names(),
            (std::vector<std::string>{"base", "link1", "link2", "link3", "tip"}));
  EXPECT_EQ(robot->joint_names(), (std::vector<std::string>{"joint1", "joint2", "joint3"}));
  EXPECT_TRUE(std::isinf(robot->joint_limits().lower[0]) && robot->joint_limits().lower[0] < 0);
  EXPECT_TRUE(std::isinf(robot->joint_limits().upper[2]));
}

TEST(PlanarNLink, TwoLinkMatchesClosedForm) {
  vfkit::PluginRegistry registry;
  const double L1 = 0.7, L2 = 0.4;
  auto robot = make(registry, {{"links", {L1, L2}}});
  const int tip = robot->link_index("tip");
  const int link2 = robot->link_index("link2");
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  vfkit::Jacobian J(6, 2);
  for (int k = 0; k < 300; ++k) {
    const double q1 = angle(rng), q2 = angle(rng);
    ASSERT_TRUE(robot->set_configuration(Eigen::Vector2d(q1, q2)));
    const vfkit::Isometry3& X = robot->link_pose(tip);
    const Vector3 p(L1 * std::cos(q1) + L2 * std::cos(q1 + q2),
                    L1 * std::sin(q1) + L2 * std::sin(q1 + q2), 0.0);
    EXPECT_LT((X.translation() - p).norm(), 1e-14);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(q1 + q2, Vector3::UnitZ()).toRotationMatrix();
    EXPECT_LT((X.linear() - R).cwiseAbs().maxCoeff(), 1e-14);
    // Joint 2 sits at the end of link 1.
    EXPECT_LT(
        (robot->link_pose(link2).translation() - Vector3(L1 * std::cos(q1), L1 * std::sin(q1), 0.0))
            .norm(),
        1e-14);

    robot->point_jacobian(tip, p, J);
    vfkit::Jacobian J_true = vfkit::Jacobian::Zero(6, 2);
    J_true(0, 0) = -L1 * std::sin(q1) - L2 * std::sin(q1 + q2);
    J_true(0, 1) = -L2 * std::sin(q1 + q2);
    J_true(1, 0) = L1 * std::cos(q1) + L2 * std::cos(q1 + q2);
    J_true(1, 1) = L2 * std::cos(q1 + q2);
    J_true(5, 0) = 1.0;
    J_true(5, 1) = 1.0;
    EXPECT_LT((J - J_true).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(PlanarNLink, JacobianOfLink1IgnoresLaterJoints) {
  vfkit::PluginRegistry registry;
  auto robot = make(registry, {{"links", {0.5, 0.5, 0.5}}});
  ASSERT_TRUE(robot->set_configuration(Eigen::Vector3d(0.3, -0.2, 0.9)));
  vfkit::Jacobian J(6, 3);
  const int link1 = robot->link_index("link1");
  robot->point_jacobian(link1, robot->link_pose(link1) * Vector3(0.25, 0.0, 0.0), J);
  EXPECT_EQ(J.rightCols(2).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_NEAR(J(5, 0), 1.0, 1e-15);
}

TEST(PlanarNLink, SixLinkJacobianMatchesFiniteDifferences) {
  vfkit::PluginRegistry registry;
  auto robot = make(registry, {{"links", {0.3, 0.25, 0.2, 0.15, 0.1, 0.05}}});
  const double worst = vfkit::testing::check_jacobians(*robot, 300, 11, Vector3(0.05, -0.02, 0.1));
  EXPECT_LT(worst, 1e-7);
}

// A robot whose Jacobian is off by 1e-6 in one entry: the finite-difference check must see it,
// or the checks above prove nothing.
class SkewedJacobian final : public vfkit::Robot {
 public:
  explicit SkewedJacobian(vfkit::Robot& inner) : inner_(inner) {}
  int dof() const noexcept override { return inner_.dof(); }
  const std::vector<std::string>& link_names() const noexcept override {
    return inner_.link_names();
  }
  const std::vector<std::string>& joint_names() const noexcept override {
    return inner_.joint_names();
  }
  const vfkit::JointLimits& joint_limits() const noexcept override { return inner_.joint_limits(); }

 private:
  bool do_set_configuration(const Eigen::Ref<const vfkit::VectorX>& q) noexcept override {
    return inner_.set_configuration(q);
  }
  const vfkit::Isometry3& do_link_pose(int link) const noexcept override {
    return inner_.link_pose(link);
  }
  void do_point_jacobian(int link, const Vector3& p_base,
                         Eigen::Ref<vfkit::Jacobian> J) const noexcept override {
    inner_.point_jacobian(link, p_base, J);
    J(1, 0) += 1e-6;
  }
  vfkit::Robot& inner_;
};

TEST(PlanarNLink, FiniteDifferenceCheckCatchesAWrongJacobian) {
  vfkit::PluginRegistry registry;
  auto robot = make(registry, {{"links", {0.3, 0.2}}});
  SkewedJacobian skewed(*robot);
  double worst = 0.0;
  EXPECT_NONFATAL_FAILURE(
      worst = vfkit::testing::check_jacobians(skewed, 5, 1, Vector3(0.01, 0.0, 0.0)), "link base");
  EXPECT_GT(worst, 9e-7);
}

TEST(PlanarNLink, JointLimitsAreSymmetricOrPerJoint) {
  vfkit::PluginRegistry registry;
  auto one = make(registry, {{"links", {0.3, 0.2}}, {"joint_limits", {1.5}}});
  EXPECT_EQ(one->joint_limits().lower, Eigen::Vector2d(-1.5, -1.5));
  EXPECT_EQ(one->joint_limits().upper, Eigen::Vector2d(1.5, 1.5));
  auto each = make(registry, {{"links", {0.3, 0.2}}, {"joint_limits", {1.0, 2.0}}});
  EXPECT_EQ(each->joint_limits().lower, Eigen::Vector2d(-1.0, -2.0));
  EXPECT_EQ(each->joint_limits().upper, Eigen::Vector2d(1.0, 2.0));
}

TEST(PlanarNLink, RejectsBadParametersWithPathQualifiedMessages) {
  vfkit::PluginRegistry registry;
  EXPECT_EQ(error_of(registry, {{"links", Json::array()}}),
            "links: expected at least 1 element(s), got 0");
  EXPECT_EQ(error_of(registry, {{"links", {0.3, 0.0}}}),
            "links[1]: expected a positive number, got 0.0");
  EXPECT_EQ(error_of(registry, {{"links", {0.3, -0.2}}}),
            "links[1]: expected a positive number, got -0.2");
  EXPECT_EQ(error_of(registry, Json::object()), "links: required key is missing");
  EXPECT_EQ(error_of(registry, {{"links", {0.3, 0.2, 0.1}}, {"joint_limits", {1.0, 2.0}}}),
            "joint_limits: expected 0, 1 or 3 entries (one per link), got 2");
  EXPECT_EQ(error_of(registry, {{"links", {0.3}}, {"joint_limits", {-1.0}}}),
            "joint_limits[0]: expected a positive number, got -1.0");
}

TEST(PlanarNLink, RejectsWrongConfigurationLeavingPoseUnchanged) {
  vfkit::PluginRegistry registry;
  auto robot = make(registry, {{"links", {0.3, 0.2}}});
  ASSERT_TRUE(robot->set_configuration(Eigen::Vector2d(0.1, 0.2)));
  const vfkit::Isometry3 before = robot->link_pose(robot->link_index("tip"));
  EXPECT_FALSE(robot->set_configuration(Eigen::Vector3d(0.1, 0.2, 0.3)));
  EXPECT_FALSE(robot->set_configuration(Eigen::Vector2d(0.1, std::nan(""))));
  EXPECT_TRUE(robot->link_pose(robot->link_index("tip")).isApprox(before, 0.0));
}

TEST(PlanarNLink, SetConfigurationAndJacobianAllocateNothing) {
  vfkit::PluginRegistry registry;
  auto robot = make(registry, {{"links", {0.3, 0.25, 0.2, 0.15, 0.1, 0.05}}});
  const int tip = robot->link_index("tip");
  vfkit::Jacobian J(6, 6);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(6, 0.3);
  vfkit::testing::AllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    q[k % 6] += 0.01;
    robot->set_configuration(q);
    robot->point_jacobian(tip, robot->link_pose(tip).translation(), J);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
