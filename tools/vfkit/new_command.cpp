// vfkit new: writes the skeleton of a plugin (CMakeLists.txt, source, GoogleTest test, README,
// fixture) that builds in the tree or against an installed vfkit and passes its test as is.

#include <cctype>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <string>
#include <vector>

#include <vfkit/plugin_registry.h>
#include <vfkit/sdk/errors.h>

#include "cli.h"

namespace vfkit::cli {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Templates. @NAME@ is the plugin id (snake_case), @CLASS@ its CamelCase class name, @KIND@ the
// kind word, @VERSION@ the vfkit version the skeleton was written for.

constexpr const char* kCMakeLists =
    R"~~(# In the vfkit tree (plugins/, solvers/ or robots/) the top level has already included
# vfkit_add_plugin; on its own it builds against an installed vfkit:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<vfkit prefix> && cmake --build build
#   ctest --test-dir build
if(NOT COMMAND vfkit_add_plugin)
  cmake_minimum_required(VERSION 3.25)
  project(@NAME@ VERSION 0.1.0 LANGUAGES CXX)
  find_package(vfkit @VERSION_MM@ CONFIG REQUIRED)
  enable_testing()
endif()

# vfkit::testing: the shared checks (finite differences, the allocation counter, the solver
# conformance suite) the test uses, in the tree and in an installed SDK.
vfkit_add_plugin(@NAME@ KIND @KIND@ SOURCES @NAME@.cpp TEST @NAME@_test.cpp
                 TEST_LINK vfkit::testing)
)~~";

// --- primitive ---------------------------------------------------------------------------------

constexpr const char* kPrimitiveSource =
    R"~~(// @NAME@: keep the task frame's origin within a ball around a point (a vfkit primitive).
// Written by `vfkit new primitive @NAME@`: replace the geometry, keep the structure. README.md.

#include <vfkit/sdk/params.h>
#include <vfkit/sdk/plugin.h>
#include <vfkit/sdk/primitive.h>

namespace {

using vfkit::ErrorShape;
using vfkit::ErrorValue;
using vfkit::FrameState;
using vfkit::ObjectiveBlock;
using vfkit::UserCommand;
using vfkit::Vector3;
using vfkit::Vector6;

/// The fixture's "params": plain data with defaults, described once for the loader,
/// `vfkit plugins` and error messages.
struct @CLASS@Params {
  Vector3 point = Vector3::Zero();
  double gain = 1.0;

  static void describe(vfkit::ParamSchema<@CLASS@Params>& s) {
    s.add("point", &@CLASS@Params::point,
          {.unit = "m", .description = "centre x0 of the region, base frame", .required = true});
    s.add("gain", &@CLASS@Params::gain,
          {.unit = "1",
           .description = "fraction of the user's desired translation followed per cycle",
           .min = 0.0,
           .max = 1.0});
  }
};

/// e(dx) = p + dp - x0 (a sphere error): the fixture's regions bound ||e||. The objective
/// follows the user's desired translation, scaled by `gain`.
class @CLASS@ final : public vfkit::Primitive {
 public:
  explicit @CLASS@(const @CLASS@Params& params) : params_(params) {}

  ErrorShape shape() const noexcept override { return ErrorShape::sphere; }
  int objective_rows() const noexcept override { return 3; }

  bool update(const FrameState& frame, const UserCommand& user) noexcept override {
    if (!frame.p_base.allFinite() || !user.dx_desired.allFinite()) return false;
    offset_ = frame.p_base - params_.point;
    target_ = params_.gain * user.dx_desired.head<3>();
    return true;
  }

  void objective(ObjectiveBlock& block) const noexcept override {
    block.rows.setZero();
    block.rows.leftCols<3>().setIdentity();
    block.target = target_;
  }

  void error(const Vector6& dx, ErrorValue& value) const noexcept override {
    value.e = offset_ + dx.head<3>();
    value.de_ddx.setZero();
    value.de_ddx.leftCols<3>().setIdentity();
  }

