#pragma once
/// @file fixture_errors.h
/// The true geometric error of each fixture of an assembly at a joint configuration, measured
/// on the robot's forward kinematics: what `vfkit run` records after every step and checks
/// against each fixture's boundary, and what a test or an embedding simulation needs to judge
/// a controller from outside.
///
/// The evaluator owns its own robot, task frames and primitive instances, built from the
/// assembly with the same plugins as the controller, so it never touches a controller's
/// warm-start or geometry state. The error is the primitive's nominal error of Table I:
/// update() on the frame state at q, then error(0); its norm for the regions (point, line,
/// direction), the signed value for a half-space.

#include <memory>
#include <span>
#include <vector>

#include "vfkit/assembly.h"
#include "vfkit/fixture_layout.h"
#include "vfkit/fixture_pose.h"
#include "vfkit/plugin_registry.h"
#include "vfkit/sdk/primitive.h"
#include "vfkit/sdk/task_frame.h"

namespace vfkit {

class FixtureErrors {
 public:
  /// Loads the robot and the constrained fixtures' primitives. Throws InputError (a parameter
  /// path, without the file) or PluginError.
  FixtureErrors(const Assembly& assembly, const PluginRegistry& registry);
  ~FixtureErrors();
  FixtureErrors(const FixtureErrors&) = delete;
  FixtureErrors& operator=(const FixtureErrors&) = delete;

  /// Number of fixtures of the assembly (constrained or not).
  int size() const noexcept;
  /// True if fixture `index` has a constraint (an error to measure).
  bool constrained(int index) const noexcept;
  /// The error shape of a constrained fixture's primitive (ErrorShape::none if unconstrained).
  ErrorShape shape(int index) const noexcept;
  /// The farthest the fixture's constraint lets the error go (region units): the outer radius
  /// of the enforced limit (fixture_layout.h), the limit itself but for a circumscribed
  /// polytope. 0 for an unconstrained fixture.
  double enforced(int index) const noexcept;
  /// The layout of fixture `index` (form none if unconstrained).
  const FixtureLayout& layout(int index) const noexcept;

  /// Writes the error of each fixture at q into `errors` (size(); NaN where the fixture is
  /// unconstrained or its primitive cannot compute its geometry). Returns false, with every
  /// error NaN, if the robot or a task frame fails at q. Real-time safe: noexcept, no
  /// allocation.
  bool evaluate(const Eigen::Ref<const VectorX>& q, std::span<double> errors) noexcept;
  /// The state of task frame `index` (assembly order) at the q of the last evaluate().
  const FrameState& frame_state(int index) const noexcept;
  /// The error of constrained fixture `index` at the q of the last evaluate() and its
  /// derivative with respect to the frame's motion dx = [dp; dw] (the primitive's error(0)):
  /// its linearisation, in the fixture's frame if it moved. Zero if the fixture is
  /// unconstrained or its primitive failed there.
  const ErrorValue& linearisation(int index) const noexcept;
  /// The robot, at the q of the last evaluate().
  const Robot& robot() const noexcept;
  /// The linearisation of constrained fixture `index` (as linearisation()) for its frame at
  /// `state`, any state, not only one the robot reaches: what `vfkit view` follows to trace
  /// where a fixture's error vanishes. Returns false if the fixture is unconstrained or its
  /// primitive cannot compute its geometry there. The fixture's geometry then stays that of
  /// `state` until the next evaluate(). Real-time safe.
  bool linearise_at(int index, const FrameState& state, ErrorValue& value) noexcept;
  /// Measures fixture `index` in its moved geometry (fixture_pose.h) from now on. Real-time
  /// safe. The caller (Controller::set_fixture_pose) has checked the index.
  void set_pose(int index, const FixturePose& pose) noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vfkit
