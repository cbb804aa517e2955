#include "vfkit/fixture_layout.h"

#include "vfkit/polytope.h"
#include "vfkit/sdk/errors.h"

namespace vfkit {

FixtureLayout make_fixture_layout(const std::optional<ConstraintSpec>& constraint, ErrorShape shape,
                                  RegionUnit unit) {
  FixtureLayout f;
  f.shape = shape;
  f.unit = unit;
  f.dim = error_dimension(shape);
  f.tolerance = unit == RegionUnit::angle ? kDefaultAngleTolerance : kDefaultLengthTolerance;
  if (!constraint) return f;
  const ConstraintSpec& spec = *constraint;
  if (shape == ErrorShape::none) {
    throw InputError("", "has no constraint (objective only); remove the constraint entry");
  }
  if (shape != ErrorShape::halfspace && spec.preferred < 0.0) {
    throw InputError("preferred", "expected a non-negative radius, got " +
                                      std::to_string(spec.preferred) +
                                      " (only a half-space allows negative margins)");
  }
  f.form = spec.form;
  f.preferred = spec.preferred;
  f.limit = spec.outer();
  if (spec.tolerance > 0.0) f.tolerance = spec.tolerance;
  f.soft = spec.soft();
  f.fit = spec.polytope;
  f.band = spec.band;
  if (f.linear() && shape != ErrorShape::halfspace) {
    const int n = spec.hyperplanes;
    try {
      if (shape == ErrorShape::polygon) {
        const auto normals = polygon_normals(n);
        f.normals.setZero(n, 3);
        for (int k = 0; k < n; ++k)
          f.normals.row(k).head<2>() = normals[static_cast<std::size_t>(k)];
        f.circumradius = circumradius(normals);
      } else {
        const auto normals = sphere_normals(n);
        f.normals.setZero(n, 3);
        for (int k = 0; k < n; ++k) f.normals.row(k) = normals[static_cast<std::size_t>(k)];
        f.circumradius = circumradius(normals);
      }
    } catch (const InputError& e) {
      throw InputError("hyperplanes", e.message());
    }
    f.faces = n;
    f.face_scale = f.fit == PolytopeFit::inscribed ? 1.0 / f.circumradius : 1.0;
    f.radial_band = f.soft && f.band == BandSlack::radial;
    f.rows = f.radial_band ? n + 1 : n;
  } else {
    // A half-space (either form) and the nonlinear form's ball are exact.
    f.rows = 1;
    if (f.linear()) {
      f.faces = 1;
      f.normals.setZero(1, 3);
      f.normals(0, 0) = 1.0;
    }
  }
  f.slacks = !f.soft ? 0 : f.radial_band ? 1 : f.rows;
  auto enforced = [&](double r) {
    const double h = f.level(r);
    return EnforcedRegion{h, h * f.circumradius};
  };
  // The radial row's slack is zero exactly inside the preferred ball (u' e <= ||e||).
  f.enforced_preferred =
      f.radial_band ? EnforcedRegion{f.preferred, f.preferred} : enforced(f.preferred);
  f.enforced_limit = enforced(f.limit);
  return f;
}

}  // namespace vfkit