 private:
  @CLASS@Params params_;
  Vector3 offset_ = Vector3::Zero();  // p - x0 (m)
  Vector3 target_ = Vector3::Zero();  // desired increment of p this cycle (m)
};

}  // namespace

VFKIT_PRIMITIVE_PLUGIN(@CLASS@, @CLASS@Params,
                       "Keep the frame origin within a ball around a point (skeleton)")
)~~";

constexpr const char* kPrimitiveTest =
    R"~~(// Tests of @NAME@ through the real plugin loader (VFKIT_PLUGIN_PATH is set by ctest).

#include <random>
#include <string>

#include <gtest/gtest.h>

#include <vfkit/sdk/errors.h>
#include <vfkit/plugin_registry.h>
#include <vfkit/testing/primitive_checks.h>

namespace {

// vfkit::testing's check at random frames and increments: de/ddx against central differences.
TEST(@CLASS@, ErrorDerivativePassesTheSharedCheck) {
  vfkit::PluginRegistry registry;
  auto p = registry.create_primitive(VFKIT_PLUGIN_NAME, {{"point", {0.1, -0.2, 0.3}}}, {});
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    ASSERT_TRUE(p->update(vfkit::testing::random_frame(rng, 0.3), {}));
    const vfkit::Vector6 dx = vfkit::testing::random_dx(rng, 0.01, 0.1);
    EXPECT_LT(vfkit::testing::derivative_error(*p, dx), 1e-7) << "trial " << trial;
  }
}

TEST(@CLASS@, ErrorDerivativeMatchesCentralDifferences) {
  vfkit::PluginRegistry registry;
  auto p = registry.create_primitive(VFKIT_PLUGIN_NAME, {{"point", {0.1, -0.2, 0.3}}}, {});
  ASSERT_EQ(p->shape(), vfkit::ErrorShape::sphere);
  vfkit::FrameState frame;
  frame.p_base = {0.4, 0.1, -0.2};
  ASSERT_TRUE(p->update(frame, {}));
  EXPECT_NEAR(p->nominal_error(), (frame.p_base - vfkit::Vector3(0.1, -0.2, 0.3)).norm(), 1e-15);

  vfkit::Vector6 dx;
  dx << 0.01, -0.02, 0.005, 0.1, 0.2, -0.1;
  vfkit::ErrorValue at;
  p->error(dx, at);
  const double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    vfkit::ErrorValue plus, minus;
    vfkit::Vector6 step = vfkit::Vector6::Zero();
    step[k] = h;
    p->error(dx + step, plus);
    p->error(dx - step, minus);
    const vfkit::Vector3 numeric = (plus.e - minus.e) / (2 * h);
    EXPECT_LT((numeric - at.de_ddx.col(k)).norm(), 1e-8) << "column " << k;
  }
}

TEST(@CLASS@, ObjectiveFollowsTheScaledDesiredTranslation) {
  vfkit::PluginRegistry registry;
  auto p = registry.create_primitive(VFKIT_PLUGIN_NAME, {{"point", {0, 0, 0}}, {"gain", 0.5}}, {});
  vfkit::UserCommand user;
  user.dx_desired << 0.002, -0.004, 0.006, 0.1, 0.1, 0.1;
  ASSERT_TRUE(p->update(vfkit::FrameState{}, user));
  vfkit::ObjectiveBlock block;
  block.rows.resize(p->objective_rows(), 6);
  block.target.resize(p->objective_rows());
  p->objective(block);
  EXPECT_NEAR((block.target - vfkit::Vector3(0.001, -0.002, 0.003)).norm(), 0.0, 1e-15);
}

