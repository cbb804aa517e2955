#pragma once
/// @file task_frame.h
/// Task frames: frames attached to parts of the instrument (tool tip, handle, the point of the
/// shaft closest to a port) whose pose and Jacobian are computed from the robot every cycle.

#include <memory>
#include <string>

#include "vfkit/sdk/robot.h"
#include "vfkit/sdk/types.h"

namespace vfkit {

/// The state of a task frame at the current configuration, in the robot's base frame.
/// By convention the frame's z axis is the tool direction l_t of the paper.
struct FrameState {
  Vector3 p_base = Vector3::Zero();      ///< origin of the frame (m)
  Matrix3 R_base = Matrix3::Identity();  ///< orientation, columns are the frame's axes
  Jacobian J_base;                       ///< 6 x dof geometric Jacobian of the origin

  /// The tool direction l_t (unit z axis of the frame) in the base frame.
  Vector3 axis() const { return R_base.col(2); }
};

/// A frame whose pose and Jacobian follow the robot.
///
/// configure() runs once when a fixture is built (may allocate, throws InputError for an
/// unknown link). update() runs every cycle: noexcept, allocation-free; it returns false if
/// the frame cannot be computed (non-finite pose or Jacobian).
class TaskFrame {
 public:
  virtual ~TaskFrame() = default;

  /// Resolves link names against `robot` and sizes `state.J_base` to 6 x robot.dof().
  virtual void configure(const Robot& robot, FrameState& state) = 0;
  /// Recomputes `state` from the robot's last configuration (Robot::set_configuration).
  virtual bool update(const Robot& robot, FrameState& state) const noexcept = 0;
};

}  // namespace vfkit
