// follow_input: an objective-only primitive. The frame (normally the handle the user holds)
// moves proportionally to the user's force and torque: Step 1 of the paper, dx_d = k tau.
// The core computes dx_desired = gain * wrench * period with the assembly's bound on the step;
// this primitive turns it into objective rows. See README.md.

#include "vfkit/sdk/params.h"
#include "vfkit/sdk/plugin.h"
#include "vfkit/sdk/primitive.h"

namespace {

using vfkit::ErrorShape;
using vfkit::ErrorValue;
using vfkit::FrameState;
using vfkit::ObjectiveBlock;
using vfkit::UserCommand;
using vfkit::Vector6;

struct FollowInputParams {
  bool translation = true;
  bool rotation = true;
  double gain = 1.0;

  static void describe(vfkit::ParamSchema<FollowInputParams>& s) {
    s.add("translation", &FollowInputParams::translation,
          {.unit = "", .description = "follow the user's force: 3 rows over dp"});
    s.add("rotation", &FollowInputParams::rotation,
          {.unit = "", .description = "follow the user's torque: 3 rows over dw"});
    s.add("gain", &FollowInputParams::gain,
          {.unit = "1",
           .description = "scale on the desired increment (<= 1 keeps the assembly's step bound)",
           .min = 0.0,
           .max = 1.0});
  }
};

class FollowInput final : public vfkit::Primitive {
 public:
  explicit FollowInput(const FollowInputParams& params) : params_(params) {
    if (!params.translation && !params.rotation) {
      throw vfkit::InputError("rotation",
                              "expected true when translation is false (the primitive would "
                              "have no objective rows), got false");
    }
    rows_ = (params.translation ? 3 : 0) + (params.rotation ? 3 : 0);
  }

  ErrorShape shape() const noexcept override { return ErrorShape::none; }
  int objective_rows() const noexcept override { return rows_; }

  bool update(const FrameState&, const UserCommand& user) noexcept override {
    if (!user.dx_desired.allFinite()) return false;
    target_ = params_.gain * user.dx_desired;
    return true;
  }

  // Identity rows on the selected components of dx, target gain * dx_desired.
  void objective(ObjectiveBlock& block) const noexcept override {
    block.rows.setZero();
    int row = 0;
    if (params_.translation) {
      block.rows.block<3, 3>(row, 0).setIdentity();
      block.target.segment<3>(row) = target_.head<3>();
      row += 3;
    }
    if (params_.rotation) {
      block.rows.block<3, 3>(row, 3).setIdentity();
      block.target.segment<3>(row) = target_.tail<3>();
    }
  }

  void error(const Vector6&, ErrorValue& value) const noexcept override {
    value.e.setZero();
    value.de_ddx.setZero();
  }

  double nominal_error() const noexcept override { return 0.0; }

 private:
  FollowInputParams params_;
  int rows_ = 6;
  Vector6 target_ = Vector6::Zero();
};

}  // namespace

VFKIT_PRIMITIVE_PLUGIN(FollowInput, FollowInputParams,
                       "Objective only: the frame moves proportionally to the user's force and "
                       "torque (Step 1: dx_d = k tau)")