TEST(@CLASS@, RejectsAGainAboveOneNamingTheParameter) {
  vfkit::PluginRegistry registry;
  try {
    registry.create_primitive(VFKIT_PLUGIN_NAME, {{"point", {0, 0, 0}}, {"gain", 2.0}}, {});
    FAIL() << "no error";
  } catch (const vfkit::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("gain"), std::string::npos) << e.what();
  }
}

}  // namespace
)~~";

constexpr const char* kPrimitiveFixture = R"~~({
  "name": "@NAME@ example",
  "description": "a planar 3-link arm whose tip stays within the @NAME@ fixture's regions",
  "robot": {"plugin": "planar_nlink", "params": {"links": [0.3, 0.2, 0.1]},
            "q0": [0.3, -0.4, 0.2]},
  "frames": [{"name": "tip", "link": "tip"}],
  "fixtures": [
    {"name": "@NAME@", "primitive": "@NAME@", "frame": "tip",
     "params": {"point": [0.5, 0.1, 0.0]},
     "constraint": {"form": "linear", "hyperplanes": 16, "preferred": 0.2}}
  ],
  "solver": {"plugin": "qp"},
  "input": {"frame": "tip"}
}
)~~";

// --- solver ------------------------------------------------------------------------------------

constexpr const char* kSolverSource =
    R"~~(// @NAME@: projected-gradient solver for problems with bounds only (a vfkit solver).
// Written by `vfkit new solver @NAME@`: replace do_solve() with your method. README.md.

#include <cmath>

#include <vfkit/sdk/errors.h>
#include <vfkit/sdk/params.h>
#include <vfkit/sdk/plugin.h>
#include <vfkit/sdk/solver.h>

namespace {

using vfkit::Problem;
using vfkit::ProblemShape;
using vfkit::SolveInfo;
using vfkit::SolverStatus;
using vfkit::VectorX;

struct @CLASS@Params {
  int max_iterations = 10000;
  double tolerance = 1e-10;

  static void describe(vfkit::ParamSchema<@CLASS@Params>& s) {
    s.add("max_iterations", &@CLASS@Params::max_iterations,
          {.unit = "1", .description = "iteration budget per solve", .min = 1.0});
    s.add("tolerance", &@CLASS@Params::tolerance,
          {.unit = "1",
           .description = "stop when the projected gradient step is below this (inf-norm)",
           .min = 0.0,
           .min_exclusive = true});
  }
};

/// min 0.5 x'Hx + g'x s.t. lb <= x <= ub by projected gradient with step 1 / lambda_max(H).
/// Linear rows and nonlinear constraints are not supported (configure() says so).
class @CLASS@ final : public vfkit::Solver {
 public:
  explicit @CLASS@(const @CLASS@Params& params) : params_(params) {}

  bool supports_nonlinear() const noexcept override { return false; }

 private:
  void do_configure(const ProblemShape& shape) override {
    if (shape.m_linear > 0 || shape.m_nonlinear > 0) {
      throw vfkit::InputError("", "solver " VFKIT_PLUGIN_NAME
                                  " handles bounds only, got " +
                                      std::to_string(shape.m_linear) + " linear and " +
                                      std::to_string(shape.m_nonlinear) +
                                      " nonlinear constraints");
    }
    gradient_.resize(shape.n());
    next_.resize(shape.n());
  }

  SolveInfo do_solve(const Problem& problem, Eigen::Ref<VectorX> x) noexcept override {
    SolveInfo info;
    // A Lipschitz constant of the gradient: Gershgorin's bound on the largest eigenvalue of H.
    double lipschitz = 0.0;
    for (Eigen::Index i = 0; i < problem.H.rows(); ++i) {
      lipschitz = std::max(lipschitz, problem.H.row(i).cwiseAbs().sum());
    }
    if (!(lipschitz > 0.0)) {
      info.status = SolverStatus::numerical_error;
      return info;
    }
    const double step = 1.0 / lipschitz;
    x = x.cwiseMax(problem.lb).cwiseMin(problem.ub);
    for (int k = 0; k < params_.max_iterations; ++k) {
      gradient_.noalias() = problem.H * x;
      gradient_ += problem.g;
      next_ = (x - step * gradient_).cwiseMax(problem.lb).cwiseMin(problem.ub);
      const double change = (next_ - x).lpNorm<Eigen::Infinity>();
      x = next_;
      info.iterations = k + 1;
      if (change <= params_.tolerance) {
        info.status = SolverStatus::optimal;
        info.kkt_residual = change / step;
        return info;
      }
    }
    info.status = SolverStatus::max_iterations;
    return info;
  }

