#pragma once
/// @file primitive.h
/// Task primitives (Table I of the paper): each contributes objective rows and one error
/// vector e on its task frame, from which the core builds both constraint forms.
///
/// A primitive is written in the task space of its frame: every row and gradient it gives is
/// over the task increment dx = [dp; dw] (6-vector, base frame), and the core maps it to
/// joint space with the frame's Jacobian (dx = J dq). This keeps primitives independent of
/// the robot.
///
/// The constraint is a bound on an error vector e(dx) of dimension 1, 2 or 3 (the shape):
///  - halfspace (dim 1):  e <= r                         (stay above a plane)
///  - polygon   (dim 2):  ||e|| <= r, e in a plane        (move along / rotate around a line)
///  - sphere    (dim 3):  ||e|| <= r                      (stay on a point, maintain a direction)
/// where r is the radius of a region of the fixture (preferred or limit). The core builds
///  - the nonlinear form: 0.5 ||e(dx)||^2 <= 0.5 r^2 (halfspace: e(dx) <= r) with the
///    gradient e' de/ddx J, exactly Table II's shape;
///  - the linear form: N hyperplanes n_k' (e(0) + de/ddx(0) dx) <= r circumscribing the
///    region (polygon of N edges, polyhedron of N faces, or the exact half-space).
/// and the slack variables of soft fixtures (see docs/primitives.md).

#include "vfkit/sdk/task_frame.h"
#include "vfkit/sdk/types.h"

namespace vfkit {

/// The geometry of a primitive's tolerance region, hence the size of its error vector.
enum class ErrorShape {
  none,       ///< objective only (follow_input): no constraint
  halfspace,  ///< scalar error, one-sided
  polygon,    ///< 2-vector error, circle approximated by an N-gon
  sphere,     ///< 3-vector error, ball approximated by an N-face polyhedron
};
/// The unit of a primitive's error and of its fixture's regions: a length (m), or an angle
/// (rad, or the sine of an angle, dimensionless and equal to the angle to first order).
enum class RegionUnit { length, angle };
/// "m" or "rad".
const char* to_string(RegionUnit unit) noexcept;

/// Length of the error vector of `shape` (0, 1, 2, 3).
int error_dimension(ErrorShape shape) noexcept;
/// "none", "halfspace", "polygon" or "sphere".
const char* to_string(ErrorShape shape) noexcept;

/// What the user asks for this cycle, already mapped to the base frame by the core.
struct UserCommand {
  Vector6 wrench_base = Vector6::Zero();  ///< user force and torque [F; T] (N, N m), base axes
  /// Desired increment [dp; dw] (m, rad) of the input frame: gain * wrench * period, with the
  /// assembly's bound on the incremental motion applied (Step 1 of the paper).
  Vector6 dx_desired = Vector6::Zero();
  double period = 1e-3;  ///< control period (s)
};

/// Objective rows of one primitive: cost w * sum_k (rows.row(k) dx - target(k))^2, where w is
/// the fixture's weight. The core sizes both to objective_rows() before the first cycle.
struct ObjectiveBlock {
  Eigen::Matrix<double, Eigen::Dynamic, 6> rows;
  VectorX target;
};

/// The error vector and its derivative at a task increment dx. Only the first
/// error_dimension(shape()) entries (rows) are read.
struct ErrorValue {
  Vector3 e = Vector3::Zero();
  Eigen::Matrix<double, 3, 6> de_ddx = Eigen::Matrix<double, 3, 6>::Zero();
};

/// What a primitive needs of its task frame, checked when the fixture is built: a primitive
/// defined through a `closest_point` frame (port: the shaft point nearest the port) names the
/// target that frame must have, so the two cannot disagree, and whether the frame may clamp
/// its point to a `segment`.
struct FrameRequirement {
  bool closest_point = false;        ///< the frame must be a closest_point frame ...
  Vector3 target = Vector3::Zero();  ///< ... whose target is this point (base frame, m)
  bool allows_segment = true;        ///< false: the frame may not have a segment
};

/// A task primitive.
///
/// The factory (the plugin macro) constructs it from its parameter struct and may throw
/// InputError. Every other member is real-time safe: noexcept and allocation-free.
class Primitive {
 public:
  virtual ~Primitive() = default;

  /// Shape of the tolerance region; fixed for the object's lifetime.
  virtual ErrorShape shape() const noexcept = 0;
  /// What the primitive needs of its frame (default: nothing); fixed for the object's
  /// lifetime.
  virtual FrameRequirement frame_requirement() const noexcept { return {}; }
  /// Unit of the error and the regions; fixed for the object's lifetime (default: length).
  virtual RegionUnit region_unit() const noexcept { return RegionUnit::length; }
  /// Number of objective rows; fixed for the object's lifetime (may be 0).
  virtual int objective_rows() const noexcept = 0;

  /// Recomputes the geometry that depends on the frame state (closest point on a curve, the
  /// reference line of this cycle...). Returns false if it cannot (non-finite input, a
  /// degenerate geometry); the controller then holds still and names this fixture.
  virtual bool update(const FrameState& frame, const UserCommand& user) noexcept = 0;

  /// Writes the objective rows over dx and their targets (the desired increment). Called after
  /// update(); `block` is sized to objective_rows().
  virtual void objective(ObjectiveBlock& block) const noexcept = 0;

  /// The error vector e(dx) on the linearised state x + dx, and its exact derivative de/ddx.
  /// Called after update(), with dx = 0 for the linear form and at every iterate for the
  /// nonlinear form. Units are those of the fixture's regions (m or rad).
  virtual void error(const Vector6& dx, ErrorValue& value) const noexcept = 0;

  /// The nominal error term of Table I as a scalar, for reports (default: ||e(0)||, or e(0)
  /// for a half-space).
  virtual double nominal_error() const noexcept;
};

}  // namespace vfkit
