// Tests of the ipopt solver plugin, loaded through the real plugin loader. Truth comes from
// closed-form projections, a 1-D oracle for the soft ball, an independent KKT check
// (tests/support/nlp_problems.h), and the sqp plugin on random problems (cross-check).

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "conformance_suite.h"
#include "nlp_problems.h"
#include "vfkit/plugin_registry.h"

namespace vfkit {
namespace {

using testing::Ball;
using testing::BallConstraints;
using testing::check_kkt;
using testing::project_on_ball;
using testing::project_on_two_balls;
using testing::projection_problem;
using testing::random_problem;
using testing::random_vector;
using testing::RandomProblem;
using testing::soft_ball_radius;

PluginPtr<Solver> make_solver(const PluginRegistry& registry, Json params = Json::object(),
                              const char* name = "ipopt") {
  if (!params.contains("max_time")) params["max_time"] = 10.0;
  return registry.create_solver(name, params, {});
}

TEST(Ipopt, LoadsThroughTheRegistryAndHandlesNonlinearRows) {
  PluginRegistry registry;
  EXPECT_EQ(registry.find(PluginKind::solver, "ipopt").name, "ipopt");
  auto solver = make_solver(registry);
  EXPECT_TRUE(solver->supports_nonlinear());
  EXPECT_NO_THROW(solver->configure({3, 1, 2, 4}));
}

TEST(Ipopt, RejectsBadParametersWithTheirPath) {
  PluginRegistry registry;
  try {
    make_solver(registry, {{"hessian", "exact"}});
    FAIL() << "an unknown hessian was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), "hessian");
    EXPECT_NE(std::string(e.what()).find("finite_difference"), std::string::npos) << e.what();
  }
  try {
    make_solver(registry, {{"max_iterations", 0}});
    FAIL() << "max_iterations = 0 was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), "max_iterations");
  }
}

class IpoptHessians : public ::testing::TestWithParam<const char*> {};

TEST_P(IpoptHessians, ProjectsOntoABallAtUnitAndRadianScale) {
  PluginRegistry registry;
  auto solver = make_solver(registry, {{"hessian", GetParam()}});
  std::mt19937 rng(7);
  for (double scale : {1.0, 1e-3}) {
    for (int trial = 0; trial < 10; ++trial) {
      const int n = 2 + trial % 6;
      const VectorX center = random_vector(rng, n, scale);
      const double radius = scale * (0.2 + 0.5 * std::abs(random_vector(rng, 1, 1.0)[0]));
      const VectorX p = random_vector(rng, n, 3.0 * scale);
      BallConstraints balls({{center, radius}});
      Problem problem = projection_problem(p, 0, 0, 1);
      problem.nonlinear = &balls;
      solver->configure(problem.shape);
      VectorX x = VectorX::Zero(n);
      const SolveInfo info = solver->solve(problem, x);
      ASSERT_EQ(info.status, SolverStatus::optimal) << scale << " " << trial;
      EXPECT_LE((x - project_on_ball(p, center, radius)).norm(), 1e-8 * scale)
          << scale << " " << trial;
      const auto kkt = check_kkt(problem, x);
      EXPECT_LE(kkt.stationarity, 1e-6);
      EXPECT_LE(kkt.violation, 1e-8);
      EXPECT_LE(info.kkt_residual, 1e-7 * scale);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Hessian, IpoptHessians,
                         ::testing::Values("finite_difference", "limited_memory"));

TEST(Ipopt, ProjectsOntoTheIntersectionOfTwoBalls) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const double scale = trial % 2 == 0 ? 1.0 : 1e-3;
    const int n = 2 + trial % 3;
    Ball a{random_vector(rng, n, 0.5 * scale), 0.8 * scale};
    Ball b{a.center + random_vector(rng, n, 0.6 * scale), 0.7 * scale};
    const VectorX p = random_vector(rng, n, 2.0 * scale);
    BallConstraints balls({a, b});
    Problem problem = projection_problem(p, 0, 0, 2);
    problem.nonlinear = &balls;
    solver->configure(problem.shape);
    VectorX x = VectorX::Zero(n);
    const SolveInfo info = solver->solve(problem, x);
    ASSERT_EQ(info.status, SolverStatus::optimal) << trial;
    EXPECT_LE((x - project_on_two_balls(p, a, b)).norm(), 1e-8 * scale) << trial;
  }
}

// Ball |x| <= 1, row x0 <= 0.9, bounds x1 <= 0.6 and x2 >= 0: the answer is the corner
// (0.8, 0.6, 0) of ball and bound. With p2 = -0.1 the bound on x2 is strictly active.
TEST(Ipopt, HandlesABallTogetherWithLinearRowsAndBounds) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  for (double scale : {1.0, 1e-3}) {
    BallConstraints balls({{VectorX::Zero(3), scale}});
    Problem problem =
        projection_problem((VectorX(3) << 1.0, 3.0, -0.1).finished() * scale, 0, 1, 1);
    problem.nonlinear = &balls;
    problem.A(0, 0) = 1.0;
    problem.ubA[0] = 0.9 * scale;
    problem.ub[1] = 0.6 * scale;
    problem.lb[2] = 0.0;
    solver->configure(problem.shape);
    VectorX x = VectorX::Zero(3);
    const SolveInfo info = solver->solve(problem, x);
    ASSERT_EQ(info.status, SolverStatus::optimal);
    const VectorX expected = (VectorX(3) << 0.8, 0.6, 0.0).finished() * scale;
    EXPECT_LE((x - expected).norm(), 1e-8 * scale) << x.transpose();
  }
}

// With p2 = 0 the bound x2 >= 0 is degenerate (active with a zero multiplier). An interior
// point method approaches such a bound only like sqrt(mu): the objective is exact, the
// coordinate is off by about sqrt(tolerance). Recorded here so the limitation is measured.
TEST(Ipopt, ApproachesADegenerateBoundLikeTheSquareRootOfMu) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  BallConstraints balls({{VectorX::Zero(3), 1.0}});
  Problem problem = projection_problem((VectorX(3) << 1.0, 3.0, 0.0).finished(), 0, 1, 1);
  problem.nonlinear = &balls;
  problem.A(0, 0) = 1.0;
  problem.ubA[0] = 0.9;
  problem.ub[1] = 0.6;
  problem.lb[2] = 0.0;
  solver->configure(problem.shape);
  VectorX x = VectorX::Zero(3);
  const SolveInfo info = solver->solve(problem, x);
  ASSERT_EQ(info.status, SolverStatus::optimal);
  const VectorX expected = (VectorX(3) << 0.8, 0.6, 0.0).finished();
  EXPECT_NEAR(info.objective, problem.objective(expected), 1e-9 * std::abs(info.objective));
  EXPECT_LE((x - expected).norm(), 1e-4);
  EXPECT_GT(x[2], 0.0);  // strictly interior, as an interior point method leaves it
}