  @CLASS@Params params_;
  VectorX gradient_, next_;  // sized by configure(): solve() allocates nothing
};

}  // namespace

VFKIT_SOLVER_PLUGIN(@CLASS@, @CLASS@Params,
                    "Projected-gradient QP solver for problems with bounds only (skeleton)")
)~~";

constexpr const char* kSolverTest =
    R"~~(// Tests of @NAME@ through the real plugin loader (VFKIT_PLUGIN_PATH is set by ctest).

#include <random>
#include <string>

#include <gtest/gtest.h>

#include <vfkit/sdk/errors.h>
#include <vfkit/plugin_registry.h>
#include <vfkit/sdk/problem.h>
#include <vfkit/testing/allocation_counter.h>

namespace {

// A random strictly convex QP with bounds only.
vfkit::Problem random_problem(int n, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  vfkit::Problem p;
  p.resize({.n_dq = n});
  vfkit::MatrixX m(n, n);
  for (auto& v : m.reshaped()) v = normal(rng);
  p.H = m * m.transpose() + vfkit::MatrixX::Identity(n, n);
  for (auto& v : p.g) v = normal(rng);
  p.lb.setConstant(-0.3);
  p.ub.setConstant(0.3);
  return p;
}

TEST(@CLASS@, SolutionSatisfiesTheKktConditionsOfABoxQp) {
  vfkit::PluginRegistry registry;
  auto solver = registry.create_solver(VFKIT_PLUGIN_NAME, {{"tolerance", 1e-12}}, {});
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const vfkit::Problem p = random_problem(5, rng);
    solver->configure(p.shape);
    vfkit::VectorX x = vfkit::VectorX::Zero(5);
    const vfkit::SolveInfo info = solver->solve(p, x);
    ASSERT_EQ(info.status, vfkit::SolverStatus::optimal) << "trial " << trial;
    // KKT for bounds: the gradient vanishes on free variables, pushes outward on active ones.
    const vfkit::VectorX grad = p.H * x + p.g;
    for (int i = 0; i < 5; ++i) {
      ASSERT_GE(x[i], p.lb[i] - 1e-12);
      ASSERT_LE(x[i], p.ub[i] + 1e-12);
      if (x[i] > p.lb[i] + 1e-9 && x[i] < p.ub[i] - 1e-9) {
        EXPECT_NEAR(grad[i], 0.0, 1e-7) << "trial " << trial << " x" << i;
      } else if (x[i] <= p.lb[i] + 1e-9) {
        EXPECT_GE(grad[i], -1e-7) << "trial " << trial << " x" << i;
      } else {
        EXPECT_LE(grad[i], 1e-7) << "trial " << trial << " x" << i;
      }
    }
  }
}

// The real-time contract, with vfkit::testing's counter: once configured, solve() allocates
// nothing.
TEST(@CLASS@, SolveAllocatesNothing) {
  vfkit::PluginRegistry registry;
  auto solver = registry.create_solver(VFKIT_PLUGIN_NAME, {}, {});
  std::mt19937 rng(5);
  const vfkit::Problem p = random_problem(5, rng);
  solver->configure(p.shape);
  vfkit::VectorX x = vfkit::VectorX::Zero(5);
  solver->solve(p, x);
  vfkit::testing::AllocationScope scope;
  solver->solve(p, x);
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(@CLASS@, RefusesLinearRowsAtConfigure) {
  vfkit::PluginRegistry registry;
  auto solver = registry.create_solver(VFKIT_PLUGIN_NAME, {}, {});
  try {
    solver->configure({.n_dq = 2, .m_linear = 3});
    FAIL() << "no error";
  } catch (const vfkit::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("3 linear"), std::string::npos) << e.what();
  }
}

}  // namespace
)~~";

