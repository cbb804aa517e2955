// Soft fixtures as springs (docs/fixture-format.md, "Stiffness"): a constant push into a band
// with `constraint.stiffness` K settles at the penetration F / K, at 1 ms and at 30 ms, in the
// linear and the nonlinear form; the preferred region gives no resistance; the outer edge is
// never crossed; the reported feedback wrench is the spring's force at the user's hand. The
// truth is the closed-form spring law and the applied force (at equilibrium the user's push and
// the fixture's force balance).

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include <vfkit/controller.h>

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

// Band of the plane: the tip may come within 2 mm of the plane freely (preferred -2 mm), then
// resists with stiffness K down to the plane itself (limit 0). The plane lies 5 mm below the
// tip's start (normal +y), the user (force in base axes) pushes along -y.
constexpr double kPlaneGap = 0.005, kPlanePreferred = -0.002, kPlaneLimit = 0.0;

Json plane_assembly(const std::string& form, double period, double stiffness) {
  const Vector3 tip = planar_tip(kQ0);
  Json constraint = {{"form", form},
                     {"preferred", kPlanePreferred},
                     {"limit", kPlaneLimit},
                     {"stiffness", stiffness}};
  return Json{
      {"robot", {{"plugin", "planar_nlink"}, {"params", {{"links", kLinks}}}, {"q0", kQ0}}},
      {"frames", {{{"name", "tip"}, {"link", "tip"}}}},
      {"fixtures",
       {{{"name", "floor"},
         {"primitive", "stay_above_plane"},
         {"frame", "tip"},
         {"weight", 0.0},
         {"params", {{"point", {tip.x(), tip.y() - kPlaneGap, 0.0}}, {"normal", {0.0, 1.0, 0.0}}}},
         {"constraint", constraint}},
        {{"name", "hand"},
         {"primitive", "follow_input"},
         {"frame", "tip"},
         {"params", {{"rotation", false}}}}}},
      {"solver", {{"plugin", form == "linear" ? "qp" : "sqp"}}},
      {"period", period},
      {"input", {{"force_gain", 0.01}, {"max_translation", 0.01}}},
  };
}

// A Cartesian stage whose tool shaft (its z axis) passes through a port 0.1 m above the tool
// frame; the user pushes the tool sideways, which the stage can only answer by translating the
// shaft across the port: the port's band (preferred 0.5 mm, limit 2 mm) alone resists it.
constexpr double kPortPreferred = 0.0005, kPortLimit = 0.002;

Json port_assembly(const std::string& form, double period, double stiffness) {
  const std::string urdf = std::string(VFKIT_TEST_DATA_DIR) + "/urdf/xyz_stage.urdf";
  Json constraint = {{"form", form},
                     {"hyperplanes", 64},
                     {"preferred", kPortPreferred},
                     {"limit", kPortLimit},
                     {"stiffness", stiffness}};
  return Json{
      {"robot",
       {{"plugin", "urdf"}, {"params", {{"file", urdf}, {"tip_link", "tool"}}}, {"q0", {0, 0, 0}}}},
      {"frames",
       {{{"name", "handle"}, {"link", "tool"}},
        {{"name", "shaft"},
         {"type", "closest_point"},
         {"link", "tool"},
         {"target", {0.0, 0.0, 0.1}}}}},
      {"fixtures",
       {{{"name", "port"},
         {"primitive", "port"},
         {"frame", "shaft"},
         {"weight", 0.0},
         {"params", {{"port", {0.0, 0.0, 0.1}}}},
         {"constraint", constraint}},
        {{"name", "hand"},
         {"primitive", "follow_input"},
         {"frame", "handle"},
         {"params", {{"rotation", false}}}}}},
      {"solver", {{"plugin", form == "linear" ? "qp" : "sqp"}}},
      {"period", period},
      {"input", {{"frame", "handle"}, {"force_gain", 0.01}, {"max_translation", 0.01}}},
  };
}

struct Settled {
  double true_error = 0.0;        // the fixture's true error at the final q (m)
  double worst_true_error = 0.0;  // over the whole run (m)
  int failures = 0;
  CycleResult last;
  FixtureReport report;
};

// Pushes with `force` (input-frame axes) for `seconds` of simulated time, integrating q += dq.
Settled settle(Controller& c, const Vector3& force, double seconds) {
  const int cycles = static_cast<int>(std::lround(seconds / c.assembly().period));
  Vector6 wrench = Vector6::Zero();
  wrench.head<3>() = force;
  VectorX q = c.initial_configuration();
  VectorX dq(c.dof());
  Settled out;
  out.worst_true_error = -1e9;
  for (int k = 0; k < cycles; ++k) {
    out.last = c.step(q, wrench, dq);
    if (out.last.status != CycleStatus::ok) ++out.failures;
    out.worst_true_error = std::max(out.worst_true_error, c.fixture_reports()[0].true_error);
    q += dq;
  }
  out.report = c.fixture_reports()[0];
  out.true_error = out.report.true_error;
  return out;
}

