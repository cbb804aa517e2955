#include <random>
#include <string>

#include <gtest/gtest.h>

#include "vfkit/plugin_registry.h"

namespace {

vfkit::PluginPtr<vfkit::Primitive> make(const vfkit::PluginRegistry& registry,
                                        const vfkit::Json& params) {
  return registry.create_primitive("stay_inside_cylinder", params, {});
}

TEST(StayInsideCylinder, ErrorNormIsTheDistanceToTheAxis) {
  vfkit::PluginRegistry registry;
  auto p = make(registry, {{"point", {0.1, 0, 0}}, {"axis", {0, 0, 2}}});
  EXPECT_EQ(p->shape(), vfkit::ErrorShape::polygon);
  vfkit::FrameState frame;
  frame.p_base = {0.13, 0.04, 0.5};  // 3-4-5: 0.05 from the axis x = 0.1, y = 0
  ASSERT_TRUE(p->update(frame, {}));
  EXPECT_NEAR(p->nominal_error(), 0.05, 1e-15);
}

TEST(StayInsideCylinder, DerivativeMatchesCentralDifferences) {
  vfkit::PluginRegistry registry;
  auto p = make(registry, {{"point", {0, 0, 0}}, {"axis", {0, 1, 1}}});
  vfkit::FrameState frame;
  frame.p_base = {0.01, 0.02, -0.03};
  ASSERT_TRUE(p->update(frame, {}));
  vfkit::Vector6 dx;
  dx << 1e-3, -2e-3, 3e-3, 0.1, 0.2, 0.3;
  vfkit::ErrorValue at;
  p->error(dx, at);
  for (int k = 0; k < 6; ++k) {
    vfkit::Vector6 plus = dx, minus = dx;
    plus(k) += 1e-6;
    minus(k) -= 1e-6;
    vfkit::ErrorValue ep, em;
    p->error(plus, ep);
    p->error(minus, em);
    const Eigen::Vector2d fd = (ep.e.head<2>() - em.e.head<2>()) / 2e-6;
    EXPECT_LT((at.de_ddx.block<2, 1>(0, k) - fd).norm(), 1e-8) << "column " << k;
  }
}

TEST(StayInsideCylinder, ObjectiveFollowsTheUser) {
  vfkit::PluginRegistry registry;
  auto p = make(registry, {{"point", {0, 0, 0}}});
  vfkit::UserCommand user;
  user.dx_desired << 1e-4, 2e-4, 3e-4, 0, 0, 0;
  ASSERT_TRUE(p->update(vfkit::FrameState{}, user));
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  p->objective(block);
  EXPECT_EQ(block.target, user.dx_desired.head<3>());
}

TEST(StayInsideCylinder, ZeroAxisIsRejectedByName) {
  vfkit::PluginRegistry registry;
  try {
    make(registry, {{"point", {0, 0, 0}}, {"axis", {0, 0, 0}}});
    FAIL() << "no error";
  } catch (const vfkit::InputError& e) {
    EXPECT_EQ(std::string(e.what()), "axis: expected a non-zero vector, got [0,0,0]");
  }
}

}  // namespace
