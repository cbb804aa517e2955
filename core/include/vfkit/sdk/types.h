#pragma once
/// @file types.h
/// Eigen aliases shared by every vfkit interface. All quantities are SI: metres, radians,
/// newtons, seconds. Frames are named in variable names (`p_tip_base`: tip position in base).

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vfkit {

using Vector3 = Eigen::Vector3d;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix3 = Eigen::Matrix3d;
using VectorX = Eigen::VectorXd;
using MatrixX = Eigen::MatrixXd;
/// A 6xN geometric Jacobian `[J_p; J_r]`: rows 0-2 map joint rates to the linear velocity
/// of a point, rows 3-5 to the angular velocity of its body, both in the base frame.
using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic>;
/// Rows over a task-space increment dx = [dp; dw] (6 columns), used by primitives.
using TaskRows = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;
using Isometry3 = Eigen::Isometry3d;

/// Bounds of magnitude at or above this value are treated as infinite (as in the QP dump).
inline constexpr double kInfinity = 1e20;

}  // namespace vfkit
