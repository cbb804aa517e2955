// port: the tool shaft passes near an entry port (Section IV, the tool shaft frame {s}). The
// task frame is the core's `closest_point` frame: its origin P_s is the point of the shaft
// closest to the port and its z axis is the tool direction l_t. The error is the offset of
// the port from the shaft line, in the plane normal to l_t; motion along the shaft is free.
// Derivation: README.md.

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

struct PortParams {
  Vector3 port = Vector3::Zero();
  double return_gain = 0.0;

  static void describe(vfkit::ParamSchema<PortParams>& s) {
    s.add("port", &PortParams::port,
          {.unit = "m",
           .description = "entry port position in the base frame (normally the target of the "
                          "fixture's closest_point frame)",
           .required = true});
    s.add("return_gain", &PortParams::return_gain,
          {.unit = "1",
           .description = "fraction of the shaft's offset from the port asked for per cycle as "
                          "an objective target (0: no lateral motion asked for)",
           .min = 0.0,
           .max = 1.0});
  }
};

class Port final : public vfkit::Primitive {
 public:
  explicit Port(const PortParams& params) : params_(params) {}

  ErrorShape shape() const noexcept override { return ErrorShape::polygon; }
  // The error is the port's offset from the whole shaft line: a frame clamped to a segment
  // would constrain a point the error does not see.
  vfkit::FrameRequirement frame_requirement() const noexcept override {
    return {.closest_point = true, .target = params_.port, .allows_segment = false};
  }
  int objective_rows() const noexcept override { return 2; }

  bool update(const FrameState& frame, const UserCommand&) noexcept override {
    if (!frame.p_base.allFinite() || !frame.R_base.allFinite()) return false;
    l_t_ = frame.R_base.col(2);
    if (!(std::abs(l_t_.norm() - 1.0) < 1e-6)) return false;
    skew_l_t_ = vfkit::skew(l_t_);
    basis_ = vfkit::basis_with_z(l_t_);
    offset_ = frame.p_base - params_.port;
    return true;
  }

  // Rows: the two directions normal to the shaft, over dp. Target: 0 (no lateral motion of
  // the shaft point), or -return_gain times the current lateral offset.
  void objective(ObjectiveBlock& block) const noexcept override {
    block.rows.setZero();
    block.rows.block<1, 3>(0, 0) = basis_.col(0).transpose();
    block.rows.block<1, 3>(1, 0) = basis_.col(1).transpose();
    block.target(0) = -params_.return_gain * basis_.col(0).dot(offset_);
    block.target(1) = -params_.return_gain * basis_.col(1).dot(offset_);
  }

  // On the linearised state the shaft line passes through P_s + dp with direction
  // l' = l_t + dw x l_t, n = l' / |l'|. With d = P_s + dp - port the offset of the port from
  // the line is u = d - n (n' d) (|u| is the exact distance), and e = [a b]' u with a, b the
  // directions normal to l_t at dx = 0. Derivatives:
  //   du/dd = I - n n',  du/dn = -(n d' + (n' d) I),  dn/dl' = (I - n n') / |l'|,
  //   dl'/ddw = -[l_t]x.
  void error(const Vector6& dx, ErrorValue& value) const noexcept override {
    const Vector3 d = offset_ + dx.head<3>();
    const Vector3 l = vfkit::linearised_direction(l_t_, dx.tail<3>());
    const double l_norm = l.norm();
    const Vector3 n = l / l_norm;
    const double along = n.dot(d);
    const Vector3 u = d - along * n;
    const Matrix3 normal_projector = Matrix3::Identity() - n * n.transpose();
    const Matrix3 du_dn = -(n * d.transpose() + along * Matrix3::Identity());
    const auto B = basis_.leftCols<2>();
    value.e << B.col(0).dot(u), B.col(1).dot(u), 0.0;
    value.de_ddx.setZero();
    value.de_ddx.block<2, 3>(0, 0) = B.transpose() * normal_projector;
    value.de_ddx.block<2, 3>(0, 3) =
        B.transpose() * du_dn * normal_projector * (-skew_l_t_) / l_norm;
  }

 private:
  PortParams params_;
  Vector3 l_t_ = Vector3::UnitZ();
  Matrix3 skew_l_t_ = Matrix3::Zero();
  Matrix3 basis_ = Matrix3::Identity();  // a, b normal to l_t, and l_t
  Vector3 offset_ = Vector3::Zero();     // P_s - port (m)
};

}  // namespace

VFKIT_PRIMITIVE_PLUGIN(Port, PortParams,
                       "Keep the tool shaft through an entry port, free to slide along the shaft "
                       "(Section IV: tool shaft frame)")
