// vfkit run: the closed loop of a fixture assembly driven by its scenario's simulated user,
// writing trace.csv, summary.json and a copy of the fixture file (docs/experiments.md).

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <spdlog/spdlog.h>

#include <vfkit/sim/runner.h>

#include "cli.h"

namespace vfkit::cli {
namespace {

// The files `vfkit run` and `vfkit plot` write into a run folder.
constexpr const char* kRunFiles[] = {"trace.csv",        "summary.json", "assembly.json",
                                     "trajectories.png", "errors.png",   "objective.png",
                                     "solve_time.png"};

// A run never mixes its files with another run's: an existing folder must be empty, or
// --force given (the files of a previous run are then removed first, except `input`, the
// fixture file being run, when it is that folder's own assembly.json).
void prepare_output(const std::filesystem::path& out, bool force,
                    const std::filesystem::path& input) {
  std::error_code ec;
  if (std::filesystem::exists(out, ec)) {
    if (!std::filesystem::is_directory(out, ec)) {
      throw InputError("--out", "'" + out.string() + "' exists and is not a folder");
    }
    if (!std::filesystem::is_empty(out, ec)) {
      if (!force) {
        throw InputError("--out", "'" + out.string() +
                                      "' exists and is not empty; give another folder, or "
                                      "--force to replace the run in it");
      }
      for (const char* name : kRunFiles) {
        if (!std::filesystem::equivalent(out / name, input, ec)) {
          std::filesystem::remove(out / name, ec);
        }
      }
    }
  }
  std::filesystem::create_directories(out, ec);
  if (ec) throw InputError("--out", "cannot create '" + out.string() + "': " + ec.message());
}

int run(const Args& args) {
  if (args.positional.size() != 1) usage_error("run", "expected exactly one FILE");
  const std::filesystem::path file = args.positional[0];
  double duration = 0.0;
  if (auto text = args.value("duration")) {
    duration = parse_numbers("duration", *text, 1)[0];
    if (!(duration > 0.0)) {
      throw InputError("--duration", "expected a positive number of seconds, got " + *text);
    }
  }
  const std::filesystem::path out = args.value("out")
                                        ? std::filesystem::path(*args.value("out"))
                                        : std::filesystem::path(file.stem().string() + "_run");
  const bool quiet = args.has("quiet");

  PluginRegistry registry;
  const Assembly assembly = load_assembly(file);
  Runner runner(assembly, registry, duration);
  log_plugins(registry, assembly);
  prepare_output(out, args.has("force"), file);

  if (!quiet) {
    std::fprintf(stderr, "vfkit run: %s, %d cycles (%.3f s at %.4g s), profile %s\n",
                 file.string().c_str(), runner.cycles(), runner.scenario().duration,
                 runner.controller().assembly().period, runner.scenario().profile.c_str());
  }
  const Trace& trace = runner.run(
      quiet ? std::function<void(const RunProgress&)>{}
            : [](const RunProgress& p) {
                std::fprintf(stderr,
                             "  %7d / %d cycles, t = %.3f s, worst solve %.1f us, failures %d\n",
                             p.cycle, p.cycles, p.time, p.worst_solve_us, p.failures);
              },
      1.0);

  const std::filesystem::path trace_file = out / "trace.csv";
  const std::filesystem::path summary_file = out / "summary.json";
  // The fixture file as it was read: `vfkit plot` labels the figures from it. Relative paths
  // in it (robot files, force samples) resolve against the original's folder, `assembly`.
  const std::filesystem::path assembly_file = out / "assembly.json";
  std::error_code ec;
  if (!std::filesystem::equivalent(file, assembly_file, ec)) {
    std::filesystem::copy_file(file, assembly_file,
                               std::filesystem::copy_options::overwrite_existing, ec);
  }
  if (ec) {
    throw InputError("--out", "cannot write '" + assembly_file.string() + "': " + ec.message());
  }
  {
    std::ofstream csv(trace_file);
    if (!csv) throw InputError("--out", "cannot write '" + trace_file.string() + "'");
    trace.write_csv(csv);
  }
  const RunSummary summary = runner.summary();
  Json j = summary.to_json();
  j["assembly"] = file.string();
  j["scenario"] = {{"description", runner.scenario().description},
                   {"profile", runner.scenario().profile},
                   {"duration_s", runner.scenario().duration},
                   {"tolerance", runner.scenario().tolerance}};
  j["period_s"] = runner.controller().assembly().period;
  j["solver"] = runner.controller().assembly().solver.plugin;
  j["files"] = {{"trace", trace_file.string()},
                {"summary", summary_file.string()},
                {"assembly", assembly_file.string()}};
  {
    std::ofstream js(summary_file);
    if (!js) throw InputError("--out", "cannot write '" + summary_file.string() + "'");
    js << j.dump(2) << '\n';
  }
  if (!quiet) {
    std::fprintf(stderr,
                 "vfkit run: %d cycles, %d failures, %d hard violations, solve median %.1f us, "
                 "p99 %.1f us, max %.1f us; wrote %s\n",
                 summary.cycles, summary.failures, summary.hard_violations,
                 summary.solve_time_median_us, summary.solve_time_p99_us, summary.solve_time_max_us,
                 out.string().c_str());
    if (summary.first_failure_cycle >= 0) {
      std::string counts;
      for (std::size_t k = 0; k < summary.status_counts.size(); ++k) {
        if (summary.status_counts[k] == 0) continue;
        counts += (counts.empty() ? "" : ", ") + std::to_string(summary.status_counts[k]) + " " +
                  to_string(static_cast<CycleStatus>(k));
      }
      std::fprintf(stderr, "  cycles by status: %s\n", counts.c_str());
      std::fprintf(stderr, "  first failure: cycle %d, %s%s%s: %s (violation %.3g)\n",
                   summary.first_failure_cycle, to_string(summary.first_failure_status),
                   summary.first_failure_culprit.empty() ? "" : ", fixture ",
                   summary.first_failure_culprit.c_str(), summary.first_failure_reason.c_str(),
                   summary.first_failure_violation);
    }
  }
  spdlog::debug("wrote {}, {} and {}", trace_file.string(), summary_file.string(),
                assembly_file.string());
  const int status = summary.failures == 0 && summary.hard_violations == 0 ? kExitOk : kExitFailure;
  if (args.has("plot")) {
    const int plotted = plot_run(out, out);
    if (plotted != kExitOk) return plotted;
  }
  return status;
}

const bool registered = register_command({
    "run",
    "close the loop on a simulated user (the assembly's scenario); write trace and summary",
    "usage: vfkit run FILE [--out DIR] [--force] [--duration S] [--plot] [--quiet]\n\n"
    "Simulates fixture assembly FILE in closed loop: each cycle the controller computes dq\n"
    "from q and the scenario's user wrench (in the input frame), and q <- q + dq exactly (a\n"
    "kinematic robot, no dynamics). The true error of every constrained fixture is measured\n"
    "on the robot's forward kinematics after each step.\n\n"
    "Writes DIR/trace.csv (one row per cycle; columns in docs/experiments.md),\n"
    "DIR/summary.json (cycles, failures, hard_violations, solve_time_us median/p99/max,\n"
    "per fixture max_error and regions, files) and DIR/assembly.json (a copy of FILE).\n"
    "DIR defaults to <FILE stem>_run; an existing DIR must be empty unless --force, which\n"
    "replaces the run in it. --duration overrides the scenario's duration (s). --plot\n"
    "then draws the figures into DIR (the same as `vfkit plot DIR`). Progress goes to\n"
    "stderr unless --quiet.\n"
    "Exit status: 0 if every cycle succeeded and no hard boundary was crossed, 1 otherwise,\n"
    "2 for bad input (the scenario is checked before the loop starts).\n\n"
    "example: vfkit run configs/port_and_path.json --out build/demo --plot\n",
    {"out", "duration"},
    {"quiet", "force", "plot"},
    &run,
});

}  // namespace
}  // namespace vfkit::cli
