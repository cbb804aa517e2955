// Soak test (docs/safety.md): the port-and-path scenario (configs/port_and_path.json: Steady-Hand,
// tip on the sinusoid, shaft through the port, soft, linear form, qp) for over 10^6 cycles in
// one continuous closed loop. The user traverses the path and back again: the scenario's
// wrench profile F(t) over its duration T, then -F(2T - t), period 2T (16600 cycles), repeated
// 60 times plus one more window of 10^4 cycles, 1006000 cycles in all (1006 s of control at
// 1 kHz). Checked:
//  - every cycle is ok and, on the robot's true forward kinematics after q += dq, every
//    fixture's error stays within its enforced boundary (the limit, for the default inscribed
//    polygon, as `vfkit run` measures it) plus the scenario's tolerance;
//  - no drift: the largest true error of the last 10^4 cycles is no larger than that of the
//    first 10^4 (the same phase of the profile), every full period after the first has the
//    same largest true error to 1e-8 m, and the null-space wander of q settles;
//  - no growth: zero heap allocations by the loop after the first cycle (the controller and
//    the evaluator; counted by tests/support), and the same anonymous resident memory
//    (/proc/self/statm, resident minus shared) at the end as after the first cycle.
// VFKIT_SOAK_CYCLES overrides the number of cycles (the sanitized build runs 10^5, too few for
// the settling of q to be judged; under ASan the resident set may move by 256 kB).

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <allocation_counter.h>
#include <vfkit/controller.h>
#include <vfkit/fixture_errors.h>
#include <vfkit/sim/runner.h>