constexpr const char* kSolverFixture = R"~~({
  "name": "@NAME@ example",
  "description": "a planar 3-link arm following the user; objective and bounds only, solved by @NAME@",
  "robot": {"plugin": "planar_nlink", "params": {"links": [0.3, 0.2, 0.1], "joint_limits": [2.0]},
            "q0": [0.3, -0.4, 0.2]},
  "frames": [{"name": "tip", "link": "tip"}],
  "fixtures": [
    {"name": "follow", "primitive": "follow_input", "frame": "tip", "params": {"rotation": false}}
  ],
  "solver": {"plugin": "@NAME@"},
  "input": {"frame": "tip"},
  "bounds": {"max_joint_step": [0.01]}
}
)~~";

// --- robot -------------------------------------------------------------------------------------

constexpr const char* kRobotSource =
    R"~~(// @NAME@: a Cartesian gantry, three prismatic joints along x, y, z (a vfkit robot).
// Written by `vfkit new robot @NAME@`: replace the kinematics, keep the structure. README.md.

#include <limits>
#include <string>
#include <vector>

#include <vfkit/sdk/errors.h>
#include <vfkit/sdk/params.h>
#include <vfkit/sdk/plugin.h>
#include <vfkit/sdk/robot.h>

namespace {

using vfkit::Isometry3;
using vfkit::Jacobian;
using vfkit::Vector3;
using vfkit::VectorX;

struct @CLASS@Params {
  std::vector<double> stroke = {0.5, 0.5, 0.5};

  static void describe(vfkit::ParamSchema<@CLASS@Params>& s) {
    s.add("stroke", &@CLASS@Params::stroke,
          {.unit = "m",
           .description = "travel of the x, y and z axes: joint i is limited to [-s_i, s_i]",
           .min = 0.0,
           .min_exclusive = true,
           .min_items = 3,
           .max_items = 3});
  }
};

/// Links: base, carriage_x, carriage_y, tool; the tool's origin is at q in the base frame and
/// it never rotates. The Jacobian of any point of link k has the first k columns of I3 on top.
class @CLASS@ final : public vfkit::Robot {
 public:
  explicit @CLASS@(const @CLASS@Params& params)
      : links_{"base", "carriage_x", "carriage_y", "tool"},
        joints_{"x", "y", "z"},
        poses_(4, Isometry3::Identity()) {
    limits_.lower = -Eigen::Map<const VectorX>(params.stroke.data(), 3);
    limits_.upper = Eigen::Map<const VectorX>(params.stroke.data(), 3);
  }

  int dof() const noexcept override { return 3; }
  const std::vector<std::string>& link_names() const noexcept override { return links_; }
  const std::vector<std::string>& joint_names() const noexcept override { return joints_; }
  const vfkit::JointLimits& joint_limits() const noexcept override { return limits_; }

 private:
  bool do_set_configuration(const Eigen::Ref<const VectorX>& q) noexcept override {
    Vector3 p = Vector3::Zero();
    for (int k = 1; k < 4; ++k) {
      p[k - 1] = q[k - 1];
      poses_[static_cast<std::size_t>(k)].translation() = p;
    }
    return true;
  }

  const Isometry3& do_link_pose(int link) const noexcept override {
    return poses_[static_cast<std::size_t>(link)];
  }

  void do_point_jacobian(int link, const Vector3& /*p_base*/,
                         Eigen::Ref<Jacobian> J) const noexcept override {
    J.setZero();
    for (int k = 0; k < link; ++k) J(k, k) = 1.0;  // joints before the link move it
  }

