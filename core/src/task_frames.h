#pragma once
// The task frames the assembly can declare. Internal to the core: users declare frames in
// JSON, and primitives see only FrameState.

#include <memory>

#include "vfkit/assembly.h"
#include "vfkit/sdk/task_frame.h"

namespace vfkit {

/// A frame fixed on a link at a constant offset (tool tip, handle).
class LinkFrame final : public TaskFrame {
 public:
  explicit LinkFrame(const FrameSpec& spec);
  void configure(const Robot& robot, FrameState& state) override;
  bool update(const Robot& robot, FrameState& state) const noexcept override;

 private:
  FrameSpec spec_;
  int link_ = -1;
  Isometry3 X_link_frame_ = Isometry3::Identity();
};

/// The point of a line fixed on a link (the tool shaft) closest to a target point fixed in the
/// base (the port), recomputed every cycle (Section IV, the tool shaft frame {s}). Its z axis
/// is the line direction; its Jacobian is that of the material point of the link that is at
/// the closest point now.
class ClosestPointFrame final : public TaskFrame {
 public:
  explicit ClosestPointFrame(const FrameSpec& spec);
  void configure(const Robot& robot, FrameState& state) override;
  bool update(const Robot& robot, FrameState& state) const noexcept override;
  /// Places the target at X_base_fixture times the file's target: the port of a fixture on
  /// this frame moved by its pose (fixture_pose.h), so the frame stays the shaft point closest
  /// to the port where it now is. Real-time safe.
  void move_target(const Isometry3& X_base_fixture) noexcept {
    target_ = X_base_fixture * spec_.target;
  }

 private:
  FrameSpec spec_;
  Vector3 target_;  ///< base frame (m): spec_.target, or where a fixture's pose moved it
  int link_ = -1;
  Vector3 direction_link_ = Vector3::UnitZ();
  Matrix3 R_link_frame_ = Matrix3::Identity();
  double min_ = -kInfinity, max_ = kInfinity;
};

/// What a fixture's pose does to the frame it is on: a closest_point frame's target moves with
/// it (ClosestPointFrame::move_target); a link frame is the robot's, and does not. Real-time
/// safe.
void follow_fixture_pose(TaskFrame& frame, const Isometry3& X_base_fixture) noexcept;

/// Makes the frame `spec` describes.
std::unique_ptr<TaskFrame> make_task_frame(const FrameSpec& spec);

/// Rotation from roll-pitch-yaw about the fixed x, y, z axes (URDF convention).
Matrix3 rotation_from_rpy(const Vector3& rpy);

}  // namespace vfkit
