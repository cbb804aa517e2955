// Tests of the sqp solver plugin (NLopt SLSQP), loaded through the real plugin loader.
// Truth comes from closed-form projections, a 1-D oracle for the soft ball, an independent
// KKT check (tests/support/nlp_problems.h) and the ipopt plugin on random problems.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <thread>

#include "allocation_counter.h"
#include "conformance_suite.h"
#include "maros_meszaros.h"
#include "nlp_problems.h"
#include "vfkit/controller.h"
#include "vfkit/plugin_registry.h"

namespace vfkit {
namespace {

// NLopt's per-solve work array comes from malloc, which the allocation counter sees except
// under ASan (the sanitizer owns malloc there; only operator new is counted).
#if defined(__SANITIZE_ADDRESS__)
constexpr std::size_t kNloptArrays = 0;
#else
constexpr std::size_t kNloptArrays = 1;
#endif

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

// The default time cap (1 ms) is a real-time fail-safe; on this shared test machine the
// accuracy tests get a generous one unless they set their own.
PluginPtr<Solver> make_solver(const PluginRegistry& registry, Json params = Json::object(),
                              const char* name = "sqp") {
  if (!params.contains("max_time")) params["max_time"] = 1.0;
  return registry.create_solver(name, params, {});
}

TEST(Sqp, LoadsThroughTheRegistryAndHandlesNonlinearRows) {
  PluginRegistry registry;
  const PluginInfo& info = registry.find(PluginKind::solver, "sqp");
  EXPECT_EQ(info.name, "sqp");
  auto solver = make_solver(registry);
  EXPECT_TRUE(solver->supports_nonlinear());
  EXPECT_NO_THROW(solver->configure({3, 1, 2, 4}));
}

TEST(Sqp, RejectsBadParametersWithTheirPath) {
  PluginRegistry registry;
  try {
    make_solver(registry, {{"tolerance", -1.0}});
    FAIL() << "a negative tolerance was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), "tolerance");
    EXPECT_NE(std::string(e.what()).find("-1"), std::string::npos) << e.what();
  }
  try {
    make_solver(registry, {{"preconditioning", "qr"}});
    FAIL() << "an unknown preconditioning was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), "preconditioning");
    EXPECT_NE(std::string(e.what()).find("cholesky"), std::string::npos) << e.what();
  }
  EXPECT_THROW(make_solver(registry, {{"max_iteration", 3}}), InputError);  // typo
}

class SqpModes : public ::testing::TestWithParam<const char*> {};

// min 0.5 |x - p|^2 s.t. 0.5 |x - c|^2 <= 0.5 r^2: the answer is the projection on the ball.
// Without the Cholesky change of variables SLSQP's quasi-Newton matrix starts far from the
// Lagrangian's Hessian and converges only linearly: those modes are held to 1e-7.
TEST_P(SqpModes, ProjectsOntoABallAtUnitAndRadianScale) {
  PluginRegistry registry;
  const bool cholesky = std::string(GetParam()) == "cholesky";
  const double accuracy = cholesky ? 1e-8 : 1e-7;
  auto solver = make_solver(
      registry, {{"preconditioning", GetParam()}, {"kkt_tolerance", cholesky ? 1e-8 : 1e-7}});
  std::mt19937 rng(7);
  for (double scale : {1.0, 1e-3}) {
    for (int trial = 0; trial < 20; ++trial) {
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
      const VectorX expected = project_on_ball(p, center, radius);
      ASSERT_EQ(info.status, SolverStatus::optimal) << "scale " << scale << " trial " << trial;
      EXPECT_LE((x - expected).norm(), accuracy * scale) << "scale " << scale << " trial " << trial;
      const auto kkt = check_kkt(problem, x);
      EXPECT_LE(kkt.stationarity, 1e-6);
      EXPECT_GE(kkt.min_multiplier, -1e-8);
      EXPECT_LE(kkt.violation, 1e-8);
      EXPECT_GT(info.iterations, 0);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Preconditioning, SqpModes,
                         ::testing::Values("cholesky", "diagonal", "none"));

TEST(Sqp, InteriorOptimumLeavesTheBallInactive) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  const VectorX center = VectorX::Zero(3);
  const VectorX p = (VectorX(3) << 0.1, -0.2, 0.3).finished();
  BallConstraints balls({{center, 1.0}});
  Problem problem = projection_problem(p, 0, 0, 1);
  problem.nonlinear = &balls;
  solver->configure(problem.shape);
  VectorX x = VectorX::Zero(3);
  const SolveInfo info = solver->solve(problem, x);
  ASSERT_EQ(info.status, SolverStatus::optimal);
  EXPECT_LE((x - p).norm(), 1e-9);
  EXPECT_LE(info.kkt_residual, 1e-9);
}

TEST(Sqp, ProjectsOntoTheIntersectionOfTwoBalls) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  std::mt19937 rng(11);
  int on_circle = 0;
  for (int trial = 0; trial < 40; ++trial) {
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
    const VectorX expected = project_on_two_balls(p, a, b);
    ASSERT_EQ(expected.size(), n) << "test set-up: the balls must intersect";
    if (std::abs((expected - a.center).norm() - a.radius) < 1e-9 * scale &&
        std::abs((expected - b.center).norm() - b.radius) < 1e-9 * scale) {
      ++on_circle;
    }
    ASSERT_EQ(info.status, SolverStatus::optimal) << trial;
    EXPECT_LE((x - expected).norm(), 1e-8 * scale) << trial;
    const auto kkt = check_kkt(problem, x);
    EXPECT_LE(kkt.stationarity, 1e-6) << trial;
    EXPECT_GE(kkt.min_multiplier, -1e-8) << trial;
  }
  EXPECT_GE(on_circle, 3) << "the set must exercise answers with both balls active";
}

// Ball |x| <= 1 with the row x0 <= 0.5 and the bound x1 <= 0.8 in 3-D, p chosen so that the
// answer sits on the corner of ball and row: (0.5, sqrt(0.75), 0) when x1 is free enough, and
// on the corner of ball and bound for another p.
TEST(Sqp, HandlesABallTogetherWithLinearRowsAndBounds) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  for (double scale : {1.0, 1e-3}) {
    BallConstraints balls({{VectorX::Zero(3), scale}});
    {
      Problem problem =
          projection_problem((VectorX(3) << 3.0, 1.0, 0.0).finished() * scale, 0, 1, 1);
      problem.nonlinear = &balls;
      problem.A(0, 0) = 1.0;
      problem.ubA[0] = 0.5 * scale;
      problem.ub[1] = 0.95 * scale;
      solver->configure(problem.shape);
      VectorX x = VectorX::Zero(3);
      const SolveInfo info = solver->solve(problem, x);
      ASSERT_EQ(info.status, SolverStatus::optimal);
      const VectorX expected = (VectorX(3) << 0.5, std::sqrt(0.75), 0.0).finished() * scale;
      EXPECT_LE((x - expected).norm(), 1e-8 * scale) << x.transpose();
      const auto kkt = check_kkt(problem, x);
      EXPECT_LE(kkt.stationarity, 1e-6);
      EXPECT_EQ(kkt.active, 2);
    }
    {
      Problem problem =
          projection_problem((VectorX(3) << 1.0, 3.0, 0.0).finished() * scale, 0, 1, 1);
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
      const auto kkt = check_kkt(problem, x);
      EXPECT_LE(kkt.stationarity, 1e-6);
      EXPECT_GE(kkt.min_multiplier, -1e-8);
    }
  }
}

TEST(Sqp, SolvesTheSoftBallToItsOneDimensionalOracle) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  std::mt19937 rng(3);
  for (double scale : {1.0, 1e-3}) {
    for (int trial = 0; trial < 12; ++trial) {
      const int n = 3;
      const VectorX center = random_vector(rng, n, scale);
      const double r = 0.5 * scale;
      const VectorX p = center + random_vector(rng, n, 2.0 * scale);
      // Slack in units of r^2: weight and cap scale accordingly.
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
      const VectorX expected = center + t * (p - center) / d;
      EXPECT_LE((x.head(n) - expected).norm(), 1e-8 * scale) << scale << " " << trial;
      EXPECT_NEAR(x[n], std::clamp(0.5 * (t * t - r * r), 0.0, s_max), 1e-8 * scale * scale);
      const auto kkt = check_kkt(problem, x);
      EXPECT_LE(kkt.stationarity, 1e-6);
      EXPECT_GE(kkt.min_multiplier, -1e-8);
    }
  }
}

