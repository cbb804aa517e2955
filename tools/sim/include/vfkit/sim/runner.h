#pragma once
/// @file runner.h
/// Closed-loop simulation of a fixture assembly driven by a scripted user (`vfkit run`, the
/// paper's experiments of Section IV-V). The robot is purely kinematic: each cycle the
/// controller computes dq from q and the user's wrench, and the simulation integrates
/// q <- q + dq exactly, with no dynamics.
///
/// The user is the assembly's `scenario` object (docs/experiments.md):
///
/// @code
/// "scenario": {
///   "description": "a gradually increasing force normal to the path",
///   "duration": 4.0,                      // simulated time (s), > 0
///   "tolerance": 1e-6,                    // allowed excess over a hard boundary (m or rad)
///   "force": {"profile": "ramp",          // constant | ramp | piecewise | samples
///             "from": [0, 0, 0, 0, 0, 0], // [Fx Fy Fz Tx Ty Tz] in the input frame (N, N m)
///             "to":   [2, 0, 0, 0, 0, 0],
///             "start": 0.0, "end": 4.0}   // ramp window (s); held constant outside it
/// }
/// @endcode
///
/// Every profile is a piecewise-linear function of time through knots (t_k, w_k), held
/// constant before the first and after the last knot:
///  - constant:  `wrench`                       one knot;
///  - ramp:      `from`, `to`, `start`, `end`   two knots (start, from), (end, to);
///  - piecewise: `points` [{time, wrench}...]   strictly increasing times;
///  - samples:   `file`                         CSV rows `time,Fx,Fy,Fz[,Tx,Ty,Tz]` (relative
///                                              to the assembly's folder; an optional header
///                                              row, `#` comments).
///
/// The true error of every constrained fixture is measured after each step on the robot's
/// forward kinematics at the new q, by a separate evaluator (FixtureErrors, fixture_errors.h:
/// its own robot, task frames and primitive instances, so the controller's warm-start state is
/// never touched): the primitive's update() on the new frame state, then error(0), the nominal
/// error of Table I.

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "vfkit/assembly.h"
#include "vfkit/controller.h"
#include "vfkit/plugin_registry.h"

namespace vfkit {

/// One knot of a force profile.
struct ForceKnot {
  double time = 0.0;                 ///< s from the start of the run
  Vector6 wrench = Vector6::Zero();  ///< [F; T] in the input frame (N, N m)
};

/// The user's wrench over time: linear between knots, constant outside them.
class ForceProfile {
 public:
  ForceProfile() = default;
  /// `knots` must be non-empty with strictly increasing times (checked by parse_scenario).
  explicit ForceProfile(std::vector<ForceKnot> knots);
  /// The wrench at time t (s). Real-time safe.
  Vector6 at(double t) const noexcept;
  const std::vector<ForceKnot>& knots() const noexcept { return knots_; }

 private:
  std::vector<ForceKnot> knots_;
};

/// The simulated user and the run's settings, read from the assembly's `scenario` section.
struct Scenario {
  std::string description;
  std::string profile;      ///< constant, ramp, piecewise or samples
  double duration = 0.0;    ///< simulated time (s)
  double tolerance = 1e-6;  ///< excess over a hard boundary still counted as respected (m, rad)
  ForceProfile force;
  std::filesystem::path samples_file;  ///< the samples profile's file, resolved
};

/// The top-level key of an assembly file that holds the scenario. Loading this library
/// registers it (register_assembly_section), so load_assembly keeps it in
/// Assembly::sections.
inline constexpr const char* kScenarioKey = "scenario";

/// The assembly's scenario section as the file writes it; null if the file has none.
const Json& scenario_section(const Assembly& assembly) noexcept;

/// Reads the assembly's scenario. `duration_override` > 0 replaces the file's duration (and
/// makes it optional). Throws InputError naming the file and the JSON path
/// (`port.json: scenario.force.profile: expected one of: ...`).
Scenario parse_scenario(const Assembly& assembly, double duration_override = 0.0);

/// Per-cycle records, preallocated for the whole run: one row per cycle, named columns
/// (docs/experiments.md lists them), plus the cycle status.
class Trace {
 public:
  const std::vector<std::string>& columns() const noexcept { return columns_; }
  int rows() const noexcept { return rows_; }
  int cols() const noexcept { return static_cast<int>(columns_.size()); }
  /// Index of column `name`; throws InputError (path `trace`) listing the columns if unknown.
  int column(std::string_view name) const;
  bool has_column(std::string_view name) const noexcept;
  double at(int row, int col) const noexcept {
    return data_[static_cast<std::size_t>(row) * columns_.size() + static_cast<std::size_t>(col)];
  }
  /// A copy of one column over all rows.
  std::vector<double> values(std::string_view name) const;
  CycleStatus status(int row) const noexcept { return status_[static_cast<std::size_t>(row)]; }
  /// Writes the header row and one line per cycle (status by name, numbers with 17
  /// significant digits, NaN as `nan`).
  void write_csv(std::ostream& out) const;

