// Microbenchmarks of the nonlinear-form solvers (sqp, ipopt) on the problems of a soft
// two-frame fixture and a hard one-frame fixture, built here from fixed Jacobians so the
// numbers do not depend on a robot plugin. Run:
//   build/bin/nlp_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// Soft two-frame fixture, nonlinear form (x = [dq (7); s (2)]):
//   min  |J_tip dq - dx_d|^2 + w_port |J_port dq|^2 + lambda |dq|^2 + w_s |s|^2
//   s.t. 0.5 |e_i + J_i dq|^2 <= 0.5 r_i^2 + s_i,  0 <= s_i <= 0.5 (l_i^2 - r_i^2)
//        |dq_k| <= 0.01 rad
// with e_i the frames' errors (m), r_i the preferred radii, l_i the limits. The sequence
// replays 1000 cycles of a user pushing the tip outwards: each cycle's errors follow from
// the previous solution (e_i += J_i dq), so consecutive problems vary slowly.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "qp_problems.h"
#include "vfkit/plugin_registry.h"
#include "vfkit/sim/statistics.h"

namespace vfkit {
namespace {

/// c_i(x) = 0.5 |e_i + J_i dq|^2 - 0.5 r_i^2 (- s_i when soft).
class FrameBalls final : public NonlinearConstraints {
 public:
  std::vector<Eigen::Matrix<double, 3, 7>> J;
  std::vector<Vector3> e;
  std::vector<double> r;
  bool soft = true;

  bool evaluate(const Eigen::Ref<const VectorX>& x, Eigen::Ref<VectorX> c,
                Eigen::Ref<MatrixX> dc_dx) const noexcept override {
    dc_dx.setZero();
    for (std::size_t i = 0; i < J.size(); ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      const Vector3 err = e[i] + J[i] * x.head<7>();
      c[k] = 0.5 * err.squaredNorm() - 0.5 * r[i] * r[i];
      dc_dx.row(k).head<7>() = err.transpose() * J[i];
      if (soft) {
        c[k] -= x[7 + k];
        dc_dx(k, 7 + k) = -1.0;
      }
    }
    return c.allFinite();
  }
};

struct Fixture {
  Problem problem;
  FrameBalls balls;
  Eigen::Matrix<double, 3, 7> J_tip;
  Vector3 dx_desired;
  double limit_port = 0.0, limit_tip = 0.0;
  double slack_hessian = 2e4;  // H_ss = 2 w_s^2

  /// The problem of the current state (errors e).
  void update() {
    const int n = problem.shape.n();
    problem.H.setZero();
    problem.H.topLeftCorner<7, 7>() = 2.0 * (J_tip.transpose() * J_tip) +
                                      2.0 * 0.1 * balls.J[0].transpose() * balls.J[0] +
                                      2.0 * 1e-8 * Eigen::Matrix<double, 7, 7>::Identity();
    problem.g.setZero();
    problem.g.head<7>() = -2.0 * J_tip.transpose() * dx_desired;
    for (int i = 0; i < 7; ++i) {
      problem.lb[i] = -0.01;
      problem.ub[i] = 0.01;
    }
    if (balls.soft) {
      for (int k = 0; k < 2; ++k) {
        problem.H(7 + k, 7 + k) = slack_hessian;
        problem.lb[7 + k] = 0.0;
        const double l = k == 0 ? limit_port : limit_tip;
        problem.ub[7 + k] = 0.5 * (l * l - balls.r[static_cast<std::size_t>(k)] *
                                               balls.r[static_cast<std::size_t>(k)]);
      }
    }
    (void)n;
  }
};

/// Two frames (port, tip) of a 7-DoF arm, Jacobians from a fixed seed (0.1-0.5 m/rad).
Fixture make_fixture(bool soft, double slack_hessian) {
  Fixture f;
  f.slack_hessian = slack_hessian;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  auto jacobian = [&] {
    Eigen::Matrix<double, 3, 7> J;
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 7; ++k) J(i, k) = u(rng);
    }
    return J;
  };
  f.J_tip = jacobian();
  f.balls.J = {jacobian(), f.J_tip};
  f.balls.soft = soft;
  f.balls.r = {2e-3, 5e-3};  // preferred radii: port 2 mm, tip 5 mm
  f.limit_port = 4e-3;
  f.limit_tip = 8e-3;
  f.balls.e = {Vector3(1.5e-3, 0.5e-3, 0.0), Vector3(4e-3, 1e-3, 0.0)};
  f.dx_desired = Vector3(1e-3, 0.3e-3, 0.0);  // 1 m/s-ish push at 1 kHz: outward
  ProblemShape shape;
  shape.n_dq = 7;
  shape.n_slack = soft ? 2 : 0;
  shape.m_nonlinear = 2;
  f.problem.resize(shape);
  if (soft) f.problem.slacks = {{0, true}, {1, true}};
  f.problem.nonlinear = &f.balls;
  f.update();
  return f;
}

