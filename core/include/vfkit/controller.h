#pragma once
/// @file controller.h
/// One control cycle, Steps 1-4 of Section III-A of the paper: read q and the user input,
/// update the task frames, assemble problem (4), solve it, return dq and a status.

#include <memory>
#include <string>
#include <vector>

#include "vfkit/assembly.h"
#include "vfkit/fixture_layout.h"
#include "vfkit/fixture_pose.h"
#include "vfkit/plugin_registry.h"
#include "vfkit/sdk/problem.h"
#include "vfkit/sdk/solver.h"
#include "vfkit/sdk/task_frame.h"

namespace vfkit {

/// Outcome of a cycle. Anything but `ok` means dq = 0 was commanded (hold position).
enum class CycleStatus {
  ok,                ///< dq solves the problem and satisfies every hard constraint and bound
  invalid_input,     ///< q or the user wrench has the wrong size or a non-finite value
  kinematics_error,  ///< the robot or a task frame gave a non-finite pose or Jacobian
  primitive_error,   ///< a primitive could not compute its geometry (see culprit)
  infeasible,        ///< no dq satisfies the hard constraints and bounds
  solver_failure,    ///< the solver failed, stalled or ran out of iterations or time
  unsafe_solution,   ///< the solver's dq violates a hard constraint or bound beyond tolerance
};
/// The status as the word printed by `vfkit step` ("ok", "infeasible", ...).
const char* to_string(CycleStatus status) noexcept;

/// Per-fixture report of the last cycle.
struct FixtureReport {
  double nominal_error = 0.0;  ///< Table I's nominal error at q (region units)
  double error_after = 0.0;    ///< ||e|| (or e) on the linearised state after dq
  /// error_after minus the limit as written. <= 0 on an ok cycle, but for a linear fixture
  /// with `polytope: circumscribed`, whose corners reach past the limit.
  double constraint = 0.0;
  /// ||e|| (or e) on the robot's true kinematics at q + dq: at most the enforced limit less the
  /// fixture's registration margin, plus its tolerance, on an ok cycle (docs/safety.md). 0 if
  /// unconstrained.
  double true_error = 0.0;
  double slack = 0.0;       ///< largest slack used (region units, both forms)
  double objective = 0.0;   ///< w_i ||rows dx - target||^2 after dq
  double slack_cost = 0.0;  ///< w_s^2 ||s||^2
  /// The band's stiffness K (N/m, or N m/rad for an angle): `constraint.stiffness`, or what
  /// the slack weight amounts to at this period and admittance; 0 for a hard fixture or when
  /// no objective follows the user's input.
  double stiffness = 0.0;
  /// K x slack (N, or N m): the spring force the band opposes along its normal.
  double spring_force = 0.0;
  /// That force as the wrench [F (N); T (N m)] it applies to the user's hand, input-frame axes
  /// (the least-squares wrench whose joint torques equal the spring's); zero outside the band.
  Vector6 feedback_wrench = Vector6::Zero();
};

/// Report of one cycle.
struct CycleResult {
  CycleStatus status = CycleStatus::invalid_input;
  SolveInfo solve;
  int culprit = -1;         ///< index of the fixture at fault, or -1
  const char* reason = "";  ///< static text saying why (never allocated)
  double objective = 0.0;   ///< objective of (4) at the commanded dq
  double violation = 0.0;   ///< worst hard-constraint/bound violation of the solver's dq
  /// Re-solves made because the true kinematics at q + dq passed a forbidden boundary.
  int corrections = 0;
  /// The fraction of the solved step that was commanded (1: all of it; < 1: shortened so that
  /// every forbidden boundary holds on the true kinematics).
  double step_scale = 1.0;
  /// The wrench the controller applies to the user's hand [F (N); T (N m)], input-frame axes:
  /// the achieved increment less the commanded one, through the admittance, (dx - dx_d) / (k T),
  /// for the parts an objective follows (the others are 0). It points back at the user: a held
  /// cycle gives minus the (bounded) push. A teleoperation master renders it as force; in a
  /// band it follows the band's stiffness. Zero if the cycle stopped before Step 1.
  Vector6 feedback_wrench = Vector6::Zero();
};

/// The configuration a controller starts from: `q0` as the file writes it (RobotSpec::q0), or,
/// when it is empty, zeros clamped into the robot's joint limits. A `q0` of another length than
/// the robot's dof is taken as empty here; the Controller refuses it.
VectorX initial_configuration(const Robot& robot, const std::vector<double>& q0);

/// The controller of one fixture assembly. Built once (loads plugins, sizes everything, may
/// throw InputError); step() is real-time safe: noexcept, no heap allocation, no logging.
class Controller {
 public:
  /// Builds the controller. Throws InputError with the assembly's file and JSON path.
  Controller(const Assembly& assembly, const PluginRegistry& registry);
  ~Controller();
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  /// One cycle. `q` (dof), `wrench_input` ([F; T] in the input frame). Writes dq (dof):
  /// the command, or zero if the status is not ok.
  CycleResult step(const Eigen::Ref<const VectorX>& q, const Vector6& wrench_input,
                   Eigen::Ref<VectorX> dq) noexcept;