struct Case {
  std::string form;
  double period;
};

class SoftStiffness : public ::testing::TestWithParam<Case> {};

TEST_P(SoftStiffness, APlaneBandIsASpringOfTheDeclaredStiffnessUpToItsEdge) {
  const Case& k = GetParam();
  const double stiffness = 500.0;  // N/m: 1 mm of band per 0.5 N
  const Vector3 normal(0.0, 1.0, 0.0);
  for (const double force : {0.2, 0.5, 0.9}) {
    SCOPED_TRACE(k.form + " at " + std::to_string(k.period) + " s, " + std::to_string(force) +
                 " N");
    Built built(plane_assembly(k.form, k.period, stiffness));
    const Settled s = settle(*built.controller, -force * normal, 3.0);
    EXPECT_EQ(s.failures, 0);
    const double penetration = s.true_error - kPlanePreferred;
    EXPECT_NEAR(penetration, force / stiffness, 0.05 * force / stiffness);
    EXPECT_LE(s.worst_true_error, kPlaneLimit + 1e-6);
    EXPECT_NEAR(s.report.stiffness, stiffness, 1e-9 * stiffness);
    // The user's hand feels the spring: the total and the fixture's own wrench push back
    // along the plane's normal with K x penetration, which at equilibrium is the push itself.
    const Vector6& total = s.last.feedback_wrench;
    const Vector6& own = s.report.feedback_wrench;
    EXPECT_NEAR(total.head<3>().dot(normal), force, 0.05 * force);
    EXPECT_NEAR(own.head<3>().dot(normal), force, 0.05 * force);
    EXPECT_LT((own.head<3>() - own.head<3>().dot(normal) * normal).norm(), 0.01 * force);
    EXPECT_NEAR(s.report.spring_force, stiffness * penetration, 1e-6 + 0.01 * force);
  }
}

TEST_P(SoftStiffness, APushPastTheBandStopsAtTheEdgeAndIsFeltWhole) {
  const Case& k = GetParam();
  const double stiffness = 500.0, force = 2.0;  // F / K = 4 mm, the band is 2 mm deep
  Built built(plane_assembly(k.form, k.period, stiffness));
  const Settled s = settle(*built.controller, Vector3(0.0, -force, 0.0), 3.0);
  EXPECT_EQ(s.failures, 0);
  EXPECT_LE(s.worst_true_error, kPlaneLimit + 1e-6);
  EXPECT_NEAR(s.true_error, kPlaneLimit, 1e-5);
  // At the edge the robot does not move: the whole push is opposed.
  EXPECT_NEAR(s.last.feedback_wrench[1], force, 1e-3 * force);
}

TEST_P(SoftStiffness, ThePreferredRegionGivesNoResistance) {
  const Case& k = GetParam();
  Built built(plane_assembly(k.form, k.period, 500.0));
  // Along the plane, 1 N for 0.2 s: the tip stays 5 mm above it, in the preferred region.
  const Settled s = settle(*built.controller, Vector3(1.0, 0.0, 0.0), 0.2);
  EXPECT_EQ(s.failures, 0);
  EXPECT_LT(s.worst_true_error, kPlanePreferred);
  EXPECT_LT(s.last.feedback_wrench.head<3>().norm(), 1e-6);
  EXPECT_EQ(s.report.feedback_wrench.norm(), 0.0);
  EXPECT_EQ(s.report.spring_force, 0.0);
}

TEST_P(SoftStiffness, APortBandIsASpringOfTheDeclaredStiffness) {
  const Case& k = GetParam();
  const double stiffness = 1000.0;  // N/m: 1 mm past the preferred radius per newton
  // Along x and two other directions, one of them half a face's angle (pi / 64 rad) off x: the
  // band is one spring in every direction, whatever face of the linear form's 64-gon is nearest.
  for (const double angle : {0.0, std::numbers::pi / 128.0, 1.0}) {
    const Vector3 direction(std::cos(angle), std::sin(angle), 0.0);
    for (const double force : {0.4, 1.0}) {
      SCOPED_TRACE(k.form + " at " + std::to_string(k.period) + " s, " + std::to_string(force) +
                   " N at " + std::to_string(angle) + " rad");
      Built built(port_assembly(k.form, k.period, stiffness));
      const Settled s = settle(*built.controller, force * direction, 3.0);
      EXPECT_EQ(s.failures, 0);
      EXPECT_NEAR(s.true_error - kPortPreferred, force / stiffness, 0.05 * force / stiffness);
      EXPECT_LE(s.worst_true_error, kPortLimit + 1e-6);
      // Back at the user, along the push (the shaft's normal to the port).
      EXPECT_NEAR(s.last.feedback_wrench.head<3>().dot(direction), -force, 0.05 * force);
      EXPECT_NEAR(s.report.feedback_wrench.head<3>().dot(direction), -force, 0.05 * force);
      EXPECT_LT(s.report.feedback_wrench.head<3>().cross(direction).norm(), 0.01 * force);
    }
  }
}