/// Records `cycles` problems of the closed loop with `solver` (the reference trajectory), so
/// every benchmark replays the same states.
std::vector<std::vector<Vector3>> record_states(Solver& solver, bool soft, double slack_hessian,
                                                int cycles) {
  Fixture f = make_fixture(soft, slack_hessian);
  solver.configure(f.problem.shape);
  std::vector<std::vector<Vector3>> states;
  VectorX x = VectorX::Zero(f.problem.shape.n());
  for (int k = 0; k < cycles; ++k) {
    states.push_back(f.balls.e);
    f.update();
    const SolveInfo info = solver.solve(f.problem, x);
    if (info.status != SolverStatus::optimal) x.setZero();
    for (std::size_t i = 0; i < 2; ++i) f.balls.e[i] += f.balls.J[i] * x.head<7>();
    // The user keeps pushing but turns slowly.
    const double angle = 0.002 * k;
    f.dx_desired = 1e-3 * Vector3(std::cos(angle), std::sin(angle), 0.1);
  }
  return states;
}

struct Counters {
  double iterations = 0.0;
  int failures = 0;
  int capped = 0;  // of the failures: max_iterations (iteration or time cap)
  int solves = 0;
  std::vector<double> times_us;  // SolveInfo::solve_time_us of each solve
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return quantile_of_sorted(v, q);
}

void run_sequence(benchmark::State& state, const char* name, const Json& params, bool soft,
                  bool warm, double slack_hessian = 2e4) {
  PluginRegistry registry;
  // A generous time cap: on this shared machine a preempted solve would otherwise count as a
  // capped failure; the default (1 ms) is for the control loop.
  Json with_cap = params;
  if (!with_cap.contains("max_time")) with_cap["max_time"] = 0.1;
  auto solver = registry.create_solver(name, with_cap, {});
  auto reference = registry.create_solver("sqp", Json{{"max_time", 0.1}}, {});
  const auto states = record_states(*reference, soft, slack_hessian, 1000);
  Fixture f = make_fixture(soft, slack_hessian);
  solver->configure(f.problem.shape);
  VectorX x = VectorX::Zero(f.problem.shape.n());
  Counters counters;
  counters.times_us.reserve(1 << 20);
  std::size_t k = 0;
  for (auto _ : state) {
    f.balls.e = states[k];
    const double angle = 0.002 * static_cast<double>(k);
    f.dx_desired = 1e-3 * Vector3(std::cos(angle), std::sin(angle), 0.1);
    f.update();
    if (!warm) {
      solver->reset();
      x.setZero();
    }
    const SolveInfo info = solver->solve(f.problem, x);
    benchmark::DoNotOptimize(x.data());
    counters.iterations += info.iterations;
    counters.failures += info.status == SolverStatus::optimal ? 0 : 1;
    counters.capped += info.status == SolverStatus::max_iterations ? 1 : 0;
    ++counters.solves;
    if (counters.times_us.size() < counters.times_us.capacity()) {
      counters.times_us.push_back(info.solve_time_us);
    }
    if (++k == states.size()) {
      k = 0;
      solver->reset();
      x.setZero();
    }
  }
  state.counters["iterations"] = counters.iterations / std::max(counters.solves, 1);
  // Fractions of the solves: not optimal, and of those the capped ones.
  const double solves = std::max(counters.solves, 1);
  state.counters["failure_rate"] = counters.failures / solves;
  state.counters["capped_rate"] = counters.capped / solves;
  // Per-solve distribution (the benchmark's own time also includes building the problem).
  state.counters["solve_median_us"] = percentile(counters.times_us, 0.5);
  state.counters["solve_p99_us"] = percentile(counters.times_us, 0.99);
}

