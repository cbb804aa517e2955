#include "task_frames.h"

#include <algorithm>

#include "vfkit/sdk/errors.h"

namespace vfkit {

Matrix3 rotation_from_rpy(const Vector3& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Vector3::UnitZ()) *
          Eigen::AngleAxisd(rpy.y(), Vector3::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Vector3::UnitX()))
      .toRotationMatrix();
}

namespace {
int resolve_link(const Robot& robot, const std::string& link) {
  try {
    return robot.link_index(link);
  } catch (const InputError& e) {
    throw e.within("link");
  }
}
}  // namespace

LinkFrame::LinkFrame(const FrameSpec& spec) : spec_(spec) {
  X_link_frame_.linear() = rotation_from_rpy(spec.rpy);
  X_link_frame_.translation() = spec.position;
}

void LinkFrame::configure(const Robot& robot, FrameState& state) {
  link_ = resolve_link(robot, spec_.link);
  state.J_base.setZero(6, robot.dof());
}

bool LinkFrame::update(const Robot& robot, FrameState& state) const noexcept {
  const Isometry3& X_base_link = robot.link_pose(link_);
  state.R_base.noalias() = X_base_link.linear() * X_link_frame_.linear();
  state.p_base = X_base_link * X_link_frame_.translation();
  robot.point_jacobian(link_, state.p_base, state.J_base);
  return state.p_base.allFinite() && state.R_base.allFinite() && state.J_base.allFinite();
}

ClosestPointFrame::ClosestPointFrame(const FrameSpec& spec) : spec_(spec), target_(spec.target) {
  direction_link_ = spec.line_direction.normalized();
  R_link_frame_ =
      Eigen::Quaterniond::FromTwoVectors(Vector3::UnitZ(), direction_link_).toRotationMatrix();
  if (spec.segment.size() == 2) {
    min_ = spec.segment[0];
    max_ = spec.segment[1];
  }
}

void ClosestPointFrame::configure(const Robot& robot, FrameState& state) {
  link_ = resolve_link(robot, spec_.link);
  state.J_base.setZero(6, robot.dof());
}

bool ClosestPointFrame::update(const Robot& robot, FrameState& state) const noexcept {
  const Isometry3& X_base_link = robot.link_pose(link_);
  const Vector3 origin_base = X_base_link * spec_.line_origin;
  const Vector3 direction_base = X_base_link.linear() * direction_link_;
  const double t = std::clamp(direction_base.dot(target_ - origin_base), min_, max_);
  state.p_base = origin_base + t * direction_base;
  state.R_base.noalias() = X_base_link.linear() * R_link_frame_;
  robot.point_jacobian(link_, state.p_base, state.J_base);
  return state.p_base.allFinite() && state.R_base.allFinite() && state.J_base.allFinite();
}

void follow_fixture_pose(TaskFrame& frame, const Isometry3& X_base_fixture) noexcept {
  if (auto* closest = dynamic_cast<ClosestPointFrame*>(&frame)) {
    closest->move_target(X_base_fixture);
  }
}

std::unique_ptr<TaskFrame> make_task_frame(const FrameSpec& spec) {
  if (spec.type == FrameType::closest_point) return std::make_unique<ClosestPointFrame>(spec);
  return std::make_unique<LinkFrame>(spec);
}

}  // namespace vfkit
