// stay_inside_cylinder: the tutorial primitive of docs/primitives.md. The frame origin p stays
// inside a cylinder of axis (x0, l) and moves freely with the user. The cylinder's radius is
// the fixture's region radius (preferred / limit), so one plugin gives hard and soft tubes.

#include "vfkit/sdk/params.h"
#include "vfkit/sdk/plugin.h"
#include "vfkit/sdk/primitive.h"
#include "vfkit/sdk/primitive_geometry.h"

namespace {

struct StayInsideCylinderParams {
  vfkit::Vector3 point = vfkit::Vector3::Zero();
  vfkit::Vector3 axis = vfkit::Vector3::UnitZ();

  static void describe(vfkit::ParamSchema<StayInsideCylinderParams>& s) {
    s.add("point", &StayInsideCylinderParams::point,
          {.unit = "m",
           .description = "a point x0 of the cylinder's axis, base frame",
           .required = true});
    s.add("axis", &StayInsideCylinderParams::axis,
          {.unit = "1",
           .description = "direction of the axis, base frame (normalised on load)",
           .nonzero = true});
  }
};

class StayInsideCylinder final : public vfkit::Primitive {
 public:
  explicit StayInsideCylinder(const StayInsideCylinderParams& params)
      : point_(params.point), basis_(vfkit::basis_with_z(params.axis.normalized())) {}

  vfkit::ErrorShape shape() const noexcept override { return vfkit::ErrorShape::polygon; }
  int objective_rows() const noexcept override { return 3; }

  bool update(const vfkit::FrameState& frame, const vfkit::UserCommand& user) noexcept override {
    if (!frame.p_base.allFinite() || !user.dx_desired.allFinite()) return false;
    offset_ = frame.p_base - point_;
    target_ = user.dx_desired.head<3>();
    return true;
  }

  // Free motion with the user: rows [I 0], target dp_desired.
  void objective(vfkit::ObjectiveBlock& block) const noexcept override {
    block.rows.setZero();
    block.rows.leftCols<3>().setIdentity();
    block.target = target_;
  }

  // e = [a b]' (p + dp - x0): the offset from the axis; de/ddx = [[a b]' 0].
  void error(const vfkit::Vector6& dx, vfkit::ErrorValue& value) const noexcept override {
    const vfkit::Vector3 d = offset_ + dx.head<3>();
    value.e << basis_.col(0).dot(d), basis_.col(1).dot(d), 0.0;
    value.de_ddx.setZero();
    value.de_ddx.block<2, 3>(0, 0) = basis_.leftCols<2>().transpose();
  }

 private:
  vfkit::Vector3 point_;
  vfkit::Matrix3 basis_;  // a, b normal to the axis, and the axis
  vfkit::Vector3 offset_ = vfkit::Vector3::Zero();
  vfkit::Vector3 target_ = vfkit::Vector3::Zero();
};

}  // namespace

VFKIT_PRIMITIVE_PLUGIN(StayInsideCylinder, StayInsideCylinderParams,
                       "Keep the frame origin inside a cylinder, free motion with the user")
