// Numerical robustness (docs/safety.md): near-singular configurations (the planar arm stretched
// out, the Steady-Hand at its joint limits), region radii of 1e-9 m and 1 m, fixture and slack
// weights from 1e-6 to 1e6. Every cycle must return a finite dq; when it reports ok, the hard
// constraints hold on the linearised state as posed (A x <= ubA, lb <= x <= ub, checked here
// from the problem and the solution, independently of the controller's own check) and on the
// true kinematics within the second-order bound of failsafe_property_test.cpp.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include <vfkit/controller.h>

namespace vfkit {
namespace {

constexpr double kTolerance = 1e-9;

struct Case {
  std::string robot;
  Json params;
  std::string link;
  std::vector<double> q;
  std::string solver, form;
  double preferred, limit, weight, slack_weight;
};

std::string describe(const Case& c) {
  char text[256];
  std::snprintf(text, sizeof text, "%s q0[0]=%g %s/%s preferred %g limit %g w %g ws %g",
                c.robot.c_str(), c.q[0], c.solver.c_str(), c.form.c_str(), c.preferred, c.limit,
                c.weight, c.slack_weight);
  return text;
}

// Runs 20 cycles of a strong diagonal pull; returns the number of ok cycles.
int run(const Case& k, PluginRegistry& registry) {
  SCOPED_TRACE(describe(k));
  auto truth = registry.create_robot(k.robot, k.params, {});
  const int link = truth->link_index(k.link);
  VectorX q = Eigen::Map<const VectorX>(k.q.data(), static_cast<Eigen::Index>(k.q.size()));
  EXPECT_TRUE(truth->set_configuration(q));
  const Vector3 x0 = truth->link_pose(link).translation();
  Json constraint = {{"form", k.form}, {"hyperplanes", 16}, {"preferred", k.preferred}};
  if (k.limit > k.preferred) {
    constraint["limit"] = k.limit;
    constraint["slack_weight"] = k.slack_weight;
  }
  const Json doc = {
      {"robot", {{"plugin", k.robot}, {"params", k.params}, {"q0", k.q}}},
      {"frames", {{{"name", "tip"}, {"link", k.link}}}},
      {"fixtures",
       {{{"name", "point"},
         {"primitive", "stay_on_point"},
         {"frame", "tip"},
         {"weight", k.weight},
         {"params", {{"point", {x0.x(), x0.y(), x0.z()}}}},
         {"constraint", constraint}},
        {{"name", "hand"},
         {"primitive", "follow_input"},
         {"frame", "tip"},
         {"weight", k.weight},
         {"params", {{"rotation", false}}}}}},
      // sqp's default 1 ms CPU cap is a deadline, not numerics: under a sanitizer on a loaded
      // machine it would turn slow cycles into failures this test counts.
      {"solver",
       {{"plugin", k.solver},
        {"params", k.solver == "sqp" ? Json{{"max_time", 1.0}} : Json::object()}}},
      {"period", 0.001},
      {"input", {{"force_gain", 1.0}, {"max_translation", 0.01}}},
      {"bounds", {{"max_joint_step", {0.01}}}},
  };
  Controller c(parse_assembly(doc, ".", "robust.json"), registry);
  VectorX dq(c.dof());
  int ok = 0;
  for (int cycle = 0; cycle < 20; ++cycle) {
    Vector6 w = Vector6::Zero();
    w << 10.0, 7.0, -5.0, 0, 0, 0;  // 10x nominal, along the stretched arm's singular direction
    const CycleResult r = c.step(q, w, dq);
    EXPECT_TRUE(dq.allFinite()) << to_string(r.status);
    if (r.status != CycleStatus::ok) {
      EXPECT_TRUE(dq.isZero(0.0));
      continue;
    }
    ++ok;
    EXPECT_TRUE(std::isfinite(r.objective));
    const Problem& p = c.problem();
    const VectorX& x = c.solution();
    for (Eigen::Index i = 0; i < p.A.rows(); ++i) {
      EXPECT_LE(p.A.row(i).dot(x), p.ubA[i] + kTolerance) << "row " << i;
    }
    EXPECT_TRUE(((x - p.ub).array() <= kTolerance).all());
    EXPECT_TRUE(((p.lb - x).array() <= kTolerance).all());
    q += dq;
    EXPECT_TRUE(truth->set_configuration(q));
    const double moved = (truth->link_pose(link).translation() - x0).norm();
    const double l1 = dq.lpNorm<1>();
    // Linear form: the 16-face polyhedron circumscribes the ball within a factor 1/cos(45deg).
    const double reach = k.form == "linear" ? k.limit / std::cos(M_PI / 4) : k.limit;
    EXPECT_LE(moved, reach + kTolerance + 0.5 * l1 * l1) << "cycle " << cycle;
  }
  return ok;
}

TEST(NumericalRobustness, NearSingularConfigurationsExtremeRadiiAndWeightsStayFiniteAndSafe) {
  PluginRegistry registry;
  const Json planar = {{"links", {0.4, 0.3, 0.2}}};
  const std::vector<std::vector<double>> planar_q = {
      {0.0, 0.0, 0.0}, {0.0, 1e-7, -1e-7}, {1.0, 1e-4, 0.0}};
  // The Steady-Hand at its tilt limits and with the tool fully retracted.
  const std::vector<std::vector<double>> steady_q = {
      {0, 0, 0, 0, 0, 0, 0}, {0.05, -0.05, 0.05, 0.5236, -0.5236, 3.14159, -0.025}};
  int cases = 0, ok = 0;
  // ok cycles per solver and fixture weight, of 20 per case: a solver that fails a whole
  // weight class must show here, not vanish in a total.
  std::map<std::string, std::map<double, std::pair<int, int>>> tally;
  for (const char* solver_form : {"qp:linear", "lsi:linear", "sqp:nonlinear"}) {
    const std::string sf = solver_form;
    const std::string solver = sf.substr(0, sf.find(':')), form = sf.substr(sf.find(':') + 1);
    for (const double radius : {1e-9, 1.0}) {
      for (const double weight : {1e-6, 1.0, 1e6}) {
        for (const bool soft : {false, true}) {
          const double preferred = radius, limit = soft ? 2.0 * radius : radius;
          auto count = [&](int ok_cycles) {
            ok += ok_cycles;
            ++cases;
            tally[solver][weight].first += ok_cycles;
            tally[solver][weight].second += 20;
          };
          for (const auto& q : planar_q) {
            count(run(
                {"planar_nlink", planar, "tip", q, solver, form, preferred, limit, weight, weight},
                registry));
          }
          for (const auto& q : steady_q) {
            count(run({"steady_hand", Json::object(), "tool_tip", q, solver, form, preferred, limit,
                       weight, 1.0 / weight},
                      registry));
          }
        }
      }
    }
  }
  std::printf("[robustness] %d cases x 20 cycles, %d ok cycles\n", cases, ok);
  for (const auto& [solver, by_weight] : tally) {
    for (const auto& [weight, counts] : by_weight) {
      std::printf("[robustness] %-4s weight %-6g ok %3d of %3d\n", solver.c_str(), weight,
                  counts.first, counts.second);
    }
  }
  EXPECT_GT(ok, cases * 20 / 2);  // most cycles succeed: the test is not vacuous
  // Per weight class (typical: qp and lsi 400 / 400 in each, sqp 350-400). qp and lsi must
  // finish every cycle: the damping is relative to the largest H_jj, so even at weight 1e6 the
  // null space is damped at the task directions' scale (an absolute 1e-8 would leave it 1e-14
  // below them, numerically singular); and the stretched arm's faces, all nearly parallel in
  // dq, are where an NNLS whose blocking coefficient does not leave exactly would cycle.
  for (const double weight : {1e-6, 1.0, 1e6}) {
    EXPECT_EQ(tally["qp"][weight].first, tally["qp"][weight].second) << "weight " << weight;
    EXPECT_EQ(tally["lsi"][weight].first, tally["lsi"][weight].second) << "weight " << weight;
    EXPECT_GE(tally["sqp"][weight].first, tally["sqp"][weight].second * 65 / 100)
        << "weight " << weight;
  }
}

}  // namespace
}  // namespace vfkit
