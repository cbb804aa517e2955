#pragma once
/// @file fixture_layout.h
/// The shape of one fixture's constraint, worked out once from its ConstraintSpec and its
/// primitive: the constraint form, the rows and slacks it adds to the problem, the hyperplane
/// normals and their offsets, and the region the solver actually enforces. The controller,
/// the true-error evaluator, the simulator and the benchmarks all read this one description.
///
/// Enforced region. A region of radius r (a ball, or a disc in the error plane) is enforced
/// exactly by the nonlinear form and, for a half-space, by both forms. The linear form
/// enforces the polytope {e : n_k' e <= h}, k = 1..N, whose faces are all at distance h from
/// the centre and whose farthest vertex is at h R (R: the circumradius of the unit polytope,
/// 1 / cos(pi/N) for a polygon). Two fits:
///  - inscribed (the default): h = r / R. The polytope lies inside the ball of radius r and
///    touches it at its vertices: every motion the solver allows keeps ||e|| <= r on the
///    linearised state. It gives away the band between r / R and r in the directions of the
///    faces' centres.
///  - circumscribed (the paper's Figure 3): h = r. The polytope contains the ball; its corners
///    reach r R (x1.020 for a 16-gon, x1.29 for a 16-face polyhedron), past what the user wrote.
/// `inner` and `outer` are the radii of the largest ball inside and the smallest ball around
/// the enforced set (region units); for an exact region both are r.
///
/// A ball's band in the linear form (limit > preferred) is paid for in one of two ways:
///  - radial (the default): the N faces hold the limit with no slack, and one more row,
///    u' e <= preferred + s with u = e(0) / ||e(0)|| this cycle's error direction, carries the
///    one slack. u' e <= ||e||, so inside the preferred ball s = 0; along u, s is the
///    penetration ||e|| - preferred, so the band is a spring of one stiffness in every
///    direction, as in the nonlinear form. Its preferred region is enforced exactly.
///  - per_face (the paper's): the N faces sit at the preferred level, each with its own slack
///    bounded by the band. Where the error crosses several faces their penalties add up: the
///    band is stiffer than its slack weight says (up to ~7x for 64 faces).

#include <optional>
#include <string>

#include "vfkit/assembly.h"
#include "vfkit/sdk/primitive.h"
#include "vfkit/sdk/types.h"

namespace vfkit {

/// The radii bracketing an enforced set (region units): the ball of radius `inner` is inside
/// it, and it is inside the ball of radius `outer`. For a half-space both are the level.
struct EnforcedRegion {
  double inner = 0.0;
  double outer = 0.0;
};

/// Default tolerance on the true kinematics, per unit: 1 um for a length, 1e-4 for an angle
/// (rad, or the sine of an angle, which is the same to first order).
inline constexpr double kDefaultLengthTolerance = 1e-6;
inline constexpr double kDefaultAngleTolerance = 1e-4;

/// One fixture's constraint as the solver sees it.
struct FixtureLayout {
  ConstraintForm form = ConstraintForm::none;
  ErrorShape shape = ErrorShape::none;
  RegionUnit unit = RegionUnit::length;
  PolytopeFit fit = PolytopeFit::inscribed;
  BandSlack band = BandSlack::radial;
  int dim = 0;        ///< length of the error vector (0..3)
  bool soft = false;  ///< a safety band (limit > preferred) paid for with slack
  /// The linear form of a ball's band with the radial slack: `faces` rows at the limit, then
  /// the radial row with the fixture's one slack.
  bool radial_band = false;
  int faces = 0;   ///< hyperplanes of the linear form's polytope (N, 1 for a half-space)
  int rows = 0;    ///< linear rows (faces, + 1 for a radial band); 1 if nonlinear; 0 if none
  int slacks = 0;  ///< soft: 1 for a radial band, else one per row; 0 if hard
  double preferred = 0.0;  ///< radius of the preferred region, as written (region units)
  double limit = 0.0;      ///< radius of the forbidden boundary, as written (>= preferred)
  /// Faces of the linear form: unit normals n_k in error space (the first `dim` columns).
  Eigen::Matrix<double, Eigen::Dynamic, 3> normals;
  /// The linear form's face offset h for a region of radius r is r * face_scale (1 / R
  /// inscribed, 1 circumscribed; 1 for a half-space and for the nonlinear form).
  double face_scale = 1.0;
  /// Circumradius R of the unit polytope {n_k' e <= 1} (1 where there is no polytope).
  double circumradius = 1.0;
  EnforcedRegion enforced_preferred;  ///< what the solver enforces for `preferred`
  EnforcedRegion enforced_limit;      ///< ... and for `limit`: never crossed (docs/safety.md)
  /// How far the true error at q + dq may pass enforced_limit.outer before the controller
  /// corrects the step (region units).
  double tolerance = kDefaultLengthTolerance;

  bool constrained() const noexcept { return form != ConstraintForm::none; }
  bool linear() const noexcept { return form == ConstraintForm::linear; }
  /// Right-hand side of the constraint for a region of radius r: the face offset r *
  /// face_scale for the linear form, r itself for the nonlinear form and a half-space.
  double level(double r) const noexcept { return r * face_scale; }
  /// Level of the faces for a band's preferred radius: the radial row's plane is tangent to
  /// the ball (level `preferred`), the per-face polytope's faces are at level(preferred).
  double preferred_level() const noexcept { return radial_band ? preferred : level(preferred); }
  /// Upper bound of each slack (region units): the band level(limit) - level(preferred) for a
  /// face; none for the radial row, whose slack the faces already keep below limit - preferred
  /// (a bound there would be active with the faces at every vertex of the polytope: a
  /// degenerate vertex, on which active-set solvers cycle).
  double slack_bound() const noexcept {
    return radial_band ? kInfinity : level(limit) - level(preferred);
  }
  /// The linear row (offset from the fixture's first) that slack k relaxes.
  int slack_row(int k) const noexcept { return radial_band ? faces + k : k; }
  /// The slack that relaxes linear row k (offset from the fixture's first), -1 if none.
  int row_slack(int k) const noexcept {
    const int slack = radial_band ? k - faces : k;
    return slack >= 0 && slack < slacks ? slack : -1;
  }
};

/// Works out the layout of a fixture with `constraint` (std::nullopt: objective only, form
/// none) on a primitive of `shape` and `unit`. Throws InputError with a path relative to the
/// constraint ("hyperplanes", ...).
FixtureLayout make_fixture_layout(const std::optional<ConstraintSpec>& constraint, ErrorShape shape,
                                  RegionUnit unit);

}  // namespace vfkit
