#pragma once
/// @file primitive_geometry.h
/// Small, header-only geometric helpers shared by primitive plugins (and useful to anyone
/// writing one). All are pure functions: noexcept and allocation-free, safe in update() and
/// error().
///
/// The linearised state. A primitive evaluates its error on x + dx with dx = [dp; dw] in the
/// base frame. A point p becomes p + dp; a direction l attached to the frame becomes
/// l + dw x l (the first-order rotation, not renormalised: its norm is sqrt(1 + |dw x l|^2)).
/// The frame's axes R become R + [dw]x R.

#include <cmath>

#include "vfkit/sdk/types.h"

namespace vfkit {

/// The cross-product matrix: skew(v) * u == v.cross(u).
inline Matrix3 skew(const Vector3& v) noexcept {
  Matrix3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// The direction `l` carried by the frame on the linearised state: l + dw x l.
/// Its derivative with respect to dw is -skew(l).
inline Vector3 linearised_direction(const Vector3& l, const Vector3& dw) noexcept {
  return l + dw.cross(l);
}

/// A right-handed orthonormal basis [a, b, z] whose third column is the unit vector `z`:
/// the R_p / R_r of Table I of the paper (R' maps base coordinates to coordinates in the plane
/// perpendicular to z, plus the component along z). Deterministic: `a` is the normalised
/// projection, onto the plane perpendicular to z, of the base axis least aligned with z, so
/// the basis is a smooth function of z away from the switching cones.
inline Matrix3 basis_with_z(const Vector3& z) noexcept {
  int k = 0;
  z.cwiseAbs().minCoeff(&k);
  Vector3 axis = Vector3::Zero();
  axis(k) = 1.0;
  const Vector3 a = (axis - z * z.dot(axis)).normalized();
  Matrix3 basis;
  basis.col(0) = a;
  basis.col(1) = z.cross(a);
  basis.col(2) = z;
  return basis;
}

}  // namespace vfkit
