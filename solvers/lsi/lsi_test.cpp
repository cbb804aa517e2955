#include <gtest/gtest.h>

#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include "allocation_counter.h"
#include "conformance_suite.h"
#include "maros_meszaros.h"
#include "vfkit/plugin_registry.h"

namespace vfkit {
namespace {

VFKIT_QP_CONFORMANCE(LsiConformance, "lsi", Json::object(), {});

TEST(Lsi, SolveAllocatesNothing) {
  PluginRegistry registry;
  std::vector<Problem> problems = {conformance::make_hard_one_frame(16, 4u),
                                   conformance::make_soft_two_frame(16, 5u)};
  // Semidefinite H: the proximal path.
  for (const auto& c : conformance::maros_meszaros_cases()) {
    if (c.name == "HS52" || c.name == "QAFIRO") problems.push_back(c.problem);
  }
  for (const Problem& p : problems) {
    auto solver = registry.create_solver("lsi", Json::object(), {});
    solver->configure(p.shape);
    VectorX x = VectorX::Zero(p.shape.n());
    ASSERT_EQ(solver->solve(p, x).status, SolverStatus::optimal);
    testing::AllocationScope scope;
    const SolveInfo info = solver->solve(p, x);
    EXPECT_EQ(scope.allocations(), 0u) << "n = " << p.shape.n();
    EXPECT_EQ(info.status, SolverStatus::optimal);
  }
}

// A vertex of nearly opposite rows (0 and 1) far from the origin: |x| = 2e6 on unit data, the
// input tests/fuzz/regressions/qp_solver/lsi_within_tolerance_at_an_ill_conditioned_vertex in y.
// NNLS's z = -r / r_{n+1} loses digits with |z|^2 (x to 5e-6 relative); the polish on NNLS's
// active set gives it to 1e-9. The exact optimum (rational arithmetic over every active set):
// x = (162, -36474, 6027988 / 3, -5919046 / 3), rows 0, 1 at their lower sides, row 2 at its
// upper side, row 3 an equality.
TEST(Lsi, PolishedAtAnIllConditionedVertexFarFromTheOrigin) {
  constexpr double kInf = kInfinity;
  Problem p;
  p.resize(ProblemShape{.n_dq = 4, .n_slack = 0, .m_linear = 4, .m_nonlinear = 0});
  const double d = 14.863476562500001, o = 12.9150390625;
  p.H << d, o, o, o, o, d, o, o, o, o, d, o, o, o, o, d;
  p.g.setConstant(7.1875);
  p.A << -1.953125, -2, -2, -2, 1.796875, 1.796875, 1.796875, 1.796875, 1.796875, -1.796875,
      -1.8125, -1.8125, 1.53125, 1.515625, -1.03125, -1.078125;
  p.lbA << 3.59375, 3.59375, 3.59375, 3.4375;
  p.ubA << 11.1875, 11.1875, 11.1875, 3.4375;
  p.lb << -kInf, -kInf, 1.03125, -kInf;
  p.ub << kInf, kInf, kInf, 1.03125;
  Eigen::Vector4d exact(162.0, -36474.0, 6027988.0 / 3.0, -5919046.0 / 3.0);
  PluginRegistry registry;
  auto solver = registry.create_solver("lsi", Json::object(), {});
  solver->configure(p.shape);
  VectorX x = VectorX::Zero(4);
  const SolveInfo info = solver->solve(p, x);
  ASSERT_EQ(info.status, SolverStatus::optimal);
  EXPECT_LE((x - exact).lpNorm<Eigen::Infinity>(), 1e-9 * exact.lpNorm<Eigen::Infinity>())
      << x.transpose();
}

// The problem on which lsi's NNLS once stopped short (its safeguard refused a column and no
// other could enter) and lsi said optimal for an x violating row 1 by 23: the input
// tests/fuzz/regressions/qp_solver/lsi_optimal_but_infeasible_scale10 decoded. In y = x / 10
// (the fuzz target poses it at scale 10: H / 100, g / 10, bounds and right-hand sides x 10) it
// has two variables and a slack s of row 0, and it is infeasible: row 0 with s <= 1/64 needs
// y0 + y1 >= 1.75, so row 1 is -1.9375 (y0 + y1) <= -3.39 < -0.78125, its lower side.
Problem infeasible_where_nnls_stops_short() {
  constexpr double kInf = kInfinity, s = 10.0;
  Problem p;
  p.resize(ProblemShape{.n_dq = 2, .n_slack = 1, .m_linear = 3, .m_nonlinear = 0});
  p.H << 1.30048828125, -0.1953125, 0, -0.1953125, 1.210400390625, 0, 0, 0, 0.01;
  p.H /= s * s;
  p.g << -7.75 / s, -7.75 / s, 0.0;
  p.A << -0.0625, -0.0625, -1, -1.9375, -1.9375, 0, -0.390625, -1.9375, 0;
  p.lbA << -kInf, -0.78125 * s, 0.5 * s;
  p.ubA << -0.125 * s, 2.4375 * s, 0.5 * s;
  p.lb << -kInf, -kInf, 0.0;
  p.ub << kInf, kInf, 0.015625 * s;
  p.slacks = {SlackLink{0, false}};
  return p;
}

TEST(Lsi, NeverCallsOptimalAPointThatViolatesAConstraint) {
  PluginRegistry registry;
  const Problem p = infeasible_where_nnls_stops_short();
  // A second solver agrees with the proof above.
  auto qp = registry.create_solver("qp", Json::object(), {});
  qp->configure(p.shape);
  VectorX y = VectorX::Zero(3);
  ASSERT_EQ(qp->solve(p, y).status, SolverStatus::infeasible);

  auto lsi = registry.create_solver("lsi", Json::object(), {});
  lsi->configure(p.shape);
  VectorX x = VectorX::Zero(3);
  const SolveInfo info = lsi->solve(p, x);
  // Infeasible is the right answer; a reported failure (its self-check finding the point NNLS
  // gives infeasible) is allowed; optimal is wrong.
  EXPECT_TRUE(info.status == SolverStatus::infeasible ||
              info.status == SolverStatus::numerical_error)
      << to_string(info.status) << ", violation " << p.linear_violation(x);
}

// The Maros-Meszaros subset (tests/data/maros_meszaros): every problem is feasible with a
// certified optimum. lsi never claims infeasible, never claims optimal outside 1e-6 of the
// certified objective or of feasibility, and solves the listed ones (HS52 and the other
// equality-constrained semidefinite problems among them) to 1e-9.
TEST(Lsi, MarosMeszarosNeverInfeasibleNeverWronglyOptimal) {
  const std::set<std::string> must_solve = {"CVXQP1_S", "DUAL1", "DUAL2",   "DUALC1",   "HS118",
                                            "HS21",     "HS268", "HS35",    "HS35MOD",  "HS51",
                                            "HS52",     "HS53",  "HS76",    "PRIMALC1", "QPCBLEND",
                                            "QSHARE2B", "TAME",  "ZECEVIC2"};
  PluginRegistry registry;
  int solved = 0;
  for (const conformance::MarosMeszarosCase& c : conformance::maros_meszaros_cases()) {
    SCOPED_TRACE(c.name);
    auto solver = registry.create_solver("lsi", Json::object(), {});
    solver->configure(c.problem.shape);
    VectorX x = VectorX::Zero(c.problem.shape.n());
    const SolveInfo info = solver->solve(c.problem, x);
    const conformance::MarosMeszarosError e = conformance::maros_meszaros_error(c, x);
    std::printf("lsi %-9s %-15s objective %.1e feasibility %.1e gap %.1e  %s\n", c.name.c_str(),
                to_string(info.status), e.objective, e.feasibility, e.kkt.gap,
                info.reason ? info.reason : "");
    EXPECT_NE(info.status, SolverStatus::infeasible);
    EXPECT_NE(info.status, SolverStatus::unbounded);
    if (info.status == SolverStatus::optimal) {
      EXPECT_LE(e.objective, 1e-6);
      EXPECT_LE(e.feasibility, 1e-6);
      solved += e.objective <= 1e-9 && e.feasibility <= 1e-9 ? 1 : 0;
    }
    if (must_solve.count(c.name) > 0) {
      EXPECT_EQ(info.status, SolverStatus::optimal);
      EXPECT_LE(e.objective, 1e-9);
      EXPECT_LE(e.feasibility, 1e-9);
    }
  }
  std::printf("lsi: %d of 20 Maros-Meszaros problems to 1e-9\n", solved);
}

// HS52 (n = 5, three equality rows A x = b, no bounds, H singular): feasible, so never
// "infeasible"; the answer is the certified one.
TEST(Lsi, EqualityConstrainedSemidefiniteProblemIsSolved) {
  for (const conformance::MarosMeszarosCase& c : conformance::maros_meszaros_cases()) {
    if (c.name != "HS52" && c.name != "HS51") continue;
    SCOPED_TRACE(c.name);
    PluginRegistry registry;
    auto solver = registry.create_solver("lsi", Json::object(), {});
    solver->configure(c.problem.shape);
    VectorX x = VectorX::Zero(c.problem.shape.n());
    ASSERT_EQ(solver->solve(c.problem, x).status, SolverStatus::optimal);
    EXPECT_LE((x - c.x_ref).lpNorm<Eigen::Infinity>(), 1e-9);
  }
}

// A problem that is infeasible comes with a Farkas certificate; x_0 >= 1 and x_0 <= 0 with a
// singular H (the proof does not depend on H).
TEST(Lsi, InfeasibleWithASemidefiniteHessianIsInfeasible) {
  Problem p;
  p.resize(ProblemShape{.n_dq = 2, .n_slack = 0, .m_linear = 1, .m_nonlinear = 0});
  p.H << 1.0, 1.0, 1.0, 1.0;
  p.A << 1.0, 0.0;
  p.lbA << 1.0;
  p.ubA << kInfinity;
  p.ub[0] = 0.0;
  PluginRegistry registry;
  auto solver = registry.create_solver("lsi", Json::object(), {});
  solver->configure(p.shape);
  VectorX x = VectorX::Zero(2);
  EXPECT_EQ(solver->solve(p, x).status, SolverStatus::infeasible);
}

TEST(Lsi, RejectsNonlinearConstraintsAtConfigure) {
  PluginRegistry registry;
  auto solver = registry.create_solver("lsi", Json::object(), {});
  EXPECT_THROW(
      solver->configure(ProblemShape{.n_dq = 2, .n_slack = 0, .m_linear = 0, .m_nonlinear = 1}),
      InputError);
}

}  // namespace
}  // namespace vfkit