TEST(Ipopt, SolvesTheSoftBallToItsOneDimensionalOracle) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  std::mt19937 rng(3);
  for (double scale : {1.0, 1e-3}) {
    for (int trial = 0; trial < 8; ++trial) {
      const int n = 3;
      const VectorX center = random_vector(rng, n, scale);
      const double r = 0.5 * scale;
      const VectorX p = center + random_vector(rng, n, 2.0 * scale);
      const double w = (trial % 3 == 0 ? 1.0 : 10.0) / (scale * scale);
      const double s_max = (trial % 4 == 0 ? 0.05 : 1.0) * scale * scale;
      BallConstraints balls({{center, r, n, -1.0}});
      Problem problem = projection_problem(p, 1, 0, 1);
      problem.nonlinear = &balls;
      problem.H(n, n) = w;
      problem.lb[n] = 0.0;
      problem.ub[n] = s_max;
      problem.slacks[0] = {0, true};
      solver->configure(problem.shape);
      VectorX x = VectorX::Zero(n + 1);
      const SolveInfo info = solver->solve(problem, x);
      ASSERT_EQ(info.status, SolverStatus::optimal) << trial;
      const double d = (p - center).norm();
      const double t = soft_ball_radius(d, r, w, s_max);
      EXPECT_LE((x.head(n) - (center + t * (p - center) / d)).norm(), 1e-8 * scale) << trial;
    }
  }
}

// Ipopt's restoration phase converges to a point of minimal infeasibility and reports
// Infeasible_Problem_Detected, which the plugin maps to infeasible.
TEST(Ipopt, ReportsTwoDisjointHardBallsInfeasible) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  for (double scale : {1.0, 1e-3}) {
    BallConstraints balls({{(VectorX(2) << -1.0, 0.0).finished() * scale, 0.5 * scale},
                           {(VectorX(2) << 1.0, 0.0).finished() * scale, 0.5 * scale}});
    Problem problem = projection_problem((VectorX(2) << 0.1, 0.3).finished() * scale, 0, 0, 2);
    problem.nonlinear = &balls;
    solver->configure(problem.shape);
    VectorX x = VectorX::Zero(2);
    const SolveInfo info = solver->solve(problem, x);
    EXPECT_EQ(info.status, SolverStatus::infeasible) << to_string(info.status);
    EXPECT_TRUE(x.allFinite());
  }
}

TEST(Ipopt, SolvesLinearOnlyQps) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  for (double scale : {1.0, 1e-3}) {
    Problem problem = projection_problem((VectorX(3) << 2.0, 2.0, 0.5).finished() * scale, 0, 2, 0);
    problem.A.row(0) << 1.0, 1.0, 0.0;
    problem.ubA[0] = scale;
    problem.A.row(1) << 1.0, -1.0, 0.0;
    problem.lbA[1] = -0.5 * scale;
    problem.ubA[1] = 0.5 * scale;
    problem.ub[2] = 0.25 * scale;
    solver->configure(problem.shape);
    VectorX x = VectorX::Zero(3);
    ASSERT_EQ(solver->solve(problem, x).status, SolverStatus::optimal);
    EXPECT_LE((x - (VectorX(3) << 0.5, 0.5, 0.25).finished() * scale).norm(), 1e-9 * scale)
        << x.transpose();
    problem.lbA[1] = problem.ubA[1] = 0.2 * scale;  // an equality row
    x.setZero();
    ASSERT_EQ(solver->solve(problem, x).status, SolverStatus::optimal);
    EXPECT_LE((x - (VectorX(3) << 0.6, 0.4, 0.25).finished() * scale).norm(), 1e-9 * scale)
        << x.transpose();
  }
}

