// Google Benchmark program for a whole control cycle: Controller::step (robot kinematics and
// task frames, every primitive's objective and constraint rows, assembly of the problem, the
// solve, the checks of the solution) on the port-and-path fixtures of Section IV (issue 5's
// target: `qp`, N = 16, median <= 10 us and p99 <= 30 us; `sqp` on the nonlinear form of the
// soft two-frame fixture, median <= 50 us).
//
//   build/bin/cycle_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// The sequence of cycles is the fixture's own scenario: the user's wrench from its force
// profile (vfkit::parse_scenario) and q += dq, recorded once under the benchmarked solver
// and form, then replayed in order; at the end of the recording a fresh controller starts
// again from the first state (untimed), so no cycle sees a jump. Every iteration times one step()
// with the wall clock (the manual time Google Benchmark reports) and with the thread's CPU clock,
// and keeps both per iteration, so the counters give the median and p99 of both over the run:
//   median_us, p99_us          wall time of step()                 (what a 1 kHz loop sees)
//   cpu_median_us, cpu_p99_us  thread CPU time of step()           (excludes preemption:
//                                                                    prefer it on a loaded box)
//   solve_median_us            the solver's own clock, SolveInfo::solve_time_us
//   failure_rate, rate_<status>  fraction of the timed steps whose status was not ok
// Plugins are found on the default search path (build/lib/vfkit/plugins beside the core
// library) and in VFKIT_PLUGIN_PATH; the fixtures in VFKIT_SOURCE_DIR/configs.

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "vfkit/assembly.h"
#include "vfkit/controller.h"
#include "vfkit/plugin_registry.h"
#include "vfkit/sim/runner.h"
#include "vfkit/sim/statistics.h"

namespace {

using namespace vfkit;

const PluginRegistry& registry() {
  static const PluginRegistry r;
  return r;
}

double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}

double percentile(std::vector<double>& v, double p) {
  std::sort(v.begin(), v.end());
  return quantile_of_sorted(v, p);
}

// `hyperplanes` > 0 overrides every linear constraint's N; `solver` replaces the fixture's.
Assembly fixture(const char* file, const char* solver, int hyperplanes) {
  Assembly a = load_assembly(std::filesystem::path(VFKIT_SOURCE_DIR) / "configs" / file);
  a.solver.plugin = solver;
  a.solver.params = Json::object();
  for (FixtureSpec& f : a.fixtures) {
    if (f.constraint && f.constraint->form == ConstraintForm::linear && hyperplanes > 0) {
      f.constraint->hyperplanes = hyperplanes;
    }
  }
  return a;
}

void cycle(benchmark::State& state, const char* file, const char* solver, int hyperplanes) {
  const Assembly assembly = fixture(file, solver, hyperplanes);
  const Scenario scenario = parse_scenario(assembly);
  const int cycles = static_cast<int>(std::ceil(scenario.duration / assembly.period - 1e-9));

  // Record the scenario's states under this solver and form.
  std::vector<VectorX> qs;
  std::vector<Vector6> wrenches;
  {
    Controller recorder(assembly, registry());
    VectorX q = recorder.initial_configuration();
    VectorX dq(recorder.dof());
    for (int k = 0; k < cycles; ++k) {
      qs.push_back(q);
      wrenches.push_back(scenario.force.at(k * assembly.period));
      recorder.step(q, wrenches.back(), dq);
      q += dq;
    }
  }

  // The controller carries state from cycle to cycle (the solver's warm start, curve
  // tracking), so the replay never jumps from the last recorded state back to the first: at
  // the end of the sequence a fresh controller starts again (outside the timed region).
  auto controller = std::make_unique<Controller>(assembly, registry());
  VectorX dq(controller->dof());
  controller->step(qs.front(), wrenches.front(), dq);  // first cycle: lazy warm-up
  std::vector<double> wall, cpu, solve;
  constexpr std::size_t kKeep = 1 << 20;
  wall.reserve(kKeep);
  cpu.reserve(kKeep);
  solve.reserve(kKeep);
  std::size_t k = 1 % qs.size();
  long failures = 0, steps = 0;
  long by_status[7] = {};
  for (auto _ : state) {
    const double c0 = thread_cpu_us();
    const auto t0 = std::chrono::steady_clock::now();
    const CycleResult r = controller->step(qs[k], wrenches[k], dq);
    const auto t1 = std::chrono::steady_clock::now();
    const double c1 = thread_cpu_us();
    benchmark::DoNotOptimize(dq.data());
    const double us = std::chrono::duration<double, std::micro>(t1 - t0).count();
    state.SetIterationTime(1e-6 * us);
    if (wall.size() < kKeep) {
      wall.push_back(us);
      cpu.push_back(c1 - c0);
      solve.push_back(r.solve.solve_time_us);
    }
    failures += r.status != CycleStatus::ok;
    ++by_status[static_cast<int>(r.status)];
    ++steps;
    if (++k == qs.size()) {
      controller = std::make_unique<Controller>(assembly, registry());
      controller->step(qs.front(), wrenches.front(), dq);
      k = 1 % qs.size();
    }
  }
  state.counters["median_us"] = percentile(wall, 0.5);
  state.counters["p99_us"] = percentile(wall, 0.99);
  state.counters["cpu_median_us"] = percentile(cpu, 0.5);
  state.counters["cpu_p99_us"] = percentile(cpu, 0.99);
  state.counters["solve_median_us"] = percentile(solve, 0.5);
  // Fraction of the timed steps whose status was not ok, and of each failing status.
  state.counters["failure_rate"] = static_cast<double>(failures) / static_cast<double>(steps);
  for (int s = 1; s < 7; ++s) {
    if (by_status[s] == 0) continue;
    state.counters[std::string("rate_") + to_string(static_cast<CycleStatus>(s))] =
        static_cast<double>(by_status[s]) / static_cast<double>(steps);
  }
  state.counters["cycles"] = static_cast<double>(qs.size());
}

void register_all() {
  struct Case {
    const char* name;
    const char* file;
    const char* solver;
    int hyperplanes;
  };
  const Case cases[] = {
      // The demo's config (tools/demo.sh): soft, linear, the default radial band slack.
      {"Cycle/port_and_path/qp/N16", "port_and_path.json", "qp", 16},
      // The paper's formulation of the same fixtures: a slack per hyperplane.
      {"Cycle/port_and_path_soft_linear/qp/N16", "port_and_path_soft_linear.json", "qp", 16},
      {"Cycle/port_and_path_hard_linear/qp/N16", "port_and_path_hard_linear.json", "qp", 16},
      {"Cycle/port_and_path_soft_nonlinear/sqp", "port_and_path_soft_nonlinear.json", "sqp", 0},
      {"Cycle/port_and_path_hard_nonlinear/sqp", "port_and_path_hard_nonlinear.json", "sqp", 0},
  };
  for (const Case& c : cases) {
    benchmark::RegisterBenchmark(c.name, cycle, c.file, c.solver, c.hyperplanes)
        ->UseManualTime()
        ->Unit(benchmark::kMicrosecond);
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
