// A primitive that exists only to test the plugin boundary: its code, vtable and destructor
// live in this library, so calling it after the registry is gone proves the library stayed.

#include <vfkit/sdk/plugin.h>

namespace {

struct ProbeParams {
  double value = 1.0;
  static void describe(vfkit::ParamSchema<ProbeParams>& s) {
    s.add("value", &ProbeParams::value,
          {.unit = "m", .description = "returned as the nominal error", .min = 0.0});
  }
};

class LifetimeProbe final : public vfkit::Primitive {
 public:
  explicit LifetimeProbe(const ProbeParams& p) : value_(p.value) {}
  vfkit::ErrorShape shape() const noexcept override { return vfkit::ErrorShape::halfspace; }
  int objective_rows() const noexcept override { return 0; }
  bool update(const vfkit::FrameState&, const vfkit::UserCommand&) noexcept override {
    return true;
  }
  void objective(vfkit::ObjectiveBlock&) const noexcept override {}
  void error(const vfkit::Vector6&, vfkit::ErrorValue& v) const noexcept override {
    v.e[0] = value_;
  }

 private:
  double value_;
};

}  // namespace

VFKIT_PRIMITIVE_PLUGIN(LifetimeProbe, ProbeParams, "test probe for library lifetime")
