#pragma once
// The curves of follow_curve and their closest-point searches. Internal to the plugin (the
// unit test compiles curves.cpp too, to compare the searches with brute force).
//
// Every search is noexcept and allocation-free. A local search starts from the previous
// cycle's answer and only moves downhill in distance, so it stays on the branch of the curve
// the tool is following; the global search is for the first cycle (or after a failure).

#include <vector>

#include "vfkit/sdk/types.h"

namespace vfkit::follow_curve {

/// The closest point of a curve to a query point.
struct CurvePoint {
  Vector3 point = Vector3::Zero();  ///< P_c, base frame (m)
  Vector3 tangent =
      Vector3::UnitX();    ///< unit tangent at P_c, in the direction of increasing parameter
  double parameter = 0.0;  ///< sinusoid: s along the axis (m); polyline: segment + fraction
  int segment = 0;         ///< polyline: segment index; sinusoid: 0
  bool at_start = false;   ///< P_c is the first end of the curve (search clamped there)
  bool at_end = false;     ///< P_c is the last end of the curve
  double distance = 0.0;   ///< |p - P_c| (m)
};

/// c(s) = origin + s a + A sin(2 pi s / lambda + phase) b, s in [start, end]; a, b orthonormal.
class Sinusoid {
 public:
  /// `axis` and `amplitude_axis` are unit and orthogonal (the caller checks).
  Sinusoid(const Vector3& origin, const Vector3& axis, const Vector3& amplitude_axis,
           double amplitude, double wavelength, double phase, double start, double end);

  Vector3 position(double s) const noexcept;
  Vector3 derivative(double s) const noexcept;         ///< dc/ds
  Vector3 second_derivative(double s) const noexcept;  ///< d2c/ds2

  /// Dense sampling (64 samples per wavelength), the local search from every sampled local
  /// minimum of the distance, and the best of those.
  CurvePoint closest_global(const Vector3& p) const noexcept;
  /// Safeguarded Newton on f(s) = 0.5 |c(s) - p|^2 from `s_start`: steps of at most a
  /// sixteenth of a wavelength, each accepted only if f does not increase (backtracking),
  /// s clamped to [start, end]. Converges to the local minimum of f downhill from s_start.
  CurvePoint closest_local(const Vector3& p, double s_start) const noexcept;

  double start() const noexcept { return start_; }
  double end() const noexcept { return end_; }
  double wavelength() const noexcept { return wavelength_; }

 private:
  double distance_squared(const Vector3& p, double s) const noexcept;
  CurvePoint make_point(const Vector3& p, double s) const noexcept;

  Vector3 origin_, axis_, amplitude_axis_;
  double amplitude_, wavelength_, wavenumber_, phase_, start_, end_;
};

/// Straight segments between consecutive points (at least two, consecutive points distinct).
class Polyline {
 public:
  explicit Polyline(std::vector<Vector3> points);

  /// The closest point over all segments (the first segment wins ties).
  CurvePoint closest_global(const Vector3& p) const noexcept;
  /// From segment `segment`, walks to a neighbouring segment while that is strictly closer.
  CurvePoint closest_local(const Vector3& p, int segment) const noexcept;
  /// The closest point of segment k.
  CurvePoint on_segment(const Vector3& p, int k) const noexcept;

  int segments() const noexcept { return static_cast<int>(points_.size()) - 1; }

 private:
  std::vector<Vector3> points_;
};

}  // namespace vfkit::follow_curve