  std::vector<std::string> links_, joints_;
  vfkit::JointLimits limits_;
  std::vector<Isometry3> poses_;
};

}  // namespace

VFKIT_ROBOT_PLUGIN(@CLASS@, @CLASS@Params, "Cartesian xyz gantry of prismatic joints (skeleton)")
)~~";

constexpr const char* kRobotTest =
    R"~~(// Tests of @NAME@ through the real plugin loader (VFKIT_PLUGIN_PATH is set by ctest).

#include <random>
#include <string>

#include <gtest/gtest.h>

#include <vfkit/sdk/errors.h>
#include <vfkit/plugin_registry.h>
#include <vfkit/testing/robot_checks.h>

namespace {

// vfkit::testing's check: every link's point Jacobian (origin and an offset point) against
// central differences of the forward kinematics, at random configurations within the limits.
TEST(@CLASS@, JacobiansPassTheSharedCheck) {
  vfkit::PluginRegistry registry;
  auto robot = registry.create_robot(VFKIT_PLUGIN_NAME, {}, {});
  EXPECT_LT(vfkit::testing::check_jacobians(*robot, 10, 3, vfkit::Vector3(0.05, -0.02, 0.1)),
            1e-7);
}

TEST(@CLASS@, JacobianMatchesCentralDifferencesOfThePose) {
  vfkit::PluginRegistry registry;
  auto robot = registry.create_robot(VFKIT_PLUGIN_NAME, {}, {});
  const int n = robot->dof();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uniform(-0.4, 0.4);
  for (int trial = 0; trial < 10; ++trial) {
    vfkit::VectorX q(n);
    for (auto& v : q) v = uniform(rng);
    for (int link = 0; link < static_cast<int>(robot->link_names().size()); ++link) {
      ASSERT_TRUE(robot->set_configuration(q));
      const vfkit::Vector3 p = robot->link_pose(link).translation();
      vfkit::Jacobian J(6, n);
      robot->point_jacobian(link, p, J);
      const double h = 1e-6;
      for (int j = 0; j < n; ++j) {
        vfkit::VectorX qp = q, qm = q;
        qp[j] += h;
        qm[j] -= h;
        ASSERT_TRUE(robot->set_configuration(qp));
        const vfkit::Vector3 pp = robot->link_pose(link).translation();
        ASSERT_TRUE(robot->set_configuration(qm));
        const vfkit::Vector3 pm = robot->link_pose(link).translation();
        EXPECT_LT(((pp - pm) / (2 * h) - J.block<3, 1>(0, j)).norm(), 1e-8)
            << "link " << link << " joint " << j;
      }
    }
  }
}

TEST(@CLASS@, RejectsANonPositiveStrokeNamingTheParameter) {
  vfkit::PluginRegistry registry;
  try {
    registry.create_robot(VFKIT_PLUGIN_NAME, {{"stroke", {0.5, 0.0, 0.5}}}, {});
    FAIL() << "no error";
  } catch (const vfkit::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("stroke"), std::string::npos) << e.what();
  }
}

}  // namespace
)~~";

constexpr const char* kRobotFixture = R"~~({
  "name": "@NAME@ example",
  "description": "the @NAME@ robot's tool follows the user's force",
  "robot": {"plugin": "@NAME@", "params": {"stroke": [0.5, 0.5, 0.5]}, "q0": [0.1, 0.0, -0.1]},
  "frames": [{"name": "tool", "link": "tool"}],
  "fixtures": [
    {"name": "follow", "primitive": "follow_input", "frame": "tool", "params": {"rotation": false}}
  ],
  "solver": {"plugin": "qp"},
  "input": {"frame": "tool"}
}
)~~";

constexpr const char* kReadme = R"~~(# @NAME@

A vfkit @KIND@ plugin, written by `vfkit new @KIND@ @NAME@` as a starting point: it builds,
loads and passes its test as it stands. @WHAT@

