// maintain_direction: keep the tool direction l_t (frame z axis) near a reference direction
// l_r (Table I, row 2). Derivation, and where it differs from Table II: README.md.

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

struct MaintainDirectionParams {
  Vector3 direction = Vector3::UnitZ();
  bool follow_user = false;
  double return_gain = 0.0;

  static void describe(vfkit::ParamSchema<MaintainDirectionParams>& s) {
    s.add("direction", &MaintainDirectionParams::direction,
          {.unit = "1",
           .description = "reference direction l_r in the base frame (normalised on load)",
           .required = true,
           .nonzero = true});
    s.add("follow_user", &MaintainDirectionParams::follow_user,
          {.unit = "",
           .description = "objective target includes the user's desired rotation "
                          "(true: free rotation inside the regions; false: hold still)"});
    s.add("return_gain", &MaintainDirectionParams::return_gain,
          {.unit = "1",
           .description = "fraction of the rotation that aligns l_t with l_r asked for per "
                          "cycle as an objective target (0: no pull back)",
           .min = 0.0,
           .max = 1.0});
  }
};

class MaintainDirection final : public vfkit::Primitive {
 public:
  explicit MaintainDirection(const MaintainDirectionParams& params)
      : params_(params),
        l_r_(params.direction.normalized()),
        skew_l_r_(vfkit::skew(l_r_)),
        plane_(vfkit::basis_with_z(l_r_).leftCols<2>()) {}

  // l' x l_r is normal to l_r: the error lives in that plane, so its region is a disc there
  // (a polygon in the linear form), not a ball.
  ErrorShape shape() const noexcept override { return ErrorShape::polygon; }
  RegionUnit region_unit() const noexcept override { return RegionUnit::angle; }
  int objective_rows() const noexcept override { return 3; }

  bool update(const FrameState& frame, const UserCommand& user) noexcept override {
    if (!frame.R_base.allFinite() || !user.dx_desired.allFinite()) return false;
    l_t_ = frame.R_base.col(2);
    if (!(std::abs(l_t_.norm() - 1.0) < 1e-6)) return false;
    skew_l_t_ = vfkit::skew(l_t_);
    target_ = params_.return_gain * alignment_rotation();
    if (params_.follow_user) target_ += user.dx_desired.tail<3>();
    return true;
  }

  void objective(ObjectiveBlock& block) const noexcept override {
    block.rows.setZero();
    block.rows.rightCols<3>().setIdentity();
    block.target = target_;
  }

  // e(dx) = P' (l' x l_r) with l' = l_t + dw x l_t and P = [a b] an orthonormal basis of the
  // plane normal to l_r (l' x l_r lies in it, so |e| = |l' x l_r|). Since l' x l_r = -[l_r]x l'
  // and dl'/ddw = -[l_t]x, de/ddw = P' [l_r]x [l_t]x (constant: e is affine in dw).
  void error(const Vector6& dx, ErrorValue& value) const noexcept override {
    const Vector3 l = vfkit::linearised_direction(l_t_, dx.tail<3>());
    value.e << plane_.transpose() * l.cross(l_r_), 0.0;
    value.de_ddx.setZero();
    value.de_ddx.block<2, 3>(0, 3) = plane_.transpose() * skew_l_r_ * skew_l_t_;
  }

 private:
  // The rotation vector (axis * angle) that turns l_t onto l_r about their common normal.
  Vector3 alignment_rotation() const noexcept {
    const Vector3 n = l_t_.cross(l_r_);
    const double s = n.norm();
    const double angle = std::atan2(s, l_t_.dot(l_r_));
    if (s > 1e-12) return n * (angle / s);
    if (angle < 1.0) return Vector3::Zero();          // aligned
    return vfkit::basis_with_z(l_t_).col(0) * angle;  // opposite: any normal axis
  }

  MaintainDirectionParams params_;
  Vector3 l_r_;
  Matrix3 skew_l_r_;
  Eigen::Matrix<double, 3, 2> plane_;  // a, b: orthonormal, normal to l_r
  Vector3 l_t_ = Vector3::UnitZ();
  Matrix3 skew_l_t_ = Matrix3::Zero();
  Vector3 target_ = Vector3::Zero();  // desired rotation increment (rad)
};

}  // namespace

VFKIT_PRIMITIVE_PLUGIN(MaintainDirection, MaintainDirectionParams,
                       "Keep the tool direction within a cone around a reference direction "
                       "(Table I: maintain a direction)")