// The port-and-path soft fixtures (w_s = 1e-3 on a slack in m^2, H_ss = 2 w_s^2 = 2e-6)
// pushed beyond their limit: the slack sits at its cap and the ball is active, a vertex where
// the slack, nearly free, would move the row 1e5 times more than x per unit of the Cholesky
// variables. Before the slack scaling SLSQP and the KKT check disagreed there
// (numerical_error on 6185 of 8300 cycles of the soft traverse). Oracle: the 1-D soft ball.
TEST(Sqp, SolvesANearlyFreeSlackAtItsCapAtRadianScale) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  std::mt19937 rng(17);
  int at_cap = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 3;
    const double r = 0.25e-3, limit = 2e-3;  // preferred and limit radii (m)
    const double s_max = 0.5 * (limit * limit - r * r);
    const VectorX center = random_vector(rng, n, 1e-3);
    // The unconstrained point 1.2-3 limits away: the ball is active, the slack usually capped.
    const VectorX direction = random_vector(rng, n, 1.0).normalized();
    const double d = limit * (1.2 + 0.1 * trial);
    const VectorX p = center + d * direction;
    const double w = 2e-6;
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
    const double t = soft_ball_radius(d, r, w, s_max);
    if (t >= limit * (1.0 - 1e-9)) ++at_cap;
    const VectorX expected = center + t * direction;
    EXPECT_LE((x.head(n) - expected).norm(), 1e-9 * limit) << trial;
    EXPECT_NEAR(x[n], std::clamp(0.5 * (t * t - r * r), 0.0, s_max), 1e-9 * s_max) << trial;
  }
  EXPECT_GE(at_cap, 15) << "the trials exercise the capped slack";
}

