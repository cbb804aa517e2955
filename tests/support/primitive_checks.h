#pragma once
// Shared checks for primitive plugins' unit tests: random frame states, central finite
// differences of e(dx), and the gradient of the nonlinear form. Header-only; link
// `vfkit_test_support` for the include path.
//
//   std::mt19937 rng(7);
//   vfkit::FrameState frame = vfkit::testing::random_frame(rng, 0.2);
//   double err = vfkit::testing::derivative_error(*primitive, dx);   // < 1e-6

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "vfkit/plugin_registry.h"
#include "vfkit/sdk/errors.h"

#include "vfkit/sdk/primitive.h"
#include "vfkit/sdk/task_frame.h"
#include "vfkit/sdk/types.h"

namespace vfkit::testing {

/// A vector as a JSON array [x, y, z], for building plugin parameters in tests.
inline Json as_json(const Vector3& v) { return param_detail::to_json(v); }

/// A vector with independent N(0, scale^2) entries.
inline Vector3 random_vector(std::mt19937& rng, double scale) {
  std::normal_distribution<double> n(0.0, scale);
  return Vector3(n(rng), n(rng), n(rng));
}

/// A uniformly distributed unit vector.
inline Vector3 random_unit(std::mt19937& rng) {
  Vector3 v;
  do {
    v = random_vector(rng, 1.0);
  } while (v.norm() < 1e-3);
  return v.normalized();
}

/// A uniformly distributed rotation (normalised Gaussian quaternion).
inline Matrix3 random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  return q.toRotationMatrix();
}

/// A frame with a random pose (origin N(0, position_scale^2) per axis). J_base is left empty:
/// primitives work in task space and never read it.
inline FrameState random_frame(std::mt19937& rng, double position_scale) {
  FrameState frame;
  frame.p_base = random_vector(rng, position_scale);
  frame.R_base = random_rotation(rng);
  return frame;
}

/// A random task increment [dp; dw] with N(0, translation^2) and N(0, rotation^2) entries.
inline Vector6 random_dx(std::mt19937& rng, double translation, double rotation) {
  Vector6 dx;
  dx << random_vector(rng, translation), random_vector(rng, rotation);
  return dx;
}

/// The first `dim` entries of e(dx).
inline VectorX error_at(const Primitive& primitive, const Vector6& dx) {
  ErrorValue value;
  primitive.error(dx, value);
  return value.e.head(error_dimension(primitive.shape()));
}

/// Central finite differences of e at dx, column by column (dim x 6).
inline MatrixX finite_difference_jacobian(const Primitive& primitive, const Vector6& dx,
                                          double step = 1e-6) {
  const int dim = error_dimension(primitive.shape());
  MatrixX jac(dim, 6);
  for (int k = 0; k < 6; ++k) {
    Vector6 plus = dx, minus = dx;
    plus(k) += step;
    minus(k) -= step;
    jac.col(k) = (error_at(primitive, plus) - error_at(primitive, minus)) / (2.0 * step);
  }
  return jac;
}

/// ||analytic - fd||_F / ||analytic||_F for de/ddx at dx (analytic must be nonzero).
inline double derivative_error(const Primitive& primitive, const Vector6& dx, double step = 1e-6) {
  const int dim = error_dimension(primitive.shape());
  ErrorValue value;
  primitive.error(dx, value);
  const MatrixX analytic = value.de_ddx.topRows(dim);
  const MatrixX fd = finite_difference_jacobian(primitive, dx, step);
  return (analytic - fd).norm() / std::max(analytic.norm(), 1e-300);
}

/// The nonlinear form's gradient over dx as the core builds it, e' de/ddx, against central
/// differences of 0.5 ||e(dx)||^2: relative error ||g - g_fd|| / max(||g||, floor). The floor
/// (default 1e-9) keeps the ratio meaningful where the gradient vanishes (e = 0).
inline double gradient_error(const Primitive& primitive, const Vector6& dx, double step = 1e-6,
                             double floor = 1e-9) {
  const int dim = error_dimension(primitive.shape());
  ErrorValue value;
  primitive.error(dx, value);
  const Eigen::Matrix<double, 1, 6> g = value.e.head(dim).transpose() * value.de_ddx.topRows(dim);
  Eigen::Matrix<double, 1, 6> fd;
  for (int k = 0; k < 6; ++k) {
    Vector6 plus = dx, minus = dx;
    plus(k) += step;
    minus(k) -= step;
    fd(k) = (0.5 * error_at(primitive, plus).squaredNorm() -
             0.5 * error_at(primitive, minus).squaredNorm()) /
            (2.0 * step);
  }
  return (g - fd).norm() / std::max(g.norm(), floor);
}

/// A user command with the given desired increment.
inline UserCommand command_with(const Vector6& dx_desired) {
  UserCommand user;
  user.dx_desired = dx_desired;
  return user;
}

/// The what() of the InputError that creating primitive `name` with `params` throws, or
/// "no error" / "other exception: ..." so that a test comparing texts shows what happened.
inline std::string creation_error(const PluginRegistry& registry, const char* name,
                                  const Json& params) {
  try {
    registry.create_primitive(name, params, {});
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("other exception: ") + e.what();
  }
  return "no error";
}

}  // namespace vfkit::testing
