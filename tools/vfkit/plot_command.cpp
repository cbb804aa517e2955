// vfkit plot: the figures of a `vfkit run` output folder (tools/plot_run.py).

#include <filesystem>

#include <vfkit/sdk/errors.h>

#include "cli.h"

namespace vfkit::cli {

int plot_run(const std::filesystem::path& run_dir, const std::filesystem::path& out) {
  std::error_code ec;
  if (!std::filesystem::is_directory(run_dir, ec)) {
    throw InputError("", "not a folder (expected the output folder of `vfkit run`)")
        .in_file(run_dir.string());
  }
  for (const char* name : {"trace.csv", "summary.json"}) {
    if (!std::filesystem::is_regular_file(run_dir / name, ec)) {
      throw InputError("",
                       std::string("no ") + name + " (expected the output folder of `vfkit run`)")
          .in_file(run_dir.string());
    }
  }
  const int status = run_python_script("plot_run.py", {run_dir.string(), "--out", out.string()});
  if (status == kExitOk || status == kExitBadInput) return status;
  return kExitFailure;
}

namespace {

int run(const Args& args) {
  if (args.positional.size() != 1) usage_error("plot", "expected exactly one RUN_DIR");
  const std::filesystem::path run_dir = args.positional[0];
  const std::filesystem::path out =
      args.value("out") ? std::filesystem::path(*args.value("out")) : run_dir;
  return plot_run(run_dir, out);
}

const bool registered = register_command({
    "plot",
    "draw the figures of a `vfkit run` output folder (PNG, matplotlib)",
    "usage: vfkit plot RUN_DIR [--out DIR]\n\n"
    "Draws the run in RUN_DIR (trace.csv, summary.json and assembly.json, as `vfkit run`\n"
    "writes them) into DIR (default RUN_DIR), labelled from the run's own fixture file:\n"
    "  trajectories.png  every task frame's path against every fixture's geometry (points,\n"
    "                    ports, lines, planes, curves; preferred and limit radii), base\n"
    "                    frame, x-y, x-z and y-z projections\n"
    "  errors.png        each constrained fixture's true error against time, with its\n"
    "                    preferred, limit and enforced boundaries (when it has any)\n"
    "  objective.png     the objective and each fixture's objective and slack cost\n"
    "  solve_time.png    the solve time and iterations per cycle\n"
    "Prints the files written. Runs tools/plot_run.py (installed in share/vfkit) with\n"
    "Debian's " VFKIT_PYTHON
    " (python3-matplotlib). Exit status: 0 written, 2 not a run folder,\n"
    "1 the plotting failed.\n\n"
    "example: vfkit run configs/examples/port.json --out build/port_run\n"
    "         vfkit plot build/port_run\n",
    {"out"},
    {},
    &run,
});

}  // namespace
}  // namespace vfkit::cli
