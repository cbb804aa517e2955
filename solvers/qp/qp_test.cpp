#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "allocation_counter.h"
#include "conformance_suite.h"
#include "dual_active_set.h"
#include "maros_meszaros.h"
#include "vfkit/plugin_registry.h"
#include "vfkit/qp_dump.h"
#include "vfkit/sdk/errors.h"

namespace vfkit {
namespace {

using conformance::make_chain;
using conformance::make_hard_one_frame;
using conformance::make_soft_two_frame;

// The shared conformance set, with the default parameters and with every shortcut disabled
// (dense factorisation of all variables, no warm start), so both code paths meet the targets.
VFKIT_QP_CONFORMANCE(QpConformance, "qp", Json::object(), {});
VFKIT_QP_CONFORMANCE(QpDenseColdConformance, "qp",
                     (Json{{"exploit_structure", false}, {"warm_start", false}}), {});
// J = L^-T kept implicit (as Q, with triangular solves) for every size, warm and cold.
VFKIT_QP_CONFORMANCE(QpImplicitConformance, "qp", (Json{{"explicit_inverse_max", 0}}), {});

PluginPtr<Solver> make_qp(const PluginRegistry& registry, const Json& params = Json::object()) {
  return registry.create_solver("qp", params, {});
}

TEST(Qp, RejectsNonlinearConstraintsAtConfigure) {
  PluginRegistry registry;
  auto solver = make_qp(registry);
  EXPECT_FALSE(solver->supports_nonlinear());
  try {
    solver->configure(ProblemShape{.n_dq = 3, .n_slack = 0, .m_linear = 1, .m_nonlinear = 2});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nonlinear"), std::string::npos) << e.what();
  }
}

TEST(Qp, RejectsBadParametersWithTheirName) {
  PluginRegistry registry;
  try {
    make_qp(registry, Json{{"max_iterations", 0}});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), "max_iterations") << e.what();
  }
  try {
    make_qp(registry, Json{{"tolerence", 1e-9}});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tolerence"), std::string::npos) << e.what();
  }
}

TEST(Qp, SolveAllocatesNothing) {
  PluginRegistry registry;
  std::vector<Problem> problems = {make_hard_one_frame(16, 4u), make_soft_two_frame(16, 5u),
                                   make_soft_two_frame(32, 6u), make_chain(100, 32, 7u),
                                   conformance::without_slack_links(make_soft_two_frame(16, 8u))};
  // Semidefinite H: the equality penalty (HS53), the proximal path small, with slacks and
  // above explicit_inverse_max (ZECEVIC2, QAFIRO, CVXQP1_S); the range-space form's switch to
  // an explicit J at up to 230 dense variables (CVXQP1_S, QPCBLEND, QSCAGR7, PRIMALC1).
  for (const auto& c : conformance::maros_meszaros_cases()) {
    for (const char* name :
         {"HS53", "ZECEVIC2", "QAFIRO", "CVXQP1_S", "QPCBLEND", "QSCAGR7", "PRIMALC1"})
      if (c.name == name) problems.push_back(c.problem);
  }
  for (const Problem& p : problems) {
    for (const Json& params : {Json{{"warm_start", true}}, Json{{"warm_start", false}},
                               Json{{"explicit_inverse_max", 0}}}) {
      const bool warm = params.value("warm_start", true);
      auto solver = make_qp(registry, params);
      solver->configure(p.shape);
      VectorX x = VectorX::Zero(p.shape.n());
      ASSERT_EQ(solver->solve(p, x).status, SolverStatus::optimal);
      Problem next = make_soft_two_frame(16, 5u, 0.01);
      if (p.shape == next.shape) {
        ASSERT_EQ(solver->solve(next, x).status, SolverStatus::optimal);
      }
      testing::AllocationScope scope;
      const SolveInfo info = solver->solve(p, x);
      EXPECT_EQ(scope.allocations(), 0u) << "n = " << p.shape.n() << ", " << params.dump();
      (void)warm;
      EXPECT_EQ(info.status, SolverStatus::optimal);
    }
  }
}

TEST(Qp, ReportsIterationsAndStationarityResidual) {
  PluginRegistry registry;
  auto solver = make_qp(registry);
  const Problem p = make_soft_two_frame(16, 3u);
  solver->configure(p.shape);
  VectorX x = VectorX::Zero(p.shape.n());
  const SolveInfo info = solver->solve(p, x);
  ASSERT_EQ(info.status, SolverStatus::optimal);
  EXPECT_GT(info.iterations, 0);
  // The residual is in the units of the gradient: tiny against |Hx| + |g|.
  const double scale = (p.H * x).lpNorm<Eigen::Infinity>() + p.g.lpNorm<Eigen::Infinity>();
  EXPECT_LE(info.kkt_residual, 1e-12 * scale);
  EXPECT_GE(info.kkt_residual, 0.0);
  EXPECT_GT(info.solve_time_us, 0.0);
}