TEST(Sqp, ReportsTwoDisjointHardBallsInfeasible) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  for (double scale : {1.0, 1e-3}) {
    const VectorX a = (VectorX(2) << -1.0, 0.0).finished() * scale;
    const VectorX b = (VectorX(2) << 1.0, 0.0).finished() * scale;
    BallConstraints balls({{a, 0.5 * scale}, {b, 0.5 * scale}});
    Problem problem = projection_problem((VectorX(2) << 0.1, 0.3).finished() * scale, 0, 0, 2);
    problem.nonlinear = &balls;
    solver->configure(problem.shape);
    VectorX x = VectorX::Zero(2);
    const SolveInfo info = solver->solve(problem, x);
    EXPECT_EQ(info.status, SolverStatus::infeasible) << to_string(info.status);
    EXPECT_TRUE(x.allFinite());
  }
}

TEST(Sqp, ReportsAZeroRowThatExcludesZeroInfeasible) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  Problem problem = projection_problem(VectorX::Ones(2), 0, 1, 0);
  problem.lbA[0] = 1.0;  // 0 * x >= 1
  solver->configure(problem.shape);
  VectorX x = VectorX::Zero(2);
  EXPECT_EQ(solver->solve(problem, x).status, SolverStatus::infeasible);
}

// A linear-only QP: projection on {x : a_k' x <= b_k} with bounds; checked by KKT and, for
// the two-row case, by the closed form of the projection on the corner.
TEST(Sqp, SolvesLinearOnlyQps) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  for (double scale : {1.0, 1e-3}) {
    Problem problem = projection_problem((VectorX(3) << 2.0, 2.0, 0.5).finished() * scale, 0, 2, 0);
    problem.A.row(0) << 1.0, 1.0, 0.0;  // x0 + x1 <= 1
    problem.ubA[0] = scale;
    problem.A.row(1) << 1.0, -1.0, 0.0;  // -0.5 <= x0 - x1 <= 0.5 (inactive: p symmetric)
    problem.lbA[1] = -0.5 * scale;
    problem.ubA[1] = 0.5 * scale;
    problem.ub[2] = 0.25 * scale;  // bound active
    solver->configure(problem.shape);
    VectorX x = VectorX::Zero(3);
    const SolveInfo info = solver->solve(problem, x);
    ASSERT_EQ(info.status, SolverStatus::optimal);
    const VectorX expected = (VectorX(3) << 0.5, 0.5, 0.25).finished() * scale;
    EXPECT_LE((x - expected).norm(), 1e-9 * scale) << x.transpose();
    // Equality rows: x0 - x1 = 0.2 replaces the range row.
    problem.lbA[1] = problem.ubA[1] = 0.2 * scale;
    x.setZero();
    ASSERT_EQ(solver->solve(problem, x).status, SolverStatus::optimal);
    const VectorX expected_eq = (VectorX(3) << 0.6, 0.4, 0.25).finished() * scale;
    EXPECT_LE((x - expected_eq).norm(), 1e-9 * scale) << x.transpose();
    const auto kkt = check_kkt(problem, x);
    EXPECT_LE(kkt.stationarity, 1e-6);
    EXPECT_LE(kkt.violation, 1e-8);
  }
}

