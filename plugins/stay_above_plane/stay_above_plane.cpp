// stay_above_plane: keep the frame origin p in the half-space above a plane (point x0, unit
// normal d towards the free side) and move it freely with the user (Table I, row 5).
// Derivation and the sign convention of the region radius: README.md.

#include <cmath>

#include "vfkit/sdk/params.h"
#include "vfkit/sdk/plugin.h"
#include "vfkit/sdk/primitive.h"

namespace {

using vfkit::ErrorShape;
using vfkit::ErrorValue;
using vfkit::FrameState;
using vfkit::ObjectiveBlock;
using vfkit::UserCommand;
using vfkit::Vector3;
using vfkit::Vector6;

struct StayAbovePlaneParams {
  Vector3 point = Vector3::Zero();
  Vector3 normal = Vector3::UnitZ();
  double gain = 1.0;

  static void describe(vfkit::ParamSchema<StayAbovePlaneParams>& s) {
    s.add("point", &StayAbovePlaneParams::point,
          {.unit = "m",
           .description = "a point x0 of the plane in the base frame",
           .required = true});
    s.add("normal", &StayAbovePlaneParams::normal,
          {.unit = "1",
           .description = "plane normal d in the base frame, pointing to the free half-space "
                          "(normalised on load)",
           .required = true,
           .nonzero = true});
    s.add("gain", &StayAbovePlaneParams::gain,
          {.unit = "1",
           .description = "scale on the user's desired translation (objective target)",
           .min = 0.0,
           .max = 1.0});
  }
};

class StayAbovePlane final : public vfkit::Primitive {
 public:
  explicit StayAbovePlane(const StayAbovePlaneParams& params)
      : params_(params), d_(params.normal.normalized()) {}

  ErrorShape shape() const noexcept override { return ErrorShape::halfspace; }
  int objective_rows() const noexcept override { return 3; }

  bool update(const FrameState& frame, const UserCommand& user) noexcept override {
    if (!frame.p_base.allFinite() || !user.dx_desired.allFinite()) return false;
    offset_ = frame.p_base - params_.point;
    target_ = params_.gain * user.dx_desired.head<3>();
    return true;
  }

  void objective(ObjectiveBlock& block) const noexcept override {
    block.rows.setZero();
    block.rows.leftCols<3>().setIdentity();
    block.target = target_;
  }

  // e(dx) = -d' (p + dp - x0): the depth below the plane; e <= r keeps p at most r below it
  // (r < 0: at least |r| above). de/ddx = [-d' 0], constant.
  void error(const Vector6& dx, ErrorValue& value) const noexcept override {
    value.e.setZero();
    value.e(0) = -d_.dot(offset_ + dx.head<3>());
    value.de_ddx.setZero();
    value.de_ddx.block<1, 3>(0, 0) = -d_.transpose();
  }

 private:
  StayAbovePlaneParams params_;
  Vector3 d_;
  Vector3 offset_ = Vector3::Zero();  // p - x0 (m)
  Vector3 target_ = Vector3::Zero();  // desired translation this cycle (m)
};

}  // namespace

VFKIT_PRIMITIVE_PLUGIN(StayAbovePlane, StayAbovePlaneParams,
                       "Keep the frame origin above a plane and move freely with the user "
                       "(Table I: stay above a plane)")
