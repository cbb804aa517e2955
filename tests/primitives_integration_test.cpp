// Every primitive plugin in a running controller: the planar 6-link arm of the paper's Fig. 5
// (planar_nlink), the `qp` solver (linear form), a simulated user pushing on the tip.
// Each cycle: status ok, every linear row of problem (4) holds at the solver's solution, the
// slacks stay within their bounds; over the run, hard fixtures stop the tip at their region
// (circumscribing polytope included) while soft ones let it into the safety region, with a
// slack cost that grows with the push. The nonlinear form runs with the `ipopt` solver: there
// the regions hold to the solver's tolerance (no polytope), so the tip stops closer than with
// the linear form, as in the paper's Fig. 5. (With `sqp` these runs end in numerical_error
// at the time of writing: reported to the solver's owner, not worked around here.)

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "vfkit/assembly.h"
#include "vfkit/controller.h"
#include "vfkit/plugin_registry.h"
#include "vfkit/polytope.h"

namespace vfkit {
namespace {

constexpr double kPi = std::numbers::pi;
const std::vector<double> kLinks = {0.3, 0.25, 0.2, 0.15, 0.1, 0.05};
const std::vector<double> kQ0 = {0.3, 0.4, 0.3, 0.2, 0.1, 0.1};

const PluginRegistry& registry() {
  static const PluginRegistry r;
  return r;
}

// The tip position and the direction of the tip link's x axis at q (closed form).
Vector3 tip_at(const VectorX& q) {
  Vector3 p = Vector3::Zero();
  double theta = 0.0;
  for (int i = 0; i < q.size(); ++i) {
    theta += q[i];
    p += kLinks[static_cast<std::size_t>(i)] * Vector3(std::cos(theta), std::sin(theta), 0.0);
  }
  return p;
}
double heading_at(const VectorX& q) { return q.sum(); }

VectorX q0() {
  return Eigen::Map<const VectorX>(kQ0.data(), static_cast<Eigen::Index>(kQ0.size()));
}

Json as_json(const Vector3& v) { return Json::array({v.x(), v.y(), v.z()}); }

// An assembly: the user's input on the tip (follow_input, translation and rotation), plus
// the fixture under test.
Json answer_params(const std::string& solver) {
  if (solver == "ipopt") return {{"max_time", 60.0}};
  if (solver == "sqp") return {{"max_time", 1.0}};
  return Json::object();
}

Assembly assembly_with(const Json& fixture, const char* solver = "qp") {
  Json doc = {
      {"robot", {{"plugin", "planar_nlink"}, {"params", {{"links", kLinks}}}, {"q0", kQ0}}},
      {"frames",
       {{{"name", "tip"}, {"link", "tip"}},
        // z axis along the tip link (x of the link): an in-plane tool direction.
        {{"name", "tool"}, {"link", "tip"}, {"rpy", {0.0, kPi / 2, 0.0}}},
        {{"name", "shaft"},
         {"type", "closest_point"},
         {"link", "tip"},
         {"line_direction", {1, 0, 0}},
         {"rpy", {0.0, kPi / 2, 0.0}},
         {"target", as_json(tip_at(q0()) - 0.02 * Vector3(std::cos(1.4), std::sin(1.4), 0))}}}},
      {"fixtures",
       {{{"name", "handle"}, {"primitive", "follow_input"}, {"frame", "tip"}}, fixture}},
      // Time caps generous (Ipopt's wall cap, sqp's 1 ms CPU cap): these tests are about the
      // answers, and under a sanitizer on a loaded machine one solve has taken over each default.
      {"solver", {{"plugin", solver}, {"params", answer_params(solver)}}},
      {"input", {{"frame", ""}, {"force_gain", 0.01}, {"torque_gain", 0.1}}},
      {"period", 1e-3}};
  return parse_assembly(doc, "", "integration");
}

struct Trajectory {
  VectorX q;
  std::vector<FixtureReport> reports;  // the fixture under test, every cycle
};

// `cycles` cycles with the constant base-frame wrench, checking every cycle's solution.
Trajectory run(const Assembly& a, const Vector6& wrench, int cycles) {
  Controller controller(a, registry());
  Trajectory r;
  r.q = controller.initial_configuration();
  VectorX dq(r.q.size());
  for (int k = 0; k < cycles; ++k) {
    const CycleResult result = controller.step(r.q, wrench, dq);
    EXPECT_EQ(result.status, CycleStatus::ok) << "cycle " << k << ": " << result.reason;
    if (result.status != CycleStatus::ok) break;
    const Problem& p = controller.problem();
    const VectorX& x = controller.solution();
    if (p.shape.m_linear > 0) {
      const VectorX Ax = p.A * x;
      EXPECT_LE((Ax - p.ubA).maxCoeff(), 1e-9) << "cycle " << k << ": a linear row is violated";
      EXPECT_GE((Ax - p.lbA).minCoeff(), -1e-9) << "cycle " << k;
    }
    if (p.shape.m_nonlinear > 0) {
      VectorX c(p.shape.m_nonlinear);
      MatrixX dc(p.shape.m_nonlinear, p.shape.n());
      EXPECT_TRUE(p.nonlinear->evaluate(x, c, dc));
      EXPECT_LE(c.maxCoeff(), 1e-12) << "cycle " << k << ": a nonlinear constraint is violated";
    }
    EXPECT_LE((x - p.ub).maxCoeff(), 1e-12) << "cycle " << k << ": an upper bound is violated";
    EXPECT_GE((x - p.lb).minCoeff(), -1e-12) << "cycle " << k << ": a lower bound is violated";
    r.reports.push_back(controller.fixture_reports()[1]);
    r.q += dq;
  }
  return r;
}

Vector6 force(const Vector3& f) {
  Vector6 w = Vector6::Zero();
  w.head<3>() = f;
  return w;
}

TEST(PrimitivesIntegration, HardPointStopsTheTipAtThePolyhedron) {
  const Vector3 x0 = tip_at(q0());
  const double r = 0.001;
  const Trajectory hard = run(
      assembly_with({{"name", "point"},
                     {"primitive", "stay_on_point"},
                     {"frame", "tip"},
                     {"params", {{"point", as_json(x0)}}},
                     {"constraint", {{"form", "linear"}, {"hyperplanes", 16}, {"preferred", r}}}}),
      force({20, 10, 0}), 200);
  const double outer = r * circumradius(sphere_normals(16));
  const double distance = (tip_at(hard.q) - x0).norm();
  EXPECT_GT(distance, 0.9 * r);               // the user did push it to the boundary
  EXPECT_LE(distance, outer * 1.001 + 1e-7);  // and no further (linearisation: O(dq^2))
  for (const FixtureReport& rep : hard.reports) EXPECT_EQ(rep.slack, 0.0);
}

TEST(PrimitivesIntegration, SoftPointUsesSlackUpToItsBoundAndCostGrowsWithThePush) {
  const Vector3 x0 = tip_at(q0());
  const double rp = 0.001, rl = 0.002;
  auto fixture = [&](double w_s) {
    return Json{{"name", "point"},
                {"primitive", "stay_on_point"},
                {"frame", "tip"},
                {"params", {{"point", as_json(x0)}}},
                {"constraint",
                 {{"form", "linear"},
                  {"hyperplanes", 16},
                  {"preferred", rp},
                  {"limit", rl},
                  {"slack_weight", w_s}}}};
  };
  // The paper's soft fixture (w_s = 1e-3): the tip goes through the safety region to the
  // forbidden boundary, the inscribed 16-face polyhedron of rl (faces at rl / R, corners on the
  // ball of radius rl), and the radial slack, the penetration past rp, reaches at least
  // rl / R - rp and never passes rl - rp.
  const Trajectory soft = run(assembly_with(fixture(1e-3)), force({20, 0, 0}), 300);
  double max_slack = 0.0;
  for (const FixtureReport& rep : soft.reports) max_slack = std::max(max_slack, rep.slack);
  const double face = 1.0 / circumradius(sphere_normals(16));
  EXPECT_LE(max_slack, rl - rp + 1e-12);
  EXPECT_GT(max_slack, 0.99 * (rl * face - rp));
  EXPECT_GT((tip_at(soft.q) - x0).norm(), 0.9 * rl * face);
  EXPECT_LE((tip_at(soft.q) - x0).norm(), rl + 1e-6);
  // A stiffer soft fixture (w_s = 1): the equilibrium lies inside the safety region and moves
  // out, with a larger slack cost, as the user pushes harder.
  double last_error = 0.0, last_cost = 0.0;
  for (double f : {5.0, 10.0, 20.0}) {
    const Trajectory r = run(assembly_with(fixture(1.0)), force({f, 0, 0}), 300);
    const FixtureReport& end = r.reports.back();
    EXPECT_GT(end.error_after, rp * face) << "force " << f;
    EXPECT_LT(end.error_after, rl) << "force " << f;
    EXPECT_GT(end.error_after, last_error) << "force " << f;
    EXPECT_GT(end.slack_cost, last_cost) << "force " << f;
    last_error = end.error_after;
    last_cost = end.slack_cost;
  }
}

TEST(PrimitivesIntegration, LineLetsTheTipSlideAlongAndHoldsItAcross) {
  const Vector3 x0 = tip_at(q0());
  const Vector3 l(std::cos(0.5), std::sin(0.5), 0.0), across(-std::sin(0.5), std::cos(0.5), 0.0);
  const double r = 0.0005;
  const Trajectory r1 = run(
      assembly_with({{"name", "line"},
                     {"primitive", "move_along_line"},
                     {"frame", "tip"},
                     {"params", {{"point", as_json(x0)}, {"direction", as_json(l)}}},
                     {"constraint", {{"form", "linear"}, {"hyperplanes", 8}, {"preferred", r}}}}),
      force(10 * l + 10 * across), 200);
  const Vector3 moved = tip_at(r1.q) - x0;
  EXPECT_GT(moved.dot(l), 0.005);  // slid along the line
  EXPECT_LE(std::abs(moved.dot(across)), r / std::cos(kPi / 8) * 1.001 + 1e-7);
}

TEST(PrimitivesIntegration, PlaneStopsTheTipAtItsMargin) {
  const Vector3 x0 = tip_at(q0());
  const double margin = 0.001;  // stay at least 1 mm above the plane y = y0 - 2 mm
  const Trajectory r =
      run(assembly_with(
              {{"name", "floor"},
               {"primitive", "stay_above_plane"},
               {"frame", "tip"},
               {"params", {{"point", as_json(x0 - Vector3(0, 0.002, 0))}, {"normal", {0, 1, 0}}}},
               {"constraint", {{"form", "linear"}, {"preferred", -margin}}}}),
          force({5, -20, 0}), 200);
  const Vector3 tip = tip_at(r.q);
  EXPECT_NEAR(tip.y(), x0.y() - 0.002 + margin, 1e-6);  // at the margin: the half-space is exact
  EXPECT_GT(tip.x(), x0.x() + 0.001);                   // free along the plane
}

TEST(PrimitivesIntegration, CurveHoldsTheTipNearAPolyline) {
  const Vector3 x0 = tip_at(q0());
  const Json points = {as_json(x0 - Vector3(0.01, 0, 0)), as_json(x0),
                       as_json(x0 + Vector3(0.01, 0.005, 0)), as_json(x0 + Vector3(0.03, 0, 0))};
  const double r = 0.0005;
  const Trajectory run_curve = run(
      assembly_with({{"name", "curve"},
                     {"primitive", "follow_curve"},
                     {"frame", "tip"},
                     {"params", {{"polyline", {{"points", points}}}}},
                     {"constraint", {{"form", "linear"}, {"hyperplanes", 8}, {"preferred", r}}}}),
      force({20, -5, 0}), 300);
  for (const FixtureReport& rep : run_curve.reports) {
    EXPECT_LE(rep.error_after, r / std::cos(kPi / 8) * 1.001 + 1e-9);
  }
  EXPECT_GT(tip_at(run_curve.q).x(), x0.x() + 0.005);  // moved along the curve
}

TEST(PrimitivesIntegration, DirectionLimitsTheToolRotation) {
  const double heading = heading_at(q0());
  const double r = std::sin(0.01);  // 0.01 rad
  Vector6 torque = Vector6::Zero();
  torque(5) = 1.0;
  const Trajectory run_dir = run(
      assembly_with({{"name", "direction"},
                     {"primitive", "maintain_direction"},
                     {"frame", "tool"},
                     {"params", {{"direction", {std::cos(heading), std::sin(heading), 0}}}},
                     {"constraint", {{"form", "linear"}, {"hyperplanes", 16}, {"preferred", r}}}}),
      torque, 500);
  const double turned = heading_at(run_dir.q) - heading;
  EXPECT_GT(turned, 0.009);
  EXPECT_LE(std::sin(turned), r * circumradius(sphere_normals(16)) * 1.001);
}

TEST(PrimitivesIntegration, RotationAroundTheNormalFollowsTheUser) {
  const double heading = heading_at(q0());
  Vector6 torque = Vector6::Zero();
  torque(5) = 1.0;  // 0.1 (rad/s)/(N m) * 1e-3 s = 1e-4 rad per cycle asked for
  const Trajectory run_rot =
      run(assembly_with(
              {{"name", "around"},
               {"primitive", "rotate_around_line"},
               {"frame", "tool"},
               {"params", {{"direction", {0, 0, 1}}}},
               {"constraint", {{"form", "linear"}, {"hyperplanes", 8}, {"preferred", 0.01}}}}),
          torque, 100);
  EXPECT_GT(heading_at(run_rot.q) - heading, 0.5 * 100 * 1e-4);
  for (const FixtureReport& rep : run_rot.reports) EXPECT_LT(rep.error_after, 1e-9);
}

TEST(PrimitivesIntegration, SoftPortKeepsTheShaftNearThePort) {
  const double rp = 0.0005, rl = 0.001;
  const Trajectory run_port = run(
      assembly_with(
          {{"name", "port"},
           {"primitive", "port"},
           {"frame", "shaft"},
           {"params",
            {{"port", as_json(tip_at(q0()) - 0.02 * Vector3(std::cos(1.4), std::sin(1.4), 0))}}},
           {"constraint",
            {{"form", "linear"},
             {"hyperplanes", 8},
             {"preferred", rp},
             {"limit", rl},
             {"slack_weight", 1e-3}}}}),
      force({10, 10, 0}), 200);
  ASSERT_FALSE(run_port.reports.empty());
  for (const FixtureReport& rep : run_port.reports) {
    EXPECT_LE(rep.slack, rl - rp + 1e-12);
    EXPECT_LE(rep.error_after, rl / std::cos(kPi / 8) * 1.001 + 1e-9);
  }
}

Json point_fixture(const Vector3& x0, const char* form, double rp, double rl, double w_s) {
  Json constraint = {{"form", form}, {"hyperplanes", 16}, {"preferred", rp}};
  if (rl > rp) {
    constraint["limit"] = rl;
    constraint["slack_weight"] = w_s;
  }
  return {{"name", "point"},
          {"primitive", "stay_on_point"},
          {"frame", "tip"},
          {"params", {{"point", as_json(x0)}}},
          {"constraint", constraint}};
}

TEST(PrimitivesIntegration, NonlinearHardPointHoldsTheBallAndStopsInsideTheLinearPolyhedron) {
  const Vector3 x0 = tip_at(q0());
  const double r = 0.001;
  const Trajectory nonlinear = run(
      assembly_with(point_fixture(x0, "nonlinear", r, r, 0.0), "ipopt"), force({20, 10, 0}), 60);
  const Trajectory linear =
      run(assembly_with(point_fixture(x0, "linear", r, r, 0.0), "qp"), force({20, 10, 0}), 60);
  for (const FixtureReport& rep : nonlinear.reports) EXPECT_LE(rep.error_after, r * (1.0 + 1e-6));
  const double d_nonlinear = (tip_at(nonlinear.q) - x0).norm();
  const double d_linear = (tip_at(linear.q) - x0).norm();
  EXPECT_GT(d_nonlinear, 0.99 * r);
  EXPECT_LE(d_nonlinear, r + 1e-7);  // the ball itself, up to the arm's O(dq^2) linearisation
  EXPECT_LE(d_linear, r + 1e-6);     // the inscribed polyhedron stays inside the ball
  // The paper's circumscribed polyhedron lets it further, to its corners.
  Json circumscribed = point_fixture(x0, "linear", r, r, 0.0);
  circumscribed["constraint"]["polytope"] = "circumscribed";
  const Trajectory paper = run(assembly_with(circumscribed, "qp"), force({20, 10, 0}), 60);
  EXPECT_GT((tip_at(paper.q) - x0).norm(), d_nonlinear + 0.05 * r);
}

TEST(PrimitivesIntegration, NonlinearSoftPointSlackStaysWithinItsBound) {
  const Vector3 x0 = tip_at(q0());
  const double rp = 0.001, rl = 0.002;
  const Trajectory soft = run(assembly_with(point_fixture(x0, "nonlinear", rp, rl, 1e-3), "ipopt"),
                              force({20, 0, 0}), 80);
  // The nonlinear ball's slack is a length, bounded by the band.
  const double bound = rl - rp;
  double max_slack = 0.0;
  for (const FixtureReport& rep : soft.reports) {
    max_slack = std::max(max_slack, rep.slack);
    EXPECT_LE(rep.error_after, rl * (1.0 + 1e-6));
  }
  EXPECT_LE(max_slack, bound * (1.0 + 1e-9));
  EXPECT_GT(max_slack, 0.9 * bound);
  EXPECT_GT((tip_at(soft.q) - x0).norm(), 0.99 * rl);
  EXPECT_LE((tip_at(soft.q) - x0).norm(), rl + 1e-7);
}

TEST(PrimitivesIntegration, NonlinearPortAndLineHold) {
  const Vector3 x0 = tip_at(q0());
  const Vector3 l(std::cos(0.5), std::sin(0.5), 0.0), across(-std::sin(0.5), std::cos(0.5), 0.0);
  const double r = 0.0005;
  const Trajectory line =
      run(assembly_with({{"name", "line"},
                         {"primitive", "move_along_line"},
                         {"frame", "tip"},
                         {"params", {{"point", as_json(x0)}, {"direction", as_json(l)}}},
                         {"constraint", {{"form", "nonlinear"}, {"preferred", r}}}},
                        "ipopt"),
          force(10 * l + 10 * across), 60);
  const Vector3 moved = tip_at(line.q) - x0;
  EXPECT_GT(moved.dot(l), 0.002);
  EXPECT_LE(std::abs(moved.dot(across)), r + 1e-7);
  const Vector3 port = x0 - 0.02 * Vector3(std::cos(1.4), std::sin(1.4), 0);
  const Trajectory shaft = run(assembly_with({{"name", "port"},
                                              {"primitive", "port"},
                                              {"frame", "shaft"},
                                              {"params", {{"port", as_json(port)}}},
                                              {"constraint",
                                               {{"form", "nonlinear"},
                                                {"preferred", 0.0005},
                                                {"limit", 0.001},
                                                {"slack_weight", 1e-3}}}},
                                             "ipopt"),
                               force({10, 10, 0}), 60);
  for (const FixtureReport& rep : shaft.reports) EXPECT_LE(rep.error_after, 0.001 * (1.0 + 1e-6));
}

}  // namespace
}  // namespace vfkit
