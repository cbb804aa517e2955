// Google Benchmark program for the `qp` solver plugin on the problems of issue 5's targets
// (and the `lsi` plugin, the paper's method, on the first two):
//   hard, one frame, N = 16        7 variables, 16 rows
//   soft, two frames, N = 16      39 variables (7 dq + 32 slacks), 32 rows
//   soft, two frames, N = 32      71 variables, 64 rows
//   100-DoF chain                100 variables, 32 rows
//   warm start over a slowly varying 1000-cycle sequence (1 kHz, phase step 1e-3)
// `qp_bench --write-qp-sets DIR` writes instead the problem sets of the comparison with other
// dense QP solvers (docs/benchmarks.md) as QP dumps, each beside its certified answer
// (NAME.expect.json, as in tests/data/maros_meszaros), and exits.
// Each benchmark cycles through a recorded sequence of problems (different Jacobians and user
// motions), so the median is over problems, not one problem solved repeatedly. Run with
//   build/bin/qp_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// The solver is loaded through the plugin registry and called through Solver::solve, as the
// controller calls it (input checks and timing included).

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "qp_problems.h"
#include "vfkit/plugin_registry.h"
#include "vfkit/qp_dump.h"
#include "vfkit/sim/statistics.h"

namespace {

using namespace vfkit;

std::vector<Problem> sequence(const std::function<Problem(double)>& make, int count) {
  std::vector<Problem> out;
  out.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) out.push_back(make(1e-3 * i));
  return out;
}

const PluginRegistry& registry() {
  static const PluginRegistry r;
  return r;
}

// Each benchmark iteration writes the next recorded problem into the solver's input (as the
// controller's assembly does every cycle, which also brings it into cache) and times the solve
// alone with the solver's own clock (SolveInfo::solve_time_us, the number `vfkit bench`
// reports). `median_us` and `p99_us` are over the solves of one run.
void run(benchmark::State& state, const std::vector<Problem>& problems, const Json& params,
         const char* plugin = "qp") {
  PluginPtr<Solver> solver = registry().create_solver(plugin, params, {});
  solver->configure(problems.front().shape);
  Problem current = problems.front();
  VectorX x = VectorX::Zero(problems.front().shape.n());
  std::vector<double> times;
  times.reserve(1 << 20);
  std::size_t i = 0;
  long iterations = 0, failures = 0;
  for (auto _ : state) {
    current.H = problems[i].H;
    current.g = problems[i].g;
    current.A = problems[i].A;
    current.lbA = problems[i].lbA;
    current.ubA = problems[i].ubA;
    current.lb = problems[i].lb;
    current.ub = problems[i].ub;
    const SolveInfo info = solver->solve(current, x);
    benchmark::DoNotOptimize(x.data());
    state.SetIterationTime(1e-6 * info.solve_time_us);
    if (times.size() < times.capacity()) times.push_back(info.solve_time_us);
    iterations += info.iterations;
    failures += info.status != SolverStatus::optimal;
    if (++i == problems.size()) i = 0;
  }
  std::sort(times.begin(), times.end());
  const double count = static_cast<double>(times.size());
  state.counters["median_us"] = quantile_of_sorted(times, 0.5);
  state.counters["p99_us"] = quantile_of_sorted(times, 0.99);
  state.counters["iterations"] = static_cast<double>(iterations) / count;
  state.counters["failures"] = static_cast<double>(failures);
}

const Json kCold = {{"warm_start", false}};
const Json kWarm = {{"warm_start", true}};
const Json kColdDense = {{"warm_start", false}, {"exploit_structure", false}};

// Cold solves over problems from many configurations (phases 0.1 apart, seeds varying).
std::vector<Problem> scattered(const std::function<Problem(unsigned, double)>& make, int count) {
  std::vector<Problem> out;
  for (int i = 0; i < count; ++i) out.push_back(make(100u + static_cast<unsigned>(i), 0.1 * i));
  return out;
}

