// vfkit bench: Table III for vfkit. Records a fixture's scenario once (q and the user's
// wrench per cycle), then replays exactly those cycles through every solver and form, so
// every solver sees the same problems.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include <vfkit/controller.h>
#include <vfkit/qp_dump.h>
#include <vfkit/sim/runner.h>
#include <vfkit/sim/statistics.h>

#include "cli.h"

namespace vfkit::cli {
namespace {

struct Row {
  std::string solver, problem, form;
  int hyperplanes = 0;
  std::vector<double> times_us;
  std::vector<double> objectives;  // NaN where the cycle failed
  std::vector<double> violations;  // worst excess over the solved problem's hard rows and bounds
  double iterations_sum = 0;
  int failures = 0;
  double max_violation = 0;  // worst excess over the exact constraint (m or rad)
  double objective_gap = 0;  // worst relative distance to the reference objective of the cycle
};

// The p-quantile of v (vfkit/sim/statistics.h); 0 for no samples (the JSON report's convention).
double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return quantile_of_sorted(v, p);
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> items;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    if (end > start) items.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return items;
}

bool handles_nonlinear(const PluginRegistry& registry, const std::string& solver) {
  PluginPtr<Solver> s = registry.create_solver(solver, Json::object(), {});
  return s->supports_nonlinear();
}

// The recorded user: the states the scenario visits under the assembly's own solver and form.
struct Recording {
  std::vector<VectorX> q;
  std::vector<Vector6> wrench;
};

Recording record(const Assembly& assembly, const PluginRegistry& registry, int max_cycles) {
  const Scenario scenario = parse_scenario(assembly);
  Controller controller(assembly, registry);
  const int cycles = std::min<int>(
      max_cycles, static_cast<int>(std::ceil(scenario.duration / assembly.period - 1e-9)));
  Recording rec;
  VectorX q = controller.initial_configuration();
  VectorX dq(controller.dof());
  for (int k = 0; k < cycles; ++k) {
    const Vector6 w = scenario.force.at(k * assembly.period);
    rec.q.push_back(q);
    rec.wrench.push_back(w);
    controller.step(q, w, dq);
    q += dq;
  }
  return rec;
}

Assembly variant(Assembly assembly, const std::string& solver, ConstraintForm form, int n) {
  assembly.solver.plugin = solver;
  assembly.solver.params = Json::object();
  for (FixtureSpec& f : assembly.fixtures) {
    if (!f.constraint) continue;
    f.constraint->form = form;
    if (form == ConstraintForm::linear) f.constraint->hyperplanes = n;
  }
  return assembly;
}

void replay(const Assembly& assembly, const PluginRegistry& registry, const Recording& rec,
            Row& row) {
  Controller controller(assembly, registry);
  VectorX dq(controller.dof());
  for (std::size_t k = 0; k < rec.q.size(); ++k) {
    const CycleResult r = controller.step(rec.q[k], rec.wrench[k], dq);
    row.times_us.push_back(r.solve.solve_time_us);
    row.iterations_sum += r.solve.iterations;
    if (r.status != CycleStatus::ok) {
      ++row.failures;
      row.objectives.push_back(std::nan(""));
      row.violations.push_back(std::nan(""));
      continue;
    }
    // The objective the solver minimised (0.5 x'Hx + g'x, the regularisation included): the
    // fixtures' reported costs leave the regularisation out, and on a near-zero motion it is
    // a sizeable part of them.
    row.objectives.push_back(r.solve.objective);
    row.violations.push_back(r.violation);
    // The exact constraint on the linearised state, whatever form was solved: how far the
    // commanded motion leaves the fixture's forbidden boundary.
    for (const FixtureReport& report : controller.fixture_reports()) {
      row.max_violation = std::max(row.max_violation, report.constraint);
    }
  }
}

// Rows [first, end) solved the same cycles of the same problem and form. The reference of a
// cycle is the lowest objective among the solutions that satisfy the problem to kExact: the
// controller accepts 1e-9 m, but a point that far outside can lower the objective of a 10 um
// step noticeably, so a loosely feasible answer (an interior point's) must not set the
// standard. The gap is the relative distance to the reference, on either side.
void fill_gaps(std::vector<Row>& rows, std::size_t first) {
  constexpr double kExact = 1e-12;
  const std::size_t cycles = rows[first].objectives.size();
  for (std::size_t k = 0; k < cycles; ++k) {
    double exact = std::numeric_limits<double>::infinity();
    double any = std::numeric_limits<double>::infinity();
    for (std::size_t r = first; r < rows.size(); ++r) {
      const double v = rows[r].objectives[k];
      if (std::isnan(v)) continue;
      any = std::min(any, v);
      if (rows[r].violations[k] <= kExact) exact = std::min(exact, v);
    }
    const double reference = std::isfinite(exact) ? exact : any;
    if (!std::isfinite(reference)) continue;
    for (std::size_t r = first; r < rows.size(); ++r) {
      const double v = rows[r].objectives[k];
      if (std::isnan(v)) continue;
      rows[r].objective_gap = std::max(
          rows[r].objective_gap, std::abs(v - reference) / std::max(std::abs(reference), 1e-30));
    }
  }
}

Json row_json(const Row& r) {
  const double n = static_cast<double>(std::max<std::size_t>(1, r.times_us.size()));
  return {{"solver", r.solver},
          {"problem", r.problem},
          {"form", r.form},
          {"hyperplanes", r.hyperplanes},
          {"cycles", r.times_us.size()},
          {"median_us", percentile(r.times_us, 0.5)},
          {"p99_us", percentile(r.times_us, 0.99)},
          {"max_us", percentile(r.times_us, 1.0)},
          {"iterations_mean", r.iterations_sum / n},
          {"failures", r.failures},
          {"objective_gap", r.objective_gap},
          {"max_violation", r.max_violation}};
}

void print_table(const std::vector<Row>& rows) {
  std::printf("%-8s %-10s %-4s %8s %10s %10s %10s %8s %6s %10s %10s  %s\n", "solver", "form", "N",
              "cycles", "median_us", "p99_us", "max_us", "iter", "fail", "obj_gap", "viol_m",
              "problem");
  for (const Row& r : rows) {
    const Json j = row_json(r);
    std::printf("%-8s %-10s %-4s %8zu %10.2f %10.2f %10.2f %8.2f %6d %10.2e %10.2e  %s\n",
                r.solver.c_str(), r.form.c_str(),
                r.form == "linear" ? std::to_string(r.hyperplanes).c_str() : "-", r.times_us.size(),
                j["median_us"].get<double>(), j["p99_us"].get<double>(), j["max_us"].get<double>(),
                j["iterations_mean"].get<double>(), r.failures, r.objective_gap, r.max_violation,
                r.problem.c_str());
  }
}

std::vector<Row> bench_fixtures(const Args& args, const PluginRegistry& registry,
                                const std::vector<std::string>& solvers) {
  std::vector<int> hyperplanes = {4, 8, 16, 32};
  if (auto text = args.value("hyperplanes")) {
    hyperplanes.clear();
    for (double v : parse_numbers("hyperplanes", *text)) {
      if (v < 3 || v > 256 || v != std::floor(v)) {
        throw InputError("--hyperplanes", "expected integers in [3, 256]");
      }
      hyperplanes.push_back(static_cast<int>(v));
    }
  }
  int max_cycles = 1000;
  if (auto text = args.value("cycles")) {
    const double v = parse_numbers("cycles", *text, 1)[0];
    if (v < 1 || v != std::floor(v)) throw InputError("--cycles", "expected a positive integer");
    max_cycles = static_cast<int>(v);
  }
  std::map<std::string, bool> nonlinear;
  for (const std::string& s : solvers) nonlinear[s] = handles_nonlinear(registry, s);

  std::vector<Row> rows;
  for (const std::string& file : args.positional) {
    const Assembly assembly = load_assembly(file);
    if (scenario_section(assembly).is_null()) {
      throw InputError("scenario",
                       "required key is missing: `vfkit bench` replays the cycles of the "
                       "assembly's scenario (the simulated user: duration and force profile, "
                       "docs/experiments.md), or QP dumps with --qp")
          .in_file(file);
    }
    log_plugins(registry, assembly);
    std::cerr << "vfkit bench: recording " << file << "\n";
    const Recording rec = record(assembly, registry, max_cycles);
    std::vector<std::pair<ConstraintForm, int>> forms;
    for (int n : hyperplanes) forms.emplace_back(ConstraintForm::linear, n);
    forms.emplace_back(ConstraintForm::nonlinear, 0);
    for (const auto& [form, n] : forms) {
      const std::size_t first = rows.size();
      for (const std::string& solver : solvers) {
        if (form == ConstraintForm::nonlinear && !nonlinear[solver]) continue;
        Row row{solver, file, to_string(form), n, {}, {}, {}, 0, 0, 0, 0};
        std::cerr << "vfkit bench: " << solver << " " << to_string(form)
                  << (n ? " N=" + std::to_string(n) : "") << "\n";
        replay(variant(assembly, solver, form, n), registry, rec, row);
        rows.push_back(std::move(row));
      }
      if (rows.size() > first) fill_gaps(rows, first);
    }
  }
  return rows;
}

// The dumps named on the command line; a folder stands for its *.json files in name order,
// except *.expect.json (the reference answers that sit beside a standard set's dumps).
std::vector<std::string> dump_files(const Args& args) {
  std::vector<std::string> files;
  for (const std::string& arg : args.positional) {
    if (!std::filesystem::is_directory(arg)) {
      files.push_back(arg);
      continue;
    }
    std::vector<std::string> found;
    for (const auto& entry : std::filesystem::directory_iterator(arg)) {
      const std::string name = entry.path().filename().string();
      const bool reference =
          name.size() > 12 && name.compare(name.size() - 12, 12, ".expect.json") == 0;
      if (entry.is_regular_file() && entry.path().extension() == ".json" && !reference)
        found.push_back(entry.path().string());
    }
    if (found.empty()) throw InputError("", "folder '" + arg + "' holds no *.json dumps");
    std::sort(found.begin(), found.end());
    files.insert(files.end(), found.begin(), found.end());
  }
  return files;
}

// One row per dump and solver (the dump's gap is to the best exact answer among the solvers
// on that dump), then one pooled row per solver over every dump.
std::vector<Row> bench_dumps(const Args& args, const PluginRegistry& registry,
                             const std::vector<std::string>& solvers) {
  const std::vector<std::string> files = dump_files(args);
  std::vector<Problem> problems;
  for (const std::string& file : files) problems.push_back(load_problem(file));
  std::vector<Row> rows;
  for (std::size_t d = 0; d < problems.size(); ++d) {
    const Problem& p = problems[d];
    const std::size_t first = rows.size();
    for (const std::string& solver_name : solvers) {
      Row row{solver_name, files[d], "dump", 0, {}, {}, {}, 0, 0, 0, 0};
      PluginPtr<Solver> solver = registry.create_solver(solver_name, Json::object(), {});
      solver->configure(p.shape);
      // Cold solves, repeated to see past timer resolution: the median of 11.
      std::vector<double> times;
      SolveInfo info;
      VectorX x(p.shape.n());
      for (int r = 0; r < 11; ++r) {
        x.setZero();
        solver->reset();
        info = solver->solve(p, x);
        times.push_back(info.solve_time_us);
      }
      row.times_us.push_back(percentile(times, 0.5));
      row.iterations_sum += info.iterations;
      if (info.status != SolverStatus::optimal) {
        ++row.failures;
        row.objectives.push_back(std::nan(""));
        row.violations.push_back(std::nan(""));
      } else {
        row.objectives.push_back(info.objective);
        row.violations.push_back(p.linear_violation(x));
        row.max_violation = std::max(row.max_violation, p.linear_violation(x));
      }
      rows.push_back(std::move(row));
    }
    fill_gaps(rows, first);
  }
  if (problems.size() > 1) {
    const std::string pooled = "all " + std::to_string(problems.size()) + " dumps";
    for (std::size_t s = 0; s < solvers.size(); ++s) {
      Row sum{solvers[s], pooled, "dump", 0, {}, {}, {}, 0, 0, 0, 0};
      for (std::size_t d = 0; d < problems.size(); ++d) {
        const Row& r = rows[d * solvers.size() + s];
        sum.times_us.insert(sum.times_us.end(), r.times_us.begin(), r.times_us.end());
        sum.objectives.insert(sum.objectives.end(), r.objectives.begin(), r.objectives.end());
        sum.violations.insert(sum.violations.end(), r.violations.begin(), r.violations.end());
        sum.iterations_sum += r.iterations_sum;
        sum.failures += r.failures;
        sum.max_violation = std::max(sum.max_violation, r.max_violation);
        sum.objective_gap = std::max(sum.objective_gap, r.objective_gap);
      }
      rows.push_back(std::move(sum));
    }
  }
  return rows;
}

int run(const Args& args) {
  if (args.positional.empty()) usage_error("bench", "expected at least one FILE");
  PluginRegistry registry;
  const bool dumps = args.has("qp");
  std::vector<std::string> solvers;
  if (auto text = args.value("solvers")) {
    solvers = split(*text);
  } else {
    for (const PluginInfo& info : registry.plugins()) {
      if (info.kind == PluginKind::solver) solvers.push_back(info.name);
    }
  }
  if (solvers.empty()) throw InputError("--solvers", "no solver plugins to benchmark");
  for (const std::string& s : solvers) {
    try {
      registry.find(PluginKind::solver, s);
    } catch (const InputError& e) {
      throw e.within("--solvers");
    }
  }
  std::vector<Row> rows =
      dumps ? bench_dumps(args, registry, solvers) : bench_fixtures(args, registry, solvers);
  print_table(rows);
  Json list = Json::array();
  for (const Row& r : rows) list.push_back(row_json(r));
  if (auto out = args.value("json")) {
    std::ofstream file(*out);
    if (!file) throw InputError("--json", "cannot write '" + *out + "'");
    file << Json{{"rows", list}}.dump(2) << '\n';
  }
  if (auto plot = args.value("plot")) {
    const std::string data = *plot + ".json";
    std::ofstream(data) << Json{{"rows", list}}.dump() << '\n';
    if (run_python_script("plot_bench.py", {data, *plot}) != 0) {
      std::cerr << "vfkit bench: --plot: the plotting script failed\n";
      return kExitFailure;
    }
  }
  return kExitOk;
}

const bool registered = register_command({
    "bench",
    "benchmark solvers and forms on the same recorded cycles (Table III)",
    "usage: vfkit bench FIXTURE.json... [--solvers LIST] [--hyperplanes LIST] [--cycles N]\n"
    "                   [--json OUT] [--plot OUT.png]\n"
    "       vfkit bench --qp DUMP.json|FOLDER... [--solvers LIST] [--json OUT]\n\n"
    "Runs each fixture's scenario once with its own solver and records q and the user's\n"
    "wrench per cycle (at most --cycles, default 1000), then replays exactly those cycles\n"
    "through every solver (default: all solver plugins) in the linear form with each N of\n"
    "--hyperplanes (default 4,8,16,32) and in the nonlinear form (solvers that support it).\n"
    "Prints one row per solver, form and N: solve time median / p99 / max (us), mean\n"
    "iterations, failures, the worst relative objective gap to the best exact solution on the "
    "same\n"
    "cycles, and the worst violation (m or rad) of the exact (nonlinear) constraint on the\n"
    "linearised state. --qp solves QP dumps (`vfkit step --dump-qp`, or a folder of them such as\n"
    "tests/data/maros_meszaros: its *.json except *.expect.json) instead, cold, each solve\n"
    "repeated 11 times (median): one row per dump and solver (gap to the best exact answer on\n"
    "that dump), then one pooled row per solver over all dumps.\n\n"
    "example: vfkit bench configs/port_and_path_soft_linear.json --solvers qp,lsi,sqp\n"
    "         --hyperplanes 4,8,16,32 --cycles 500 --json table3.json\n",
    {"solvers", "hyperplanes", "cycles", "json", "plot"},
    {"qp"},
    &run,
});

}  // namespace
}  // namespace vfkit::cli