namespace vfkit {
namespace {

// Resident memory that is not file-backed (resident minus shared pages of /proc/self/statm),
// in kB: heap, stacks and anonymous maps. Code pages of the libraries, faulted in the first
// time a rarely taken path runs, are shared and would otherwise count as growth.
long resident_kb() {
  long pages_total = 0, pages_resident = 0, pages_shared = 0;
  FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return -1;
  const int read = std::fscanf(f, "%ld %ld %ld", &pages_total, &pages_resident, &pages_shared);
  std::fclose(f);
  return read == 3 ? (pages_resident - pages_shared) * 4 : -1;
}

TEST(Soak, PortAndPathOverAMillionCyclesNoDriftNoGrowthNoAllocation) {
  PluginRegistry registry;
  const Assembly assembly = load_assembly(VFKIT_SOURCE_DIR "/configs/port_and_path.json");
  ASSERT_EQ(assembly.solver.plugin, "qp");
  const Scenario scenario = parse_scenario(assembly);
  Controller controller(assembly, registry);
  // The true errors, on the evaluator's own robot (as `vfkit run` measures them).
  FixtureErrors truth(assembly, registry);
  std::vector<int> constrained;  // fixture indices
  for (int i = 0; i < truth.size(); ++i) {
    if (truth.constrained(i)) constrained.push_back(i);
  }
  const int n_fix = static_cast<int>(constrained.size());
  ASSERT_EQ(n_fix, 2);  // path and port, both linear
  auto fixture_name = [&](int k) -> const std::string& {
    return assembly.fixtures[static_cast<std::size_t>(constrained[static_cast<std::size_t>(k)])]
        .name;
  };
  // The boundary the linear form enforces, from the polygon's geometry (independent of the
  // evaluator's enforced()): the inscribed N-gon's vertices lie on the limit's circle; the
  // circumscribed one's at the limit times 1 / cos(pi / N).
  std::vector<double> enforced;
  for (int i : constrained) {
    const ConstraintSpec& c = *assembly.fixtures[static_cast<std::size_t>(i)].constraint;
    ASSERT_EQ(c.form, ConstraintForm::linear);
    ASSERT_EQ(truth.shape(i), ErrorShape::polygon);
    const double limit = c.outer();
    enforced.push_back(c.polytope == PolytopeFit::circumscribed
                           ? limit / std::cos(std::numbers::pi / c.hyperplanes)
                           : limit);
    EXPECT_NEAR(truth.enforced(i), enforced.back(), 1e-15);
  }
  std::vector<double> all_errors(static_cast<std::size_t>(truth.size()));

  const double period = assembly.period;
  const int half = static_cast<int>(std::lround(scenario.duration / period));  // 8300
  const int cycle_len = 2 * half;                                              // 16600
  constexpr int kWindow = 10000;
  long total = 60L * cycle_len + kWindow;  // 1006000
  if (const char* env = std::getenv("VFKIT_SOAK_CYCLES")) {
    total =
        std::max<long>(2L * cycle_len + kWindow, std::atol(env) / cycle_len * cycle_len + kWindow);
  }
  const long periods = (total - kWindow) / cycle_len;

  // Everything the loop writes is allocated here.
  std::vector<double> first(static_cast<std::size_t>(kWindow) * n_fix);
  std::vector<double> last(first.size());
  const int dof = controller.dof();
  MatrixX q_at_phase0(dof, periods + 1);
  std::vector<double> errors(static_cast<std::size_t>(n_fix));
  std::vector<double> worst_excess(static_cast<std::size_t>(n_fix), -1.0);
  std::vector<double> worst_error(static_cast<std::size_t>(n_fix), 0.0);
  std::vector<long> status_count(8, 0);
  MatrixX period_max = MatrixX::Zero(n_fix, periods + 1);  // largest true error per period
  VectorX q = controller.initial_configuration();
  VectorX dq = VectorX::Zero(dof);
  long kinematics_failures = 0;
  const double tolerance = scenario.tolerance;

  auto one_cycle = [&](long k) noexcept {
    const long phase = k % cycle_len;
    if (phase == 0) q_at_phase0.col(k / cycle_len) = q;
    const double t = static_cast<double>(phase) * period;
    const Vector6 wrench =
        phase < half ? scenario.force.at(t) : Vector6(-scenario.force.at(2.0 * half * period - t));
    const CycleResult r = controller.step(q, wrench, dq);
    ++status_count[static_cast<std::size_t>(r.status)];
    q += dq;
    if (!truth.evaluate(q, all_errors)) {
      ++kinematics_failures;
      return;
    }
    for (int i = 0; i < n_fix; ++i) {
      errors[static_cast<std::size_t>(i)] =
          all_errors[static_cast<std::size_t>(constrained[static_cast<std::size_t>(i)])];
      if (std::isnan(errors[static_cast<std::size_t>(i)])) ++kinematics_failures;
    }
    for (int i = 0; i < n_fix; ++i) {
      const std::size_t u = static_cast<std::size_t>(i);
      worst_error[u] = std::max(worst_error[u], errors[u]);
      worst_excess[u] = std::max(worst_excess[u], errors[u] - enforced[u]);
      period_max(i, k / cycle_len) = std::max(period_max(i, k / cycle_len), errors[u]);
    }
    if (k < kWindow) {
      for (int i = 0; i < n_fix; ++i) first[static_cast<std::size_t>(k * n_fix + i)] = errors[i];
    } else if (k >= total - kWindow) {
      const long w = k - (total - kWindow);
      for (int i = 0; i < n_fix; ++i) last[static_cast<std::size_t>(w * n_fix + i)] = errors[i];
    }
  };

  const auto start = std::chrono::steady_clock::now();
  one_cycle(0);  // the first cycle may size what the solver sizes lazily
  const long rss_start = resident_kb();
  std::size_t allocations = 0;
  {
    testing::AllocationScope scope;
    for (long k = 1; k < total; ++k) one_cycle(k);
    allocations = scope.allocations();
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const long rss_end = resident_kb();

  // Every cycle ok, no true violation, the kinematics always computable.
  EXPECT_EQ(status_count[static_cast<std::size_t>(CycleStatus::ok)], total);
  EXPECT_EQ(kinematics_failures, 0);
  for (int i = 0; i < n_fix; ++i) {
    EXPECT_LE(worst_excess[static_cast<std::size_t>(i)], tolerance) << fixture_name(i);
  }
  // No drift of the constraints: the largest true error of the first and of the last 10^4
  // cycles (the same phase of the profile), and of every full period after the first (the
  // first starts from q0, not from where a return trip ends), agree to 1e-8 m.
  double max_first[2] = {0, 0}, max_last[2] = {0, 0};
  for (long k = 0; k < kWindow; ++k) {
    for (int i = 0; i < n_fix; ++i) {
      max_first[i] = std::max(max_first[i], first[static_cast<std::size_t>(k * n_fix + i)]);
      max_last[i] = std::max(max_last[i], last[static_cast<std::size_t>(k * n_fix + i)]);
    }
  }
  double period_spread[2] = {0, 0};
  for (int i = 0; i < n_fix; ++i) {
    const std::string& name = fixture_name(i);
    EXPECT_LE(max_last[i], max_first[i] + 1e-8) << name;
    for (long p = 2; p < periods; ++p) {
      period_spread[i] = std::max(period_spread[i], std::abs(period_max(i, p) - period_max(i, 1)));
    }
    EXPECT_LE(period_spread[i], 1e-8) << name;
  }
  // The robot is redundant for these fixtures (7 joints; the tip on a curve and the shaft in a
  // port fix 4 task coordinates, the user drives the rest), so q wanders in the null space from
  // one return trip to the next; that wander must settle, not grow without bound.
  const double q_wander =
      (q_at_phase0.col(periods - 1) - q_at_phase0.col(1)).lpNorm<Eigen::Infinity>();
  const double q_last_step =
      (q_at_phase0.col(periods - 1) - q_at_phase0.col(periods - 2)).lpNorm<Eigen::Infinity>();
  if (periods >= 40) {  // it settles after about 20 periods; a shortened run cannot tell
    EXPECT_LE(q_last_step, 1e-6);
  }
  // No growth.
  EXPECT_EQ(allocations, 0u);
#if defined(__SANITIZE_ADDRESS__)
  // ASan's shadow memory and bookkeeping move the resident set by tens of kB on their own (its
  // malloc is not counted above, only operator new).
  constexpr long kRssSlackKb = 256;
#else
  constexpr long kRssSlackKb = 0;
#endif
  EXPECT_LE(rss_end - rss_start, kRssSlackKb)
      << "resident set grew from " << rss_start << " kB to " << rss_end << " kB";

  std::printf(
      "[soak] %ld cycles (%ld periods of %d + %d) in %.1f s, %.2f us/cycle (controller + "
      "evaluator)\n"
      "[soak] ok %ld; allocations after the first cycle %zu; anonymous RSS %ld kB -> %ld kB\n",
      total, periods, cycle_len, kWindow, seconds, 1e6 * seconds / static_cast<double>(total),
      status_count[0], allocations, rss_start, rss_end);
  for (int i = 0; i < n_fix; ++i) {
    std::printf(
        "[soak] %s: worst true error %.9g m (enforced %.9g m, excess %.3g m); max over the first "
        "10^4 cycles %.9g, the last %.9g; per-period max spread %.3g m\n",
        fixture_name(i).c_str(), worst_error[i], enforced[static_cast<std::size_t>(i)],
        worst_excess[i], max_first[i], max_last[i], period_spread[i]);
  }
  std::printf(
      "[soak] q at the start of a period: moved %.3g (rad or m) from period 1 to %ld in the "
      "null space, %.3g over the last period\n",
      q_wander, periods - 1, q_last_step);
}

}  // namespace
}  // namespace vfkit
