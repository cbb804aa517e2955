#include "curves.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace vfkit::follow_curve {

namespace {
constexpr int kSamplesPerWavelength = 64;
constexpr int kMaxSamples = 400001;
constexpr int kMaxNewtonIterations = 100;
constexpr int kMaxBacktracks = 40;
}  // namespace

Sinusoid::Sinusoid(const Vector3& origin, const Vector3& axis, const Vector3& amplitude_axis,
                   double amplitude, double wavelength, double phase, double start, double end)
    : origin_(origin),
      axis_(axis),
      amplitude_axis_(amplitude_axis),
      amplitude_(amplitude),
      wavelength_(wavelength),
      wavenumber_(2.0 * std::numbers::pi / wavelength),
      phase_(phase),
      start_(start),
      end_(end) {}

Vector3 Sinusoid::position(double s) const noexcept {
  return origin_ + s * axis_ + amplitude_ * std::sin(wavenumber_ * s + phase_) * amplitude_axis_;
}

Vector3 Sinusoid::derivative(double s) const noexcept {
  return axis_ + amplitude_ * wavenumber_ * std::cos(wavenumber_ * s + phase_) * amplitude_axis_;
}

Vector3 Sinusoid::second_derivative(double s) const noexcept {
  return -amplitude_ * wavenumber_ * wavenumber_ * std::sin(wavenumber_ * s + phase_) *
         amplitude_axis_;
}

double Sinusoid::distance_squared(const Vector3& p, double s) const noexcept {
  return (position(s) - p).squaredNorm();
}

CurvePoint Sinusoid::make_point(const Vector3& p, double s) const noexcept {
  CurvePoint c;
  c.parameter = s;
  c.point = position(s);
  c.tangent = derivative(s).normalized();  // |dc/ds| >= 1: a is a unit vector normal to b
  c.at_start = s <= start_;
  c.at_end = s >= end_;
  c.distance = (c.point - p).norm();
  return c;
}

CurvePoint Sinusoid::closest_local(const Vector3& p, double s_start) const noexcept {
  const double max_step = wavelength_ / 16.0;
  double s = std::clamp(s_start, start_, end_);
  double f = distance_squared(p, s);
  for (int iteration = 0; iteration < kMaxNewtonIterations; ++iteration) {
    const Vector3 r = position(s) - p;
    const Vector3 c1 = derivative(s);
    const double g = c1.dot(r);                                       // f'(s) / 1
    const double h = second_derivative(s).dot(r) + c1.squaredNorm();  // f''(s)
    double step = h > 0.0 ? -g / h : (g > 0.0 ? -max_step : max_step);
    step = std::clamp(step, -max_step, max_step);
    double s_new = std::clamp(s + step, start_, end_);
    double f_new = distance_squared(p, s_new);
    int backtracks = 0;
    while (f_new > f && backtracks < kMaxBacktracks) {
      step *= 0.5;
      s_new = std::clamp(s + step, start_, end_);
      f_new = distance_squared(p, s_new);
      ++backtracks;
    }
    if (f_new > f || s_new == s) break;  // no descent left: a minimum, or clamped at an end
    const double moved = std::abs(s_new - s);
    s = s_new;
    f = f_new;
    if (moved <= 1e-15 * (wavelength_ + std::abs(s))) break;
  }
  return make_point(p, s);
}

CurvePoint Sinusoid::closest_global(const Vector3& p) const noexcept {
  // Sample, then refine every discrete local minimum of the sampled distance and keep the
  // best: one refinement per basin, so a far query cannot land in the wrong one.
  const double extent = end_ - start_;
  const double wanted = std::ceil(extent / wavelength_ * kSamplesPerWavelength) + 1.0;
  const int samples = static_cast<int>(std::clamp(wanted, 3.0, double(kMaxSamples)));
  auto sample = [&](int k) {
    return k == samples - 1 ? end_ : start_ + extent * k / (samples - 1);
  };
  CurvePoint best;
  best.distance = std::numeric_limits<double>::infinity();
  double f_prev = std::numeric_limits<double>::infinity();
  double f_here = distance_squared(p, sample(0));
  for (int k = 0; k < samples; ++k) {
    const double f_next = k + 1 < samples ? distance_squared(p, sample(k + 1))
                                          : std::numeric_limits<double>::infinity();
    if (f_here <= f_prev && f_here <= f_next) {
      const CurvePoint candidate = closest_local(p, sample(k));
      if (candidate.distance < best.distance) best = candidate;
    }
    f_prev = f_here;
    f_here = f_next;
  }
  return best;
}

Polyline::Polyline(std::vector<Vector3> points) : points_(std::move(points)) {}

CurvePoint Polyline::on_segment(const Vector3& p, int k) const noexcept {
  const Vector3& a = points_[k];
  const Vector3 d = points_[k + 1] - a;
  const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  CurvePoint c;
  c.segment = k;
  c.parameter = k + t;
  c.point = a + t * d;
  c.tangent = d.normalized();
  c.at_start = k == 0 && t == 0.0;
  c.at_end = k == segments() - 1 && t == 1.0;
  c.distance = (c.point - p).norm();
  return c;
}

CurvePoint Polyline::closest_local(const Vector3& p, int segment) const noexcept {
  int k = std::clamp(segment, 0, segments() - 1);
  CurvePoint best = on_segment(p, k);
  for (;;) {
    if (k > 0) {
      const CurvePoint down = on_segment(p, k - 1);
      if (down.distance < best.distance) {
        best = down;
        --k;
        continue;
      }
    }
    if (k < segments() - 1) {
      const CurvePoint up = on_segment(p, k + 1);
      if (up.distance < best.distance) {
        best = up;
        ++k;
        continue;
      }
    }
    return best;
  }
}

CurvePoint Polyline::closest_global(const Vector3& p) const noexcept {
  CurvePoint best = on_segment(p, 0);
  for (int k = 1; k < segments(); ++k) {
    const CurvePoint c = on_segment(p, k);
    if (c.distance < best.distance) best = c;
  }
  return best;
}

}  // namespace vfkit::follow_curve