void BM_HardOneFrameN16_Cold(benchmark::State& state) {
  static const auto problems = scattered(
      [](unsigned s, double ph) { return conformance::make_hard_one_frame(16, s, ph); }, 200);
  run(state, problems, kCold);
}
void BM_SoftTwoFrameN16_Cold(benchmark::State& state) {
  static const auto problems = scattered(
      [](unsigned s, double ph) { return conformance::make_soft_two_frame(16, s, ph); }, 200);
  run(state, problems, kCold);
}
void BM_SoftTwoFrameN16_ColdNoStructure(benchmark::State& state) {
  static const auto problems = scattered(
      [](unsigned s, double ph) { return conformance::make_soft_two_frame(16, s, ph); }, 200);
  run(state, problems, kColdDense);
}
void BM_SoftTwoFrameN16_ColdDump(benchmark::State& state) {
  static const auto problems = scattered(
      [](unsigned s, double ph) {
        return conformance::without_slack_links(conformance::make_soft_two_frame(16, s, ph));
      },
      200);
  run(state, problems, kCold);
}
void BM_SoftTwoFrameN32_Cold(benchmark::State& state) {
  static const auto problems = scattered(
      [](unsigned s, double ph) { return conformance::make_soft_two_frame(32, s, ph); }, 100);
  run(state, problems, kCold);
}
void BM_Chain100Dof32Rows_Cold(benchmark::State& state) {
  static const auto problems =
      scattered([](unsigned s, double ph) { return conformance::make_chain(100, 32, s, ph); }, 50);
  run(state, problems, kCold);
}

// The 1000-cycle slowly varying sequences, solved in order, cold and warm.
const std::vector<Problem>& hard_sequence() {
  static const auto p =
      sequence([](double ph) { return conformance::make_hard_one_frame(16, 21u, ph); }, 1000);
  return p;
}
const std::vector<Problem>& soft_sequence() {
  static const auto p =
      sequence([](double ph) { return conformance::make_soft_two_frame(16, 22u, ph); }, 1000);
  return p;
}
void BM_HardOneFrameN16_Sequence_Cold(benchmark::State& s) { run(s, hard_sequence(), kCold); }
void BM_HardOneFrameN16_Sequence_Warm(benchmark::State& s) { run(s, hard_sequence(), kWarm); }
void BM_SoftTwoFrameN16_Sequence_Cold(benchmark::State& s) { run(s, soft_sequence(), kCold); }
void BM_SoftTwoFrameN16_Sequence_Warm(benchmark::State& s) { run(s, soft_sequence(), kWarm); }

// The paper's own method (lsi plugin) on the same problems, for Table III.
void BM_Lsi_HardOneFrameN16(benchmark::State& state) {
  static const auto problems = scattered(
      [](unsigned s, double ph) { return conformance::make_hard_one_frame(16, s, ph); }, 200);
  run(state, problems, Json::object(), "lsi");
}
void BM_Lsi_SoftTwoFrameN16(benchmark::State& state) {
  static const auto problems = scattered(
      [](unsigned s, double ph) { return conformance::make_soft_two_frame(16, s, ph); }, 200);
  run(state, problems, Json::object(), "lsi");
}

BENCHMARK(BM_HardOneFrameN16_Cold)->UseManualTime();
BENCHMARK(BM_SoftTwoFrameN16_Cold)->UseManualTime();
BENCHMARK(BM_SoftTwoFrameN16_ColdDump)->UseManualTime();
BENCHMARK(BM_SoftTwoFrameN16_ColdNoStructure)->UseManualTime();
BENCHMARK(BM_SoftTwoFrameN32_Cold)->UseManualTime();
BENCHMARK(BM_Chain100Dof32Rows_Cold)->UseManualTime();
BENCHMARK(BM_HardOneFrameN16_Sequence_Cold)->UseManualTime();
BENCHMARK(BM_HardOneFrameN16_Sequence_Warm)->UseManualTime();
BENCHMARK(BM_SoftTwoFrameN16_Sequence_Cold)->UseManualTime();
BENCHMARK(BM_SoftTwoFrameN16_Sequence_Warm)->UseManualTime();
BENCHMARK(BM_Lsi_HardOneFrameN16)->UseManualTime();
BENCHMARK(BM_Lsi_SoftTwoFrameN16)->UseManualTime();