TEST(Ipopt, SatisfiesKktOnRandomMixedProblems) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  std::mt19937 rng(5);
  for (double scale : {1.0, 1e-3}) {
    for (int trial = 0; trial < 10; ++trial) {
      const int n = 2 + trial % 7;
      RandomProblem rp = random_problem(rng, n, scale);
      solver->configure(rp.problem.shape);
      VectorX x = VectorX::Zero(n);
      const SolveInfo info = solver->solve(rp.problem, x);
      ASSERT_EQ(info.status, SolverStatus::optimal) << scale << " " << trial;
      const auto kkt = check_kkt(rp.problem, x, 1e-7);
      EXPECT_LE(kkt.stationarity, 1e-6) << scale << " " << trial;
      EXPECT_GE(kkt.min_multiplier, -1e-6) << scale << " " << trial;
      EXPECT_LE(kkt.complementarity, 1e-7) << scale << " " << trial;
      EXPECT_LE(kkt.violation, 1e-8) << scale << " " << trial;
    }
  }
}

// The two nonlinear solvers, different algorithms (SQP and interior point), agree on random
// feasible problems with balls, rows and bounds.
TEST(Ipopt, AgreesWithSqpOnRandomFeasibleProblems) {
  PluginRegistry registry;
  auto ipopt = make_solver(registry);
  auto sqp = make_solver(registry, Json::object(), "sqp");
  std::mt19937 rng(23);
  for (double scale : {1.0, 1e-3}) {
    for (int trial = 0; trial < 20; ++trial) {
      const int n = 2 + trial % 9;
      RandomProblem rp = random_problem(rng, n, scale);
      ipopt->configure(rp.problem.shape);
      sqp->configure(rp.problem.shape);
      VectorX x_ipopt = VectorX::Zero(n), x_sqp = VectorX::Zero(n);
      const SolveInfo a = ipopt->solve(rp.problem, x_ipopt);
      const SolveInfo b = sqp->solve(rp.problem, x_sqp);
      ASSERT_EQ(a.status, SolverStatus::optimal) << scale << " " << trial;
      ASSERT_EQ(b.status, SolverStatus::optimal) << scale << " " << trial;
      EXPECT_LE(std::abs(a.objective - b.objective), 1e-6 * std::abs(b.objective))
          << scale << " " << trial;
      EXPECT_LE((x_ipopt - x_sqp).norm(), 1e-6 * x_sqp.norm()) << scale << " " << trial;
    }
  }
}

TEST(Ipopt, IterationCapFailsSafeWithAFiniteIterate) {
  PluginRegistry registry;
  auto solver = make_solver(registry, {{"max_iterations", 2}});
  std::mt19937 rng(13);
  RandomProblem rp = random_problem(rng, 7, 1.0);
  solver->configure(rp.problem.shape);
  VectorX x = VectorX::Zero(7);
  const SolveInfo info = solver->solve(rp.problem, x);
  EXPECT_EQ(info.status, SolverStatus::max_iterations);
  EXPECT_LE(info.iterations, 2);
  EXPECT_TRUE(x.allFinite());
  EXPECT_TRUE((x.array() >= rp.problem.lb.array()).all());
  EXPECT_TRUE((x.array() <= rp.problem.ub.array()).all());
}

TEST(Ipopt, TimeCapFailsSafe) {
  PluginRegistry registry;
  auto solver = make_solver(registry, {{"max_time", 1e-9}});
  std::mt19937 rng(13);
  RandomProblem rp = random_problem(rng, 7, 1.0);
  solver->configure(rp.problem.shape);
  VectorX x = VectorX::Zero(7);
  const SolveInfo info = solver->solve(rp.problem, x);
  EXPECT_EQ(info.status, SolverStatus::max_iterations);
  EXPECT_TRUE(x.allFinite());
}

TEST(Ipopt, NonFiniteConstraintIsANumericalError) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  BallConstraints balls({{VectorX::Zero(2), 1.0}});
  balls.set_failure(true);
  Problem problem = projection_problem(VectorX::Ones(2), 0, 0, 1);
  problem.nonlinear = &balls;
  solver->configure(problem.shape);
  VectorX x = VectorX::Zero(2);
  EXPECT_EQ(solver->solve(problem, x).status, SolverStatus::numerical_error);
}

// The shared QP conformance set (tests/conformance): linear rows only, every case cold and
// warm, checked by the suite's own KKT certificate.
VFKIT_QP_CONFORMANCE(IpoptConformance, "ipopt", (Json{{"max_time", 10.0}}), {});

}  // namespace
}  // namespace vfkit
