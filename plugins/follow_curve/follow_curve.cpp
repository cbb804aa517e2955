// follow_curve: the tool tip moves along a curve C (Section IV). Each cycle the closest point
// P_c of C to the frame origin and the unit tangent there define the line of move_along_line
// for that cycle. Curves: a sinusoid or a polyline (curves.h). Derivation: README.md.

#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include "curves.h"
#include "vfkit/sdk/params.h"
#include "vfkit/sdk/plugin.h"
#include "vfkit/sdk/primitive.h"
#include "vfkit/sdk/primitive_geometry.h"

namespace {

using vfkit::ErrorShape;
using vfkit::ErrorValue;
using vfkit::FrameState;
using vfkit::InputError;
using vfkit::Matrix3;
using vfkit::ObjectiveBlock;
using vfkit::UserCommand;
using vfkit::Vector3;
using vfkit::Vector6;
using vfkit::follow_curve::CurvePoint;
using vfkit::follow_curve::Polyline;
using vfkit::follow_curve::Sinusoid;

// A sinusoid spanning at most this many wavelengths (its global search samples each one).
constexpr double kMaxWavelengths = 10000.0;

struct SinusoidSpec {
  Vector3 origin = Vector3::Zero();
  Vector3 axis = Vector3::UnitX();
  Vector3 amplitude_axis = Vector3::UnitY();
  double amplitude = 0.0;
  double wavelength = 0.0;  // 0 only when the object is absent: wavelength is required
  double phase = 0.0;
  double start = 0.0;
  double end = 0.0;

  static void describe(vfkit::ParamSchema<SinusoidSpec>& s) {
    s.add(
        "origin", &SinusoidSpec::origin,
        {.unit = "m", .description = "point of the curve at s = 0 (before the sine), base frame"});
    s.add("axis", &SinusoidSpec::axis,
          {.unit = "1",
           .description = "direction a along which the sinusoid advances, base frame "
                          "(normalised on load)",
           .nonzero = true});
    s.add("amplitude_axis", &SinusoidSpec::amplitude_axis,
          {.unit = "1",
           .description = "direction b of the oscillation, base frame; its component along "
                          "axis is removed and the rest normalised",
           .nonzero = true});
    s.add("amplitude", &SinusoidSpec::amplitude,
          {.unit = "m", .description = "amplitude A", .min = 0.0, .required = true});
    s.add("wavelength", &SinusoidSpec::wavelength,
          {.unit = "m",
           .description = "wavelength lambda",
           .min = 0.0,
           .min_exclusive = true,
           .required = true});
    s.add("phase", &SinusoidSpec::phase,
          {.unit = "rad",
           .description = "phase phi: c(s) = origin + s a + A sin(2 pi s/lambda + phi) b"});
    s.add("start", &SinusoidSpec::start,
          {.unit = "m",
           .description = "first end of the curve, along axis from origin",
           .required = true});
    s.add("end", &SinusoidSpec::end,
          {.unit = "m",
           .description = "last end of the curve, along axis from origin (> start)",
           .required = true});
  }
};

struct PolylineSpec {
  std::vector<Vector3> points;

  static void describe(vfkit::ParamSchema<PolylineSpec>& s) {
    s.add("points", &PolylineSpec::points,
          {.unit = "m",
           .description = "vertices in the base frame, in the order of travel; consecutive "
                          "points distinct",
           .required = true,
           .min_items = 2});
  }
};

struct FollowCurveParams {
  SinusoidSpec sinusoid;
  PolylineSpec polyline;
  double gain = 1.0;
  double perpendicular_weight = 1.0;