 private:
  friend class Runner;
  std::vector<std::string> columns_;
  std::vector<double> data_;
  std::vector<CycleStatus> status_;
  int rows_ = 0;
};

/// What a run established, per constrained fixture.
struct FixtureSummary {
  std::string name;
  std::string primitive;
  std::string form;     ///< linear or nonlinear
  int hyperplanes = 0;  ///< linear form: N
  bool soft = false;
  double preferred = 0.0;       ///< radius of the preferred region (region units)
  double limit = 0.0;           ///< radius of the forbidden boundary
  double enforced = 0.0;        ///< the farthest the enforced region reaches (its outer radius):
                                ///< the limit, but for a circumscribed polytope (fixture_layout.h)
  double enforced_inner = 0.0;  ///< the radius of the ball inside the enforced region
  std::string polytope;         ///< linear form: inscribed or circumscribed
  /// Excess over `enforced` still counted as respected: the larger of the scenario's
  /// tolerance and the fixture's own (region units).
  double tolerance = 0.0;
  double max_error = 0.0;   ///< largest true error over the run (region units)
  double max_excess = 0.0;  ///< largest true error minus `enforced` (<= tolerance: respected)
  int cycles_beyond_preferred = 0;
  int cycles_beyond_limit = 0;     ///< true error > limit + tolerance (the exact region)
  int cycles_beyond_enforced = 0;  ///< true error > enforced + tolerance: a hard violation
};

/// Summary statistics of a run.
struct RunSummary {
  int cycles = 0;
  double simulated_time = 0.0;  ///< s
  int failures = 0;             ///< cycles whose status was not ok
  /// Cycles after which a hard boundary was crossed on the true kinematics beyond the
  /// tolerance: a fixture's enforced forbidden boundary, or a joint limit.
  int hard_violations = 0;
  double worst_violation = 0.0;  ///< the largest such excess (m or rad), 0 if none
  int joint_limit_violations = 0;
  double solve_time_median_us = 0.0, solve_time_p99_us = 0.0, solve_time_max_us = 0.0;
  double solve_time_mean_us = 0.0;
  int max_iterations = 0;
  std::vector<int> status_counts;  ///< indexed by CycleStatus
  /// The first cycle whose status was not ok (-1 if none), with its status, reason and the
  /// fixture it named (empty if none).
  int first_failure_cycle = -1;
  CycleStatus first_failure_status = CycleStatus::ok;
  std::string first_failure_reason;
  std::string first_failure_culprit;
  double first_failure_violation = 0.0;  ///< its CycleResult::violation (m or rad)
  std::vector<FixtureSummary> fixtures;
  Json to_json() const;
};

/// Progress of a run, for a progress line.
struct RunProgress {
  int cycle = 0;                ///< cycles done
  int cycles = 0;               ///< cycles in the run
  double time = 0.0;            ///< simulated s
  double worst_solve_us = 0.0;  ///< worst solve time so far
  int failures = 0;
};

/// The closed loop of one assembly and its scenario.
class Runner {
 public:
  /// Parses the scenario (before anything else, so a bad scenario fails first), builds the
  /// controller and the evaluator and checks that the trace fits (every check `vfkit run`
  /// makes before its loop; `vfkit validate` builds a Runner for them). Throws InputError.
  Runner(const Assembly& assembly, const PluginRegistry& registry, double duration_override = 0.0);
  ~Runner();
  Runner(const Runner&) = delete;
  Runner& operator=(const Runner&) = delete;

  const Scenario& scenario() const noexcept;
  Controller& controller() noexcept;
  /// Number of cycles of the run: ceil(duration / period).
  int cycles() const noexcept;

  /// Runs the loop from the assembly's initial configuration (the controller is reset first).
  /// `progress`, if set, is called about every `progress_interval_s` of wall time and once at
  /// the end (outside the timed solve). The first call allocates the trace, before the loop;
  /// the loop itself, and every later call, allocates nothing.
  const Trace& run(const std::function<void(const RunProgress&)>& progress = {},
                   double progress_interval_s = 1.0);
  const Trace& trace() const noexcept;
  RunSummary summary() const;
  /// The final configuration.
  const VectorX& configuration() const noexcept;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace vfkit
