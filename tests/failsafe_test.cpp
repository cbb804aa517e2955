// Fail-safe control (docs/safety.md): every failure mode of a cycle one by one, with the exact
// status, reason and culprit; dq = 0 on every failure; the next good cycle recovers without a
// rebuild. Test doubles (tests/plugins): nan_arm (NaN Jacobian, or failing kinematics, past a
// chosen q), glitch (a primitive whose update() fails, or whose objective overflows, past a chosen
// frame position) and scripted_solver (any solver status, or a wrong x, on demand through
// $VFKIT_SCRIPTED_SOLVER; it reports its reset() count and the guess it was handed).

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

// One failing cycle: the status, the reason, the culprit, dq exactly zero. `dq_size` is the
// size of the caller's dq (default: the robot's dof).
void expect_hold(Controller& c, const VectorX& q, const Vector6& w, CycleStatus status,
                 const char* reason, int culprit, int dq_size = -1) {
  VectorX dq = VectorX::Constant(dq_size < 0 ? c.dof() : dq_size, 7.0);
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

// The test robot nan_arm failing, in the way `failure` names, past q[0] = 0.5: a good cycle
// at q = (0.2, 0.3), the failure at (0.6, 0.3) with exactly `reason`, then recovery.
void expect_kinematics_failure_holds_and_recovers(const char* failure, const char* reason) {
  Json doc = assembly("qp");
  doc["robot"] = {{"plugin", "nan_arm"}, {"params", {{failure, 0.5}}}, {"q0", {0.2, 0.3}}};
  doc["fixtures"][0]["params"]["point"] = {0.6, 0.3, 0.0};
  doc["fixtures"][0].erase("constraint");
  Built built(doc);
  Controller& c = *built.controller;
  VectorX good(2), bad(2);
  good << 0.2, 0.3;
  bad << 0.6, 0.3;
  expect_recovers(c, good);
  expect_hold(c, bad, pull(2.0), CycleStatus::kinematics_error, reason, -1);
  expect_recovers(c, good);
}

TEST(FailSafe, NaNJacobianAtAChosenConfigurationIsAKinematicsErrorAndRecovers) {
  expect_kinematics_failure_holds_and_recovers("nan_above",
                                               "a task frame has a non-finite pose or Jacobian");
}

TEST(FailSafe, DqOfTheWrongSizeHoldsAndRecovers) {
  Built built(assembly("qp"));
  Controller& c = *built.controller;
  const VectorX q = c.initial_configuration();
  for (const int size : {0, 2, 4}) {
    SCOPED_TRACE(size);
    expect_hold(c, q, pull(2.0), CycleStatus::invalid_input, "dq has the wrong size", -1, size);
    expect_recovers(c, q);
  }
}

TEST(FailSafe, RobotKinematicsFailureAtAChosenConfigurationHoldsAndRecovers) {
  expect_kinematics_failure_holds_and_recovers("fail_above",
                                               "the robot could not compute its kinematics at q");
}

// The assembly with a third fixture, the test primitive `glitch` on the tip (index 2), whose
// frame x at the start is 0.664 m and 0.9 m at q = 0 (the arm stretched along x).
Json with_glitch(const Json& glitch_params) {
  Json doc = assembly("qp");
  doc["fixtures"].push_back(
      {{"name", "glitch"}, {"primitive", "glitch"}, {"frame", "tip"}, {"params", glitch_params}});
  return doc;
}

TEST(FailSafe, APrimitiveThatCannotComputeItsGeometryIsNamedAndTheNextGoodCycleRecovers) {
  Built built(with_glitch({{"fail_above", 0.8}}));
  Controller& c = *built.controller;
  const VectorX q = c.initial_configuration();
  ASSERT_LT(planar_tip({0.4, 0.3, 0.2}, q).x(), 0.8);
  expect_recovers(c, q);
  expect_hold(c, VectorX::Zero(3), pull(2.0), CycleStatus::primitive_error,
              "a primitive could not compute its geometry", 2);
  expect_recovers(c, q);
}

TEST(FailSafe, AnAssembledProblemThatOverflowsHoldsAndRecovers) {
  // At q = 0 the glitch's objective row is 1e200: w r'r = 1e400 overflows, so H has an
  // infinite (and, times the zero entries of J, a NaN) value. The controller checks the
  // assembled H, g, A and ubA, then looks for the fixture whose share overflowed: the glitch.
  Built built(with_glitch({{"huge_above", 0.8}}));
  Controller& c = *built.controller;
  const VectorX q = c.initial_configuration();
  expect_recovers(c, q);
  expect_hold(c, VectorX::Zero(3), pull(2.0), CycleStatus::primitive_error,
              "the assembled problem has a non-finite value", 2);
  EXPECT_FALSE(c.problem().H.allFinite());
  expect_recovers(c, q);
  EXPECT_TRUE(c.problem().H.allFinite());
}

TEST(FailSafe, EveryFailureResetsTheSolverAndClearsTheWarmStart) {
  // scripted_solver reports the number of reset() calls so far (iterations) and the infinity
  // norm of the guess it was handed (kkt_residual); half_step returns dq = half the step
  // bound (0.025 rad a joint), a nonzero solution the next cycle gets as its guess. No
  // constraint, so that dq is safe.
  Script script("half_step");
  Built built(assembly("scripted_solver", Json::object(), "linear", Vector3::Zero(), false));
  Controller& c = *built.controller;
  const VectorX q = c.initial_configuration();
  VectorX dq(3);
  CycleResult r = c.step(q, pull(2.0), dq);
  ASSERT_EQ(r.status, CycleStatus::ok) << r.reason;
  int resets = r.solve.iterations;
  const double half_step = 0.025;
  EXPECT_EQ(dq, VectorX::Constant(3, half_step));
  // A good cycle: no reset, and the warm start is the previous solution.
  r = c.step(q, pull(2.0), dq);
  ASSERT_EQ(r.status, CycleStatus::ok) << r.reason;
  EXPECT_EQ(r.solve.iterations, resets);
  EXPECT_EQ(r.solve.kkt_residual, half_step);
  const struct {
    const char* mode;  // the solver's answer in the failing cycle
    bool bad_q;        // or the cycle fails before the solver is called
    CycleStatus status;
  } failures[] = {
      {"half_step", true, CycleStatus::invalid_input},
      {"infeasible", false, CycleStatus::infeasible},
      {"max_iterations", false, CycleStatus::solver_failure},
      {"out_of_bounds", false, CycleStatus::unsafe_solution},
  };
  for (const auto& f : failures) {
    SCOPED_TRACE(f.mode);
    SCOPED_TRACE(f.bad_q);
    script.set(f.mode);
    VectorX q_in = q;
    if (f.bad_q) q_in[1] = kNaN;
    VectorX held = VectorX::Constant(3, 7.0);
    EXPECT_EQ(c.step(q_in, pull(2.0), held).status, f.status);
    EXPECT_TRUE(held.isZero(0.0));
    script.set("half_step");
    r = c.step(q, pull(2.0), dq);
    ASSERT_EQ(r.status, CycleStatus::ok) << r.reason;
    EXPECT_EQ(r.solve.iterations, resets + 1) << "the failure did not reset the solver";
    EXPECT_EQ(r.solve.kkt_residual, 0.0) << "the failure left the warm start in place";
    EXPECT_EQ(dq, VectorX::Constant(3, half_step));
    resets = r.solve.iterations;
  }
}

// A configuration of the 3-link arm whose tip is `offset` from where it is at q: Gauss-Newton
// on the closed-form tip (finite-difference Jacobian), checked to 1e-9 m (the 1 mm ball of the
// test assembly is then certainly satisfied).
VectorX tip_moved_by(const VectorX& q, const Vector3& offset) {
  const std::vector<double> links = {0.4, 0.3, 0.2};
  const Vector3 target = planar_tip(links, q) + offset;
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
  EXPECT_LT((planar_tip(links, inside) - target).norm(), 1e-9);
  return inside;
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
    const VectorX inside = tip_moved_by(q, Vector3(0.05, 0, 0));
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
  VectorX dq0(3);
  const int resets_before = c.step(q, pull(2.0), dq0).solve.iterations;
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
    const CycleResult r = c.step(q, pull(2.0), dq);
    EXPECT_EQ(r.status, CycleStatus::ok);
    EXPECT_TRUE(dq.isZero(0.0));
    // scripted_solver counts its reset() calls: one per failure.
    EXPECT_EQ(r.solve.iterations, resets_before + (&k - cases) + 1);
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

// A soft nonlinear ball (preferred 50 um, limit 100 um) whose tip starts 105 um from its
// centre, and a solver that says optimal for dq = 0 with the slack 0.9e-9 past its bound. The
// bound's tolerance is 1e-9, but the slack is in m^2 / 2: used as given it would admit
// |e| <= sqrt(r_l^2 + 1.8e-9) = 108.6 um, and the 105 um start would pass as ok, 5 um beyond
// the forbidden boundary. The slack counts only up to its bound.
TEST(FailSafe, ASlackPastItsBoundDoesNotWidenTheForbiddenBoundary) {
  Json doc = assembly("scripted_solver", Json::object(), "nonlinear", Vector3(105e-6, 0, 0));
  doc["fixtures"][0]["constraint"] = {
      {"form", "nonlinear"}, {"preferred", 50e-6}, {"limit", 100e-6}, {"slack_weight", 1.0}};
  Script script("slack_past_bound");
  Built built(doc);
  Controller& c = *built.controller;
  const VectorX q = c.initial_configuration();
  expect_hold(c, q, Vector6::Zero(), CycleStatus::unsafe_solution,
              "the solver's motion violates a hard constraint or bound", 0);
  // Within the limit (95 um), the same slack is harmless: ok.
  doc["fixtures"][0]["params"]["point"][0] =
      doc["fixtures"][0]["params"]["point"][0].get<double>() - 10e-6;
  Built inside(doc);
  VectorX dq(3);
  const CycleResult r = inside.controller->step(q, Vector6::Zero(), dq);
  EXPECT_EQ(r.status, CycleStatus::ok) << r.reason;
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

TEST(FailSafe, NonlinearFormInfeasibleStartIsInfeasibleNamesTheFixtureAndRecoversInside) {
  // sqp is deterministic (no randomness) once its time cap is out of reach: the default 1 ms of
  // CPU is exceeded under a sanitizer on a loaded machine (CI saw max_iterations there). Then
  // the same problem gets the same answer: status, reason and culprit are exact, every cycle.
  Json doc = assembly("sqp", {{"max_time", 10.0}}, "nonlinear", Vector3(0.05, 0, 0));
  doc["bounds"]["max_joint_step"] = {1e-4};
  Built built(doc);
  Controller& c = *built.controller;
  const VectorX q = c.initial_configuration();
  for (int cycle = 0; cycle < 3; ++cycle) {
    SCOPED_TRACE(cycle);
    expect_hold(c, q, pull(2.0), CycleStatus::infeasible,
                "a fixture starts beyond its forbidden boundary and cannot return within the "
                "step bounds",
                0);
  }
  VectorX dq(3);
  const CycleResult r = c.step(tip_moved_by(q, Vector3(0.05, 0, 0)), pull(0.0), dq);
  EXPECT_EQ(r.status, CycleStatus::ok) << r.reason;
  EXPECT_TRUE(dq.allFinite());
}

}  // namespace
}  // namespace vfkit