  /// Degrees of freedom of the robot: the length of q and dq.
  int dof() const noexcept;
  /// The robot plugin object.
  const Robot& robot() const noexcept;
  /// The assembly the controller was built from.
  const Assembly& assembly() const noexcept;
  /// The initial configuration: the assembly's q0 (zeros if absent) within the joint limits.
  const VectorX& initial_configuration() const noexcept;
  /// Throws InputError (path `robot.q0`, with the file) if a constrained fixture's true error
  /// at the initial configuration is beyond its forbidden boundary (the enforced limit plus
  /// the fixture's tolerance): every cycle from there would hold or fail. Not real-time.
  void check_initial_configuration();
  /// The problem of the last cycle (valid after step()).
  const Problem& problem() const noexcept;
  /// The commanded x = [dq; s] of the last cycle: step_scale times the solution of problem().
  /// A shortened step (step_scale < 1) satisfies problem()'s rows only where dq = 0 does;
  /// from a start past a face it moves back less far than the row asks.
  const VectorX& solution() const noexcept;
  /// Step 1 of the last cycle: the user's wrench in base axes and the desired increment dx_d
  /// of the input frame, as the primitives saw them; zero before the first cycle and when the
  /// cycle stopped before Step 1 (invalid input, kinematics error).
  const UserCommand& user_command() const noexcept;
  /// One report per fixture (assembly order) of the last cycle.
  const std::vector<FixtureReport>& fixture_reports() const noexcept;
  /// The state of task frame `index` (assembly order) after the last step.
  const FrameState& frame_state(int index) const noexcept;
  /// Index of the task frame `name`. Throws InputError for an unknown name.
  int frame_index(const std::string& name) const;
  /// The layout of fixture `index` (assembly order): its rows, levels and enforced region.
  const FixtureLayout& fixture_layout(int index) const noexcept;
  /// The band stiffness of fixture `index` (N/m or N m/rad; FixtureReport::stiffness).
  double fixture_stiffness(int index) const noexcept;
  /// Moves fixture `index`'s geometry to `pose` (X_base_fixture and the registration margin,
  /// fixture_pose.h) from the next step on. On a closest_point frame the frame's target (the
  /// port) moves with it, X_base_fixture times the file's target, for every fixture on that
  /// frame. Real-time safe: noexcept, no allocation. Returns false and changes nothing for an
  /// unknown index.
  bool set_fixture_pose(int index, const FixturePose& pose) noexcept;
  /// The pose of fixture `index` (identity, margin 0, unless set).
  const FixturePose& fixture_pose(int index) const noexcept;
  /// The solver, to benchmark or reset it.
  Solver& solver() noexcept;
  /// Forgets the warm start (the next cycle solves cold).
  void reset() noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vfkit