// docs/fixture-format.md's worked example: a port band from 0.5 mm to 2 mm of 1000 N/m. At
// 0.5 N the surgeon feels 0.5 N, 0.5 mm into the band; at 2 N the shaft stops at the outer edge
// (the linear form's inscribed 64-gon: between its inner radius and the limit) and the whole
// 2 N is felt.
TEST_P(SoftStiffness, TheWorkedExampleOfTheDocsFeelsWhatItSays) {
  const Case& k = GetParam();
  Built soft(port_assembly(k.form, k.period, 1000.0));
  const Settled s = settle(*soft.controller, Vector3(0.5, 0.0, 0.0), 3.0);
  EXPECT_EQ(s.failures, 0);
  EXPECT_NEAR(s.true_error - kPortPreferred, 0.0005, 0.05 * 0.0005);
  EXPECT_NEAR(s.last.feedback_wrench[0], -0.5, 0.05 * 0.5);

  Built wall(port_assembly(k.form, k.period, 1000.0));
  const Settled w = settle(*wall.controller, Vector3(2.0, 0.0, 0.0), 3.0);
  EXPECT_EQ(w.failures, 0);
  EXPECT_GE(w.true_error, wall.controller->fixture_layout(0).enforced_limit.inner - 1e-6);
  EXPECT_LE(w.worst_true_error, kPortLimit + 1e-6);
  EXPECT_NEAR(w.last.feedback_wrench[0], -2.0, 0.01 * 2.0);
}

// The paper's formulation, kept as `band: per_face`: each of the N faces has its own slack, and
// a ball's error crosses several faces at once, whose penalties add up: the same stiffness
// lets the shaft less than half as far into the band (fixture-format.md).
TEST(SoftStiffnessBand, ThePapersSlackPerFaceMakesABallsBandStifferThanDeclared) {
  const double stiffness = 1000.0, force = 1.0;
  Json radial = port_assembly("linear", 1e-3, stiffness);
  Json per_face = radial;
  per_face["fixtures"][0]["constraint"]["band"] = "per_face";
  Built built_radial(radial), built_per_face(per_face);
  const Settled r = settle(*built_radial.controller, Vector3(force, 0.0, 0.0), 3.0);
  const Settled p = settle(*built_per_face.controller, Vector3(force, 0.0, 0.0), 3.0);
  EXPECT_EQ(built_radial.controller->problem().shape.n_slack, 1);
  EXPECT_EQ(built_per_face.controller->problem().shape.n_slack, 64);
  EXPECT_NEAR(r.true_error - kPortPreferred, force / stiffness, 0.05 * force / stiffness);
  EXPECT_LT(p.true_error - kPortPreferred, 0.5 * force / stiffness);
  EXPECT_GT(p.true_error - kPortPreferred, 0.0);
}

INSTANTIATE_TEST_SUITE_P(FormsAndPeriods, SoftStiffness,
                         ::testing::Values(Case{"linear", 1e-3}, Case{"linear", 0.03},
                                           Case{"nonlinear", 1e-3}, Case{"nonlinear", 0.03}),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           return info.param.form + (info.param.period < 0.01
                                                         ? std::string("_1ms")
                                                         : std::string("_30ms"));
                         });

TEST(SoftStiffnessInput, StiffnessAndSlackWeightAreExclusiveAndStiffnessNeedsAnAdmittance) {
  Json both = plane_assembly("linear", 1e-3, 500.0);
  both["fixtures"][0]["constraint"]["slack_weight"] = 1.0;
  EXPECT_NE(build_error(both).find("fixtures[0].constraint.stiffness"), std::string::npos)
      << build_error(both);

  Json no_input = plane_assembly("linear", 1e-3, 500.0);
  no_input["fixtures"][1]["weight"] = 0.0;  // nothing follows the user's force
  const std::string message = build_error(no_input);
  EXPECT_NE(message.find("fixtures[0].constraint.stiffness"), std::string::npos) << message;
  EXPECT_NE(message.find("follow"), std::string::npos) << message;
}

TEST(SoftStiffnessInput, SlackWeightIsThePapersRawParameterWhoseStiffnessDependsOnThePeriod) {
  // w_s^2 = K w k T: the same slack_weight is 30 times softer at 30 ms than at 1 ms.
  for (const double period : {1e-3, 0.03}) {
    Json document = plane_assembly("linear", period, 0.0);
    document["fixtures"][0]["constraint"].erase("stiffness");
    document["fixtures"][0]["constraint"]["slack_weight"] = 0.1;
    Built built(document);
    Controller& c = *built.controller;
    VectorX dq(c.dof());
    c.step(c.initial_configuration(), Vector6::Zero(), dq);
    EXPECT_NEAR(c.fixture_reports()[0].stiffness, 0.1 * 0.1 / (1.0 * 0.01 * period), 1e-9)
        << period;
  }
}

}  // namespace
}  // namespace vfkit
