// The controller end to end with real plugins: planar_nlink (robot), stay_on_point and
// follow_input (primitives), qp (solver), loaded through the real registry.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <vfkit/controller.h>
#include <vfkit/polytope.h>

#include "allocation_counter.h"
#include "built_controller.h"

namespace vfkit {
namespace {

const std::vector<double> kLinks = {0.4, 0.3, 0.2};
const std::vector<double> kQ0 = {0.3, 0.5, 0.4};

Vector3 planar_tip(const std::vector<double>& q) {
  double angle = 0, x = 0, y = 0;
  for (std::size_t i = 0; i < kLinks.size(); ++i) {
    angle += q[i];
    x += kLinks[i] * std::cos(angle);
    y += kLinks[i] * std::sin(angle);
  }
  return {x, y, 0.0};
}

// A 3-link planar arm whose tip must stay within `preferred`/`limit` of where it starts,
// while the user pulls it along +x.
Json point_assembly(const Json& constraint, const Vector3& offset = Vector3::Zero()) {
  const Vector3 x0 = planar_tip(kQ0) + offset;
  return Json{
      {"robot", {{"plugin", "planar_nlink"}, {"params", {{"links", kLinks}}}, {"q0", kQ0}}},
      {"frames", {{{"name", "tip"}, {"link", "tip"}}}},
      {"fixtures",
       {{{"name", "point"},
         {"primitive", "stay_on_point"},
         {"frame", "tip"},
         {"weight", 0.0},
         {"params", {{"point", {x0.x(), x0.y(), x0.z()}}}},
         {"constraint", constraint}},
        {{"name", "hand"},
         {"primitive", "follow_input"},
         {"frame", "tip"},
         {"params", {{"rotation", false}}}}}},
      {"solver", {{"plugin", "qp"}}},
      {"input", {{"force_gain", 1.0}, {"max_translation", 0.01}}},  // forces in base axes
      {"bounds", {{"max_joint_step", {0.05}}}},
  };
}

const Json kHardLinear = {{"form", "linear"}, {"hyperplanes", 16}, {"preferred", 0.001}};

TEST(Controller, HardLinearConstraintHoldsAndTheMotionIsAsGoodAsTheBestBoundaryPoint) {
  Built built(point_assembly(kHardLinear));
  Controller& c = *built.controller;
  const VectorX q = c.initial_configuration();
  Vector6 force = Vector6::Zero();
  force[0] = 5.0;  // desired 5 mm along x this cycle, far outside the 1 mm ball
  VectorX dq(3);
  const CycleResult result = c.step(q, force, dq);
  ASSERT_EQ(result.status, CycleStatus::ok) << result.reason;
  EXPECT_EQ(result.solve.status, SolverStatus::optimal);

  // The tip's linearised motion J dq stays inside every face of the polyhedron.
  const FrameState& tip = c.frame_state(0);
  const Vector3 moved = tip.J_base.topRows<3>() * dq;
  const std::vector<Vector3> normals = sphere_normals(16);
  // The inscribed polyhedron's faces: at 1 mm / R, so that its corners touch the 1 mm ball.
  const double h = c.fixture_layout(0).level(0.001);
  EXPECT_NEAR(h, 0.001 / circumradius(normals), 1e-15);
  double best_x = std::numeric_limits<double>::infinity();
  for (const Vector3& n : normals) {
    EXPECT_LE(n.dot(moved), h + 1e-9);
    if (n.x() > 1e-12) best_x = std::min(best_x, h / n.x());
  }
  EXPECT_LE(moved.norm(), 0.001 + 1e-9) << "inside the ball as written";
  // Independent optimum bound: the point t e_x on the polyhedron's boundary is reachable (the
  // arm is redundant in the plane), so the solver's motion is at least as close to 5 mm x.
  const Vector3 desired(0.005, 0, 0);
  EXPECT_LE((moved - desired).norm(), (Vector3(best_x, 0, 0) - desired).norm() + 1e-9);
  EXPECT_GT(moved.x(), 0.85 * h);  // it did move toward the user's pull
}

TEST(Controller, SoftConstraintUsesSlackUpToItsBoundAndStiffnessFollowsTheSlackWeight) {
  Vector6 force = Vector6::Zero();
  force[0] = 5.0;
  VectorX dq(3);
  auto error_after = [&](double slack_weight, double* slack) {
    Built built(point_assembly({{"form", "linear"},
                                {"hyperplanes", 16},
                                {"preferred", 0.001},
                                {"limit", 0.002},
                                {"slack_weight", slack_weight}}));
    const CycleResult r =
        built.controller->step(built.controller->initial_configuration(), force, dq);
    EXPECT_EQ(r.status, CycleStatus::ok) << r.reason;
    *slack = built.controller->fixture_reports()[0].slack;
    return built.controller->fixture_reports()[0].error_after;
  };
  double soft_slack = 0, hard_slack = 0;
  const double soft = error_after(1e-3, &soft_slack);
  const double hard = error_after(1e3, &hard_slack);
  // Soft: the tip goes into the safety region, up to the forbidden boundary and no further.
  EXPECT_GT(soft, 0.0015);
  EXPECT_LE(soft_slack, 0.001 + 1e-12);
  EXPECT_LE(soft, 0.002 / std::cos(M_PI / 4) + 1e-9);
  // Hard (w_s = 1e3): the slack costs more than the handle objective gains; it stays near the
  // preferred region.
  EXPECT_LT(hard, soft);
  EXPECT_LT(hard_slack, soft_slack);
}

TEST(Controller, ACycleAllocatesNothingAfterTheFirst) {
  Built built(point_assembly({{"form", "linear"},
                              {"hyperplanes", 16},
                              {"preferred", 0.001},
                              {"limit", 0.002},
                              {"slack_weight", 1e-3}}));
  Controller& c = *built.controller;
  VectorX q = c.initial_configuration();
  VectorX dq(3);
  Vector6 force = Vector6::Zero();
  ASSERT_EQ(c.step(q, force, dq).status, CycleStatus::ok);
  vfkit::testing::AllocationScope scope;
  int ok = 0;
  for (int k = 0; k < 500; ++k) {
    force[0] = 3.0 * std::sin(0.01 * k);
    force[1] = 2.0 * std::cos(0.013 * k);
    ok += c.step(q, force, dq).status == CycleStatus::ok;
    q += dq;
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(ok, 500);
}

TEST(Controller, NonFiniteOrMissizedInputHoldsStillAndTheNextGoodCycleRecovers) {
  Built built(point_assembly(kHardLinear));
  Controller& c = *built.controller;
  const VectorX q = c.initial_configuration();
  VectorX dq = VectorX::Constant(3, 7.0);
  Vector6 force = Vector6::Zero();
  force[0] = 1.0;

  VectorX bad_q = q;
  bad_q[1] = std::numeric_limits<double>::quiet_NaN();
  CycleResult r = c.step(bad_q, force, dq);
  EXPECT_EQ(r.status, CycleStatus::invalid_input);
  EXPECT_STREQ(r.reason, "joint configuration q has the wrong size or a non-finite value");
  EXPECT_TRUE(dq.isZero(0.0));

  Vector6 bad_force = force;
  bad_force[4] = std::numeric_limits<double>::infinity();
  dq.setConstant(7.0);
  r = c.step(q, bad_force, dq);
  EXPECT_EQ(r.status, CycleStatus::invalid_input);
  EXPECT_STREQ(r.reason, "user input (wrench) has a non-finite value");
  EXPECT_TRUE(dq.isZero(0.0));

  r = c.step(VectorX::Zero(2), force, dq);
  EXPECT_EQ(r.status, CycleStatus::invalid_input);

  r = c.step(q, force, dq);
  EXPECT_EQ(r.status, CycleStatus::ok) << r.reason;
  EXPECT_GT(dq.norm(), 0.0);
}

TEST(Controller, StartingBeyondAForbiddenBoundaryThatCannotBeLeftIsInfeasibleAndNamesTheFixture) {
  Json doc = point_assembly(kHardLinear, Vector3(0.05, 0, 0));  // 50 mm away, 1 mm allowed
  doc["bounds"]["max_joint_step"] = {1e-4};                     // cannot get back in one cycle
  Built built(doc);
  VectorX dq = VectorX::Constant(3, 1.0);
  const CycleResult r =
      built.controller->step(built.controller->initial_configuration(), Vector6::Zero(), dq);
  EXPECT_EQ(r.status, CycleStatus::infeasible);
  EXPECT_EQ(r.culprit, 0);
  EXPECT_STREQ(r.reason,
               "a fixture starts beyond its forbidden boundary and cannot return within the step "
               "bounds");
  EXPECT_TRUE(dq.isZero(0.0));
}

TEST(Controller, TheInfeasibleCulpritIsOutsideItsPolytopeNotOnlyOutsideItsBall) {
  // Fixture 0: a cube (N = 6) of 1 mm around a point 1.2 mm away along the xy diagonal: outside
  // the ball, inside the cube (0.85 mm on each axis), so dq = 0 satisfies it as posed.
  // Fixture 2: 50 mm away, which steps of 1e-4 rad cannot undo. Judged by the ball radius,
  // the culprit was fixture 0.
  Json doc = point_assembly(
      {{"form", "linear"}, {"hyperplanes", 6}, {"preferred", 0.001}, {"polytope", "circumscribed"}},
      Vector3(0.00085, 0.00085, 0));
  Json far = doc["fixtures"][0];
  const Vector3 far_point = planar_tip(kQ0) + Vector3(0.05, 0, 0);
  far["name"] = "far";
  far["params"]["point"] = {far_point.x(), far_point.y(), far_point.z()};
  doc["fixtures"].push_back(far);
  doc["bounds"]["max_joint_step"] = {1e-4};
  Built built(doc);
  VectorX dq(3);
  const VectorX q = built.controller->initial_configuration();
  const CycleResult r = built.controller->step(q, Vector6::Zero(), dq);
  ASSERT_EQ(r.status, CycleStatus::infeasible) << r.reason;
  EXPECT_EQ(r.culprit, 2);
  // Alone, fixture 0 is satisfied by holding still: an ok cycle, the start outside the ball.
  doc["fixtures"].erase(2);
  Built alone(doc);
  EXPECT_EQ(alone.controller->step(q, Vector6::Zero(), dq).status, CycleStatus::ok);
  EXPECT_GT(alone.controller->fixture_reports()[0].nominal_error, 0.0011);
}

TEST(Controller, StartingInTheSafetyRegionPullsBackInsteadOfFailing) {
  // 1.5 mm away: outside the preferred 1 mm, inside the 2 mm limit.
  Json doc = point_assembly({{"form", "linear"},
                             {"hyperplanes", 16},
                             {"preferred", 0.001},
                             {"limit", 0.002},
                             {"slack_weight", 1e3}},
                            Vector3(0.0015, 0, 0));
  doc["fixtures"][0]["weight"] = 1.0;  // the point primitive's objective: hold still
  Built built(doc);
  Controller& c = *built.controller;
  VectorX q = c.initial_configuration();
  VectorX dq(3);
  const double before = (planar_tip(kQ0) - (planar_tip(kQ0) + Vector3(0.0015, 0, 0))).norm();
  const CycleResult r = c.step(q, Vector6::Zero(), dq);
  ASSERT_EQ(r.status, CycleStatus::ok) << r.reason;
  q += dq;
  std::vector<double> q_after(q.data(), q.data() + 3);
  const double after = (planar_tip(q_after) - (planar_tip(kQ0) + Vector3(0.0015, 0, 0))).norm();
  EXPECT_LT(after, before - 1e-4);  // the stiff slack pulled the tip toward the preferred region
}

// The 3-link arm with joint limits +-2.8 rad and only the user's input: joint 0 has been
// pushed 0.2 rad past its upper limit.
struct BeyondALimit {
  Built built{[] {
    Json doc = point_assembly(kHardLinear);
    doc["robot"]["params"]["joint_limits"] = {2.8};
    doc["fixtures"].erase(0);  // follow_input alone
    doc["bounds"] = {{"max_joint_step", {0.05}}, {"joint_limits", true}};
    return doc;
  }()};
  VectorX q = (VectorX(3) << 3.0, 0.5, 0.4).finished();
};

TEST(Controller, AJointPastItsLimitIsNotDrivenBackWithoutInput) {
  BeyondALimit arm;
  VectorX dq(3);
  const CycleResult r = arm.built.controller->step(arm.q, Vector6::Zero(), dq);
  ASSERT_EQ(r.status, CycleStatus::ok) << r.reason;
  EXPECT_LE(dq.lpNorm<Eigen::Infinity>(), 1e-12);  // no input: hold still, not jump 0.2 rad
}

TEST(Controller, AJointPastItsLimitMayMoveBackButNeverFurtherOut) {
  BeyondALimit arm;
  Controller& c = *arm.built.controller;
  VectorX dq(3);
  // Joint 0 turns the whole arm about the base z axis: a push along z x p (p the tip) would
  // open it further, the opposite push closes it.
  const Vector3 p = planar_tip({arm.q[0], arm.q[1], arm.q[2]});
  const Vector3 opening = Vector3(-p.y(), p.x(), 0.0).normalized();
  for (const double sign : {1.0, -1.0}) {
    Vector6 w = Vector6::Zero();
    w.head<3>() = sign * 5.0 * opening;
    const CycleResult r = c.step(arm.q, w, dq);
    ASSERT_EQ(r.status, CycleStatus::ok) << r.reason;
    EXPECT_LE(dq[0], 1e-12) << "sign " << sign;  // never further beyond 2.8 rad
    EXPECT_GE(dq[0], -0.05 - 1e-12);             // back by at most one step
    if (sign < 0.0) {
      EXPECT_LT(dq[0], -1e-3);  // a push inwards moves it back
    }
  }
}

TEST(Controller, AStartOutsideTheJointLimitsIsAnInputError) {
  Json doc = point_assembly(kHardLinear);
  doc["robot"]["params"]["joint_limits"] = {2.8};
  doc["robot"]["q0"] = {0.3, -2.9, 0.4};
  EXPECT_EQ(build_error(doc),
            "test.json: robot.q0[1]: expected a configuration within the robot's joint limits, got "
            "-2.9 for joint 1 ('joint2'), whose limits are [-2.8, 2.8]");
  doc["bounds"]["joint_limits"] = false;  // limits off: any start
  EXPECT_EQ(build_error(doc), "no error");
}

TEST(Controller, AProblemTooLargeToHoldIsAnInputErrorNotAnAllocationFailure) {
  // 8 soft fixtures of 256 faces (the paper's slack per face) on a 1000-joint arm: n = 3048
  // variables, m = 2048 rows, (n + m) n = 15.5 million entries in H and A, past the 8.4 million
  // cap.
  Json doc = point_assembly({{"form", "linear"},
                             {"hyperplanes", 256},
                             {"preferred", 0.001},
                             {"limit", 0.002},
                             {"slack_weight", 1.0},
                             {"band", "per_face"}});
  doc["robot"]["params"]["links"] = std::vector<double>(1000, 0.001);
  doc["robot"].erase("q0");
  const Json point = doc["fixtures"][0];
  for (int i = 1; i < 8; ++i) {
    Json f = point;
    f["name"] = "point" + std::to_string(i);
    doc["fixtures"].push_back(f);
  }
  EXPECT_EQ(build_error(doc),
            "test.json: fixtures: expected a problem of at most 8388608 entries in H and A, "
            "(n + m) n, got n = 3048 variables (1000 joints, 2048 slacks) and m = 2048 rows: "
            "fewer fixtures, fewer hyperplanes or the nonlinear form");
}

// An Assembly edited in C++ after parsing (as vfkit bench does) gets the parser's checks again
// when the controller is built: before, an unknown frame silently meant frame 0.
TEST(Controller, AnAssemblyEditedInCppIsCheckedAgainWhenTheControllerIsBuilt) {
  PluginRegistry registry;
  const Assembly parsed = parse_assembly(point_assembly(kHardLinear), ".", "test.json");
  auto error_after = [&](auto edit) {
    Assembly a = parsed;
    edit(a);
    try {
      Controller controller(a, registry);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_after([](Assembly&) {}), "no error");
  EXPECT_EQ(error_after([](Assembly& a) { a.fixtures[0].frame = "tool"; }),
            "test.json: fixtures[0].frame: unknown frame 'tool' (frames: tip)");
  EXPECT_EQ(error_after([](Assembly& a) { a.input.frame = "hand"; }),
            "test.json: input.frame: unknown frame 'hand' (frames: tip)");
  EXPECT_EQ(error_after([](Assembly& a) { a.fixtures[1].weight = std::nan(""); }),
            "test.json: fixtures[1].weight: expected a number in [0, 1000000000], got nan");
  EXPECT_EQ(error_after([](Assembly& a) { a.fixtures[0].constraint->hyperplanes = 1000; }),
            "test.json: fixtures[0].constraint.hyperplanes: expected an integer in [3, 256], got "
            "1000");
  EXPECT_EQ(error_after([](Assembly& a) { a.fixtures[0].constraint->form = ConstraintForm::none; }),
            "test.json: fixtures[0].constraint.form: expected one of: linear, nonlinear; got none");
  EXPECT_EQ(error_after([](Assembly& a) { a.fixtures[0].constraint->tolerance = -1.0; }),
            "test.json: fixtures[0].constraint.tolerance: expected a number in [0, 1], got -1.0");
  EXPECT_EQ(error_after([](Assembly& a) { a.fixtures[0].primitive.clear(); }),
            "test.json: fixtures[0].primitive: expected a non-empty string");
  // A band with no stiffness, and a limit inside the preferred region.
  EXPECT_EQ(error_after([](Assembly& a) { a.fixtures[0].constraint->limit = 0.002; }),
            "test.json: fixtures[0].constraint.stiffness: a soft constraint (limit > "
            "preferred) needs a positive stiffness (N/m or N m/rad) or slack_weight");
  EXPECT_EQ(error_after([](Assembly& a) { a.fixtures[0].constraint->limit = -1.0; }),
            "test.json: fixtures[0].constraint.limit: expected a number >= preferred (0.001), "
            "got -1");
  EXPECT_EQ(error_after([](Assembly& a) { a.fixtures[1].name = "point"; }),
            "test.json: fixtures[1].name: duplicate fixture name 'point'");
}

TEST(Controller, BuildErrorsNameTheFileAndTheJsonPath) {
  Json doc = point_assembly(kHardLinear);
  doc["fixtures"][0]["params"].erase("point");
  EXPECT_EQ(build_error(doc), "test.json: fixtures[0].params.point: required key is missing");

  doc = point_assembly(kHardLinear);
  doc["fixtures"][0]["primitive"] = "stay_on_pont";
  EXPECT_EQ(build_error(doc).rfind("test.json: fixtures[0].primitive: unknown primitive plugin "
                                   "'stay_on_pont' (known: ",
                                   0),
            0u)
      << build_error(doc);

  doc = point_assembly(kHardLinear);
  doc["robot"]["params"]["links"] = {0.4, -0.3};
  EXPECT_EQ(build_error(doc).rfind("test.json: robot.params.links", 0), 0u) << build_error(doc);

  doc = point_assembly(kHardLinear);
  doc["robot"]["q0"] = {0.1};
  EXPECT_EQ(build_error(doc), "test.json: robot.q0: expected 3 values (the robot's dof), got 1");

  doc = point_assembly(kHardLinear);
  doc["frames"][0]["link"] = "hand";
  EXPECT_EQ(build_error(doc).rfind("test.json: frames[0].link: unknown link 'hand' (links: ", 0),
            0u)
      << build_error(doc);

  doc = point_assembly({{"form", "nonlinear"}, {"preferred", 0.001}});
  EXPECT_EQ(build_error(doc),
            "test.json: solver.plugin: this solver handles linear constraints only, the problem "
            "has 1 nonlinear constraint(s): use the linear form or a nonlinear solver (sqp, "
            "ipopt)");

  doc = point_assembly(kHardLinear);
  doc["fixtures"][1]["constraint"] = kHardLinear;
  EXPECT_EQ(build_error(doc),
            "test.json: fixtures[1].constraint: primitive 'follow_input' has no constraint "
            "(objective only); remove the constraint entry");

  doc = point_assembly({{"form", "linear"}, {"preferred", -0.001}});
  EXPECT_EQ(build_error(doc).rfind("test.json: fixtures[0].constraint.preferred: expected a "
                                   "non-negative radius",
                                   0),
            0u)
      << build_error(doc);
}

TEST(Controller, AFailedCycleKeepsTheNominalErrorsAtQ) {
  Json doc = point_assembly(kHardLinear, Vector3(0.05, 0, 0));  // 50 mm away, 1 mm allowed
  doc["bounds"]["max_joint_step"] = 1e-4;                       // one number: every joint
  Built built(doc);
  VectorX dq(3);
  const CycleResult r =
      built.controller->step(built.controller->initial_configuration(), Vector6::Zero(), dq);
  ASSERT_EQ(r.status, CycleStatus::infeasible);
  EXPECT_NEAR(built.controller->fixture_reports()[0].nominal_error, 0.05, 1e-12);
}

TEST(Controller, AStartBeyondAForbiddenBoundaryIsNamedWithItsDistance) {
  Built built(point_assembly(kHardLinear, Vector3(0.05, 0, 0)));
  try {
    built.controller->check_initial_configuration();
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("test.json: robot.q0: fixture 'point' starts outside "
                                          "its forbidden boundary: error 0.05 m against a limit "
                                          "of 0.001 (0.049 beyond)",
                                          0),
              0u)
        << e.what();
  }
  Built inside(point_assembly(kHardLinear));
  EXPECT_NO_THROW(inside.controller->check_initial_configuration());
}

TEST(Controller, TheDefaultStepBoundFollowsTheSmallestRegion) {
  Json doc = point_assembly(kHardLinear);
  doc.erase("bounds");
  Built built(doc);
  // sqrt(2 * 1 mm) = 0.0447 rad per joint.
  const Problem& p = built.controller->problem();
  VectorX dq(3);
  built.controller->step(built.controller->initial_configuration(), Vector6::Zero(), dq);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(p.ub[j], std::sqrt(0.002), 1e-15);
}

// The slack is the penetration d past the preferred ball in both forms (the linear form's
// radial row, the nonlinear form's ball) and its bound is the band: at equilibrium the push
// balances the slack's cost, w_f k F T = w_s^2 d.
TEST(Controller, OneSlackWeightMeansTheSamePenaltyInBothForms) {
  for (double slack_weight : {0.3, 1.0, 1e3}) {
    double penetration[2] = {0, 0};
    for (int form = 0; form < 2; ++form) {
      Json doc = point_assembly({{"form", form == 0 ? "linear" : "nonlinear"},
                                 {"hyperplanes", 6},  // a cube: it holds the limit
                                 {"preferred", 0.001},
                                 {"limit", 0.003},
                                 {"slack_weight", slack_weight}});
      doc["solver"] = {{"plugin", form == 0 ? "qp" : "sqp"}, {"params", {{"max_time", 10.0}}}};
      if (form == 0) doc["solver"]["params"] = Json::object();
      doc["input"]["force_gain"] = 0.01;
      Built built(doc);
      Controller& c = *built.controller;
      VectorX q = c.initial_configuration(), dq(3);
      Vector6 force = Vector6::Zero();
      force[1] = 2.0;  // along +y: 0.02 mm per cycle asked for
      for (int k = 0; k < 3000; ++k) {
        ASSERT_EQ(c.step(q, force, dq).status, CycleStatus::ok);
        q += dq;
      }
      penetration[form] = c.fixture_reports()[0].nominal_error - 0.001;
    }
    // w_f = 1 (follow_input), k T = 1e-5 m/N, F = 2 N.
    const double push = 1e-5 * 2.0 / (slack_weight * slack_weight);
    const double expected = std::min(push, 0.003 - 0.001);
    EXPECT_NEAR(penetration[0], expected, 0.05 * expected + 2e-6) << "linear, w_s " << slack_weight;
    EXPECT_NEAR(penetration[1], expected, 0.05 * expected + 2e-6)
        << "nonlinear, w_s " << slack_weight;
  }
}

TEST(Controller, APortNamesItsFrameRequirement) {
  const Json port_fixture = {{"name", "port"},
                             {"primitive", "port"},
                             {"frame", "shaft"},
                             {"weight", 0.0},
                             {"params", {{"port", {0.5, 0.3, 0.0}}}},
                             {"constraint", kHardLinear}};
  Json doc = point_assembly(kHardLinear);
  doc["fixtures"] = Json::array({port_fixture});
  doc["frames"].push_back({{"name", "shaft"},
                           {"type", "closest_point"},
                           {"link", "tip"},
                           {"line_direction", {1, 0, 0}},
                           {"target", {0.5, 0.3, 0.0}}});
  EXPECT_EQ(build_error(doc), "no error");
  Json moved = doc;
  moved["frames"][1]["target"] = {0.5, 0.31, 0.0};
  EXPECT_EQ(build_error(moved).rfind("test.json: frames[1].target: frame 'shaft' targets", 0), 0u)
      << build_error(moved);
  Json clamped = doc;
  clamped["frames"][1]["segment"] = {0.03, 0.2};
  EXPECT_EQ(build_error(clamped).rfind("test.json: frames[1].segment: primitive 'port' "
                                       "constrains the whole shaft line",
                                       0),
            0u)
      << build_error(clamped);
  Json link = doc;
  link["fixtures"][0]["frame"] = "tip";
  EXPECT_EQ(build_error(link).rfind("test.json: fixtures[0].frame: primitive 'port' needs a "
                                    "closest_point frame",
                                    0),
            0u)
      << build_error(link);
}

}  // namespace
}  // namespace vfkit