TEST(Sqp, SatisfiesKktOnRandomMixedProblems) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  std::mt19937 rng(5);
  int active_total = 0;
  for (double scale : {1.0, 1e-3}) {
    for (int trial = 0; trial < 25; ++trial) {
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
      active_total += kkt.active;
    }
  }
  EXPECT_GE(active_total, 50) << "the random set must have active constraints";
}

TEST(Sqp, WarmStartFromThePreviousSolutionNeedsFewerIterations) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  std::mt19937 rng(9);
  RandomProblem rp = random_problem(rng, 7, 1e-3);
  solver->configure(rp.problem.shape);
  VectorX x = VectorX::Zero(7);
  const SolveInfo cold = solver->solve(rp.problem, x);
  ASSERT_EQ(cold.status, SolverStatus::optimal);
  const VectorX solution = x;
  const SolveInfo warm = solver->solve(rp.problem, x);
  ASSERT_EQ(warm.status, SolverStatus::optimal);
  EXPECT_LT(warm.iterations, cold.iterations);
  EXPECT_LE((x - solution).norm(), 1e-8 * solution.norm());
  // After reset() the passed x is ignored: the solve is cold again.
  solver->reset();
  const SolveInfo again = solver->solve(rp.problem, x);
  EXPECT_EQ(again.iterations, cold.iterations);
}

TEST(Sqp, IterationCapFailsSafeWithAFiniteIterate) {
  PluginRegistry registry;
  auto solver = make_solver(registry, {{"max_iterations", 1}});
  std::mt19937 rng(13);
  RandomProblem rp = random_problem(rng, 7, 1.0);
  solver->configure(rp.problem.shape);
  VectorX x = VectorX::Zero(7);
  const SolveInfo info = solver->solve(rp.problem, x);
  EXPECT_EQ(info.status, SolverStatus::max_iterations);
  EXPECT_LE(info.iterations, 1);
  EXPECT_TRUE(x.allFinite());
  EXPECT_TRUE((x.array() >= rp.problem.lb.array()).all());
  EXPECT_TRUE((x.array() <= rp.problem.ub.array()).all());
}

// Section III-C: the first cycle starts from the linear approximation's solution. From dq = 0
// with W = H, SLSQP's first subproblem is exactly the problem with the constraint linearised
// at 0; its first iterate (max_iterations = 1) must be that solution, here the projection of
// p on the tangent half-space c(0) + grad c(0)' x <= 0 of the ball.
TEST(Sqp, FirstIterateFromRestIsTheLinearisedSolution) {
  PluginRegistry registry;
  auto solver = make_solver(registry, {{"max_iterations", 1}, {"max_passes", 1}});
  for (double scale : {1.0, 1e-3}) {
    const VectorX center = (VectorX(3) << 2.0, 0.5, -0.3).finished() * scale;
    const double r = 1.0 * scale;
    const VectorX p = (VectorX(3) << 0.2, 1.5, 0.4).finished() * scale;
    BallConstraints balls({{center, r}});
    Problem problem = projection_problem(p, 0, 0, 1);
    problem.nonlinear = &balls;
    solver->configure(problem.shape);
    VectorX x = VectorX::Zero(3);
    solver->solve(problem, x);
    // c(0) + grad c(0)' x = 0.5 |c|^2 - 0.5 r^2 - c' x <= 0, i.e. c' x >= b.
    const double b = 0.5 * (center.squaredNorm() - r * r);
    const VectorX expected = p + std::max(0.0, b - center.dot(p)) / center.squaredNorm() * center;
    EXPECT_LE((x - expected).norm(), 1e-10 * scale)
        << x.transpose() << " vs " << expected.transpose();
  }
}