// Solver::solve's input checks (every plugin's): a NaN or infinity anywhere in H, g or A, a NaN
// bound or a lower bound above its upper one is invalid_input, at any position (the finiteness
// test sums eight entries per trip and then the rest); finite entries whose sum overflows are
// not; a non-finite guess is replaced by 0.
TEST(Qp, NonFiniteDataOrCrossedBoundsAreInvalidInput) {
  PluginRegistry registry;
  const Problem base = make_hard_one_frame(16, 3u);
  auto solver = make_qp(registry);
  solver->configure(base.shape);
  const int n = base.shape.n(), m = base.shape.m_linear;
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  constexpr double inf = std::numeric_limits<double>::infinity();  // kInfinity is finite
  const std::vector<std::pair<const char*, std::function<void(Problem&)>>> defects = {
      {"H NaN first", [](Problem& p) { p.H(0, 0) = nan; }},
      {"H inf inside", [](Problem& p) { p.H(3, 5) = inf; }},
      {"H -inf last", [n](Problem& p) { p.H(n - 1, n - 1) = -inf; }},
      {"H +inf and -inf", [](Problem& p) { p.H(1, 2) = inf, p.H(2, 1) = -inf; }},
      {"g NaN", [n](Problem& p) { p.g[n - 1] = nan; }},
      {"A inf", [m, n](Problem& p) { p.A(m - 1, n - 1) = inf; }},
      {"A NaN", [](Problem& p) { p.A(2, 1) = nan; }},
      {"lb NaN", [](Problem& p) { p.lb[1] = nan; }},
      {"ub NaN", [](Problem& p) { p.ub[0] = nan; }},
      {"lb > ub", [](Problem& p) { p.lb[2] = p.ub[2] + 1.0; }},
      {"lbA NaN", [](Problem& p) { p.lbA[0] = nan; }},
      {"lbA > ubA", [m](Problem& p) { p.lbA[m - 1] = 1.0, p.ubA[m - 1] = 0.5; }},
  };
  for (const auto& [name, defect] : defects) {
    SCOPED_TRACE(name);
    Problem p = base;
    defect(p);
    VectorX x = VectorX::Zero(n);
    const SolveInfo info = solver->solve(p, x);
    EXPECT_EQ(info.status, SolverStatus::invalid_input);
    ASSERT_NE(info.reason, nullptr);
  }
  Problem huge = base;  // finite, but the sum of H's entries overflows
  huge.H(0, 1) = huge.H(1, 0) = huge.H(2, 3) = huge.H(3, 2) = 1.5e308;
  VectorX x = VectorX::Zero(n);
  EXPECT_NE(solver->solve(huge, x).status, SolverStatus::invalid_input);
  x.setConstant(nan);
  EXPECT_EQ(solver->solve(base, x).status, SolverStatus::optimal) << "a NaN guess is reset to 0";
  EXPECT_TRUE(x.allFinite());
}

TEST(Qp, IterationCapReturnsMaxIterationsNotOptimal) {
  PluginRegistry registry;
  auto solver = make_qp(registry, Json{{"max_iterations", 1}, {"warm_start", false}});
  const Problem p = make_soft_two_frame(16, 3u);
  solver->configure(p.shape);
  VectorX x = VectorX::Zero(p.shape.n());
  EXPECT_EQ(solver->solve(p, x).status, SolverStatus::max_iterations);
}

TEST(Qp, NonConvexHessianIsANumericalErrorThatSaysSo) {
  PluginRegistry registry;
  auto solver = make_qp(registry);
  Problem p;
  p.resize(ProblemShape{.n_dq = 2, .n_slack = 0, .m_linear = 0, .m_nonlinear = 0});
  p.H << 1.0, 2.0, 2.0, 1.0;  // eigenvalues 3 and -1
  p.g << 1.0, 0.0;
  p.lb.setConstant(-1.0);
  p.ub.setConstant(1.0);
  solver->configure(p.shape);
  VectorX x = VectorX::Zero(2);
  const SolveInfo info = solver->solve(p, x);
  EXPECT_EQ(info.status, SolverStatus::numerical_error);
  ASSERT_NE(info.reason, nullptr);
  EXPECT_NE(std::string(info.reason).find("not positive semidefinite"), std::string::npos)
      << info.reason;
  // Which pivot and how small: H + eps I = [1 2; 2 1] + eps I fails at variable 1 with the
  // Schur complement 1 + eps - 4 / (1 + eps), about -3.
  EXPECT_NE(std::string(info.reason).find("variable 1"), std::string::npos) << info.reason;
  EXPECT_NE(std::string(info.reason).find("is -3"), std::string::npos) << info.reason;
  qp::DualActiveSet s;
  s.configure(2, 0);
  ASSERT_EQ(s.solve(p, x).status, SolverStatus::numerical_error);
  EXPECT_EQ(s.last_failed_pivot(), 1);
}

// g = (-2, -5.1e301): the unconstrained minimiser has an entry of 2.55e301, whose square
// overflows. The violation tolerance scales with |x|, which must stay finite: the row
// x0 + 2 x1 <= 1 is violated by 5.1e301 there and has to enter (the fuzz_qp_dump regression
// optimal_but_infeasible_minimiser_past_1e154).
TEST(Qp, AMinimiserWhoseSquareOverflowsIsStillHeldToTheRows) {
  PluginRegistry registry;
  auto solver = make_qp(registry);
  Problem p;
  p.resize(ProblemShape{.n_dq = 2, .n_slack = 0, .m_linear = 1, .m_nonlinear = 0});
  p.H << 2.0, 0.0, 0.0, 2.0;
  p.g << -2.0, -5.1e301;
  p.A << 1.0, 2.0;
  p.lbA << -kInfinity;
  p.ubA << 1.0;
  p.lb << 0.0, -kInfinity;
  p.ub << 0.0, 3.0;
  solver->configure(p.shape);
  VectorX x = VectorX::Zero(2);
  const SolveInfo info = solver->solve(p, x);
  ASSERT_EQ(info.status, SolverStatus::optimal) << (info.reason ? info.reason : "");
  EXPECT_LE(p.linear_violation(x), 1e-9);
  EXPECT_EQ(x[0], 0.0);
  // x1 = 0.5 exactly; the path from 2.55e301 keeps it to that scale's rounding only.
  EXPECT_LE(x[1], 0.5 + 1e-9);
}

