// Fail-safe control, issue 7: every failure mode of a cycle one by one, with the exact status,
// reason and culprit; dq = 0 on every failure; the next good cycle recovers without a rebuild.
// Test doubles (tests/plugins): nan_arm (NaN Jacobian past a chosen q) and scripted_solver
// (any solver status, or a wrong x, on demand through $VFKIT_SCRIPTED_SOLVER).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>

#include <vfkit/controller.h>

namespace vfkit {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<std::filesystem::path> search_path() {
  std::vector<std::filesystem::path> path = PluginRegistry::default_search_path();
  path.emplace_back(VFKIT_TEST_PLUGIN_DIR "/good");
  return path;
}

// The tip of a planar arm of links `links` at q (closed form).
Vector3 planar_tip(const std::vector<double>& links, const VectorX& q) {
  double angle = 0, x = 0, y = 0;
  for (std::size_t i = 0; i < links.size(); ++i) {
    angle += q[static_cast<Eigen::Index>(i)];
    x += links[i] * std::cos(angle);
    y += links[i] * std::sin(angle);
  }
  return {x, y, 0.0};
}

// Planar 3-link arm, the tip held within 1 mm (hard) of where it starts plus `offset`, the
// user pulling it; solver and constraint form chosen by the test.
Json assembly(const std::string& solver, const Json& solver_params = Json::object(),
              const std::string& form = "linear", const Vector3& offset = Vector3::Zero(),
              bool constrained = true) {
  const std::vector<double> links = {0.4, 0.3, 0.2};
  VectorX q0(3);
  q0 << 0.3, 0.5, 0.4;
  const Vector3 x0 = planar_tip(links, q0) + offset;
  Json point = {{"name", "point"},
                {"primitive", "stay_on_point"},
                {"frame", "tip"},
                {"weight", 0.0},
                {"params", {{"point", {x0.x(), x0.y(), x0.z()}}}}};
  if (constrained)
    point["constraint"] = {{"form", form}, {"hyperplanes", 16}, {"preferred", 0.001}};
  return Json{
      {"robot",
       {{"plugin", "planar_nlink"}, {"params", {{"links", links}}}, {"q0", {0.3, 0.5, 0.4}}}},
      {"frames", {{{"name", "tip"}, {"link", "tip"}}}},
      {"fixtures",
       {point,
        {{"name", "hand"},
         {"primitive", "follow_input"},
         {"frame", "tip"},
         {"params", {{"rotation", false}}}}}},
      {"solver", {{"plugin", solver}, {"params", solver_params}}},
      {"input", {{"force_gain", 1.0}, {"max_translation", 0.01}}},
      {"bounds", {{"max_joint_step", {0.05}}}},
  };
}

struct Built {
  PluginRegistry registry{search_path()};
  std::unique_ptr<Controller> controller;
  explicit Built(const Json& document)
      : controller(
            std::make_unique<Controller>(parse_assembly(document, ".", "test.json"), registry)) {}
};

Vector6 pull(double fx) {
  Vector6 w = Vector6::Zero();
  w[0] = fx;
  return w;
}

// Sets $VFKIT_SCRIPTED_SOLVER for the scope of one test.
struct Script {
  explicit Script(const char* mode) { set(mode); }
  ~Script() { unsetenv("VFKIT_SCRIPTED_SOLVER"); }
  void set(const char* mode) { setenv("VFKIT_SCRIPTED_SOLVER", mode, 1); }
};

// One failing cycle: the status, the reason, the culprit, dq exactly zero.
void expect_hold(Controller& c, const VectorX& q, const Vector6& w, CycleStatus status,
                 const char* reason, int culprit) {
  VectorX dq = VectorX::Constant(c.dof(), 7.0);
  const CycleResult r = c.step(q, w, dq);
  EXPECT_EQ(r.status, status) << to_string(r.status) << ": " << r.reason;
  EXPECT_STREQ(r.reason, reason);
  EXPECT_EQ(r.culprit, culprit);
  EXPECT_TRUE(dq.isZero(0.0)) << dq.transpose();
}

// The next good cycle: ok, finite, a move toward the pull.
void expect_recovers(Controller& c, const VectorX& q, double min_motion = 1e-6) {
  VectorX dq(c.dof());
  const CycleResult r = c.step(q, pull(2.0), dq);
  EXPECT_EQ(r.status, CycleStatus::ok) << r.reason;
  EXPECT_TRUE(dq.allFinite());
  EXPECT_GE(dq.norm(), min_motion);
}

TEST(FailSafe, NonFiniteJointConfigurationEachEntryAndEachKindHoldsAndRecovers) {
  Built built(assembly("qp"));
  Controller& c = *built.controller;
  const VectorX q = c.initial_configuration();
  for (const double bad : {kNaN, kInf, -kInf}) {
    for (int j = 0; j < 3; ++j) {
      VectorX q_bad = q;
      q_bad[j] = bad;
      expect_hold(c, q_bad, pull(2.0), CycleStatus::invalid_input,
                  "joint configuration q has the wrong size or a non-finite value", -1);
      expect_recovers(c, q);
    }
  }
  expect_hold(c, VectorX::Zero(4), pull(2.0), CycleStatus::invalid_input,
              "joint configuration q has the wrong size or a non-finite value", -1);
  expect_recovers(c, q);
}

TEST(FailSafe, NonFiniteWrenchEachComponentHoldsAndRecovers) {
  Built built(assembly("qp"));
  Controller& c = *built.controller;
  const VectorX q = c.initial_configuration();
  for (const double bad : {kNaN, kInf, -kInf}) {
    for (int k = 0; k < 6; ++k) {
      Vector6 w = pull(2.0);
      w[k] = bad;
      expect_hold(c, q, w, CycleStatus::invalid_input, "user input (wrench) has a non-finite value",
                  -1);
      expect_recovers(c, q);
    }
  }
}

TEST(FailSafe, NaNJacobianAtAChosenConfigurationIsAKinematicsErrorAndRecovers) {
  Json doc = assembly("qp");
  doc["robot"] = {{"plugin", "nan_arm"}, {"params", {{"nan_above", 0.5}}}, {"q0", {0.2, 0.3}}};
  doc["fixtures"][0]["params"]["point"] = {0.6, 0.3, 0.0};
  doc["fixtures"][0].erase("constraint");
  Built built(doc);
  Controller& c = *built.controller;
  VectorX good(2), bad(2);
  good << 0.2, 0.3;
  bad << 0.6, 0.3;
  expect_recovers(c, good);
  expect_hold(c, bad, pull(2.0), CycleStatus::kinematics_error,
              "a task frame has a non-finite pose or Jacobian", -1);
  expect_recovers(c, good);
}

TEST(FailSafe, HardConstraintNoMotionCanSatisfyIsInfeasibleNamesTheFixtureAndRecoversInside) {
  for (const char* solver : {"qp", "lsi"}) {
    SCOPED_TRACE(solver);
    // The point is 50 mm off the start, 1 mm allowed, steps of at most 1e-4 rad.
    Json doc = assembly(solver, Json::object(), "linear", Vector3(0.05, 0, 0));
    doc["bounds"]["max_joint_step"] = {1e-4};
    Built built(doc);
    Controller& c = *built.controller;
    const VectorX q = c.initial_configuration();
    expect_hold(c, q, pull(2.0), CycleStatus::infeasible,
                "a fixture starts beyond its forbidden boundary and cannot return within the "
                "step bounds",
                0);
    // A configuration inside the boundary: Gauss-Newton on the closed-form tip (finite-
    // difference Jacobian) puts the tip on the point.
    const std::vector<double> links = {0.4, 0.3, 0.2};
    const Vector3 target = planar_tip(links, q) + Vector3(0.05, 0, 0);
    VectorX inside = q;
    for (int it = 0; it < 50; ++it) {
      Eigen::Matrix<double, 2, 3> J;
      for (int j = 0; j < 3; ++j) {
        VectorX h = inside;
        h[j] += 1e-7;
        J.col(j) = (planar_tip(links, h) - planar_tip(links, inside)).head<2>() / 1e-7;
      }
      const Eigen::Vector2d r = (target - planar_tip(links, inside)).head<2>();
      inside += J.transpose() * (J * J.transpose()).ldlt().solve(r);
    }
    const double best = (planar_tip(links, inside) - target).norm();
    ASSERT_LT(best, 1e-3);
    VectorX dq(3);
    const CycleResult r = c.step(inside, pull(0.0), dq);
    EXPECT_EQ(r.status, CycleStatus::ok) << r.reason;
  }
}

TEST(FailSafe, EachSolverFailureStatusHoldsWithItsOwnReasonAndRecovers) {
  Script script("optimal");
  Built built(assembly("scripted_solver"));
  Controller& c = *built.controller;
  const VectorX q = c.initial_configuration();
  const struct {
    const char* mode;
    CycleStatus status;
    const char* reason;
  } cases[] = {
      {"infeasible", CycleStatus::infeasible,
       "no motion satisfies the hard constraints and the joint bounds"},
      {"max_iterations", CycleStatus::solver_failure, "the solver ran out of iterations or time"},
      {"numerical_error", CycleStatus::solver_failure, "the solver hit a numerical error"},
      {"invalid_input", CycleStatus::solver_failure, "the solver rejected the problem"},
  };
  for (const auto& k : cases) {
    SCOPED_TRACE(k.mode);
    script.set(k.mode);
    expect_hold(c, q, pull(2.0), k.status, k.reason, -1);
    script.set("optimal");  // x = 0: a valid, motionless solution
    VectorX dq = VectorX::Constant(3, 7.0);
    EXPECT_EQ(c.step(q, pull(2.0), dq).status, CycleStatus::ok);
    EXPECT_TRUE(dq.isZero(0.0));
  }
}

TEST(FailSafe, ASolutionBeyondAHardConstraintIsUnsafeAndNamesTheFixture) {
  Script script("wrong_x");  // dq = the step bound on every joint: the tip leaves the 1 mm ball
  Built built(assembly("scripted_solver"));
  Controller& c = *built.controller;
  const VectorX q = c.initial_configuration();
  expect_hold(c, q, pull(2.0), CycleStatus::unsafe_solution,
              "the solver's motion violates a hard constraint or bound", 0);
  script.set("optimal");
  VectorX dq(3);
  EXPECT_EQ(c.step(q, pull(2.0), dq).status, CycleStatus::ok);
}

TEST(FailSafe, ASolutionBeyondTheStepBoundsIsUnsafeWithNoFixtureToBlame) {
  Script script("out_of_bounds");  // dq = 2 x the step bound, no constraint to violate
  Built built(assembly("scripted_solver", Json::object(), "linear", Vector3::Zero(), false));
  Controller& c = *built.controller;
  const VectorX q = c.initial_configuration();
  expect_hold(c, q, pull(2.0), CycleStatus::unsafe_solution,
              "the solver's motion violates a hard constraint or bound", -1);
  script.set("optimal");
  VectorX dq(3);
  EXPECT_EQ(c.step(q, pull(2.0), dq).status, CycleStatus::ok);
}

TEST(FailSafe, ANaNSolutionIsNeverCommandedEvenWithoutConstraints) {
  Script script("nan_x");
  for (const bool constrained : {true, false}) {
    SCOPED_TRACE(constrained);
    Built built(
        assembly("scripted_solver", Json::object(), "linear", Vector3::Zero(), constrained));
    Controller& c = *built.controller;
    const VectorX q = c.initial_configuration();
    // The Solver base class refuses a non-finite x from any plugin (numerical_error); the
    // controller's own check would also reject it (unsafe_solution).
    expect_hold(c, q, pull(2.0), CycleStatus::solver_failure, "the solver hit a numerical error",
                -1);
  }
}

TEST(FailSafe, TheQpOutOfIterationsIsASolverFailureAndTheNextCycleWithBudgetRecovers) {
  // 16 faces and a strong pull: the optimum has several active faces, more than one
  // active-set change from the cold start.
  Built built(assembly("qp", {{"max_iterations", 1}, {"warm_start", false}}));
  Controller& c = *built.controller;
  const VectorX q = c.initial_configuration();
  Vector6 w = pull(10.0);
  w[1] = 7.0;
  expect_hold(c, q, w, CycleStatus::solver_failure, "the solver ran out of iterations or time", -1);
  // A cycle that needs no active-set change (no pull: dq = 0 is optimal) succeeds.
  VectorX dq(3);
  EXPECT_EQ(c.step(q, Vector6::Zero(), dq).status, CycleStatus::ok);
}

TEST(FailSafe, NonlinearFormInfeasibleStartHoldsStill) {
  Json doc = assembly("sqp", Json::object(), "nonlinear", Vector3(0.05, 0, 0));
  doc["bounds"]["max_joint_step"] = {1e-4};
  Built built(doc);
  Controller& c = *built.controller;
  VectorX dq = VectorX::Constant(3, 7.0);
  const CycleResult r = c.step(c.initial_configuration(), pull(2.0), dq);
  EXPECT_TRUE(r.status == CycleStatus::infeasible || r.status == CycleStatus::solver_failure)
      << to_string(r.status) << ": " << r.reason;
  EXPECT_TRUE(dq.isZero(0.0));
}

}  // namespace
}  // namespace vfkit
