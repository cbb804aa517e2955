// The urdf plugin against orocos KDL (an independent implementation of the same kinematics),
// built here from urdfdom's model the way kdl_parser does it, on every robot description in
// robots/urdf/models; against finite differences of its own FK; against the closed form of the
// planar 2-link fixture; and its error messages.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <set>

#include <unistd.h>

#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include "allocation_counter.h"
#include "kdl_chain.h"
#include "robot_checks.h"
#include "vfkit/plugin_registry.h"
#include "vfkit/sdk/errors.h"

namespace {

namespace fs = std::filesystem;
using vfkit::Json;
using vfkit::Vector3;

const fs::path kUrdfDir = fs::path(VFKIT_URDF_MODELS_DIR);

struct ChainSpec {
  std::string base, tip;
  int dof;
};
// Base and end links from robots/urdf/models/SOURCES.md. Every .urdf file there must be listed.
const std::map<std::string, std::vector<ChainSpec>> kChains = {
    {"panda.urdf", {{"panda_link0", "panda_link8", 7}, {"panda_link0", "panda_hand_tcp", 7}}},
    {"iiwa14.urdf", {{"iiwa_link_0", "iiwa_link_ee", 7}}},
    {"ur5e.urdf", {{"base_link", "tool0", 6}}},
    {"ur5.urdf", {{"base_link", "tool0", 6}}},
    {"dvrk_psm.urdf", {{"PSM1_base_link", "PSM1_tool_tip_link", 6}}},
    {"planar_2link.urdf", {{"base", "tip", 2}}},
};

vfkit::PluginPtr<vfkit::Robot> load(const vfkit::PluginRegistry& registry, const fs::path& file,
                                    const std::string& base, const std::string& tip) {
  return registry.create_robot(
      "urdf", {{"file", file.string()}, {"base_link", base}, {"tip_link", tip}}, {});
}

std::string error_of(const vfkit::PluginRegistry& registry, const Json& params) {
  try {
    registry.create_robot("urdf", params, {});
  } catch (const vfkit::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// The KDL chain from `base` to `tip` (tests/support/kdl_chain.h).
KDL::Chain kdl_chain(const fs::path& file, const std::string& base, const std::string& tip) {
  try {
    return vfkit::testing::kdl_chain(file, base, tip);
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what();
    return KDL::Chain();
  }
}

TEST(Urdf, EveryRobotDescriptionHasAChainUnderTest) {
  ASSERT_TRUE(fs::is_directory(kUrdfDir)) << kUrdfDir;
  std::set<std::string> files;
  for (const auto& entry : fs::directory_iterator(kUrdfDir)) {
    if (entry.path().extension() == ".urdf") files.insert(entry.path().filename().string());
  }
  EXPECT_GE(files.size(), 6u);
  for (const std::string& f : files) EXPECT_TRUE(kChains.count(f)) << f << " is not tested";
}

// Largest difference between the plugin and KDL over poses and Jacobians (link origin and a
// point 0.1 m along the link's z) of every link, at q = 0 and random configurations.
double compare_with_kdl(vfkit::Robot& robot, const KDL::Chain& chain, int configurations,
                        std::mt19937& rng) {
  const int n = robot.dof();
  EXPECT_EQ(static_cast<int>(chain.getNrOfJoints()), n);
  EXPECT_EQ(robot.link_names().size(), chain.getNrOfSegments() + 1);
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac(chain);
  KDL::JntArray q_kdl(n);
  KDL::Frame F;
  KDL::Jacobian J_kdl(n);
  vfkit::Jacobian J(6, n);
  double worst = 0.0;
  for (int c = 0; c < configurations; ++c) {
    Eigen::VectorXd q = vfkit::testing::random_configuration(robot.joint_limits(), rng);
    if (c == 0) q.setZero();
    q_kdl.data = q;
    EXPECT_TRUE(robot.set_configuration(q));
    for (int link = 1; link < static_cast<int>(robot.link_names().size()); ++link) {
      EXPECT_EQ(robot.link_names()[link], chain.getSegment(link - 1).getName());
      EXPECT_GE(fk.JntToCart(q_kdl, F, link), 0);
      const vfkit::Isometry3& X = robot.link_pose(link);
      Eigen::Matrix3d R_kdl;
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) R_kdl(r, k) = F.M(r, k);
      }
      const Vector3 p_kdl(F.p.x(), F.p.y(), F.p.z());
      worst = std::max(worst, (X.translation() - p_kdl).cwiseAbs().maxCoeff());
      worst = std::max(worst, (X.linear() - R_kdl).cwiseAbs().maxCoeff());

      EXPECT_GE(jac.JntToJac(q_kdl, J_kdl, link), 0);
      robot.point_jacobian(link, X.translation(), J);
      worst = std::max(worst, (J - J_kdl.data).cwiseAbs().maxCoeff());
      const Vector3 p = X * Vector3(0.0, 0.0, 0.1);
      const Vector3 shift = p - X.translation();
      J_kdl.changeRefPoint(KDL::Vector(shift.x(), shift.y(), shift.z()));
      robot.point_jacobian(link, p, J);
      worst = std::max(worst, (J - J_kdl.data).cwiseAbs().maxCoeff());
    }
  }
  return worst;
}

TEST(Urdf, MatchesKdlOnEveryRobotDescription) {
  vfkit::PluginRegistry registry;
  std::mt19937 rng(20240611);
  for (const auto& [file, specs] : kChains) {
    for (const ChainSpec& spec : specs) {
      SCOPED_TRACE(file + ": " + spec.base + " -> " + spec.tip);
      auto robot = load(registry, kUrdfDir / file, spec.base, spec.tip);
      ASSERT_EQ(robot->dof(), spec.dof);
      const double worst =
          compare_with_kdl(*robot, kdl_chain(kUrdfDir / file, spec.base, spec.tip), 200, rng);
      std::cout << file << " " << spec.base << " -> " << spec.tip
                << ": max |vfkit - KDL| (poses, Jacobians, every link) = " << worst << "\n";
      EXPECT_LT(worst, 1e-9);
    }
  }
}

TEST(Urdf, JacobianMatchesFiniteDifferencesOnEveryRobotDescription) {
  vfkit::PluginRegistry registry;
  for (const auto& [file, specs] : kChains) {
    const ChainSpec& spec = specs.front();
    SCOPED_TRACE(file);
    auto robot = load(registry, kUrdfDir / file, spec.base, spec.tip);
    const double worst =
        vfkit::testing::check_jacobians(*robot, 200, 17, Vector3(0.02, -0.03, 0.1));
    EXPECT_LT(worst, 1e-7);
  }
}

TEST(Urdf, Planar2LinkMatchesClosedForm) {
  vfkit::PluginRegistry registry;
  auto robot = load(registry, kUrdfDir / "planar_2link.urdf", "base", "tip");
  EXPECT_EQ(robot->joint_names(), (std::vector<std::string>{"j1", "j2"}));
  const double L1 = 0.7, L2 = 0.4;
  const int tip = robot->link_index("tip");
  std::mt19937 rng(5);
  vfkit::Jacobian J(6, 2);
  for (int k = 0; k < 300; ++k) {
    const Eigen::VectorXd q = vfkit::testing::random_configuration(robot->joint_limits(), rng);
    ASSERT_TRUE(robot->set_configuration(q));
    const double c1 = std::cos(q[0]), s1 = std::sin(q[0]);
    const double c12 = std::cos(q[0] + q[1]), s12 = std::sin(q[0] + q[1]);
    const Vector3 p(L1 * c1 + L2 * c12, L1 * s1 + L2 * s12, 0.0);
    EXPECT_LT((robot->link_pose(tip).translation() - p).norm(), 1e-14);
    EXPECT_LT((robot->link_pose(tip).linear() -
               Eigen::AngleAxisd(q[0] + q[1], Vector3::UnitZ()).toRotationMatrix())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-14);
    robot->point_jacobian(tip, p, J);
    Eigen::Matrix<double, 6, 2> J_true = Eigen::Matrix<double, 6, 2>::Zero();
    J_true.col(0) << -L1 * s1 - L2 * s12, L1 * c1 + L2 * c12, 0, 0, 0, 1;
    J_true.col(1) << -L2 * s12, L2 * c12, 0, 0, 0, 1;
    EXPECT_LT((J - J_true).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(Urdf, ReportsLimitsFromTheFile) {
  vfkit::PluginRegistry registry;
  auto panda = load(registry, kUrdfDir / "panda.urdf", "panda_link0", "panda_link8");
  EXPECT_EQ(panda->joint_names().front(), "panda_joint1");
  EXPECT_EQ(panda->joint_names().back(), "panda_joint7");
  EXPECT_DOUBLE_EQ(panda->joint_limits().lower[3], -3.0718);
  EXPECT_DOUBLE_EQ(panda->joint_limits().upper[3], -0.0698);
  EXPECT_DOUBLE_EQ(panda->joint_limits().upper[5], 3.7525);
  auto psm = load(registry, kUrdfDir / "dvrk_psm.urdf", "PSM1_base_link", "PSM1_tool_tip_link");
  EXPECT_EQ(psm->joint_names()[2], "insertion");
  EXPECT_DOUBLE_EQ(psm->joint_limits().lower[2], 0.0);
  EXPECT_DOUBLE_EQ(psm->joint_limits().upper[2], 0.240);
}

TEST(Urdf, ResolvesARelativeFileAgainstTheJsonFolder) {
  vfkit::PluginRegistry registry;
  vfkit::ParamContext context{kUrdfDir.parent_path()};
  auto robot = registry.create_robot(
      "urdf", {{"file", "models/planar_2link.urdf"}, {"base_link", "base"}, {"tip_link", "tip"}},
      context);
  EXPECT_EQ(robot->dof(), 2);
  // Without base_link the chain starts at the URDF's root link.
  auto from_root = registry.create_robot(
      "urdf", {{"file", (kUrdfDir / "ur5e.urdf").string()}, {"tip_link", "tool0"}}, {});
  EXPECT_EQ(from_root->link_names().front(), "world");
  EXPECT_EQ(from_root->dof(), 6);
}

class UrdfFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vfkit_urdf_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return dir_ / name;
  }
  fs::path dir_;
  vfkit::PluginRegistry registry_;
};

TEST_F(UrdfFiles, MissingFileIsNamed) {
  const fs::path missing = dir_ / "no_such_robot.urdf";
  EXPECT_EQ(error_of(registry_, {{"file", missing.string()}, {"tip_link", "tip"}}),
            "file: cannot open URDF file '" + missing.string() + "': No such file or directory");
  EXPECT_EQ(error_of(registry_, {{"tip_link", "tip"}}), "file: required key is missing");
  // A device would be read into memory forever: refused before reading.
  EXPECT_EQ(error_of(registry_, {{"file", "/dev/zero"}, {"tip_link", "tip"}}),
            "file: '/dev/zero' is not a regular file");
  EXPECT_EQ(error_of(registry_, {{"file", (kUrdfDir / "panda.urdf").string()}}),
            "tip_link: required key is missing");
}

TEST_F(UrdfFiles, MalformedFileIsNamedWithUrdfdomsReason) {
  const fs::path bad = write("broken.urdf", "<robot name=\"r\"><link name=\"a\"/><joint");
  const std::string message = error_of(registry_, {{"file", bad.string()}, {"tip_link", "a"}});
  const std::string prefix = "file: '" + bad.string() + "' is not a valid URDF: ";
  EXPECT_EQ(message.rfind(prefix, 0), 0u) << message;
  EXPECT_GT(message.size(), prefix.size()) << "urdfdom's reason is missing";

  const fs::path no_robot = write("empty.urdf", "<?xml version=\"1.0\"?><nothing/>");
  EXPECT_EQ(error_of(registry_, {{"file", no_robot.string()}, {"tip_link", "a"}})
                .rfind("file: '" + no_robot.string() + "' is not a valid URDF", 0),
            0u);
}

TEST_F(UrdfFiles, UnknownLinkListsTheKnownLinks) {
  const std::string file = (kUrdfDir / "planar_2link.urdf").string();
  EXPECT_EQ(error_of(registry_, {{"file", file}, {"base_link", "base"}, {"tip_link", "hand"}}),
            "tip_link: unknown link 'hand' in planar_2link.urdf (links: base, link1, link2, tip)");
  EXPECT_EQ(error_of(registry_, {{"file", file}, {"base_link", "world"}, {"tip_link", "tip"}}),
            "base_link: unknown link 'world' in planar_2link.urdf (links: base, link1, link2, "
            "tip)");
}

TEST_F(UrdfFiles, TipMustBeBelowTheBase) {
  const std::string file = (kUrdfDir / "panda.urdf").string();
  EXPECT_EQ(error_of(registry_,
                     {{"file", file}, {"base_link", "panda_link8"}, {"tip_link", "panda_link0"}}),
            "tip_link: link 'panda_link0' is not below base_link 'panda_link8' in panda.urdf");
  // Two branches of the tree: not a serial chain from one to the other.
  EXPECT_EQ(error_of(registry_, {{"file", file},
                                 {"base_link", "panda_leftfinger"},
                                 {"tip_link", "panda_rightfinger"}}),
            "tip_link: link 'panda_rightfinger' is not below base_link 'panda_leftfinger' in "
            "panda.urdf");
  EXPECT_EQ(error_of(registry_,
                     {{"file", file}, {"base_link", "panda_link3"}, {"tip_link", "panda_link3"}}),
            "tip_link: expected a link below base_link 'panda_link3' in panda.urdf, got the base "
            "link itself");
}

TEST_F(UrdfFiles, MimicJointOnTheChainIsRefusedButOffTheChainIgnored) {
  const std::string file = (kUrdfDir / "panda.urdf").string();
  EXPECT_EQ(
      error_of(registry_,
               {{"file", file}, {"base_link", "panda_hand"}, {"tip_link", "panda_rightfinger"}}),
      "tip_link: joint 'panda_finger_joint2' on the chain panda_hand -> panda_rightfinger "
      "in panda.urdf is a mimic joint (of 'panda_finger_joint1'); mimic joints on the chain "
      "are not supported");
  EXPECT_NO_THROW(load(registry_, kUrdfDir / "panda.urdf", "panda_hand", "panda_leftfinger"));
}

TEST_F(UrdfFiles, FloatingAndPlanarJointsAreRefusedContinuousIsUnlimited) {
  const fs::path file = write("odd.urdf", R"(<?xml version="1.0"?>
<robot name="odd">
  <link name="a"/> <link name="b"/> <link name="c"/> <link name="d"/>
  <joint name="spin" type="continuous">
    <parent link="a"/> <child link="b"/> <axis xyz="0 0 1"/>
  </joint>
  <joint name="free" type="floating">
    <parent link="b"/> <child link="c"/>
  </joint>
  <joint name="slide" type="planar">
    <parent link="b"/> <child link="d"/> <axis xyz="0 0 1"/>
  </joint>
</robot>)");
  auto robot = load(registry_, file, "a", "b");
  ASSERT_EQ(robot->dof(), 1);
  EXPECT_TRUE(std::isinf(robot->joint_limits().lower[0]) && robot->joint_limits().lower[0] < 0);
  EXPECT_TRUE(std::isinf(robot->joint_limits().upper[0]) && robot->joint_limits().upper[0] > 0);
  EXPECT_EQ(error_of(registry_, {{"file", file.string()}, {"base_link", "a"}, {"tip_link", "c"}}),
            "tip_link: joint 'free' on the chain a -> c in odd.urdf is floating; only revolute, "
            "continuous, prismatic and fixed joints are supported");
  EXPECT_EQ(error_of(registry_, {{"file", file.string()}, {"base_link", "a"}, {"tip_link", "d"}}),
            "tip_link: joint 'slide' on the chain a -> d in odd.urdf is planar; only revolute, "
            "continuous, prismatic and fixed joints are supported");
}

// Oblique and negative axes, rotated origins and prismatic joints: the paths of the chain that
// the real descriptions (all principal axes) do not exercise.
TEST_F(UrdfFiles, GeneralAxesMatchKdlAndFiniteDifferences) {
  const fs::path file = write("oblique.urdf", R"(<?xml version="1.0"?>
<robot name="oblique">
  <link name="a"/> <link name="b"/> <link name="c"/> <link name="d"/> <link name="e"/>
  <joint name="j1" type="revolute">
    <parent link="a"/> <child link="b"/> <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.9"/>
    <axis xyz="0.6 0 0.8"/> <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="prismatic">
    <parent link="b"/> <child link="c"/> <origin xyz="0 0.1 0" rpy="1.2 0 0"/>
    <axis xyz="0 -1 0"/> <limit lower="-0.1" upper="0.2" effort="1" velocity="1"/>
  </joint>
  <joint name="j3" type="continuous">
    <parent link="c"/> <child link="d"/> <origin xyz="0.05 0 0.2" rpy="0 0.4 0"/>
    <axis xyz="1 2 -2"/>
  </joint>
  <joint name="j4" type="fixed">
    <parent link="d"/> <child link="e"/> <origin xyz="0 0 0.1" rpy="0.1 0.2 0.3"/>
  </joint>
</robot>)");
  auto robot = load(registry_, file, "a", "e");
  ASSERT_EQ(robot->dof(), 3);
  std::mt19937 rng(8);
  EXPECT_LT(compare_with_kdl(*robot, kdl_chain(file, "a", "e"), 200, rng), 1e-9);
  EXPECT_LT(vfkit::testing::check_jacobians(*robot, 200, 8, Vector3(0.02, -0.03, 0.1)), 1e-7);
}

// The modified-DH table of the Panda in robots/dh_chain/README.md and robot_bench describes the
// same frames as panda.urdf (SOURCES.md: "identical frames"). Loads the dh_chain plugin too.
TEST(Urdf, PandaMatchesItsModifiedDhTable) {
  vfkit::PluginRegistry registry;
  auto urdf = load(registry, kUrdfDir / "panda.urdf", "panda_link0", "panda_link8");
  const double h = std::numbers::pi / 2;
  const double a[7] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
  const double alpha[7] = {0, -h, h, h, -h, h, h};
  const double d[7] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  Json rows = Json::array();
  for (int i = 0; i < 7; ++i) rows.push_back({{"a", a[i]}, {"alpha", alpha[i]}, {"d", d[i]}});
  auto dh = registry.create_robot("dh_chain",
                                  {{"convention", "modified"},
                                   {"joints", rows},
                                   {"tool", {{"position", {0, 0, 0.107}}, {"rpy", {0, 0, 0}}}}},
                                  {});
  std::mt19937 rng(12);
  vfkit::Jacobian Ju(6, 7), Jd(6, 7);
  const int tip_u = urdf->link_index("panda_link8"), tip_d = dh->link_index("tool");
  for (int k = 0; k < 200; ++k) {
    const Eigen::VectorXd q = vfkit::testing::random_configuration(urdf->joint_limits(), rng);
    ASSERT_TRUE(urdf->set_configuration(q));
    ASSERT_TRUE(dh->set_configuration(q));
    for (int i = 1; i <= 7; ++i) {
      const int lu = urdf->link_index("panda_link" + std::to_string(i));
      const int ld = dh->link_index("link" + std::to_string(i));
      EXPECT_LT((urdf->link_pose(lu).matrix() - dh->link_pose(ld).matrix()).cwiseAbs().maxCoeff(),
                1e-12);
    }
    EXPECT_LT(
        (urdf->link_pose(tip_u).matrix() - dh->link_pose(tip_d).matrix()).cwiseAbs().maxCoeff(),
        1e-12);
    const Vector3 p = urdf->link_pose(tip_u) * Vector3(0, 0, 0.1);
    urdf->point_jacobian(tip_u, p, Ju);
    dh->point_jacobian(tip_d, p, Jd);
    EXPECT_LT((Ju - Jd).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Urdf, SetConfigurationAndJacobianAllocateNothing) {
  vfkit::PluginRegistry registry;
  auto robot = load(registry, kUrdfDir / "panda.urdf", "panda_link0", "panda_hand_tcp");
  const int tip = robot->link_index("panda_hand_tcp");
  vfkit::Jacobian J(6, 7);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(7, 0.1);
  vfkit::testing::AllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    q[k % 7] += 0.01;
    robot->set_configuration(q);
    robot->point_jacobian(tip, robot->link_pose(tip) * Vector3(0, 0, 0.05), J);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
