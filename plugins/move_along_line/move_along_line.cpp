// move_along_line: keep the frame origin p near a line L (point x0, direction l_r) and move it
// along L proportionally to the user's input (Table I, row 3). Derivation: README.md.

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
using vfkit::UserCommand;
using vfkit::Vector3;
using vfkit::Vector6;

struct MoveAlongLineParams {
  Vector3 point = Vector3::Zero();
  Vector3 direction = Vector3::UnitX();
  double gain = 1.0;
  double perpendicular_weight = 1.0;

  static void describe(vfkit::ParamSchema<MoveAlongLineParams>& s) {
    s.add("point", &MoveAlongLineParams::point,
          {.unit = "m",
           .description = "a point x0 of the line L in the base frame",
           .required = true});
    s.add("direction", &MoveAlongLineParams::direction,
          {.unit = "1",
           .description = "direction l_r of L in the base frame (normalised on load)",
           .required = true,
           .nonzero = true});
    s.add("gain", &MoveAlongLineParams::gain,
          {.unit = "1",
           .description = "scale on the user's desired motion along L (objective target)",
           .min = 0.0,
           .max = 1.0});
    s.add("perpendicular_weight", &MoveAlongLineParams::perpendicular_weight,
          {.unit = "1",
           .description = "relative weight of the 'no motion perpendicular to L' objective "
                          "rows (0: only the constraint limits the offset)",
           .min = 0.0});
  }
};

class MoveAlongLine final : public vfkit::Primitive {
 public:
  explicit MoveAlongLine(const MoveAlongLineParams& params)
      : params_(params), R_line_base_(vfkit::basis_with_z(params.direction.normalized())) {}

  ErrorShape shape() const noexcept override { return ErrorShape::polygon; }
  int objective_rows() const noexcept override { return 3; }

  bool update(const FrameState& frame, const UserCommand& user) noexcept override {
    if (!frame.p_base.allFinite() || !user.dx_desired.allFinite()) return false;
    offset_ = frame.p_base - params_.point;
    along_target_ = params_.gain * R_line_base_.col(2).dot(user.dx_desired.head<3>());
    return true;
  }

  // Row 0: motion along l_r, target gain * l_r' dp_desired. Rows 1-2: the two components
  // perpendicular to L, target 0, scaled by sqrt(perpendicular_weight).
  void objective(ObjectiveBlock& block) const noexcept override {
    const double s = std::sqrt(params_.perpendicular_weight);
    block.rows.setZero();
    block.rows.block<1, 3>(0, 0) = R_line_base_.col(2).transpose();
    block.rows.block<1, 3>(1, 0) = s * R_line_base_.col(0).transpose();
    block.rows.block<1, 3>(2, 0) = s * R_line_base_.col(1).transpose();
    block.target.setZero();
    block.target(0) = along_target_;
  }

  // e(dx) = H R_p' (p + dp - x0): the offset from L in the plane normal to l_r (the third
  // component is zero by construction and not used); de/ddx = [H R_p'  0], constant.
  void error(const Vector6& dx, ErrorValue& value) const noexcept override {
    const Vector3 d = offset_ + dx.head<3>();
    value.e << R_line_base_.col(0).dot(d), R_line_base_.col(1).dot(d), 0.0;
    value.de_ddx.setZero();
    value.de_ddx.block<2, 3>(0, 0) = R_line_base_.leftCols<2>().transpose();
  }

 private:
  MoveAlongLineParams params_;
  Matrix3 R_line_base_;               // R_p: columns a, b (normal to L) and l_r
  Vector3 offset_ = Vector3::Zero();  // p - x0 (m)
  double along_target_ = 0.0;         // desired motion along l_r this cycle (m)
};

}  // namespace

VFKIT_PRIMITIVE_PLUGIN(MoveAlongLine, MoveAlongLineParams,
                       "Keep the frame origin within a cylinder around a line and move along it "
                       "with the user (Table I: move along a line)")
