// A primitive that exists only for the fail-safe tests: an objective of one row, "stay at
// rest along base x" (cost w (dx_x)^2, target 0), no constraint of its own. It fails on
// demand by where its frame is:
//   - update() returns false where the frame origin's x > `fail_above` (a primitive that cannot
//     compute its geometry);
//   - where the frame origin's x > `huge_above` its objective row is 1e200 instead of 1, so the
//     assembled Hessian w J' r' r J overflows to infinity (a finite but absurd primitive output
//     that only the assembled problem shows).

#include <vfkit/sdk/plugin.h>

namespace {

struct GlitchParams {
  double fail_above = 1e9;
  double huge_above = 1e9;
  static void describe(vfkit::ParamSchema<GlitchParams>& s) {
    s.add("fail_above", &GlitchParams::fail_above,
          {.unit = "m", .description = "update() returns false where the frame's x > fail_above"});
    s.add("huge_above", &GlitchParams::huge_above,
          {.unit = "m",
           .description = "the objective row is 1e200 (not 1) where the frame's x > huge_above"});
  }
};

class Glitch final : public vfkit::Primitive {
 public:
  explicit Glitch(const GlitchParams& p) : fail_above_(p.fail_above), huge_above_(p.huge_above) {}
  vfkit::ErrorShape shape() const noexcept override { return vfkit::ErrorShape::halfspace; }
  int objective_rows() const noexcept override { return 1; }
  bool update(const vfkit::FrameState& frame, const vfkit::UserCommand&) noexcept override {
    x_ = frame.p_base.x();
    return !(x_ > fail_above_);
  }
  void objective(vfkit::ObjectiveBlock& block) const noexcept override {
    block.rows.setZero();
    block.rows(0, 0) = x_ > huge_above_ ? 1e200 : 1.0;
    block.target.setZero();
  }
  void error(const vfkit::Vector6& dx, vfkit::ErrorValue& v) const noexcept override {
    v.e[0] = dx[0] - 1.0;  // never used as a constraint by the tests: far inside
    v.de_ddx.setZero();
    v.de_ddx(0, 0) = 1.0;
  }

 private:
  double fail_above_;
  double huge_above_;
  double x_ = 0.0;
};

}  // namespace

VFKIT_PRIMITIVE_PLUGIN(Glitch, GlitchParams, "test primitive: fails or overflows on demand")