TEST(Sqp, TimeCapFailsSafe) {
  PluginRegistry registry;
  auto solver = make_solver(registry, {{"max_time", 1e-12}});
  std::mt19937 rng(13);
  RandomProblem rp = random_problem(rng, 7, 1.0);
  solver->configure(rp.problem.shape);
  VectorX x = VectorX::Zero(7);
  const SolveInfo info = solver->solve(rp.problem, x);
  EXPECT_EQ(info.status, SolverStatus::max_iterations);
  EXPECT_TRUE(x.allFinite());
}

// The cap is on the solving thread's CPU time by default: time the thread spends descheduled
// (here: asleep inside the constraint callback, as if preempted) does not count; on the wall
// clock it does.
TEST(Sqp, TimeCapCountsTheThreadsCpuTimeUnlessTheWallClockIsChosen) {
  PluginRegistry registry;
  class SleepyBall final : public NonlinearConstraints {
   public:
    bool evaluate(const Eigen::Ref<const VectorX>& x, Eigen::Ref<VectorX> c,
                  Eigen::Ref<MatrixX> dc_dx) const noexcept override {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      c[0] = 0.5 * x.squaredNorm() - 0.5;
      dc_dx.row(0) = x.transpose();
      return true;
    }
  } ball;
  Problem problem = projection_problem((VectorX(2) << 2.0, 1.0).finished(), 0, 0, 1);
  problem.nonlinear = &ball;
  for (const char* clock : {"cpu", "wall"}) {
    // 15 ms: two evaluations exceed it on the wall clock; the solve's own work (two variables)
    // stays far below it on the CPU clock, also under a sanitizer on a loaded machine.
    auto solver = make_solver(registry, {{"max_time", 15e-3}, {"time_cap_clock", clock}});
    solver->configure(problem.shape);
    VectorX x = VectorX::Zero(2);
    const SolveInfo info = solver->solve(problem, x);
    EXPECT_GT(info.solve_time_us, 10000.0) << clock;
    if (std::string(clock) == "cpu") {
      EXPECT_EQ(info.status, SolverStatus::optimal) << "asleep is not solving";
      EXPECT_NEAR(x.norm(), 1.0, 1e-9);
    } else {
      EXPECT_EQ(info.status, SolverStatus::max_iterations);
    }
    EXPECT_TRUE(x.allFinite());
  }
  try {
    make_solver(registry, {{"time_cap_clock", "tsc"}});
    FAIL() << "an unknown clock was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), "time_cap_clock");
  }
}