// The Maros-Meszaros subset (tests/data/maros_meszaros, certified references): every problem,
// the 10 with a semidefinite H included, to 1e-9 of the certified objective and 1e-9
// feasibility relative to each row's scale, with an independent KKT certificate (NNLS
// multipliers) whose duality gap is below 1e-9; cold from x = 0 and again from x = 1 with the
// solver's warm-start state, in each qp setting.
class QpMarosMeszaros : public ::testing::TestWithParam<std::size_t> {};

TEST_P(QpMarosMeszaros, SolvesToTheCertifiedReference) {
  const conformance::MarosMeszarosCase& c = conformance::maros_meszaros_cases().at(GetParam());
  PluginRegistry registry;
  for (const Json& params :
       {Json::object(), Json{{"exploit_structure", false}, {"warm_start", false}},
        Json{{"explicit_inverse_max", 0}},
        Json{{"explicit_inverse_max", 0}, {"explicit_after", -1}}, Json{{"explicit_after", -1}}}) {
    SCOPED_TRACE(params.dump());
    auto solver = make_qp(registry, params);
    solver->configure(c.problem.shape);
    for (const double start : {0.0, 1.0}) {
      SCOPED_TRACE(start == 0.0 ? "cold from x = 0" : "again from x = 1");
      VectorX x = VectorX::Constant(c.problem.shape.n(), start);
      const SolveInfo info = solver->solve(c.problem, x);
      ASSERT_EQ(info.status, SolverStatus::optimal)
          << to_string(info.status) << ": " << (info.reason ? info.reason : "");
      const conformance::MarosMeszarosError e = conformance::maros_meszaros_error(c, x);
      EXPECT_LE(e.objective, 1e-9) << "objective " << info.objective << " vs " << c.objective_ref;
      EXPECT_LE(e.feasibility, 1e-9);
      EXPECT_LE(e.kkt.gap, 1e-9) << e.kkt.active << " active";
      EXPECT_LE(e.kkt.stationarity, 1e-8) << e.kkt.active << " active";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Set, QpMarosMeszaros, ::testing::Range<std::size_t>(0, 20),
                         [](const ::testing::TestParamInfo<std::size_t>& info) {
                           return conformance::maros_meszaros_cases().at(info.param).name;
                         });

TEST(Qp, MarosMeszarosSetHasTwentyProblemsTenSemidefinite) {
  const auto& cases = conformance::maros_meszaros_cases();
  ASSERT_EQ(cases.size(), 20u);
  int semidefinite = 0;
  for (const auto& c : cases) semidefinite += c.semidefinite ? 1 : 0;
  EXPECT_EQ(semidefinite, 10);
}

// Whether H is positive definite on the null space of the equalities (equality rows and fixed
// variables): the reduced Hessian Z'HZ, Z an orthonormal basis of that null space (from a QR of
// the equalities' transpose), has its smallest eigenvalue above 1e-9 max |H_ij|.
bool definite_on_equalities(const Problem& p) {
  const int n = p.shape.n();
  std::vector<VectorX> rows;
  for (int k = 0; k < p.shape.m_linear; ++k)
    if (p.lbA[k] == p.ubA[k]) rows.push_back(p.A.row(k).transpose());
  for (int j = 0; j < n; ++j)
    if (p.lb[j] == p.ub[j]) rows.push_back(VectorX::Unit(n, j));
  if (rows.empty()) return false;
  MatrixX E(n, static_cast<Eigen::Index>(rows.size()));
  for (std::size_t r = 0; r < rows.size(); ++r) E.col(static_cast<Eigen::Index>(r)) = rows[r];
  Eigen::ColPivHouseholderQR<MatrixX> qr(E);
  const Eigen::Index rank = qr.rank();
  if (rank == n) return true;
  const MatrixX Q = qr.householderQ();
  const MatrixX Z = Q.rightCols(n - rank);
  const MatrixX reduced = Z.transpose() * p.H * Z;
  const double smallest = Eigen::SelfAdjointEigenSolver<MatrixX>(reduced).eigenvalues().minCoeff();
  return smallest > 1e-9 * p.H.cwiseAbs().maxCoeff();
}

// The positive-definite problems take the direct path, with the equality penalty when they
// have equality rows; the semidefinite ones whose H is definite on the null space of the
// equalities the equality penalty (no proximal iteration), the others the proximal path.
TEST(DualActiveSet, EachMarosMeszarosProblemTakesThePathItsHessianCallsFor) {
  int penalised = 0;
  for (const conformance::MarosMeszarosCase& c : conformance::maros_meszaros_cases()) {
    SCOPED_TRACE(c.name);
    qp::DualActiveSet s;
    s.configure(c.problem.shape.n(), c.problem.shape.m_linear);
    VectorX x = VectorX::Zero(c.problem.shape.n());
    ASSERT_EQ(s.solve(c.problem, x).status, SolverStatus::optimal);
    if (!c.semidefinite) {
      EXPECT_EQ(s.last_proximal_iterations(), 0);
      const bool equality_rows = (c.problem.lbA.array() == c.problem.ubA.array()).any();
      EXPECT_EQ(s.last_equality_penalty() > 0.0, equality_rows);
    } else if (definite_on_equalities(c.problem)) {
      EXPECT_EQ(s.last_proximal_iterations(), 0);
      EXPECT_GT(s.last_equality_penalty(), 0.0);
      ++penalised;
    } else {
      EXPECT_GT(s.last_proximal_iterations(), 0);
      EXPECT_EQ(s.last_equality_penalty(), 0.0);
    }
  }
  EXPECT_EQ(penalised, 4) << "HS51, HS52, HS53 and TAME";
}

// H = [1 1 0; 1 1 0; 0 0 0] (rank 1) with x_0 = x_1 and x_2 = 3 fixed: H is definite on the
// null space of the equalities (span (1, 1, 0), curvature 4), so the equality penalty gives the
// unique solution with no proximal iteration. With g = -(1, 1, 0) the objective along x_0 = x_1
// = t is 2 t^2 - 2 t: t = 1/2, or t = 1 under the row x_0 + x_2 >= 4 (multipliers: -1 for the
// equality, 2 for the row). With x_2 free instead of fixed, e_2 is a null direction of both H and
// the equalities: the proximal path, and the least-norm answer x_2 = 4 - 1/2.
TEST(DualActiveSet, EqualityPenaltySolvesASemidefiniteProblemDefiniteOnItsEqualities) {
  Problem p;
  p.resize(ProblemShape{.n_dq = 3, .n_slack = 0, .m_linear = 2, .m_nonlinear = 0});
  p.H << 1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0;
  p.g << -1.0, -1.0, 0.0;
  p.A << 1.0, -1.0, 0.0,  // x_0 - x_1 = 0
      1.0, 0.0, 1.0;      // x_0 + x_2 >= 4
  p.lbA << 0.0, 4.0;
  p.ubA << 0.0, kInfinity;
  p.lb << -10.0, -10.0, 3.0;
  p.ub << 10.0, 10.0, 3.0;
  // The optimum x = (t, t, 3) with the original problem's multipliers, through the penalty.
  auto expect_optimum = [](const qp::DualActiveSet& s, const SolveInfo& info, const VectorX& x,
                           double t) {
    ASSERT_EQ(info.status, SolverStatus::optimal);
    EXPECT_NEAR(x[0], t, 1e-12);
    EXPECT_NEAR(x[1], t, 1e-12);
    EXPECT_EQ(x[2], 3.0);
    EXPECT_LE(info.kkt_residual, 1e-12) << "the multipliers are those of the original problem";
    EXPECT_GT(s.last_equality_penalty(), 0.0);
  };
  for (const qp::DualActiveSetOptions options :
       {qp::DualActiveSetOptions{}, qp::DualActiveSetOptions{.exploit_structure = false},
        qp::DualActiveSetOptions{.explicit_inverse_max = 0}}) {
    qp::DualActiveSet s(options);
    s.configure(3, 2);
    for (int round = 0; round < 2; ++round) {  // cold, then warm from the first answer
      SCOPED_TRACE(round);
      VectorX x = VectorX::Zero(3);
      const SolveInfo info = s.solve(p, x);
      expect_optimum(s, info, x, 1.0);
      EXPECT_EQ(s.last_proximal_iterations(), 0);
    }
  }
  // Cold, with the row: the minimiser on the two equalities (t = 1/2) violates it, so the hot
  // start from the equalities alone is refused and the Goldfarb-Idnani path adds the row.
  {
    qp::DualActiveSet s;
    s.configure(3, 2);
    VectorX x = VectorX::Zero(3);
    ASSERT_EQ(s.solve(p, x).status, SolverStatus::optimal);
    EXPECT_FALSE(s.last_hot_started());
    EXPECT_NEAR(x[0], 1.0, 1e-12);
  }
  Problem q = p;
  q.lbA[1] = -kInfinity;  // without the row: t = 1/2, settled by the equalities' hot start
  for (const bool warm_start : {true, false}) {
    qp::DualActiveSet s(qp::DualActiveSetOptions{.warm_start = warm_start});
    s.configure(3, 2);
    VectorX x = VectorX::Zero(3);
    const SolveInfo info = s.solve(q, x);
    expect_optimum(s, info, x, 0.5);
    EXPECT_TRUE(s.last_hot_started()) << "a cold solve, from the equalities alone";
    EXPECT_FALSE(s.last_warm_started());
  }
  qp::DualActiveSet s;
  s.configure(3, 2);
  VectorX x = VectorX::Zero(3);
  q = p;
  q.lb[2] = -10.0;  // x_2 free: null(H) and null(equalities) share e_2
  q.ub[2] = 10.0;
  x.setZero();
  ASSERT_EQ(s.solve(q, x).status, SolverStatus::optimal);
  EXPECT_EQ(s.last_equality_penalty(), 0.0);
  EXPECT_GT(s.last_proximal_iterations(), 0);
  EXPECT_NEAR(x[0], 0.5, 1e-9);
  EXPECT_NEAR(x[2], 3.5, 1e-9);
}

// H = [1 1; 1 1] (rank 1), g = -(2, 2): every x with x_0 + x_1 = 2 is optimal. The answer is
// the one of least norm, (1, 1), whatever the guess, to the rounding of a solve with H + eps I
// (condition 2e6: 1e-9 along the null direction); with the bound x_0 <= 0.25 it is optimal
// (x_0 + x_1 = 2, x_0 <= 0.25). Along the range of H the error is that of the stopping rule: the
// stationarity residual H e it leaves is at most tolerance (|g| + max H_ii |x|) = 1e-12 * 3, so
// |x_0 + x_1 - 2| <= 3e-12.
TEST(DualActiveSet, SemidefiniteHessianGivesTheLeastNormSolution) {
  Problem p;
  p.resize(ProblemShape{.n_dq = 2, .n_slack = 0, .m_linear = 0, .m_nonlinear = 0});
  p.H << 1.0, 1.0, 1.0, 1.0;
  p.g << -2.0, -2.0;
  for (const qp::DualActiveSetOptions options :
       {qp::DualActiveSetOptions{}, qp::DualActiveSetOptions{.exploit_structure = false},
        qp::DualActiveSetOptions{.explicit_inverse_max = 0}}) {
    qp::DualActiveSet s(options);
    s.configure(2, 0);
    p.ub.setConstant(kInfinity);
    for (const VectorX& guess : {VectorX(VectorX::Zero(2)), VectorX(VectorX::Constant(2, 5.0))}) {
      VectorX x = guess;
      const SolveInfo info = s.solve(p, x);
      ASSERT_EQ(info.status, SolverStatus::optimal);
      EXPECT_NEAR(x[0] + x[1], 2.0, 3e-12);
      EXPECT_NEAR(x[0] - x[1], 0.0, 1e-9);
      EXPECT_NEAR(info.kkt_residual, 0.0, 1e-12);
      EXPECT_GT(s.last_proximal_iterations(), 0);
    }
    p.ub[0] = 0.25;
    VectorX x = VectorX::Zero(2);
    ASSERT_EQ(s.solve(p, x).status, SolverStatus::optimal);
    EXPECT_NEAR(x[0] + x[1], 2.0, 3e-12);
    EXPECT_LE(x[0], 0.25 + 1e-15);
  }
}

// A direction of zero curvature and descent that no constraint blocks is "unbounded"; the same
// direction blocked by a row far away is an optimum on that row.
TEST(DualActiveSet, UnblockedZeroCurvatureDescentIsUnbounded) {
  Problem p;
  p.resize(ProblemShape{.n_dq = 3, .n_slack = 0, .m_linear = 1, .m_nonlinear = 0});
  p.H.diagonal() << 1.0, 0.0, 0.0;  // x_1, x_2 have no curvature
  p.g << -1.0, -1.0, 0.0;           // descent along +x_1
  p.A << 0.0, 1.0, 1.0;             // x_1 + x_2 >= -1: does not block +x_1
  p.lbA << -1.0;
  p.ubA << kInfinity;
  p.lb.setConstant(-10.0);
  p.ub << 10.0, kInfinity, 10.0;
  for (const qp::DualActiveSetOptions options :
       {qp::DualActiveSetOptions{}, qp::DualActiveSetOptions{.exploit_structure = false}}) {
    qp::DualActiveSet s(options);
    s.configure(3, 1);
    VectorX x = VectorX::Zero(3);
    const SolveInfo info = s.solve(p, x);
    EXPECT_EQ(info.status, SolverStatus::unbounded);
    ASSERT_NE(info.reason, nullptr);
    EXPECT_NE(std::string(info.reason).find("unbounded"), std::string::npos);
    EXPECT_LE(p.linear_violation(x), 1e-9) << "the ray starts at a feasible point";
  }
  p.ubA << 1e6;  // x_1 + x_2 <= 1e6 now blocks it: x = (1, 1e6 + 10, -10)
  qp::DualActiveSet s;
  s.configure(3, 1);
  VectorX x = VectorX::Zero(3);
  ASSERT_EQ(s.solve(p, x).status, SolverStatus::optimal);
  EXPECT_NEAR(x[0], 1.0, 1e-9);
  EXPECT_NEAR(x[1], 1e6 + 10.0, 1e-6);
  EXPECT_NEAR(x[2], -10.0, 1e-9);
  // A linear program (H = 0): min -x_0 s.t. x_0 >= 0 is unbounded, with x_0 <= 3 it is x_0 = 3.
  Problem lp;
  lp.resize(ProblemShape{.n_dq = 1, .n_slack = 0, .m_linear = 0, .m_nonlinear = 0});
  lp.g << -1.0;
  lp.lb << 0.0;
  qp::DualActiveSet l;
  l.configure(1, 0);
  VectorX y = VectorX::Zero(1);
  EXPECT_EQ(l.solve(lp, y).status, SolverStatus::unbounded);
  lp.ub << 3.0;
  ASSERT_EQ(l.solve(lp, y).status, SolverStatus::optimal);
  EXPECT_DOUBLE_EQ(y[0], 3.0);
}

// A slowly varying 1 kHz sequence: the warm-started solver must return the cold answers and
// spend fewer active-set changes on them.
TEST(Qp, WarmStartGivesColdAnswersWithFewerIterations) {
  PluginRegistry registry;
  auto warm = make_qp(registry);
  auto cold = make_qp(registry, Json{{"warm_start", false}});
  const Problem first = make_soft_two_frame(16, 11u);
  warm->configure(first.shape);
  cold->configure(first.shape);
  VectorX xw = VectorX::Zero(first.shape.n()), xc = xw;
  long warm_iterations = 0, cold_iterations = 0;
  for (int cycle = 0; cycle < 300; ++cycle) {
    const Problem p = make_soft_two_frame(16, 11u, 1e-3 * cycle);
    const SolveInfo iw = warm->solve(p, xw);
    const SolveInfo ic = cold->solve(p, xc);
    ASSERT_EQ(iw.status, SolverStatus::optimal) << "cycle " << cycle;
    ASSERT_EQ(ic.status, SolverStatus::optimal) << "cycle " << cycle;
    ASSERT_LE((xw - xc).lpNorm<Eigen::Infinity>(), 1e-12 * xc.lpNorm<Eigen::Infinity>())
        << "cycle " << cycle;
    warm_iterations += iw.iterations;
    cold_iterations += ic.iterations;
  }
  EXPECT_LT(warm_iterations, cold_iterations);
}

// The hot start accepts the previous active set only when it is optimal for the new problem:
// over slowly varying sequences it settles most cycles, and every answer is the cold one and
// passes an independent KKT certificate. A jump in the problem changes the active set: the
// hot start must refuse it and the fallback still give the cold answer.
TEST(DualActiveSet, HotStartSettlesSlowSequencesWithTheColdAnswers) {
  struct Case {
    const char* name;
    std::function<Problem(double)> make;
  };
  const std::vector<Case> cases = {
      {"hard N=16", [](double ph) { return make_hard_one_frame(16, 5u, ph); }},
      {"soft N=16", [](double ph) { return make_soft_two_frame(16, 6u, ph); }},
      {"soft N=16 dump",
       [](double ph) { return conformance::without_slack_links(make_soft_two_frame(16, 6u, ph)); }},
      {"100-DoF chain (implicit J)",
       [](double ph) { return conformance::make_chain(100, 32, 7u, ph); }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const Problem first = c.make(0.0);
    qp::DualActiveSet hot, cold({.warm_start = false});
    hot.configure(first.shape.n(), first.shape.m_linear);
    cold.configure(first.shape.n(), first.shape.m_linear);
    VectorX xh = VectorX::Zero(first.shape.n()), xc = xh;
    int hot_cycles = 0;
    const int cycles = 200;
    for (int cycle = 0; cycle < cycles; ++cycle) {
      // A jump at cycle 100 moves the optimum to another vertex.
      const Problem p = c.make(1e-3 * cycle + (cycle >= 100 ? 1.0 : 0.0));
      const SolveInfo ih = hot.solve(p, xh);
      ASSERT_EQ(ih.status, SolverStatus::optimal) << "cycle " << cycle;
      ASSERT_EQ(cold.solve(p, xc).status, SolverStatus::optimal) << "cycle " << cycle;
      if (cycle == 100) {
        EXPECT_FALSE(hot.last_hot_started()) << "the jump changed the active set";
      }
      hot_cycles += hot.last_hot_started() ? 1 : 0;
      ASSERT_LE((xh - xc).lpNorm<Eigen::Infinity>(), 1e-10 * (1.0 + xc.lpNorm<Eigen::Infinity>()))
          << "cycle " << cycle;
      const conformance::KktReport kkt = conformance::kkt_certificate(p, xh);
      ASSERT_LE(kkt.primal, 1e-9) << "cycle " << cycle;
      ASSERT_LE(kkt.gap, 1e-9) << "cycle " << cycle;
      if (hot.last_hot_started()) {
        EXPECT_EQ(ih.iterations, 0);
      }
    }
    EXPECT_GT(hot_cycles, cycles / 2);
  }
}

// min ||x - t||^2 s.t. x_0 <= 1, x_1 <= 1, in closed form: x = min(t, 1). The previous active
// set {x_0 <= 1} stops being optimal in the two ways a hot start must detect: its multiplier
// turns negative (t_0 < 1: the row must leave), or another row becomes violated (t_1 > 1).
TEST(DualActiveSet, HotStartRefusesAChangedActiveSet) {
  Problem p;
  p.resize(ProblemShape{.n_dq = 2, .n_slack = 0, .m_linear = 2, .m_nonlinear = 0});
  p.H = 2.0 * MatrixX::Identity(2, 2);
  p.A = MatrixX::Identity(2, 2);
  p.ubA << 1.0, 1.0;
  qp::DualActiveSet s;
  s.configure(2, 2);
  VectorX x = VectorX::Zero(2);
  auto solve_for = [&](double t0, double t1) {
    p.g << -2.0 * t0, -2.0 * t1;
    EXPECT_EQ(s.solve(p, x).status, SolverStatus::optimal);
    EXPECT_NEAR(x[0], std::min(t0, 1.0), 1e-15);
    EXPECT_NEAR(x[1], std::min(t1, 1.0), 1e-15);
    return s.last_hot_started();
  };
  EXPECT_FALSE(solve_for(2.0, 0.0));  // first solve: nothing to start from
  EXPECT_TRUE(solve_for(3.0, 0.5));   // same active set, new point
  EXPECT_FALSE(solve_for(0.5, 0.0));  // x_0's multiplier would be negative
  EXPECT_FALSE(solve_for(2.0, 0.0));  // empty set -> {x_0}: a violation
  EXPECT_FALSE(solve_for(2.0, 2.0));  // {x_0} -> {x_0, x_1}: x_1 violated
  EXPECT_TRUE(solve_for(4.0, 3.0));
}

// The hot start applies the cold path's dependence test, scale term included: a working set
// the cold path would call dependent is refused, not factorised. x_1 is nearly free (H_11 =
// 2e-12: J = L^-T has entries of 7e5, the rounding scale of d = J'n; dense, no separable
// shortcut); rows x_0 <= 1 and x_0 + delta (x_1 - a) <= 1 keep the same active set (both:
// the optimum (1, a)) as delta falls from 1 to 1e-13, where the second normal's component
// outside the first, delta 7e5, is below 1e3 eps of that scale: rounding, not a direction.
// Without the scale term the hot start accepted it (and put x_1 2e-3 off); either way x_1
// is numerically free there, so the answers agree in x_0 and in the objective.
TEST(DualActiveSet, HotStartRefusesAWorkingSetTheColdPathCallsDependent) {
  const double a = 0.5, b = 0.5001, t0 = 2.0;
  Problem p;
  p.resize(ProblemShape{.n_dq = 2, .n_slack = 0, .m_linear = 2, .m_nonlinear = 0});
  p.H << 2.0, 0.0, 0.0, 2e-12;
  p.g << -2.0 * t0, -2e-12 * b;
  qp::DualActiveSet hot({.exploit_structure = false});
  qp::DualActiveSet cold({.warm_start = false, .exploit_structure = false});
  hot.configure(2, 2);
  cold.configure(2, 2);
  VectorX xh = VectorX::Zero(2), xc = xh;
  auto solve_with = [&](double delta) {
    p.A << 1.0, 0.0, 1.0, delta;
    p.ubA << 1.0, 1.0 + delta * a;
    const SolveInfo ih = hot.solve(p, xh), ic = cold.solve(p, xc);
    EXPECT_EQ(ih.status, SolverStatus::optimal);
    EXPECT_EQ(ic.status, SolverStatus::optimal);
    EXPECT_NEAR(xh[0], 1.0, 1e-12);
    EXPECT_NEAR(ih.objective, ic.objective, 1e-12);
    return hot.last_hot_started();
  };
  EXPECT_FALSE(solve_with(1.0));  // nothing to start from
  EXPECT_NEAR(xh[1], a, 1e-9);
  EXPECT_TRUE(solve_with(1e-3)) << "same active set, independent normals";
  EXPECT_FALSE(solve_with(1e-13)) << "the cold path calls this working set dependent";
}

// Found by fuzz_qp_solver (regressions/qp_solver/infeasible_duplicate_equality_through_zero):
// min 0.5 y'Hy + g'y with H = [8.05 8; 8 8.05], g = (-8, -8), y_0 = -4 (a bound equality) and
// the equality -2 y_0 - 2 y_1 = 0 twice, so y = (-4, 4). The first equality projects the
// unconstrained minimiser (0.0498, 0.0498) onto y_0 + y_1 = 0: y is 0 up to rounding, and the
// duplicate's residual, rounding of the same size, was judged against that |y| alone:
// "infeasible". Posed at x = 0.1 y, as the fuzz target poses it, in every qp setting.
TEST(DualActiveSet, ADuplicateEqualityThroughTheOriginIsConsistent) {
  const double s = 0.1;
  Problem p;
  p.resize(ProblemShape{.n_dq = 2, .n_slack = 0, .m_linear = 4, .m_nonlinear = 0});
  p.H << 8.05, 8.0, 8.0, 8.05;
  p.H /= s * s;
  p.g << -8.0 / s, -8.0 / s;
  p.A.setConstant(-2.0);
  p.lbA << -4.0 * s, -4.0 * s, 0.0, 0.0;
  p.ubA << kInfinity, kInfinity, 0.0, 0.0;
  p.lb[0] = p.ub[0] = -4.0 * s;
  for (const qp::DualActiveSetOptions options :
       {qp::DualActiveSetOptions{}, qp::DualActiveSetOptions{.exploit_structure = false},
        qp::DualActiveSetOptions{.explicit_inverse_max = 0}}) {
    qp::DualActiveSet solver(options);
    solver.configure(2, 4);
    VectorX x = VectorX::Zero(2);
    ASSERT_EQ(solver.solve(p, x).status, SolverStatus::optimal);
    EXPECT_NEAR(x[0], -0.4, 1e-12);
    EXPECT_NEAR(x[1], 0.4, 1e-12);
  }
}

// Found by fuzz_qp_solver (regressions/qp_solver/warm_resolve_dropped_a_bound_equality): two
// row equalities, each written twice, and the bound equality y_2 = 0.84375 on 4 variables. The
// hot start admitted equalities until the working set had n members and silently left the
// bound out; the duplicated rows then passed its Gram test (the pivot of a duplicate is
// rounding, 1e-16 of its length squared, above kDependence^2), and the warm re-solve said
// optimal with y_2 = 2.69. Now a set that does not fit, or whose pivot is at its rounding
// level, goes to the cold path. The answer (the oracle's, to 1e-6): y = (2.06605, -1.24567,
// 0.84375, -0.09375).
TEST(DualActiveSet, AWarmReSolveKeepsEveryEqualityWhenTheWorkingSetIsDependent) {
  Problem p;
  p.resize(ProblemShape{.n_dq = 4, .n_slack = 0, .m_linear = 4, .m_nonlinear = 0});
  p.H << 11.496044921875001, 8.0458984375, -1.45654296875, -5.634033203125,  //
      8.0458984375, 8.6208007812500007, -1.97412109375, -5.3701171875,       //
      -1.45654296875, -1.97412109375, 4.8996093749999998, 3.63037109375,     //
      -5.634033203125, -5.3701171875, 3.63037109375, 7.7321289062499998;
  p.g << -1.75, -3.375, -2.25, 5.0;
  p.lb << -1.125, -kInfinity, 0.84375, -2.15625;
  p.ub << 3.1875, kInfinity, 0.84375, -0.09375;
  for (int r = 0; r < 4; ++r) {
    if (r < 2) {
      p.A.row(r) << -1.03125, -1.859375, 0.703125, 0.640625;
      p.lbA[r] = p.ubA[r] = 0.71875;
    } else {
      p.A.row(r) << -2.0, -1.515625, -1.328125, 0.109375;
      p.lbA[r] = p.ubA[r] = -3.375;
    }
  }
  for (const qp::DualActiveSetOptions options :
       {qp::DualActiveSetOptions{}, qp::DualActiveSetOptions{.exploit_structure = false}}) {
    qp::DualActiveSet solver(options);
    solver.configure(4, 4);
    VectorX x = VectorX::Zero(4);
    for (int solve = 0; solve < 2; ++solve) {  // cold, then warm from its own answer
      SCOPED_TRACE(solve);
      ASSERT_EQ(solver.solve(p, x).status, SolverStatus::optimal);
      EXPECT_NEAR(x[2], 0.84375, 1e-12);
      EXPECT_NEAR(x[3], -0.09375, 1e-9);
      EXPECT_NEAR(x[0], 2.0660532276330708, 1e-6);
      EXPECT_NEAR(x[1], -1.2456681766704432, 1e-6);
      EXPECT_LE(p.linear_violation(x), 1e-9);
    }
  }
}

// Found by fuzz_qp_solver (regressions/qp_solver/warm_infeasible_at_a_one_point_feasible_set):
// y >= 0 and -0.203 y_0 - 0.984 y_1 - 1.703 y_2 >= 0 leave one feasible point, y = 0, where
// four constraints meet in three variables. Cold: optimal at 0; warm from that answer the
// dependent working set led to "infeasible". A warm start's infeasibility is now checked cold.
TEST(DualActiveSet, AWarmStartAtADegenerateVertexDoesNotTurnAnOptimumInfeasible) {
  const double s = 0.01;  // posed as the fuzz target poses it: x = s y
  Problem p;
  p.resize(ProblemShape{.n_dq = 3, .n_slack = 0, .m_linear = 2, .m_nonlinear = 0});
  p.H << 1.38349609375, 0.395263671875, 0.370849609375,  //
      0.395263671875, 1.30146484375, 0.337158203125,     //
      0.370849609375, 0.337158203125, 1.27119140625;
  p.H /= s * s;
  p.g << -2.25 / s, -1.625 / s, -5.125 / s;
  p.A.row(0) << -0.203125, -0.984375, -1.703125;
  p.A.row(1).setZero();
  p.lbA << 0.0, 0.0;
  p.ubA << 4.0 * s, 4.0 * s;
  p.lb.setZero();
  p.ub << 4.0 * s, 4.0 * s, 0.03125 * s;
  qp::DualActiveSet solver;
  solver.configure(3, 2);
  VectorX x = VectorX::Zero(3);
  for (int solve = 0; solve < 3; ++solve) {  // cold, then warm from its own answer
    SCOPED_TRACE(solve);
    ASSERT_EQ(solver.solve(p, x).status, SolverStatus::optimal);
    EXPECT_LE(x.lpNorm<Eigen::Infinity>(), 1e-12);
  }
}

// Problems recorded from the property test (tests/failsafe_property_test.cpp) on the
// Steady-Hand, whose roll joint moves no task: its column of H holds only the regularisation
// (2e-8), so J = L^-T has entries near 1/sqrt(2e-8) and the rounding in d = J'n reaches 1e-12.
// Measured against |d| that noise passed for a direction, z'n came out as -0 and the solver
// reported numerical_error (48 of 40000 cycles) or, warm, an unsafe point (2). Both must be
// solved to the KKT certificate and agree with lsi.
TEST(Qp, IllConditionedIdleJointProblemsAreSolved) {
  PluginRegistry registry;
  for (const char* name : {"idle_joint_noise_row.json", "idle_joint_unsafe.json"}) {
    SCOPED_TRACE(name);
    const Problem p = load_problem(std::filesystem::path(VFKIT_SOURCE_DIR) / "testdata" / name);
    auto qp = make_qp(registry);
    auto lsi = registry.create_solver("lsi", Json::object(), {});
    qp->configure(p.shape);
    lsi->configure(p.shape);
    VectorX x = VectorX::Zero(p.shape.n()), xl = x;
    ASSERT_EQ(qp->solve(p, x).status, SolverStatus::optimal);
    ASSERT_EQ(lsi->solve(p, xl).status, SolverStatus::optimal);
    const conformance::KktReport kkt = conformance::kkt_certificate(p, x);
    EXPECT_LE(kkt.primal, 1e-12);
    EXPECT_LE(kkt.gap, 1e-9);
    EXPECT_NEAR(p.objective(x), p.objective(xl), 1e-9 * std::abs(p.objective(xl)));
  }
}

TEST(DualActiveSet, KeepsSlacksOutOfTheFactorisation) {
  const Problem p = make_soft_two_frame(16, 2u);
  qp::DualActiveSet linked, dump, dense({.exploit_structure = false});
  for (qp::DualActiveSet* s : {&linked, &dump, &dense}) s->configure(p.shape.n(), 32);
  VectorX x1 = VectorX::Zero(39), x2 = x1, x3 = x1;
  ASSERT_EQ(linked.solve(p, x1).status, SolverStatus::optimal);
  ASSERT_EQ(dump.solve(conformance::without_slack_links(p), x2).status, SolverStatus::optimal);
  ASSERT_EQ(dense.solve(p, x3).status, SolverStatus::optimal);
  EXPECT_EQ(linked.last_dense_dimension(), 7);
  EXPECT_EQ(dump.last_dense_dimension(), 7) << "slacks recognised in a plain QP";
  EXPECT_EQ(dense.last_dense_dimension(), 39);
  EXPECT_LT(linked.last_working_dimension(), 39);
  EXPECT_LE((x1 - x2).lpNorm<Eigen::Infinity>(), 1e-15);
  EXPECT_LE((x1 - x3).lpNorm<Eigen::Infinity>(), 1e-12 * x3.lpNorm<Eigen::Infinity>());
}

TEST(DualActiveSet, CoupledSlackInAPlainQpIsTreatedAsDense) {
  Problem p = conformance::without_slack_links(make_soft_two_frame(4, 2u));
  p.H(0, 8) = p.H(8, 0) = 1e-3;       // slack 1 now couples with dq 0
  p.A(3, 9) = 0.5;                    // slack 2 now appears in two rows
  p.H(3, 10) = p.H(10, 3) = 2e-3;     // slack 3 couples with dq 3 (not the first dense column)
  p.H(11, 12) = p.H(12, 11) = -1e-3;  // slacks 4 and 5 couple with each other
  qp::DualActiveSet s;
  s.configure(p.shape.n(), p.shape.m_linear);
  VectorX x = VectorX::Zero(p.shape.n());
  ASSERT_EQ(s.solve(p, x).status, SolverStatus::optimal);
  EXPECT_EQ(s.last_dense_dimension(), 7 + 5);
  const conformance::KktReport kkt = conformance::kkt_certificate(p, x);
  EXPECT_LE(kkt.gap, 1e-9);
  EXPECT_LE(kkt.primal, 1e-9);
}

}  // namespace
}  // namespace vfkit
