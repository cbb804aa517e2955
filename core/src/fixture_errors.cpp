#include "vfkit/fixture_errors.h"

#include <algorithm>
#include <limits>
#include <string>

#include "task_frames.h"

namespace vfkit {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

struct FixtureErrors::Impl {
  struct Entry {
    PluginPtr<Primitive> primitive;  // null: unconstrained fixture
    int frame = 0;
    FixtureLayout layout;
    FixturePose pose;
    FrameState seen;   // the frame's state in the fixture's frame, when the fixture moved
    ErrorValue value;  // error(0) at the last evaluate(); zero when it failed there
  };
  PluginPtr<Robot> robot;
  std::vector<std::unique_ptr<TaskFrame>> frames;
  std::vector<FrameState> states;
  std::vector<Entry> entries;
  UserCommand idle;
};

FixtureErrors::FixtureErrors(const Assembly& a, const PluginRegistry& registry)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  const ParamContext context{a.base_dir};
  s.robot = registry.create_robot(a.robot.plugin, a.robot.params, context);
  for (const FrameSpec& spec : a.frames) {
    s.frames.push_back(make_task_frame(spec));
    s.states.emplace_back();
    s.frames.back()->configure(*s.robot, s.states.back());
  }
  s.idle.period = a.period;
  for (const FixtureSpec& spec : a.fixtures) {
    Impl::Entry e;
    for (std::size_t k = 0; k < a.frames.size(); ++k) {
      if (a.frames[k].name == spec.frame) e.frame = static_cast<int>(k);
    }
    e.seen.J_base.setZero(6, s.robot->dof());
    if (spec.constraint) {
      e.primitive = registry.create_primitive(spec.primitive, spec.params, context);
      e.layout =
          make_fixture_layout(spec.constraint, e.primitive->shape(), e.primitive->region_unit());
    }
    s.entries.push_back(std::move(e));
  }
}

FixtureErrors::~FixtureErrors() = default;

int FixtureErrors::size() const noexcept { return static_cast<int>(impl_->entries.size()); }

bool FixtureErrors::constrained(int index) const noexcept {
  return impl_->entries[static_cast<std::size_t>(index)].primitive != nullptr;
}

ErrorShape FixtureErrors::shape(int index) const noexcept {
  const auto& p = impl_->entries[static_cast<std::size_t>(index)].primitive;
  return p ? p->shape() : ErrorShape::none;
}

double FixtureErrors::enforced(int index) const noexcept {
  return layout(index).enforced_limit.outer;
}

const FixtureLayout& FixtureErrors::layout(int index) const noexcept {
  return impl_->entries[static_cast<std::size_t>(index)].layout;
}

bool FixtureErrors::evaluate(const Eigen::Ref<const VectorX>& q,
                             std::span<double> errors) noexcept {
  Impl& s = *impl_;
  std::fill(errors.begin(), errors.end(), kNaN);
  if (!s.robot->set_configuration(q)) return false;
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    if (!s.frames[i]->update(*s.robot, s.states[i])) return false;
  }
  for (std::size_t i = 0; i < s.entries.size() && i < errors.size(); ++i) {
    Impl::Entry& e = s.entries[i];
    if (!e.primitive) continue;
    const FrameState& state = s.states[static_cast<std::size_t>(e.frame)];
    if (e.pose.moved()) e.pose.to_fixture(state, e.seen);
    e.value = ErrorValue{};
    // The idle user command is zero in every frame.
    if (!e.primitive->update(e.pose.moved() ? e.seen : state, s.idle)) continue;
    ErrorValue& value = e.value;
    e.primitive->error(Vector6::Zero(), value);
    const ErrorShape shape = e.primitive->shape();
    errors[i] =
        shape == ErrorShape::halfspace ? value.e[0] : value.e.head(error_dimension(shape)).norm();
  }
  return true;
}

void FixtureErrors::set_pose(int index, const FixturePose& pose) noexcept {
  Impl::Entry& e = impl_->entries[static_cast<std::size_t>(index)];
  e.pose = pose;
  if (e.frame >= 0) {
    follow_fixture_pose(*impl_->frames[static_cast<std::size_t>(e.frame)], pose.X_base_fixture());
  }
}

const FrameState& FixtureErrors::frame_state(int index) const noexcept {
  return impl_->states[static_cast<std::size_t>(index)];
}

const ErrorValue& FixtureErrors::linearisation(int index) const noexcept {
  return impl_->entries[static_cast<std::size_t>(index)].value;
}

const Robot& FixtureErrors::robot() const noexcept { return *impl_->robot; }

bool FixtureErrors::linearise_at(int index, const FrameState& state, ErrorValue& value) noexcept {
  Impl::Entry& e = impl_->entries[static_cast<std::size_t>(index)];
  value = ErrorValue{};
  if (!e.primitive) return false;
  if (e.pose.moved()) e.pose.to_fixture(state, e.seen);
  if (!e.primitive->update(e.pose.moved() ? e.seen : state, impl_->idle)) return false;
  e.primitive->error(Vector6::Zero(), value);
  return value.e.allFinite() && value.de_ddx.allFinite();
}

}  // namespace vfkit