TEST(Sqp, NonFiniteConstraintIsANumericalError) {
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

// NLopt's SLSQP mallocs one work array per nlopt_optimize call (nlopt_slsqp in slsqp.c); the
// plugin itself allocates nothing after the first solve of a constraint layout, warm (with
// the finite-difference curvature of the active ball) or cold.
TEST(Sqp, AllocatesOnlyNloptsWorkArrayPerSolve) {
  PluginRegistry registry;
  auto solver = make_solver(registry);
  // Projection from outside a ball (active: its curvature enters W on warm solves) with an
  // inactive row and a slack-free 7-D variable.
  BallConstraints balls({{VectorX::Constant(7, 1e-3), 1e-3}});
  RandomProblem rp;
  rp.problem = projection_problem(VectorX::Constant(7, -2e-3), 0, 1, 1);
  rp.problem.nonlinear = &balls;
  rp.problem.A.row(0).setOnes();
  rp.problem.ubA[0] = 1.0;
  solver->configure(rp.problem.shape);
  VectorX x = VectorX::Zero(7);
  ASSERT_EQ(solver->solve(rp.problem, x).status, SolverStatus::optimal);
  ASSERT_LE(std::abs((x - balls.balls()[0].center).norm() - 1e-3), 1e-12);  // on the sphere
  for (bool warm : {true, false}) {
    if (!warm) solver->reset();
    std::size_t allocations = 0;
    SolveInfo info;
    {
      testing::AllocationScope scope;
      info = solver->solve(rp.problem, x);
      allocations = scope.allocations();
    }
    EXPECT_EQ(info.status, SolverStatus::optimal);
    EXPECT_EQ(allocations, kNloptArrays) << (warm ? "warm" : "cold");
  }
}

// End to end through the controller: a 3-link planar arm (planar_nlink) whose tip must stay
// within 1 mm of where it starts (stay_on_point, nonlinear form), pulled 5 mm along +x by the
// user (follow_input). The nonlinear constraint is the disc itself, so the commanded motion is
// the closest point of the disc to the pull, (1 mm, 0): sqp and ipopt must both find it.
Json planar_point_assembly(const char* solver) {
  return Json{
      {"robot",
       {{"plugin", "planar_nlink"},
        {"params", {{"links", {0.4, 0.3, 0.2}}}},
        {"q0", {0.3, 0.5, 0.4}}}},
      {"frames", {{{"name", "tip"}, {"link", "tip"}}}},
      {"fixtures",
       {{{"name", "point"},
         {"primitive", "stay_on_point"},
         {"frame", "tip"},
         {"weight", 0.0},
         {"params",
          {{"point",
            {0.4 * std::cos(0.3) + 0.3 * std::cos(0.8) + 0.2 * std::cos(1.2),
             0.4 * std::sin(0.3) + 0.3 * std::sin(0.8) + 0.2 * std::sin(1.2), 0.0}}}},
         {"constraint", {{"form", "nonlinear"}, {"preferred", 0.001}}}},
        {{"name", "hand"},
         {"primitive", "follow_input"},
         {"frame", "tip"},
         {"params", {{"rotation", false}}}}}},
      // A generous time cap: this test is about the answer, and Ipopt under a sanitizer on a
      // loaded machine has taken over a second.
      {"solver", {{"plugin", solver}, {"params", {{"max_time", 60.0}}}}},
      {"input", {{"force_gain", 1.0}, {"max_translation", 0.01}}},
      {"bounds", {{"max_joint_step", {0.05}}}},
  };
}

TEST(Sqp, DrivesTheControllerOntoTheNonlinearBoundaryLikeIpopt) {
  PluginRegistry registry;
  Vector6 force = Vector6::Zero();
  force[0] = 5.0;
  VectorX moved[2];
  int k = 0;
  for (const char* solver : {"sqp", "ipopt"}) {
    Controller c(parse_assembly(planar_point_assembly(solver), ".", "test.json"), registry);
    VectorX dq(3);
    const CycleResult r = c.step(c.initial_configuration(), force, dq);
    ASSERT_EQ(r.status, CycleStatus::ok) << solver << ": " << r.reason;
    EXPECT_EQ(r.solve.status, SolverStatus::optimal) << solver;
    moved[k] = c.frame_state(0).J_base.topRows<3>() * dq;
    EXPECT_NEAR(moved[k].x(), 0.001, 1e-9) << solver;
    EXPECT_NEAR(moved[k].y(), 0.0, 1e-9) << solver;
    EXPECT_LE(c.fixture_reports()[0].constraint, 1e-12) << solver;  // metres
    ++k;
  }
  EXPECT_LE((moved[0] - moved[1]).norm(), 1e-9);
}

// A sequence of cycles with the sqp solver: every cycle ok, and each allocates only the work
// array NLopt's SLSQP mallocs per nlopt_optimize call: once per pass, so 1 for a cycle solved
// in one pass and at most max_passes (3) (the controller itself allocates nothing).
TEST(Sqp, ControllerCyclesAllocateOnlyNloptsWorkArrays) {
  PluginRegistry registry;
  Controller c(parse_assembly(planar_point_assembly("sqp"), ".", "test.json"), registry);
  VectorX q = c.initial_configuration();
  VectorX dq(3);
  Vector6 force = Vector6::Zero();
  force[0] = 2.0;
  ASSERT_EQ(c.step(q, force, dq).status, CycleStatus::ok);
  int single_pass = 0;
  for (int cycle = 0; cycle < 40; ++cycle) {
    q += dq;
    force[1] = std::sin(0.3 * cycle);
    std::size_t allocations = 0;
    CycleResult r;
    {
      testing::AllocationScope scope;
      r = c.step(q, force, dq);
      allocations = scope.allocations();
    }
    ASSERT_EQ(r.status, CycleStatus::ok)
        << cycle << ": " << r.reason << ", " << to_string(r.solve.status) << " after "
        << r.solve.iterations << " iterations";
    EXPECT_GE(allocations, kNloptArrays) << cycle;
    EXPECT_LE(allocations, 3 * kNloptArrays) << cycle;
    single_pass += allocations == kNloptArrays ? 1 : 0;
  }
  EXPECT_GE(single_pass, 35) << "most cycles are solved in one SLSQP pass";
}

// The shared QP conformance set (tests/conformance): linear rows only, every case cold and
// warm, checked by the suite's own KKT certificate.
VFKIT_QP_CONFORMANCE(SqpConformance, "sqp", (Json{{"max_time", 1.0}}), {});

// The Maros-Meszaros subset (tests/data/maros_meszaros) with the default parameters: sqp never
// claims optimal outside 1e-6 of the certified objective or of feasibility, never infeasible
// (every problem is feasible), and never reports a failure for an x that an independent KKT
// certificate (NNLS multipliers, qp_problems.h) accepts to 1e-9.
TEST(Sqp, MarosMeszarosNeverWronglyOptimalNeverRejectsAKktPoint) {
  PluginRegistry registry;
  int solved = 0;
  for (const conformance::MarosMeszarosCase& c : conformance::maros_meszaros_cases()) {
    SCOPED_TRACE(c.name);
    auto solver = registry.create_solver("sqp", Json::object(), {});
    solver->configure(c.problem.shape);
    VectorX x = VectorX::Zero(c.problem.shape.n());
    const SolveInfo info = solver->solve(c.problem, x);
    const conformance::MarosMeszarosError e = conformance::maros_meszaros_error(c, x);
    std::printf(
        "sqp %-9s %-15s objective %.1e feasibility %.1e gap %.1e stat %.1e %d it %.0f us %s\n",
        c.name.c_str(), to_string(info.status), e.objective, e.feasibility, e.kkt.gap,
        e.kkt.stationarity, info.iterations, info.solve_time_us, info.reason ? info.reason : "");
    EXPECT_NE(info.status, SolverStatus::infeasible);
    if (info.status == SolverStatus::optimal) {
      EXPECT_LE(e.objective, 1e-6);
      EXPECT_LE(e.feasibility, 1e-6);
      solved += e.objective <= 1e-9 && e.feasibility <= 1e-9 ? 1 : 0;
    } else {
      const bool kkt_point = e.feasibility <= 1e-9 && e.kkt.gap <= 1e-9 && e.objective <= 1e-9;
      EXPECT_FALSE(kkt_point) << to_string(info.status) << " for a point the certificate accepts";
    }
  }
  std::printf("sqp: %d of 20 Maros-Meszaros problems to 1e-9\n", solved);
}

// The sign-constrained multiplier fit of the KKT check allocates nothing: HS53 and QPCBLEND
// are accepted only through it (their least-squares multipliers clip to a residual).
TEST(Sqp, SignConstrainedKktFitAllocatesNothing) {
  PluginRegistry registry;
  for (const conformance::MarosMeszarosCase& c : conformance::maros_meszaros_cases()) {
    if (c.name != "HS53" && c.name != "QPCBLEND") continue;
    SCOPED_TRACE(c.name);
    auto solver = registry.create_solver("sqp", Json::object(), {});
    solver->configure(c.problem.shape);
    VectorX x = VectorX::Zero(c.problem.shape.n());
    ASSERT_EQ(solver->solve(c.problem, x).status, SolverStatus::optimal);
    solver->reset();
    x.setZero();
    std::size_t allocations = 0;
    SolveInfo info;
    {
      testing::AllocationScope scope;
      info = solver->solve(c.problem, x);
      allocations = scope.allocations();
    }
    EXPECT_EQ(info.status, SolverStatus::optimal);
    EXPECT_EQ(allocations, kNloptArrays);
  }
}

}  // namespace
}  // namespace vfkit