void BM_SqpSoftTwoFrameWarm(benchmark::State& state) {
  run_sequence(state, "sqp", Json::object(), true, true);
}
void BM_SqpSoftTwoFrameCold(benchmark::State& state) {
  run_sequence(state, "sqp", Json::object(), true, false);
}
void BM_SqpSoftTwoFrameWarmDiagonal(benchmark::State& state) {
  run_sequence(state, "sqp", {{"preconditioning", "diagonal"}}, true, true);
}
void BM_SqpSoftTwoFrameWarmNone(benchmark::State& state) {
  run_sequence(state, "sqp", {{"preconditioning", "none"}}, true, true);
}
// The configs' slack weight, w_s = 1e-3 on a slack in m^2 (H_ss = 2e-6): the slack is nearly
// free, so the errors run to their limits and both slacks sit at their caps (the vertex where
// the slack scaling matters, solvers/sqp/README.md).
void BM_SqpSoftTwoFrameFreeSlackWarm(benchmark::State& state) {
  run_sequence(state, "sqp", Json::object(), true, true, 2e-6);
}
void BM_SqpHardTwoFrameWarm(benchmark::State& state) {
  run_sequence(state, "sqp", Json::object(), false, true);
}
void BM_IpoptSoftTwoFrameCold(benchmark::State& state) {
  run_sequence(state, "ipopt", Json::object(), true, false);
}
void BM_IpoptSoftTwoFrameWarm(benchmark::State& state) {
  run_sequence(state, "ipopt", Json::object(), true, true);
}

// The linear form of the shared conformance generators (tests/conformance/qp_problems.h), the
// problems the peer numbers were measured on (NLopt SLSQP 197 us, Ipopt 15.6 ms for
// the hard one-frame N = 16 fixture), solved cold, timed with SolveInfo::solve_time_us.
void run_linear(benchmark::State& state, const char* name, const std::vector<Problem>& problems) {
  PluginRegistry registry;
  auto solver = registry.create_solver(name, Json{{"warm_start", false}, {"max_time", 0.1}}, {});
  solver->configure(problems.front().shape);
  VectorX x = VectorX::Zero(problems.front().shape.n());
  std::vector<double> times;
  times.reserve(1 << 20);
  std::size_t i = 0;
  long iterations = 0, failures = 0;
  for (auto _ : state) {
    const SolveInfo info = solver->solve(problems[i], x);
    benchmark::DoNotOptimize(x.data());
    state.SetIterationTime(1e-6 * info.solve_time_us);
    if (times.size() < times.capacity()) times.push_back(info.solve_time_us);
    iterations += info.iterations;
    failures += info.status != SolverStatus::optimal;
    if (++i == problems.size()) i = 0;
  }
  state.counters["solve_median_us"] = percentile(times, 0.5);
  state.counters["solve_p99_us"] = percentile(times, 0.99);
  state.counters["iterations"] =
      static_cast<double>(iterations) / std::max<double>(1.0, static_cast<double>(times.size()));
  state.counters["failure_rate"] =
      static_cast<double>(failures) / std::max<double>(1.0, static_cast<double>(times.size()));
}

std::vector<Problem> scattered(Problem (*make)(int, unsigned, double), int rows, int count) {
  std::vector<Problem> out;
  for (int i = 0; i < count; ++i)
    out.push_back(make(rows, 100u + static_cast<unsigned>(i), 0.1 * i));
  return out;
}
const std::vector<Problem>& hard16() {
  static const auto p = scattered(&conformance::make_hard_one_frame, 16, 50);
  return p;
}
const std::vector<Problem>& soft16() {
  static const auto p = scattered(&conformance::make_soft_two_frame, 16, 50);
  return p;
}
void BM_SqpLinearHardOneFrameN16_Cold(benchmark::State& s) { run_linear(s, "sqp", hard16()); }
void BM_SqpLinearSoftTwoFrameN16_Cold(benchmark::State& s) { run_linear(s, "sqp", soft16()); }
void BM_IpoptLinearHardOneFrameN16_Cold(benchmark::State& s) { run_linear(s, "ipopt", hard16()); }
void BM_IpoptLinearSoftTwoFrameN16_Cold(benchmark::State& s) { run_linear(s, "ipopt", soft16()); }

BENCHMARK(BM_SqpLinearHardOneFrameN16_Cold)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SqpLinearSoftTwoFrameN16_Cold)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IpoptLinearHardOneFrameN16_Cold)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IpoptLinearSoftTwoFrameN16_Cold)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SqpSoftTwoFrameWarm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SqpSoftTwoFrameCold)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SqpSoftTwoFrameWarmDiagonal)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SqpSoftTwoFrameWarmNone)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SqpSoftTwoFrameFreeSlackWarm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SqpHardTwoFrameWarm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IpoptSoftTwoFrameCold)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IpoptSoftTwoFrameWarm)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace vfkit

BENCHMARK_MAIN();