## Build and test
Out of tree, against an installed vfkit (prefix `P`):

    cmake -S . -B build -DCMAKE_PREFIX_PATH=P
    cmake --build build -j2
    ctest --test-dir build --output-on-failure
    VFKIT_PLUGIN_PATH=$PWD/build/lib/vfkit/plugins P/bin/vfkit plugins
    VFKIT_PLUGIN_PATH=$PWD/build/lib/vfkit/plugins P/bin/vfkit step fixture.json

In the vfkit tree, put this folder under `@TREE@/` and rebuild; nothing else changes.
`docs/extending.md` explains the rules (units, real-time safety, ABI version).

## Parameters
@PARAMS@

## Example
`fixture.json` is a complete fixture assembly using this plugin.
)~~";

struct Kind {
  const char* word;
  const char* tree;
  const char* source;
  const char* test;
  const char* fixture;
  const char* what;
  const char* params;
};

const Kind kKinds[] = {
    {"primitive", "plugins", kPrimitiveSource, kPrimitiveTest, kPrimitiveFixture,
     "The frame origin p stays within a ball around `point` (error e = p + dp - x0, a sphere "
     "region) while the objective follows the user's desired translation.",
     "| name | type | unit | default | range | description |\n|---|---|---|---|---|---|\n"
     "| `point` | vector3 | m | required | | centre x0 of the region, base frame |\n"
     "| `gain` | number | 1 | `1` | [0, 1] | fraction of the user's desired translation "
     "followed per cycle |"},
    {"solver", "solvers", kSolverSource, kSolverTest, kSolverFixture,
     "It solves min 0.5 x'Hx + g'x subject to lb <= x <= ub by projected gradient and refuses "
     "problems with linear or nonlinear rows at configure time.",
     "| name | type | unit | default | range | description |\n|---|---|---|---|---|---|\n"
     "| `max_iterations` | integer | 1 | `10000` | [1, inf) | iteration budget per solve |\n"
     "| `tolerance` | number | 1 | `1e-10` | (0, inf) | stop when the projected step is "
     "below this (inf-norm) |"},
    {"robot", "robots", kRobotSource, kRobotTest, kRobotFixture,
     "A Cartesian gantry: joints x, y, z are prismatic along the base axes; links base, "
     "carriage_x, carriage_y, tool.",
     "| name | type | unit | default | range | description |\n|---|---|---|---|---|---|\n"
     "| `stroke` | vector (3) | m | `[0.5, 0.5, 0.5]` | (0, inf) | travel of each axis: joint i "
     "in [-s_i, s_i] |"},
};

std::string substitute(std::string text,
                       const std::vector<std::pair<std::string, std::string>>& values) {
  for (const auto& [key, value] : values) {
    for (std::size_t at = text.find(key); at != std::string::npos;
         at = text.find(key, at + value.size())) {
      text.replace(at, key.size(), value);
    }
  }
  return text;
}

std::string camel_case(const std::string& id) {
  std::string out;
  bool upper = true;
  for (char c : id) {
    if (c == '_') {
      upper = true;
      continue;
    }
    out += upper ? static_cast<char>(std::toupper(static_cast<unsigned char>(c))) : c;
    upper = false;
  }
  return out;
}

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  if (!out || !(out << text)) throw InputError("DIR", "cannot write '" + path.string() + "'");
}

