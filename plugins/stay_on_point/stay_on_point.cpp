// stay_on_point: keep the frame origin p near a reference point x0 (Table I, row 1).
// Derivation and parameters: README.md.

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

struct StayOnPointParams {
  Vector3 point = Vector3::Zero();
  bool follow_user = false;
  double return_gain = 0.0;

  static void describe(vfkit::ParamSchema<StayOnPointParams>& s) {
    s.add(
        "point", &StayOnPointParams::point,
        {.unit = "m", .description = "reference position x0 in the base frame", .required = true});
    s.add("follow_user", &StayOnPointParams::follow_user,
          {.unit = "",
           .description = "objective target includes the user's desired translation "
                          "(true: free motion inside the regions; false: hold still)"});
    s.add("return_gain", &StayOnPointParams::return_gain,
          {.unit = "1",
           .description = "fraction of the offset x0 - p asked for per cycle as an "
                          "objective target (0: no pull back toward x0)",
           .min = 0.0,
           .max = 1.0});
  }
};

class StayOnPoint final : public vfkit::Primitive {
 public:
  explicit StayOnPoint(const StayOnPointParams& params) : params_(params) {}

  ErrorShape shape() const noexcept override { return ErrorShape::sphere; }
  int objective_rows() const noexcept override { return 3; }

  bool update(const FrameState& frame, const UserCommand& user) noexcept override {
    if (!frame.p_base.allFinite() || !user.dx_desired.allFinite()) return false;
    offset_ = frame.p_base - params_.point;
    target_ = -params_.return_gain * offset_;
    if (params_.follow_user) target_ += user.dx_desired.head<3>();
    return true;
  }

  void objective(ObjectiveBlock& block) const noexcept override {
    block.rows.setZero();
    block.rows.leftCols<3>().setIdentity();
    block.target = target_;
  }

  // e(dx) = p + dp - x0; de/ddx = [I 0], constant.
  void error(const Vector6& dx, ErrorValue& value) const noexcept override {
    value.e = offset_ + dx.head<3>();
    value.de_ddx.setZero();
    value.de_ddx.leftCols<3>().setIdentity();
  }

 private:
  StayOnPointParams params_;
  Vector3 offset_ = Vector3::Zero();  // p - x0 at the current configuration (m)
  Vector3 target_ = Vector3::Zero();  // desired increment of p this cycle (m)
};

}  // namespace

VFKIT_PRIMITIVE_PLUGIN(
    StayOnPoint, StayOnPointParams,
    "Keep the frame origin within a ball around a point (Table I: stay on a point)")