  static void describe(vfkit::ParamSchema<FollowCurveParams>& s) {
    s.object("sinusoid", &FollowCurveParams::sinusoid,
             {.description = "the curve is a sinusoid (give exactly one of sinusoid, polyline)"});
    s.object("polyline", &FollowCurveParams::polyline,
             {.description = "the curve is a polyline (give exactly one of sinusoid, polyline)"});
    s.add("gain", &FollowCurveParams::gain,
          {.unit = "1",
           .description = "scale on the user's desired motion along the tangent (objective target)",
           .min = 0.0,
           .max = 1.0});
    s.add("perpendicular_weight", &FollowCurveParams::perpendicular_weight,
          {.unit = "1",
           .description = "relative weight of the 'no motion normal to the tangent' objective "
                          "rows (0: only the constraint limits the offset)",
           .min = 0.0});
  }
};

std::string shown(const Vector3& v) { return vfkit::Json::array({v.x(), v.y(), v.z()}).dump(); }
std::string shown(double v) { return vfkit::Json(v).dump(); }

class FollowCurve final : public vfkit::Primitive {
 public:
  explicit FollowCurve(const FollowCurveParams& params) : params_(params) {
    const bool has_sinusoid = params.sinusoid.wavelength > 0.0;
    const bool has_polyline = !params.polyline.points.empty();
    if (has_sinusoid == has_polyline) {
      throw InputError("", std::string("expected exactly one curve, sinusoid or polyline, got ") +
                               (has_sinusoid ? "both" : "neither"));
    }
    if (has_sinusoid) {
      const SinusoidSpec& c = params.sinusoid;
      if (!(c.end > c.start)) {
        throw InputError("sinusoid.end",
                         "expected a number > start (" + shown(c.start) + "), got " + shown(c.end));
      }
      if ((c.end - c.start) / c.wavelength > kMaxWavelengths) {
        throw InputError("sinusoid.end", "expected end - start of at most 10000 wavelengths, got " +
                                             shown((c.end - c.start) / c.wavelength));
      }
      const Vector3 a = c.axis.normalized();
      const Vector3 b = c.amplitude_axis - a * a.dot(c.amplitude_axis);
      if (b.norm() < 1e-9 * c.amplitude_axis.norm()) {
        throw InputError(
            "sinusoid.amplitude_axis",
            "expected a direction not parallel to axis, got " + shown(c.amplitude_axis));
      }
      sinusoid_.emplace(c.origin, a, b.normalized(), c.amplitude, c.wavelength, c.phase, c.start,
                        c.end);
    } else {
      const auto& points = params.polyline.points;
      for (std::size_t k = 1; k < points.size(); ++k) {
        if ((points[k] - points[k - 1]).norm() < 1e-12) {
          throw InputError("polyline.points[" + std::to_string(k) + "]",
                           "expected a point distinct from points[" + std::to_string(k - 1) +
                               "], got " + shown(points[k]));
        }
      }
      polyline_.emplace(points);
    }
  }

  ErrorShape shape() const noexcept override { return ErrorShape::polygon; }
  int objective_rows() const noexcept override { return 3; }

  // First cycle (or after a failure): global search. Then: local search from last cycle's
  // closest point, so the fixture cannot jump to another branch of the curve.
  bool update(const FrameState& frame, const UserCommand& user) noexcept override {
    if (!frame.p_base.allFinite() || !user.dx_desired.allFinite()) {
      tracking_ = false;
      return false;
    }
    const Vector3& p = frame.p_base;
    if (sinusoid_) {
      closest_ = tracking_ ? sinusoid_->closest_local(p, closest_.parameter)
                           : sinusoid_->closest_global(p);
    } else {
      closest_ =
          tracking_ ? polyline_->closest_local(p, closest_.segment) : polyline_->closest_global(p);
    }
    if (!closest_.point.allFinite() || !closest_.tangent.allFinite()) {
      tracking_ = false;
      return false;
    }
    tracking_ = true;
    basis_ = vfkit::basis_with_z(closest_.tangent);
    offset_ = p - closest_.point;
    along_target_ = params_.gain * closest_.tangent.dot(user.dx_desired.head<3>());
    // At an end of the curve the objective does not ask to leave it.
    if ((closest_.at_start && along_target_ < 0.0) || (closest_.at_end && along_target_ > 0.0)) {
      along_target_ = 0.0;
    }
    return true;
  }

  void objective(ObjectiveBlock& block) const noexcept override {
    const double s = std::sqrt(params_.perpendicular_weight);
    block.rows.setZero();
    block.rows.block<1, 3>(0, 0) = basis_.col(2).transpose();
    block.rows.block<1, 3>(1, 0) = s * basis_.col(0).transpose();
    block.rows.block<1, 3>(2, 0) = s * basis_.col(1).transpose();
    block.target.setZero();
    block.target(0) = along_target_;
  }

  // move_along_line on this cycle's line (P_c, tangent), both frozen for the cycle:
  // e = [a b]' (p + dp - P_c), de/ddx = [[a b]' 0].
  void error(const Vector6& dx, ErrorValue& value) const noexcept override {
    const Vector3 d = offset_ + dx.head<3>();
    value.e << basis_.col(0).dot(d), basis_.col(1).dot(d), 0.0;
    value.de_ddx.setZero();
    value.de_ddx.block<2, 3>(0, 0) = basis_.leftCols<2>().transpose();
  }

 private:
  FollowCurveParams params_;
  std::optional<Sinusoid> sinusoid_;
  std::optional<Polyline> polyline_;
  bool tracking_ = false;  // closest_ holds last cycle's answer
  CurvePoint closest_;
  Matrix3 basis_ = Matrix3::Identity();  // a, b normal to the tangent, and the tangent
  Vector3 offset_ = Vector3::Zero();     // p - P_c (m)
  double along_target_ = 0.0;            // desired motion along the tangent (m)
};

}  // namespace

VFKIT_PRIMITIVE_PLUGIN(FollowCurve, FollowCurveParams,
                       "Keep the tool tip near a curve (sinusoid or polyline) and move along it "
                       "with the user (Section IV)")