int run(const Args& args) {
  if (args.positional.size() < 2 || args.positional.size() > 3) {
    usage_error("new", "expected KIND NAME [DIR]");
  }
  const std::string& kind_word = args.positional[0];
  const std::string& name = args.positional[1];
  const Kind* kind = nullptr;
  for (const Kind& k : kKinds) {
    if (kind_word == k.word) kind = &k;
  }
  if (kind == nullptr) {
    throw InputError("KIND", "expected primitive, solver or robot, got '" + kind_word + "'");
  }
  if (!std::regex_match(name, std::regex("[a-z][a-z0-9_]*")) || name.back() == '_') {
    throw InputError("NAME", "expected a snake_case id ([a-z][a-z0-9_]*), got '" + name + "'");
  }
  // Plugins load by name: a second plugin of a name already on the search path (a built-in
  // one such as `port`, or one already installed) would make that name unusable.
  const PluginRegistry registry;
  for (const PluginInfo& info : registry.plugins()) {
    if (info.name == name) {
      throw InputError("NAME", "'" + name + "' is already the name of a " + to_string(info.kind) +
                                   " plugin (" + info.library.string() +
                                   "); plugins load by name, so choose another");
    }
  }
  const fs::path dir = args.positional.size() == 3 ? fs::path(args.positional[2]) : fs::path(name);
  std::error_code ec;
  if (fs::exists(dir, ec) && !(fs::is_directory(dir, ec) && fs::is_empty(dir, ec))) {
    throw InputError("DIR", "'" + dir.string() + "' exists and is not an empty folder");
  }
  fs::create_directories(dir, ec);
  if (ec) throw InputError("DIR", "cannot create '" + dir.string() + "': " + ec.message());

  const std::string version = VFKIT_VERSION;
  const std::string major_minor = version.substr(0, version.rfind('.'));
  const std::vector<std::pair<std::string, std::string>> values = {
      {"@NAME@", name},
      {"@CLASS@", camel_case(name)},
      {"@KIND@", kind->word},
      {"@TREE@", kind->tree},
      {"@WHAT@", kind->what},
      {"@PARAMS@", kind->params},
      {"@VERSION_MM@", major_minor},
  };
  const std::vector<std::pair<std::string, const char*>> files = {
      {"CMakeLists.txt", kCMakeLists},  {name + ".cpp", kind->source},
      {name + "_test.cpp", kind->test}, {"README.md", kReadme},
      {"fixture.json", kind->fixture},
  };
  for (const auto& [file, text] : files) write_file(dir / file, substitute(text, values));

  if (args.has("json")) {
    Json list = Json::array();
    for (const auto& f : files) list.push_back((dir / f.first).string());
    print_json({{"kind", kind->word}, {"name", name}, {"dir", dir.string()}, {"files", list}});
  } else {
    std::cout << "wrote " << kind->word << " plugin '" << name << "' in " << dir.string() << "/:\n";
    for (const auto& f : files) std::cout << "  " << f.first << '\n';
    std::cout << "build it against an installed vfkit:\n"
              << "  cmake -S " << dir.string() << " -B " << (dir / "build").string()
              << " -DCMAKE_PREFIX_PATH=<prefix> && cmake --build " << (dir / "build").string()
              << " && ctest --test-dir " << (dir / "build").string() << '\n'
              << "or move it under " << kind->tree << "/ in the vfkit tree.\n";
  }
  return kExitOk;
}

const bool registered = register_command({
    "new",
    "write the skeleton of a primitive, solver or robot plugin",
    "usage: vfkit new primitive|solver|robot NAME [DIR] [--json]\n\n"
    "Writes a plugin skeleton into DIR (default ./NAME; it must not exist or be empty):\n"
    "CMakeLists.txt (one vfkit_add_plugin call; builds in the tree or against an installed\n"
    "vfkit found by find_package), NAME.cpp (a params struct with describe(), the class, the\n"
    "export macro), NAME_test.cpp (GoogleTest through the real loader), README.md and\n"
    "fixture.json (an assembly using the plugin, for `vfkit step`). It builds and passes its\n"
    "test as written. NAME is the plugin id, snake_case, and no plugin on the search path\n"
    "may have it already (`vfkit plugins` lists them). --json prints the files written.\n\n"
    "example: vfkit new primitive stay_in_box plugins/stay_in_box\n",
    {},
    {"json"},
    &run,
});

}  // namespace
}  // namespace vfkit::cli
