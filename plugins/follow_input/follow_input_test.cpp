#include <gtest/gtest.h>

#include "allocation_counter.h"
#include "primitive_checks.h"
#include "vfkit/plugin_registry.h"

namespace {

using vfkit::ErrorShape;
using vfkit::Json;
using vfkit::Vector6;
namespace vt = vfkit::testing;

class FollowInputTest : public ::testing::Test {
 protected:
  vfkit::PluginPtr<vfkit::Primitive> make(const Json& params) {
    return registry_.create_primitive("follow_input", params, {});
  }
  vfkit::PluginRegistry registry_;
};

Vector6 some_desired() {
  Vector6 d;
  d << 1e-4, -2e-4, 3e-4, 1e-3, -2e-3, 3e-3;
  return d;
}

TEST_F(FollowInputTest, DefaultsFollowAllSixComponents) {
  auto p = make(Json::object());
  EXPECT_EQ(p->shape(), ErrorShape::none);
  ASSERT_EQ(p->objective_rows(), 6);
  ASSERT_TRUE(p->update(vfkit::FrameState{}, vt::command_with(some_desired())));
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(6, 6), vfkit::VectorX::Zero(6)};
  p->objective(block);
  EXPECT_EQ(block.rows, (Eigen::Matrix<double, 6, 6>::Identity()));
  EXPECT_EQ(block.target, some_desired());
  EXPECT_EQ(p->nominal_error(), 0.0);
}

TEST_F(FollowInputTest, TranslationOnlyWithGain) {
  auto p = make({{"rotation", false}, {"gain", 0.5}});
  ASSERT_EQ(p->objective_rows(), 3);
  ASSERT_TRUE(p->update(vfkit::FrameState{}, vt::command_with(some_desired())));
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  p->objective(block);
  Eigen::Matrix<double, 3, 6> expected = Eigen::Matrix<double, 3, 6>::Zero();
  expected.leftCols<3>().setIdentity();
  EXPECT_EQ(block.rows, expected);
  EXPECT_LT((block.target - 0.5 * some_desired().head<3>()).norm(), 1e-18);
}

TEST_F(FollowInputTest, RotationOnly) {
  auto p = make({{"translation", false}});
  ASSERT_EQ(p->objective_rows(), 3);
  ASSERT_TRUE(p->update(vfkit::FrameState{}, vt::command_with(some_desired())));
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(3, 6), vfkit::VectorX::Zero(3)};
  p->objective(block);
  Eigen::Matrix<double, 3, 6> expected = Eigen::Matrix<double, 3, 6>::Zero();
  expected.rightCols<3>().setIdentity();
  EXPECT_EQ(block.rows, expected);
  EXPECT_EQ(vfkit::Vector3(block.target), vfkit::Vector3(some_desired().tail<3>()));
}

TEST_F(FollowInputTest, RejectsNonFiniteCommand) {
  auto p = make(Json::object());
  Vector6 bad = some_desired();
  bad(4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(p->update(vfkit::FrameState{}, vt::command_with(bad)));
}

TEST_F(FollowInputTest, RealTimeCallsDoNotAllocate) {
  auto p = make(Json::object());
  vfkit::ObjectiveBlock block{decltype(block.rows)::Zero(6, 6), vfkit::VectorX::Zero(6)};
  vfkit::ErrorValue value;
  vt::AllocationScope scope;
  ASSERT_TRUE(p->update(vfkit::FrameState{}, vt::command_with(some_desired())));
  p->objective(block);
  p->error(Vector6::Zero(), value);
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST_F(FollowInputTest, BadParametersAreNamed) {
  EXPECT_EQ(
      vt::creation_error(registry_, "follow_input", {{"translation", false}, {"rotation", false}}),
      "rotation: expected true when translation is false (the primitive would have no "
      "objective rows), got false");
  EXPECT_EQ(vt::creation_error(registry_, "follow_input", {{"gain", 1.5}}),
            "gain: expected a number in [0, 1], got 1.5");
  EXPECT_EQ(vt::creation_error(registry_, "follow_input", {{"translation", 1}}),
            "translation: expected true or false, got 1");
}

}  // namespace
