// rotate_around_line: keep the tool direction l_t (frame z axis) perpendicular to a line of
// direction l_r and rotate it about that line with the user (Table I, row 4). Derivation:
// README.md.

#include <cmath>

#include "vfkit/sdk/params.h"
#include "vfkit/sdk/plugin.h"
#include "vfkit/sdk/primitive.h"
#include "vfkit/sdk/primitive_geometry.h"

namespace {

using vfkit::ErrorShape;
using vfkit::ErrorValue;
using vfkit::FrameState;
using vfkit::Matrix3;
using vfkit::ObjectiveBlock;
using vfkit::RegionUnit;
using vfkit::UserCommand;
using vfkit::Vector3;
using vfkit::Vector6;

// Below this norm of the projection of l' on the plane normal to l_r, the tool is along the
// line (the largest error) and the in-plane direction u is undefined.
constexpr double kDegenerateProjection = 1e-12;

struct RotateAroundLineParams {
  Vector3 direction = Vector3::UnitZ();
  double gain = 1.0;
  double perpendicular_weight = 1.0;

  static void describe(vfkit::ParamSchema<RotateAroundLineParams>& s) {
    s.add("direction", &RotateAroundLineParams::direction,
          {.unit = "1",
           .description = "direction l_r of the line L in the base frame (normalised on load)",
           .required = true,
           .nonzero = true});
    s.add("gain", &RotateAroundLineParams::gain,
          {.unit = "1",
           .description = "scale on the user's desired rotation about L (objective target)",
           .min = 0.0,
           .max = 1.0});
    s.add("perpendicular_weight", &RotateAroundLineParams::perpendicular_weight,
          {.unit = "1",
           .description = "relative weight of the 'no rotation about axes normal to L' "
                          "objective rows (0: only the constraint limits the tilt)",
           .min = 0.0});
  }
};

class RotateAroundLine final : public vfkit::Primitive {
 public:
  explicit RotateAroundLine(const RotateAroundLineParams& params)
      : params_(params), R_line_base_(vfkit::basis_with_z(params.direction.normalized())) {}

  ErrorShape shape() const noexcept override { return ErrorShape::polygon; }
  RegionUnit region_unit() const noexcept override { return RegionUnit::angle; }
  int objective_rows() const noexcept override { return 3; }

  bool update(const FrameState& frame, const UserCommand& user) noexcept override {
    if (!frame.R_base.allFinite() || !user.dx_desired.allFinite()) return false;
    l_t_ = frame.R_base.col(2);
    if (!(std::abs(l_t_.norm() - 1.0) < 1e-6)) return false;
    skew_l_t_ = vfkit::skew(l_t_);
    around_target_ = params_.gain * R_line_base_.col(2).dot(user.dx_desired.tail<3>());
    return true;
  }

  // Row 0: rotation about l_r, target gain * l_r' dw_desired. Rows 1-2: rotation about the
  // two axes normal to L, target 0, scaled by sqrt(perpendicular_weight).
  void objective(ObjectiveBlock& block) const noexcept override {
    const double s = std::sqrt(params_.perpendicular_weight);
    block.rows.setZero();
    block.rows.block<1, 3>(0, 3) = R_line_base_.col(2).transpose();
    block.rows.block<1, 3>(1, 3) = s * R_line_base_.col(0).transpose();
    block.rows.block<1, 3>(2, 3) = s * R_line_base_.col(1).transpose();
    block.target.setZero();
    block.target(0) = around_target_;
  }

  // Table I: delta_r = H R_r' (u x l'), u = q / |q|, q = P l', P = I - l_r l_r',
  // l' = l_t + dw x l_t. Since l' = q + s l_r with s = l_r' l', u x l' = -s [l_r]x u, so
  // |delta_r| = |s| = |l_r' l'|. Derivative: d(u x l')/dl' = -[l_r]x (u l_r' + s du/dl'),
  // du/dl' = (I - u u') P / |q|, dl'/ddw = -[l_t]x.
  void error(const Vector6& dx, ErrorValue& value) const noexcept override {
    const Vector3& l_r = R_line_base_.col(2);
    const Vector3 l = vfkit::linearised_direction(l_t_, dx.tail<3>());
    const double s = l_r.dot(l);
    const Vector3 q = l - s * l_r;
    const double q_norm = q.norm();
    Vector3 u;
    Matrix3 du_dl = Matrix3::Zero();
    if (q_norm > kDegenerateProjection) {
      u = q / q_norm;
      du_dl = (Matrix3::Identity() - u * u.transpose()) *
              (Matrix3::Identity() - l_r * l_r.transpose()) / q_norm;
    } else {
      u = R_line_base_.col(0);  // any in-plane direction: |delta_r| = |s| still holds
    }
    const Matrix3 skew_l_r = vfkit::skew(l_r);
    const Vector3 v = -s * (skew_l_r * u);
    const Matrix3 dv_dl = -skew_l_r * (u * l_r.transpose() + s * du_dl);
    value.e << R_line_base_.col(0).dot(v), R_line_base_.col(1).dot(v), 0.0;
    value.de_ddx.setZero();
    value.de_ddx.block<2, 3>(0, 3) = R_line_base_.leftCols<2>().transpose() * dv_dl * (-skew_l_t_);
  }

 private:
  RotateAroundLineParams params_;
  Matrix3 R_line_base_;  // R_r: columns a, b (the plane normal to L) and l_r
  Vector3 l_t_ = Vector3::UnitZ();
  Matrix3 skew_l_t_ = Matrix3::Zero();
  double around_target_ = 0.0;  // desired rotation about l_r this cycle (rad)
};

}  // namespace

VFKIT_PRIMITIVE_PLUGIN(RotateAroundLine, RotateAroundLineParams,
                       "Keep the tool direction perpendicular to a line and rotate about it with "
                       "the user (Table I: rotate around a line)")