// A 100-joint chain whose rows are soft: make_chain's hard rows, each relaxed by its own slack
// s_k in [0, 3e-4] with cost 9 s_k^2 (the slack structure of make_soft_two_frame).
Problem soft_chain(int dof, int rows, unsigned seed, double phase) {
  const Problem hard = conformance::make_chain(dof, rows, seed, phase);
  Problem p;
  p.resize(ProblemShape{.n_dq = dof, .n_slack = rows, .m_linear = rows, .m_nonlinear = 0});
  p.H.setZero();
  p.H.topLeftCorner(dof, dof) = hard.H;
  p.g.setZero();
  p.g.head(dof) = hard.g;
  p.A.setZero();
  p.A.leftCols(dof) = hard.A;
  p.lbA = hard.lbA;
  p.ubA = hard.ubA;
  p.lb.head(dof) = hard.lb;
  p.ub.head(dof) = hard.ub;
  for (int k = 0; k < rows; ++k) {
    p.A(k, dof + k) = -1.0;
    p.H(dof + k, dof + k) = 18.0;
    p.lb[dof + k] = 0.0;
    p.ub[dof + k] = 3e-4;
  }
  return conformance::without_slack_links(p);
}

// Writes DIR/SET/NAME.json (the dump, slack structure not announced) and NAME.expect.json (x
// and objective of qp's cold answer, kept only with an independent KKT certificate: relative
// violation, stationarity and duality gap all below 1e-9).
int write_qp_sets(const std::filesystem::path& dir) {
  struct Set {
    const char* name;
    int count;
    std::function<Problem(unsigned, double)> make;
  };
  const std::vector<Set> sets = {
      {"hard7_n4", 20,
       [](unsigned s, double ph) { return conformance::make_hard_one_frame(4, s, ph); }},
      {"hard7_n8", 20,
       [](unsigned s, double ph) { return conformance::make_hard_one_frame(8, s, ph); }},
      {"hard7_n16", 20,
       [](unsigned s, double ph) { return conformance::make_hard_one_frame(16, s, ph); }},
      {"hard7_n32", 20,
       [](unsigned s, double ph) { return conformance::make_hard_one_frame(32, s, ph); }},
      {"soft2_n16", 20,
       [](unsigned s, double ph) {
         return conformance::without_slack_links(conformance::make_soft_two_frame(16, s, ph));
       }},
      {"soft2_n32", 20,
       [](unsigned s, double ph) {
         return conformance::without_slack_links(conformance::make_soft_two_frame(32, s, ph));
       }},
      {"chain100_soft", 10, [](unsigned s, double ph) { return soft_chain(100, 32, s, ph); }},
  };
  for (const Set& set : sets) {
    const std::filesystem::path folder = dir / set.name;
    std::filesystem::create_directories(folder);
    for (int i = 0; i < set.count; ++i) {
      const Problem p = set.make(100u + static_cast<unsigned>(i), 0.1 * i);
      PluginPtr<Solver> solver = registry().create_solver("qp", kCold, {});
      solver->configure(p.shape);
      VectorX x = VectorX::Zero(p.shape.n());
      const SolveInfo info = solver->solve(p, x);
      const conformance::KktReport kkt = conformance::kkt_certificate(p, x);
      if (info.status != SolverStatus::optimal || kkt.primal > 1e-9 || kkt.stationarity > 1e-9 ||
          kkt.gap > 1e-9) {
        std::fprintf(stderr, "%s %d: no certified answer (status %s, gap %g)\n", set.name, i,
                     to_string(info.status), kkt.gap);
        return 1;
      }
      char stem[32];
      std::snprintf(stem, sizeof stem, "%02d", i);
      std::ofstream(folder / (std::string(stem) + ".json")) << problem_to_json(p).dump() << '\n';
      Json expect = {{"status", "optimal"},
                     {"x", std::vector<double>(x.data(), x.data() + x.size())},
                     {"objective", info.objective},
                     {"reference_source", "qp cold, KKT certificate (NNLS multipliers)"}};
      std::ofstream(folder / (std::string(stem) + ".expect.json")) << expect.dump() << '\n';
    }
    std::printf("%s: %d problems in %s\n", set.name, set.count, folder.string().c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--write-qp-sets") == 0) return write_qp_sets(argv[2]);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
