#include "vfkit/controller.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "assembly_check.h"
#include "task_frames.h"
#include "vfkit/fixture_errors.h"
#include "vfkit/fixture_layout.h"

namespace vfkit {

const char* to_string(CycleStatus status) noexcept {
  switch (status) {
    case CycleStatus::ok:
      return "ok";
    case CycleStatus::invalid_input:
      return "invalid_input";
    case CycleStatus::kinematics_error:
      return "kinematics_error";
    case CycleStatus::primitive_error:
      return "primitive_error";
    case CycleStatus::infeasible:
      return "infeasible";
    case CycleStatus::solver_failure:
      return "solver_failure";
    case CycleStatus::unsafe_solution:
      return "unsafe_solution";
  }
  return "unknown";
}

namespace {

// (n + m) n, the entries of H and A together: 8.4 million doubles, 64 MiB per copy.
constexpr long long kMaxProblemEntries = 8388608;

// A solution may exceed a hard bound by this much (m or rad) and still count as satisfying it:
// well above solver round-off at the radians scale, far below the robots' resolution (10 um).
constexpr double kFeasibilityTolerance = 1e-9;

// Re-solves with the limits pulled in by what the true kinematics showed, before the step is
// shortened instead (Controller::Impl::hold_true_boundaries).
constexpr int kMaxCorrections = 2;
// Step shortening: dq, dq/2, ... dq/2^kMaxHalvings; beyond that the controller holds.
constexpr int kMaxHalvings = 8;

// One fixture as the controller runs it: its primitive, its layout, and where its rows and
// slacks live in the problem.
struct Fixture {
  std::string name;
  PluginPtr<Primitive> primitive;
  int frame = 0;
  double weight = 1.0;
  double slack_weight = 0.0;
  // The band's stiffness K (N/m or N m/rad): given, or what slack_weight amounts to.
  double stiffness = 0.0;
  FixtureLayout layout;
  ObjectiveBlock objective;
  int first_row = 0;    // linear rows in A, or the nonlinear constraint's index
  int first_slack = 0;  // index among the slacks (variable n_dq + first_slack)
  // How far this cycle's correction pulls the forbidden boundary in (region units), after the
  // true kinematics at q + dq passed it; 0 outside a correction.
  double shrink = 0.0;
  // The shrink of the levels the accepted step was solved with (a failed re-solve returns to
  // it, so that problem() is always the problem the accepted step solves).
  double shrink_solved = 0.0;
  // The error at dq = 0 this cycle (region units), written by assemble().
  Vector3 e0 = Vector3::Zero();
  // A radial band's row normal u = e0 / ||e0|| (fixture_layout.h); kept while e0 = 0.
  Vector3 band_normal = Vector3::UnitX();
  // Where the fixture's geometry is (fixture_pose.h), and, when it moved, its frame's state
  // and the user's command seen from it: what the primitive and every Jacobian product use.
  FixturePose pose;
  FrameState seen;
  UserCommand seen_user;

  // The constraint's right-hand side this cycle (region units: a face offset for the linear
  // form, a radius or a half-space level otherwise; a radial band's row: the preferred radius)
  // and the bound of each slack. A shrink eats the band first, then the preferred level; a
  // ball's level never goes below 0.
  void levels(double& level, double& slack_bound) const noexcept {
    const bool ball = layout.shape != ErrorShape::halfspace;
    if (!layout.soft) {
      level = layout.level(layout.limit) - shrink;
      slack_bound = 0.0;
    } else {
      level = layout.preferred_level();
      slack_bound = layout.slack_bound() - shrink;
      if (slack_bound < 0.0) {
        level += slack_bound;
        slack_bound = 0.0;
      }
    }
    if (ball && level < 0.0) level = 0.0;
  }

  // The level of a radial band's faces this cycle: the limit's, pulled in by the shrink.
  double face_level() const noexcept { return std::max(layout.level(layout.limit) - shrink, 0.0); }

  // The nonlinear form's band on a ball, ||e|| <= level + s, is posed as m(||e||) <= level + s
  // with m(r) = (r^2 + r0^2) / (2 r0), the parabola tangent to r at r0 = this cycle's ||e(0)||
  // (at least the level, or a thousandth of the limit): m >= r, so the outer edge (s at its
  // bound) is never passed, and m = r with slope 1 at r0, so at equilibrium (dq = 0) the slack
  // is the penetration and its multiplier the spring force along the normal, as in the linear
  // form. Smooth everywhere and linear in s, unlike ||e|| itself (not differentiable at 0).
  // Returns r0 (region units).
  double ball_tangent_radius(double level) const noexcept {
    return std::max({e0.head(layout.dim).norm(), level, 1e-3 * layout.limit});
  }
};

// Throws InputError if fixture `spec`'s frame is not what its primitive requires.
void check_frame_requirement(const FrameRequirement& need, const Assembly& assembly, int frame,
                             const FixtureSpec& spec, const std::string& path) {
  if (!need.closest_point) return;
  const FrameSpec& f = assembly.frames[static_cast<std::size_t>(frame)];
  const std::string where = "frames[" + std::to_string(frame) + "]";
  if (f.type != FrameType::closest_point) {
    throw InputError(path + ".frame", "primitive '" + spec.primitive +
                                          "' needs a closest_point "
                                          "frame (the shaft point nearest its target); frame '" +
                                          f.name + "' is of type " + to_string(f.type));
  }
  const double gap = (f.target - need.target).norm();
  if (!(gap <= 1e-12 * (1.0 + need.target.norm()))) {
    std::ostringstream msg;
    msg << "frame '" << f.name << "' targets (" << f.target.transpose() << ") but primitive '"
        << spec.primitive << "' is defined at (" << need.target.transpose() << "), " << gap
        << " m apart: they must be the same point";
    throw InputError(where + ".target", msg.str());
  }
  if (!need.allows_segment && !f.segment.empty()) {
    throw InputError(where + ".segment",
                     "primitive '" + spec.primitive +
                         "' constrains the whole shaft line; a "
                         "segment would clamp the frame's point where its error does not see it "
                         "(limit the insertion with a stay_above_plane fixture instead)");
  }
}

// The joint step bound when the assembly sets none (rad or m per cycle): sqrt(2 r) for the
// smallest region radius r of a constrained fixture, the step at which the second-order term
// of a 1 m lever, |dq|^2 / 2, equals that radius, clamped to [kMinDefaultStep,
// kMaxDefaultStep]. It keeps the linearisation within the size of what it constrains; the
// true-kinematics check (Step 5) is what guarantees the boundary.
constexpr double kMinDefaultStep = 0.01;
constexpr double kMaxDefaultStep = 0.2;
double default_joint_step(const std::vector<Fixture>& fixtures) {
  double smallest = kInfinity;
  for (const Fixture& f : fixtures) {
    if (!f.layout.constrained() || f.layout.shape == ErrorShape::halfspace) continue;
    smallest = std::min(smallest, f.layout.limit);
  }
  if (smallest >= kInfinity) return kMaxDefaultStep;
  return std::clamp(std::sqrt(2.0 * smallest), kMinDefaultStep, kMaxDefaultStep);
}

}  // namespace

struct Controller::Impl final : NonlinearConstraints {
  Assembly assembly;
  PluginPtr<Robot> robot;
  PluginPtr<Solver> solver;
  std::vector<std::unique_ptr<TaskFrame>> frames;
  std::vector<FrameState> states;
  std::vector<Fixture> fixtures;
  std::vector<FixtureReport> reports;
  int input_frame = -1;
  int dof = 0;

  Problem problem;
  VectorX x;  // [dq; s], kept between cycles as the warm start
  VectorX q0;
  VectorX q_lower, q_upper, step;
  Jacobian task_joint;  // 6 x dof: a task-space metric times a frame Jacobian
  Eigen::Matrix<double, 3, Eigen::Dynamic> error_joint;  // de/ddx * J (dim x dof)
  UserCommand user;
  // The user's admittance as the objectives see it (measure_admittance()): for the
  // translation and the rotation parts, a = sum of w_i g_i over the fixtures whose objective
  // follows the input (weight w_i, target g_i dx_d), the mean gain g = a / sum w_i, and the
  // frame they act on. stiffness = w_s^2 / (a k T) with k the input's gain.
  double admittance_weight[2] = {0.0, 0.0};
  double admittance_gain[2] = {0.0, 0.0};
  int driven_frame = -1;
  // The feedback wrench's least-squares map from joint torques to a wrench at the driven frame.
  Eigen::Matrix<double, 6, 6> hand_metric;
  Eigen::LDLT<Eigen::Matrix<double, 6, 6>> hand_solver;
  VectorX joint_torque;
  // The true-kinematics check: its own robot, frames and primitives (FixtureErrors), the
  // errors at q and at the candidate q + dq, the candidate, and the last step that passed the
  // linearised checks.
  std::unique_ptr<FixtureErrors> truth;
  std::vector<double> error_now, error_next;
  VectorX q_next, x_solved;

  bool evaluate(const Eigen::Ref<const VectorX>& xv, Eigen::Ref<VectorX> c,
                Eigen::Ref<MatrixX> dc_dx) const noexcept override;
  void build(const PluginRegistry& registry);
  void measure_admittance();
  void assign_stiffness();
  void size_problem();
  CycleResult cycle(const Eigen::Ref<const VectorX>& q, const Vector6& wrench) noexcept;
  void assemble(const Eigen::Ref<const VectorX>& q) noexcept;
  double check_solution(int& culprit) const noexcept;
  int non_finite_culprit() noexcept;
  bool starts_beyond_its_boundary(const Fixture& f) const noexcept;
  void write_levels(const Fixture& f) noexcept;
  double true_excess(const Eigen::Ref<const VectorX>& q, int& culprit) noexcept;
  bool hold_true_boundaries(const Eigen::Ref<const VectorX>& q, CycleResult& result) noexcept;
  void report() noexcept;
  // K T times the input's gain for a fixture of `unit` (m/N or rad/(N m) per unit stiffness):
  // w_s^2 = K x this. 0 when no objective follows that part of the input.
  double compliance_per_stiffness(RegionUnit unit) const noexcept;
  void prepare_hand_map() noexcept;
  Vector6 hand_wrench(const Eigen::Ref<const VectorX>& torque) noexcept;
  void feedback(const Eigen::Ref<const VectorX>& dq, CycleResult& result) noexcept;
  bool user_valid = false;  // this cycle's dx_desired was computed (Step 1 ran)
  const FrameState& state_of(const Fixture& f) const noexcept {
    return f.pose.moved() ? f.seen : states[static_cast<std::size_t>(f.frame)];
  }
};

// ---------------------------------------------------------------------------------------------
// Construction

void Controller::Impl::build(const PluginRegistry& registry) {
  // A parsed assembly passes again; one built in C++ would otherwise put a fixture with an
  // unknown frame on frame 0, or a NaN weight into every cycle.
  check_assembly(assembly);
  const ParamContext context{assembly.base_dir};
  try {
    robot = registry.create_robot(assembly.robot.plugin, assembly.robot.params, context);
  } catch (const InputError& e) {
    throw e.within(e.path().empty() ? "robot.plugin" : "robot.params");
  }
  dof = robot->dof();
  const JointLimits& limits = robot->joint_limits();
  q_lower = limits.lower;
  q_upper = limits.upper;

  if (!assembly.robot.q0.empty() && static_cast<int>(assembly.robot.q0.size()) != dof) {
    throw InputError("robot.q0", "expected " + std::to_string(dof) +
                                     " values (the robot's dof), got " +
                                     std::to_string(assembly.robot.q0.size()));
  }
  q0 = vfkit::initial_configuration(*robot, assembly.robot.q0);
  for (int j = 0; j < dof; ++j) {
    if (assembly.bounds.joint_limits && !(q0[j] >= q_lower[j] && q0[j] <= q_upper[j])) {
      std::ostringstream msg;
      msg << "expected a configuration within the robot's joint limits, got " << q0[j]
          << " for joint " << j << " ('" << robot->joint_names()[static_cast<std::size_t>(j)]
          << "'), whose limits are [" << q_lower[j] << ", " << q_upper[j] << "]";
      throw InputError("robot.q0[" + std::to_string(j) + "]", msg.str());
    }
  }

  const std::vector<double>& max_step = assembly.bounds.max_joint_step;
  if (max_step.size() > 1 && static_cast<int>(max_step.size()) != dof) {
    throw InputError("bounds.max_joint_step", "expected one value or " + std::to_string(dof) +
                                                  " (the robot's dof), got " +
                                                  std::to_string(max_step.size()));
  }
  step = VectorX::Constant(dof, kInfinity);
  for (int j = 0; j < dof; ++j) {
    if (!max_step.empty())
      step[j] = max_step.size() == 1 ? max_step[0] : max_step[static_cast<std::size_t>(j)];
  }

  for (std::size_t i = 0; i < assembly.frames.size(); ++i) {
    const FrameSpec& spec = assembly.frames[i];
    frames.push_back(make_task_frame(spec));
    states.emplace_back();
    try {
      frames.back()->configure(*robot, states.back());
    } catch (const InputError& e) {
      throw e.within("frames[" + std::to_string(i) + "]");
    }
    if (spec.name == assembly.input.frame) input_frame = static_cast<int>(i);
  }

  for (std::size_t i = 0; i < assembly.fixtures.size(); ++i) {
    const FixtureSpec& spec = assembly.fixtures[i];
    const std::string path = "fixtures[" + std::to_string(i) + "]";
    Fixture f;
    f.name = spec.name;
    try {
      f.primitive = registry.create_primitive(spec.primitive, spec.params, context);
    } catch (const InputError& e) {
      throw e.within(path + (e.path().empty() ? ".primitive" : ".params"));
    }
    for (std::size_t k = 0; k < assembly.frames.size(); ++k) {
      if (assembly.frames[k].name == spec.frame) f.frame = static_cast<int>(k);
    }
    check_frame_requirement(f.primitive->frame_requirement(), assembly, f.frame, spec, path);
    f.weight = spec.weight;
    f.slack_weight = spec.constraint ? spec.constraint->slack_weight : 0.0;
    const ErrorShape shape = f.primitive->shape();
    try {
      f.layout = make_fixture_layout(spec.constraint, shape, f.primitive->region_unit());
    } catch (const InputError& e) {
      if (e.path().empty()) {
        throw InputError(path + ".constraint", "primitive '" + spec.primitive + "' " + e.message());
      }
      throw InputError(path + ".constraint." + e.path(), e.message());
    }
    const int n_objective = f.primitive->objective_rows();
    if (n_objective < 0 || n_objective > 64) {
      throw InputError(path + ".primitive", "primitive declares " + std::to_string(n_objective) +
                                                " objective rows (expected 0..64)");
    }
    f.objective.rows.setZero(n_objective, 6);
    f.seen.J_base.setZero(6, dof);
    f.objective.target.setZero(n_objective);
    fixtures.push_back(std::move(f));
  }

  if (max_step.empty()) step.setConstant(default_joint_step(fixtures));
  measure_admittance();
  assign_stiffness();
  try {
    solver = registry.create_solver(assembly.solver.plugin, assembly.solver.params, context);
  } catch (const InputError& e) {
    throw e.within(e.path().empty() ? "solver.plugin" : "solver.params");
  }
  size_problem();
  try {
    solver->configure(problem.shape);
  } catch (const InputError& e) {
    throw e.within("solver.plugin");
  }
  reports.assign(fixtures.size(), FixtureReport{});
  truth = std::make_unique<FixtureErrors>(assembly, registry);
}

// Finds how the objectives follow the user's input: each primitive's objective target is
// probed at q0 with unit desired increments dx_d (the map is linear for the shipped
// primitives: follow_input's target is g dx_d). Not real-time; the primitives' state is
// rewritten by the first cycle's update().
void Controller::Impl::measure_admittance() {
  if (!robot->set_configuration(q0)) return;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (!frames[i]->update(*robot, states[i])) return;
  }
  double best = 0.0;
  for (Fixture& f : fixtures) {
    if (f.objective.rows.rows() == 0 || !(f.weight > 0.0)) continue;
    const FrameState& state = states[static_cast<std::size_t>(f.frame)];
    UserCommand probe;
    probe.period = assembly.period;
    if (!f.primitive->update(state, probe)) continue;
    f.primitive->objective(f.objective);
    const VectorX target0 = f.objective.target;
    Eigen::Matrix<double, 6, 6> follow = Eigen::Matrix<double, 6, 6>::Zero();  // C' dt/ddx_d
    constexpr double kProbe = 1e-3;                                            // m or rad
    for (int k = 0; k < 6; ++k) {
      probe.dx_desired.setZero();
      probe.dx_desired[k] = kProbe;
      if (!f.primitive->update(state, probe)) continue;
      f.primitive->objective(f.objective);
      follow.col(k) = f.objective.rows.transpose() * (f.objective.target - target0) / kProbe;
    }
    for (int part = 0; part < 2; ++part) {
      const double gain = follow.block<3, 3>(3 * part, 3 * part).trace() / 3.0;
      if (!(gain > 1e-12)) continue;
      admittance_weight[part] += f.weight;
      admittance_gain[part] += f.weight * gain;
      if (f.weight * gain > best) {
        best = f.weight * gain;
        driven_frame = f.frame;
      }
    }
  }
  for (int part = 0; part < 2; ++part) {
    if (admittance_weight[part] > 0.0) admittance_gain[part] /= admittance_weight[part];
  }
  joint_torque = VectorX::Zero(dof);
}

double Controller::Impl::compliance_per_stiffness(RegionUnit unit) const noexcept {
  const int part = unit == RegionUnit::angle ? 1 : 0;
  const double input_gain = part == 0 ? assembly.input.force_gain : assembly.input.torque_gain;
  return admittance_weight[part] * admittance_gain[part] * input_gain * assembly.period;
}

// The slack weight of every band from its stiffness, or the stiffness its slack weight gives:
// at equilibrium under a push F the objectives pull with 2 a k T F along the normal and the
// slack with 2 w_s^2 s, so s = F / K with K = w_s^2 / (a k T), at any lever between the
// user's hand and the fixture (the pull and the band meet through the same joint torques).
void Controller::Impl::assign_stiffness() {
  for (std::size_t i = 0; i < fixtures.size(); ++i) {
    Fixture& f = fixtures[i];
    if (!f.layout.soft) continue;
    const ConstraintSpec& spec = *assembly.fixtures[i].constraint;  // a soft layout has one
    const double per_stiffness = compliance_per_stiffness(f.layout.unit);
    if (spec.stiffness > 0.0) {
      if (!(per_stiffness > 0.0)) {
        const bool angle = f.layout.unit == RegionUnit::angle;
        throw InputError(
            "fixtures[" + std::to_string(i) + "].constraint.stiffness",
            std::string("a stiffness needs an objective that follows the user's ") +
                (angle ? "torque (follow_input with rotation: true" : "force (follow_input") +
                " and a weight > 0, and a non-zero input gain): the admittance that turns the "
                "user's push into motion is what the band resists; or give slack_weight");
      }
      f.stiffness = spec.stiffness;
      f.slack_weight = std::sqrt(spec.stiffness * per_stiffness);
    } else if (per_stiffness > 0.0) {
      f.stiffness = f.slack_weight * f.slack_weight / per_stiffness;
    }
  }
}

void Controller::Impl::size_problem() {
  ProblemShape shape;
  shape.n_dq = dof;
  for (Fixture& f : fixtures) {
    if (f.layout.linear()) {
      f.first_row = shape.m_linear;
      shape.m_linear += f.layout.rows;
    } else if (f.layout.constrained()) {
      f.first_row = shape.m_nonlinear;
      shape.m_nonlinear += 1;
    }
    f.first_slack = shape.n_slack;
    shape.n_slack += f.layout.slacks;
  }
  // H and A are dense and every solver keeps a few copies: refuse a problem whose size (a
  // small file can ask for 16 soft fixtures of 256 faces on a 1000-joint arm) would exhaust
  // memory, with a message instead of std::bad_alloc or the machine swapping.
  const long long n = shape.n(), m = shape.m_linear + shape.m_nonlinear;
  if ((n + m) * n > kMaxProblemEntries) {
    std::ostringstream msg;
    msg << "expected a problem of at most " << kMaxProblemEntries
        << " entries in H and A, (n + m) n, got n = " << n << " variables (" << dof << " joints, "
        << shape.n_slack << " slacks) and m = " << m
        << " rows: fewer fixtures, fewer hyperplanes or the nonlinear form";
    throw InputError("fixtures", msg.str());
  }
  problem.resize(shape);
  problem.nonlinear = shape.m_nonlinear > 0 ? this : nullptr;
  for (const Fixture& f : fixtures) {
    for (int k = 0; k < f.layout.slacks; ++k) {
      const int row = f.layout.linear() ? f.first_row + f.layout.slack_row(k) : f.first_row;
      problem.slacks[static_cast<std::size_t>(f.first_slack + k)] =
          SlackLink{row, !f.layout.linear()};
    }
  }
  // The structure that does not depend on q: slack columns and costs, the open lower side of
  // every row. assemble() rewrites the dq columns and the levels. A slack is in region units
  // in both forms (the distance the error goes past the preferred boundary), so one
  // slack_weight is one penalty per metre (or radian) in either form.
  problem.lbA.setConstant(-kInfinity);
  for (const Fixture& f : fixtures) {
    if (!f.layout.soft) continue;
    const double h = 2.0 * f.slack_weight * f.slack_weight;
    for (int k = 0; k < f.layout.slacks; ++k) {
      const int v = dof + f.first_slack + k;
      problem.H(v, v) = h;
      problem.lb[v] = 0.0;
      if (f.layout.linear()) problem.A(f.first_row + f.layout.slack_row(k), v) = -1.0;
    }
  }
  x = VectorX::Zero(shape.n());
  x_solved = VectorX::Zero(shape.n());
  q_next = VectorX::Zero(dof);
  task_joint.setZero(6, dof);
  error_joint.setZero(3, dof);
  error_now.assign(fixtures.size(), 0.0);
  error_next.assign(fixtures.size(), 0.0);
}

Controller::Controller(const Assembly& assembly, const PluginRegistry& registry)
    : impl_(std::make_unique<Impl>()) {
  impl_->assembly = assembly;
  try {
    impl_->build(registry);
  } catch (const InputError& e) {
    throw e.file().empty()
        ? e.in_file(assembly.file.empty() ? std::string("<assembly>") : assembly.file.string())
        : e;
  }
}

Controller::~Controller() = default;

// ---------------------------------------------------------------------------------------------
// The cycle

void Controller::Impl::assemble(const Eigen::Ref<const VectorX>& q) noexcept {
  // Only the dq columns change from cycle to cycle: size_problem() wrote the slack entries of
  // H, A and the bounds once. All products below have a fixed inner size (6 task coordinates,
  // at most 3 error coordinates) and are forced coefficient-based: for a 7-DoF robot Eigen's
  // blocked GEMM path costs more in set-up than the arithmetic.
  const int n = dof;
  auto H = problem.H.topLeftCorner(n, n);
  auto g = problem.g.head(n);
  H.setZero();
  g.setZero();

  for (Fixture& f : fixtures) {
    const Jacobian& J = state_of(f).J_base;
    if (f.objective.rows.rows() > 0 && f.weight > 0.0) {
      f.primitive->objective(f.objective);
      // w ||C J dq - t||^2 = dq' J'(w C'C)J dq - 2 (w C't)'J dq + const: a 6x6 task-space
      // metric, then one n x 6 x n product.
      Eigen::Matrix<double, 6, 6> metric;
      metric.noalias() =
          (2.0 * f.weight) * f.objective.rows.transpose().lazyProduct(f.objective.rows);
      Vector6 pull;
      pull.noalias() =
          (2.0 * f.weight) * f.objective.rows.transpose().lazyProduct(f.objective.target);
      task_joint.noalias() = metric.lazyProduct(J);
      H.noalias() += J.transpose().lazyProduct(task_joint);
      g.noalias() -= J.transpose().lazyProduct(pull);
    }
    if (f.layout.constrained()) {
      ErrorValue value;
      f.primitive->error(Vector6::Zero(), value);
      f.e0 = value.e;
      if (f.layout.linear()) {
        const int dim = f.layout.dim;
        auto error_rows = error_joint.topRows(dim);
        error_rows.noalias() = value.de_ddx.topRows(dim).lazyProduct(J);
        const auto normals = f.layout.normals.leftCols(dim);
        problem.A.block(f.first_row, 0, f.layout.faces, n).noalias() =
            normals.lazyProduct(error_rows);
        if (f.layout.radial_band) {
          const double norm = f.e0.head(dim).norm();
          if (norm > 0.0) f.band_normal.head(dim) = f.e0.head(dim) / norm;
          problem.A.row(f.first_row + f.layout.faces).head(n).noalias() =
              f.band_normal.head(dim).transpose().lazyProduct(error_rows);
        }
      }
    }
    write_levels(f);
  }

  // The damping lambda ||dq||^2 is relative to the objective's own scale (its largest
  // diagonal entry, at least 1): with fixture weights of 1e6 an absolute 1e-8 would leave the
  // null-space directions of a redundant robot 1e-14 below the task directions, below what any
  // factorisation resolves; at unit weights (diagonals ~0.1-2) it is the plain lambda.
  const double scale = std::max(1.0, H.diagonal().maxCoeff());
  H.diagonal().array() += 2.0 * assembly.regularization * scale;

  for (int j = 0; j < n; ++j) {
    double lower = -step[j], upper = step[j];
    if (assembly.bounds.joint_limits) {
      // Within the limits: at most to the limit. Beyond one already (pushed there by the
      // user or a servo error): back by at most one step, or not at all, never further out.
      // The joint is not driven back on its own: dq = 0 stays feasible, so a cycle without
      // input holds still and hard constraints that hold now stay satisfiable.
      upper = std::min(upper, std::max(q_upper[j] - q[j], 0.0));
      lower = std::max(lower, std::min(q_lower[j] - q[j], 0.0));
    }
    problem.lb[j] = lower <= -kInfinity ? -kInfinity : lower;
    problem.ub[j] = upper >= kInfinity ? kInfinity : upper;
  }
}

// The right-hand sides of a fixture's linear rows, n_k' (e(0) + de/ddx J dq) <= level (+ s_k),
// and its slacks' upper bound, for this cycle's levels (a correction changes them).
void Controller::Impl::write_levels(const Fixture& f) noexcept {
  if (!f.layout.constrained()) return;
  double level = 0.0, slack_bound = 0.0;
  f.levels(level, slack_bound);
  for (int k = 0; k < f.layout.slacks; ++k) problem.ub[dof + f.first_slack + k] = slack_bound;
  if (!f.layout.linear()) return;
  const int dim = f.layout.dim;
  const auto normals = f.layout.normals.leftCols(dim);
  auto faces = problem.ubA.segment(f.first_row, f.layout.faces);
  faces.noalias() = -normals.lazyProduct(f.e0.head(dim));
  faces.array() += f.layout.radial_band ? f.face_level() : level;
  if (f.layout.radial_band) {
    problem.ubA[f.first_row + f.layout.faces] = level - f.band_normal.head(dim).dot(f.e0.head(dim));
  }
}

// The nonlinear form: a half-space e(dx) <= level + s; a hard region 0.5 ||e(dx)||^2 <= 0.5
// level^2; a band ||e(dx)|| <= level + s, posed smoothly (Fixture::ball_tangent_radius()).
bool Controller::Impl::evaluate(const Eigen::Ref<const VectorX>& xv, Eigen::Ref<VectorX> c,
                                Eigen::Ref<MatrixX> dc_dx) const noexcept {
  const int n = dof;
  dc_dx.setZero();
  for (const Fixture& f : fixtures) {
    if (!f.layout.constrained() || f.layout.linear()) continue;
    const int dim = f.layout.dim;
    const Jacobian& J = state_of(f).J_base;
    Vector6 dx;
    dx.noalias() = J * xv.head(n);
    ErrorValue value;
    f.primitive->error(dx, value);
    const int j = f.first_row;
    double level = 0.0, slack_bound = 0.0;
    f.levels(level, slack_bound);
    const double s = f.layout.soft ? xv[n + f.first_slack] : 0.0;
    Eigen::Matrix<double, 1, 6> gradient_task;
    if (f.layout.shape == ErrorShape::halfspace) {
      c[j] = value.e[0] - level - s;
      gradient_task = value.de_ddx.row(0);
      if (f.layout.soft) dc_dx(j, n + f.first_slack) = -1.0;
    } else if (!f.layout.soft) {
      c[j] = 0.5 * (value.e.head(dim).squaredNorm() - level * level);
      gradient_task.noalias() = value.e.head(dim).transpose() * value.de_ddx.topRows(dim);
    } else {
      // m(||e||) - level - s <= 0 with m tangent to ||e|| at r0: see ball_tangent_radius().
      const double r0 = f.ball_tangent_radius(level);
      c[j] = (value.e.head(dim).squaredNorm() + r0 * r0) / (2.0 * r0) - level - s;
      gradient_task.noalias() =
          (1.0 / r0) * value.e.head(dim).transpose() * value.de_ddx.topRows(dim);
      dc_dx(j, n + f.first_slack) = -1.0;
    }
    dc_dx.row(j).head(n).noalias() = gradient_task * J;
  }
  return c.allFinite() && dc_dx.allFinite();
}

// The first fixture whose own share of the assembled problem is not finite, -1 if none is
// (then only their sum overflowed). Runs only after the assembled problem failed its check:
// the cycle that holds still can still say which fixture to look at. Coefficient-wise
// (lazy) products: no temporaries, no allocation.
int Controller::Impl::non_finite_culprit() noexcept {
  for (std::size_t i = 0; i < fixtures.size(); ++i) {
    const Fixture& f = fixtures[i];
    const Jacobian& J = state_of(f).J_base;
    bool finite = true;
    if (f.objective.rows.rows() > 0 && f.weight > 0.0) {
      Eigen::Matrix<double, 6, 6> metric;
      metric.noalias() =
          (2.0 * f.weight) * f.objective.rows.transpose().lazyProduct(f.objective.rows);
      task_joint.noalias() = metric.lazyProduct(J);
      finite = f.objective.target.allFinite() && metric.allFinite() && task_joint.allFinite() &&
               J.transpose().lazyProduct(task_joint).allFinite() &&
               ((2.0 * f.weight) * f.objective.rows.transpose().lazyProduct(f.objective.target))
                   .allFinite();
    }
    if (finite && f.layout.linear()) {
      finite = problem.A.block(f.first_row, 0, f.layout.rows, dof).allFinite() &&
               problem.ubA.segment(f.first_row, f.layout.rows).allFinite();
    }
    if (!finite) return static_cast<int>(i);
  }
  return -1;
}

// True if dq = 0 violates the fixture's forbidden boundary as posed: in the linear form its
// polytope (a start between the ball and a corner is inside and no culprit), in the nonlinear
// form the exact ball or half-space.
bool Controller::Impl::starts_beyond_its_boundary(const Fixture& f) const noexcept {
  if (!f.layout.constrained()) return false;
  if (!f.layout.linear()) return f.primitive->nominal_error() > f.layout.limit;
  // Row k at dq = 0: n_k . e <= level + s_k (soft, s_k <= the band) or level.
  double level = 0.0, slack_bound = 0.0;
  f.levels(level, slack_bound);
  for (int k = 0; k < f.layout.rows; ++k) {
    const double allowed = f.layout.row_slack(k) >= 0 ? slack_bound : 0.0;
    if (-problem.ubA[f.first_row + k] > allowed) return true;
  }
  return false;
}

// Worst violation of a hard requirement by x, in m or rad: bounds on dq, the forbidden
// boundary of every constrained fixture (on the linearised state, exactly as posed), slack
// bounds. Names the fixture at fault.
double Controller::Impl::check_solution(int& culprit) const noexcept {
  const int n = dof;
  double worst = 0.0;
  culprit = -1;
  // A non-finite x passes every comparison below (NaN compares false): reject it first, or an
  // assembly without constraints would command NaN.
  if (!x.allFinite()) return std::numeric_limits<double>::infinity();
  for (int j = 0; j < problem.shape.n(); ++j) {
    worst = std::max({worst, problem.lb[j] - x[j], x[j] - problem.ub[j]});
  }
  for (std::size_t i = 0; i < fixtures.size(); ++i) {
    const Fixture& f = fixtures[i];
    if (!f.layout.constrained()) continue;
    double excess = 0.0;
    // A slack is used only up to its bound: a slack within the bounds' tolerance but past
    // the bound must not widen the forbidden boundary.
    if (f.layout.linear()) {
      for (int k = 0; k < f.layout.rows; ++k) {
        const int r = f.first_row + k;
        double beyond_bound = 0.0;
        if (const int slack = f.layout.row_slack(k); slack >= 0) {
          const int js = n + f.first_slack + slack;
          beyond_bound = std::max(0.0, x[js] - problem.ub[js]);
        }
        excess = std::max(excess, problem.A.row(r).dot(x) - problem.ubA[r] + beyond_bound);
      }
    } else {
      const Jacobian& J = state_of(f).J_base;
      Vector6 dx;
      dx.noalias() = J * x.head(n);
      ErrorValue value;
      f.primitive->error(dx, value);
      double level = 0.0, slack_bound = 0.0;
      f.levels(level, slack_bound);
      const int js = n + f.first_slack;
      const double s = f.layout.soft ? std::min(x[js], problem.ub[js]) : 0.0;
      const double allowed = level + s;
      excess = f.layout.shape == ErrorShape::halfspace
                   ? value.e[0] - allowed
                   : value.e.head(f.layout.dim).norm() - allowed;
    }
    if (!(excess <= worst)) {
      worst = std::isnan(excess) ? std::numeric_limits<double>::infinity() : excess;
      culprit = static_cast<int>(i);
    }
  }
  return worst;
}

// How far a fixture's true error may reach (region units): the enforced limit's outer radius
// pulled in by the registration margin (the anatomy may be that much closer than
// registered), plus the fixture's tolerance.
namespace {
double true_edge(const Fixture& f) noexcept {
  return f.layout.enforced_limit.outer - f.pose.margin() + f.layout.tolerance;
}
}  // namespace

// How far the true errors at configuration `q_candidate` go past their forbidden boundaries
// (region units; <= 0: every boundary holds), and the fixture that goes furthest. The
// boundary is true_edge(); a fixture already past it at q (pushed there, a start outside, a
// margin set while inside it) passes if it does not go further out. Infinite if the
// kinematics fail at q_candidate.
double Controller::Impl::true_excess(const Eigen::Ref<const VectorX>& q_candidate,
                                     int& culprit) noexcept {
  culprit = -1;
  if (!truth->evaluate(q_candidate, error_next)) return std::numeric_limits<double>::infinity();
  double worst = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < fixtures.size(); ++i) {
    if (!fixtures[i].layout.constrained()) continue;
    const double edge = true_edge(fixtures[i]);
    double excess = error_next[i] - edge;
    if (error_now[i] > edge) excess = error_next[i] - error_now[i];
    if (!(excess <= worst)) {
      worst = std::isnan(excess) ? std::numeric_limits<double>::infinity() : excess;
      culprit = static_cast<int>(i);
    }
  }
  return worst;
}

// Step 5: the solved step on the robot's true forward kinematics. A step whose true errors pass
// a forbidden boundary is corrected: re-solved with that boundary pulled in by what it
// passed (the linearisation's own error, measured), at most kMaxCorrections times; then
// shortened along dq (halvings: the shortened step satisfies the same linear rows, which are
// convex and hold at dq = 0 when the start is inside). If no step holds, the cycle holds
// still. Writes the accepted step into x and the true errors there into error_next.
bool Controller::Impl::hold_true_boundaries(const Eigen::Ref<const VectorX>& q,
                                            CycleResult& result) noexcept {
  bool any = false;
  for (const Fixture& f : fixtures) any = any || f.layout.constrained();
  if (!any) return true;
  for (std::size_t i = 0; i < fixtures.size(); ++i) {
    const Fixture& f = fixtures[i];
    if (!f.layout.constrained()) continue;
    error_now[i] =
        f.layout.shape == ErrorShape::halfspace ? f.e0[0] : f.e0.head(f.layout.dim).norm();
  }
  int culprit = -1;
  double excess = 0.0;
  x_solved = x;
  for (Fixture& f : fixtures) f.shrink_solved = f.shrink;
  for (int attempt = 0;; ++attempt) {
    q_next.noalias() = q + x.head(dof);
    excess = true_excess(q_next, culprit);
    if (excess <= 0.0) break;
    if (attempt == kMaxCorrections || culprit < 0) break;
    for (std::size_t i = 0; i < fixtures.size(); ++i) {
      Fixture& f = fixtures[i];
      if (!f.layout.constrained()) continue;
      const double past = error_next[i] - std::max(true_edge(f), error_now[i]);
      if (past > 0.0) {
        f.shrink += past + f.layout.tolerance;
        write_levels(f);
      }
    }
    ++result.corrections;
    const SolveInfo info = solver->solve(problem, x);
    int unused = -1;
    if (info.status != SolverStatus::optimal ||
        !(check_solution(unused) <= kFeasibilityTolerance)) {
      x = x_solved;
      for (Fixture& f : fixtures) {
        if (f.shrink != f.shrink_solved) {
          f.shrink = f.shrink_solved;
          write_levels(f);
        }
      }
      break;
    }
    result.solve.iterations += info.iterations;
    x_solved = x;
    for (Fixture& f : fixtures) f.shrink_solved = f.shrink;
  }
  if (excess > 0.0) {
    // Shorten the last step that passed the linearised checks.
    const double first_excess = excess;
    const int first_culprit = culprit;
    double scale = 1.0;
    for (int k = 0; k < kMaxHalvings && excess > 0.0; ++k) {
      scale *= 0.5;
      q_next.noalias() = q + scale * x_solved.head(dof);
      excess = true_excess(q_next, culprit);
    }
    if (excess > 0.0) {
      result.status = CycleStatus::unsafe_solution;
      result.culprit = first_culprit;
      result.violation =
          first_excess + (first_culprit >= 0
                              ? fixtures[static_cast<std::size_t>(first_culprit)].layout.tolerance
                              : 0.0);
      result.reason =
          "on the robot's true kinematics every step found crosses a fixture's forbidden "
          "boundary by more than its tolerance";
      return false;
    }
    x = scale * x_solved;
    result.step_scale = scale;
  }
  return true;
}

void Controller::Impl::report() noexcept {
  const int n = dof;
  bool hand_map_ready = false;
  for (std::size_t i = 0; i < fixtures.size(); ++i) {
    const Fixture& f = fixtures[i];
    FixtureReport& r = reports[i];
    const Jacobian& J = state_of(f).J_base;
    Vector6 dx;
    dx.noalias() = J * x.head(n);
    const double nominal = r.nominal_error;
    r = FixtureReport{};
    r.nominal_error = nominal;
    if (f.objective.rows.rows() > 0 && f.weight > 0.0) {
      const Eigen::Index rows = f.objective.rows.rows();
      double sum = 0.0;
      for (Eigen::Index k = 0; k < rows; ++k) {
        const double residual = f.objective.rows.row(k).dot(dx) - f.objective.target[k];
        sum += residual * residual;
      }
      r.objective = f.weight * sum;
    }
    if (f.layout.constrained()) {
      ErrorValue value;
      f.primitive->error(dx, value);
      const bool halfspace = f.layout.shape == ErrorShape::halfspace;
      r.error_after = halfspace ? value.e[0] : value.e.head(f.layout.dim).norm();
      r.constraint = r.error_after - f.layout.limit;
      r.true_error = error_next[i];
      for (int k = 0; k < f.layout.slacks; ++k) {
        const double s = x[n + f.first_slack + k];
        r.slack = std::max(r.slack, s);
        r.slack_cost += f.slack_weight * f.slack_weight * s * s;
      }
      // The penetrated row (linear form): the one of the deepest slack.
      int deepest = 0;
      for (int k = 1; k < f.layout.slacks; ++k) {
        if (x[n + f.first_slack + k] > x[n + f.first_slack + deepest]) deepest = k;
      }
      r.stiffness = f.stiffness;
      if (f.layout.soft && f.stiffness > 0.0 && r.slack > 0.0 && driven_frame >= 0) {
        // The spring pushes back along the outward gradient of the penetrated row (the row
        // with the deepest slack, or the exact region's normal), as joint torques.
        r.spring_force = f.stiffness * r.slack;
        if (f.layout.linear()) {
          joint_torque =
              problem.A.row(f.first_row + f.layout.slack_row(deepest)).head(n).transpose();
        } else {
          const int dim = f.layout.dim;
          const bool halfspace = f.layout.shape == ErrorShape::halfspace;
          const double norm = value.e.head(dim).norm();
          Eigen::Matrix<double, 1, 6> gradient_task = value.de_ddx.row(0);
          if (!halfspace && norm > 0.0) {
            gradient_task.noalias() =
                (value.e.head(dim).transpose() / norm) * value.de_ddx.topRows(dim);
          }
          joint_torque.noalias() = J.transpose().lazyProduct(gradient_task.transpose());
        }
        joint_torque *= -r.spring_force;
        if (!hand_map_ready) {  // once per cycle, only when some band is penetrated
          prepare_hand_map();
          hand_map_ready = true;
        }
        r.feedback_wrench = hand_wrench(joint_torque);
      }
    }
  }
}

// The least-squares wrench at the driven frame for joint torques: (S J J' S + eps) W = S J tau,
// S keeping the parts (force, torque) an objective follows, in input-frame axes.
void Controller::Impl::prepare_hand_map() noexcept {
  const Jacobian& J = states[static_cast<std::size_t>(driven_frame)].J_base;
  hand_metric.noalias() = J.lazyProduct(J.transpose());
  for (int part = 0; part < 2; ++part) {
    if (admittance_weight[part] > 0.0) continue;
    hand_metric.middleRows<3>(3 * part).setZero();
    hand_metric.middleCols<3>(3 * part).setZero();
  }
  const double eps = 1e-12 * (hand_metric.trace() + 1.0);
  hand_metric.diagonal().array() += eps;
  hand_solver.compute(hand_metric);
}

Vector6 Controller::Impl::hand_wrench(const Eigen::Ref<const VectorX>& torque) noexcept {
  const Jacobian& J = states[static_cast<std::size_t>(driven_frame)].J_base;
  Vector6 rhs;
  rhs.noalias() = J.lazyProduct(torque);
  for (int part = 0; part < 2; ++part) {
    if (!(admittance_weight[part] > 0.0)) rhs.segment<3>(3 * part).setZero();
  }
  Vector6 w_base = hand_solver.solve(rhs);
  const Matrix3 R =
      input_frame >= 0 ? states[static_cast<std::size_t>(input_frame)].R_base : Matrix3::Identity();
  Vector6 w;
  w.head<3>().noalias() = R.transpose() * w_base.head<3>();
  w.tail<3>().noalias() = R.transpose() * w_base.tail<3>();
  return w.allFinite() ? w : Vector6::Zero();
}

// The wrench on the user's hand: the achieved increment of the driven frame less the one the
// objectives asked for, through the admittance, (dx - g dx_d) / (g k T); the command's own
// parts only. It points back at the user: a held cycle gives -F, the user's (bounded) push.
void Controller::Impl::feedback(const Eigen::Ref<const VectorX>& dq, CycleResult& result) noexcept {
  result.feedback_wrench.setZero();
  if (!user_valid || driven_frame < 0 || dq.size() != dof) return;
  const Jacobian& J = states[static_cast<std::size_t>(driven_frame)].J_base;
  Vector6 dx;
  dx.noalias() = J.lazyProduct(dq);
  Vector6 w_base = Vector6::Zero();
  for (int part = 0; part < 2; ++part) {
    if (!(admittance_weight[part] > 0.0)) continue;
    const double g = admittance_gain[part];
    const double k = part == 0 ? assembly.input.force_gain : assembly.input.torque_gain;
    if (!(g * k > 0.0)) continue;
    w_base.segment<3>(3 * part) =
        (dx.segment<3>(3 * part) - g * user.dx_desired.segment<3>(3 * part)) /
        (g * k * assembly.period);
  }
  const Matrix3 R =
      input_frame >= 0 ? states[static_cast<std::size_t>(input_frame)].R_base : Matrix3::Identity();
  result.feedback_wrench.head<3>().noalias() = R.transpose() * w_base.head<3>();
  result.feedback_wrench.tail<3>().noalias() = R.transpose() * w_base.tail<3>();
  if (!result.feedback_wrench.allFinite()) result.feedback_wrench.setZero();
}

CycleResult Controller::Impl::cycle(const Eigen::Ref<const VectorX>& q,
                                    const Vector6& wrench) noexcept {
  CycleResult result;
  user_valid = false;
  user.wrench_base.setZero();
  user.dx_desired.setZero();
  for (FixtureReport& r : reports) {
    r = FixtureReport{};
    r.nominal_error = std::numeric_limits<double>::quiet_NaN();
  }
  if (q.size() != dof || !q.allFinite()) {
    result.status = CycleStatus::invalid_input;
    result.reason = "joint configuration q has the wrong size or a non-finite value";
    return result;
  }
  if (!wrench.allFinite()) {
    result.status = CycleStatus::invalid_input;
    result.reason = "user input (wrench) has a non-finite value";
    return result;
  }
  if (!robot->set_configuration(q)) {
    result.status = CycleStatus::kinematics_error;
    result.reason = "the robot could not compute its kinematics at q";
    return result;
  }
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (!frames[i]->update(*robot, states[i])) {
      result.status = CycleStatus::kinematics_error;
      result.reason = "a task frame has a non-finite pose or Jacobian";
      return result;
    }
  }

  // Step 1: the desired increment of the input frame, bounded.
  const Matrix3 R =
      input_frame >= 0 ? states[static_cast<std::size_t>(input_frame)].R_base : Matrix3::Identity();
  user.wrench_base.head<3>().noalias() = R * wrench.head<3>();
  user.wrench_base.tail<3>().noalias() = R * wrench.tail<3>();
  user.period = assembly.period;
  Vector3 dp = assembly.input.force_gain * assembly.period * user.wrench_base.head<3>();
  Vector3 dw = assembly.input.torque_gain * assembly.period * user.wrench_base.tail<3>();
  if (dp.norm() > assembly.input.max_translation) dp *= assembly.input.max_translation / dp.norm();
  if (dw.norm() > assembly.input.max_rotation) dw *= assembly.input.max_rotation / dw.norm();
  user.dx_desired << dp, dw;
  user_valid = true;

  // Step 2: the primitives' geometry of this cycle, and the nominal errors at q (reported
  // whatever the cycle's outcome).
  for (std::size_t i = 0; i < fixtures.size(); ++i) {
    Fixture& f = fixtures[i];
    // The registration margin pulls the boundary in before any correction does.
    f.shrink = f.pose.margin();
    if (f.pose.moved()) {
      f.pose.to_fixture(states[static_cast<std::size_t>(f.frame)], f.seen);
      f.pose.to_fixture(user, f.seen_user);
    }
    if (!f.primitive->update(state_of(f), f.pose.moved() ? f.seen_user : user)) {
      if (result.culprit < 0) result.culprit = static_cast<int>(i);
      continue;
    }
    reports[i].nominal_error = f.layout.constrained() ? f.primitive->nominal_error() : 0.0;
  }
  if (result.culprit >= 0) {
    result.status = CycleStatus::primitive_error;
    result.reason = "a primitive could not compute its geometry";
    return result;
  }

  // Step 3: problem (4); Step 4: solve it.
  assemble(q);
  if (!problem.H.topLeftCorner(dof, dof).allFinite() || !problem.g.head(dof).allFinite() ||
      !problem.A.leftCols(dof).allFinite() || !problem.ubA.allFinite()) {
    result.status = CycleStatus::primitive_error;
    result.culprit = non_finite_culprit();
    result.reason = "the assembled problem has a non-finite value";
    return result;
  }
  result.solve = solver->solve(problem, x);
  switch (result.solve.status) {
    case SolverStatus::optimal:
      break;
    case SolverStatus::infeasible:
      result.status = CycleStatus::infeasible;
      result.reason = "no motion satisfies the hard constraints and the joint bounds";
      for (std::size_t i = 0; i < fixtures.size(); ++i) {
        if (starts_beyond_its_boundary(fixtures[i])) {
          result.culprit = static_cast<int>(i);
          result.reason =
              "a fixture starts beyond its forbidden boundary and cannot return "
              "within the step bounds";
          break;
        }
      }
      return result;
    case SolverStatus::unbounded:
      result.status = CycleStatus::solver_failure;
      result.reason =
          "the solver found the objective unbounded below (a direction of zero curvature "
          "and descent that no constraint blocks): add regularisation or bounds";
      return result;
    case SolverStatus::max_iterations:
      result.status = CycleStatus::solver_failure;
      result.reason = "the solver ran out of iterations or time";
      return result;
    case SolverStatus::numerical_error:
      result.status = CycleStatus::solver_failure;
      result.reason = "the solver hit a numerical error";
      return result;
    case SolverStatus::invalid_input:
      result.status = CycleStatus::solver_failure;
      result.reason = "the solver rejected the problem";
      return result;
  }
  int culprit = -1;
  result.violation = check_solution(culprit);
  if (!(result.violation <= kFeasibilityTolerance)) {
    result.status = CycleStatus::unsafe_solution;
    result.culprit = culprit;
    result.reason = "the solver's motion violates a hard constraint or bound";
    return result;
  }
  // Step 5: the step on the true kinematics.
  if (!hold_true_boundaries(q, result)) return result;
  report();
  result.status = CycleStatus::ok;
  for (const FixtureReport& r : reports) result.objective += r.objective + r.slack_cost;
  return result;
}

CycleResult Controller::step(const Eigen::Ref<const VectorX>& q, const Vector6& wrench_input,
                             Eigen::Ref<VectorX> dq) noexcept {
  Impl& s = *impl_;
  CycleResult result = s.cycle(q, wrench_input);
  if (result.status == CycleStatus::ok && dq.size() == s.dof) {
    dq = s.x.head(s.dof);
  } else {
    // Hold still; forget the warm start so a bad cycle cannot poison the next one.
    if (result.status == CycleStatus::ok) {
      result.status = CycleStatus::invalid_input;
      result.reason = "dq has the wrong size";
    }
    dq.setZero();
    s.x.setZero();
    s.solver->reset();
  }
  s.feedback(dq, result);
  return result;
}

void Controller::check_initial_configuration() {
  Impl& s = *impl_;
  const std::string file =
      s.assembly.file.empty() ? std::string("<assembly>") : s.assembly.file.string();
  if (!s.truth->evaluate(s.q0, s.error_next)) {
    throw InputError("robot.q0", "the robot's kinematics or a task frame fail at q0").in_file(file);
  }
  for (std::size_t i = 0; i < s.fixtures.size(); ++i) {
    const FixtureLayout& layout = s.fixtures[i].layout;
    if (!layout.constrained()) continue;
    const double error = s.error_next[i];
    const double edge = layout.enforced_limit.outer - s.fixtures[i].pose.margin();
    if (!(error <= edge + layout.tolerance)) {
      std::ostringstream msg;
      msg << "fixture '" << s.fixtures[i].name << "' starts outside its forbidden boundary: error "
          << error << " " << to_string(layout.unit) << " against a limit of " << edge << " ("
          << error - edge << " beyond)";
      throw InputError("robot.q0", msg.str()).in_file(file);
    }
  }
}

int Controller::dof() const noexcept { return impl_->dof; }
const Robot& Controller::robot() const noexcept { return *impl_->robot; }
const Assembly& Controller::assembly() const noexcept { return impl_->assembly; }
const VectorX& Controller::initial_configuration() const noexcept { return impl_->q0; }
const Problem& Controller::problem() const noexcept { return impl_->problem; }
const VectorX& Controller::solution() const noexcept { return impl_->x; }
double Controller::fixture_stiffness(int index) const noexcept {
  return impl_->fixtures[static_cast<std::size_t>(index)].stiffness;
}
const std::vector<FixtureReport>& Controller::fixture_reports() const noexcept {
  return impl_->reports;
}
const FrameState& Controller::frame_state(int index) const noexcept {
  return impl_->states[static_cast<std::size_t>(index)];
}
int Controller::frame_index(const std::string& name) const {
  for (std::size_t i = 0; i < impl_->assembly.frames.size(); ++i) {
    if (impl_->assembly.frames[i].name == name) return static_cast<int>(i);
  }
  throw InputError("", "unknown frame '" + name + "'");
}
Solver& Controller::solver() noexcept { return *impl_->solver; }
const UserCommand& Controller::user_command() const noexcept { return impl_->user; }

VectorX initial_configuration(const Robot& robot, const std::vector<double>& q0) {
  const JointLimits& limits = robot.joint_limits();
  VectorX q(robot.dof());
  for (int j = 0; j < robot.dof(); ++j) {
    q[j] = static_cast<int>(q0.size()) == robot.dof()
               ? q0[static_cast<std::size_t>(j)]
               : std::clamp(0.0, limits.lower[j], limits.upper[j]);
  }
  return q;
}
const FixtureLayout& Controller::fixture_layout(int index) const noexcept {
  return impl_->fixtures[static_cast<std::size_t>(index)].layout;
}

bool Controller::set_fixture_pose(int index, const FixturePose& pose) noexcept {
  Impl& s = *impl_;
  if (index < 0 || index >= static_cast<int>(s.fixtures.size())) return false;
  Fixture& f = s.fixtures[static_cast<std::size_t>(index)];
  follow_fixture_pose(*s.frames[static_cast<std::size_t>(f.frame)], pose.X_base_fixture());
  f.pose = pose;
  s.truth->set_pose(index, pose);
  return true;
}

const FixturePose& Controller::fixture_pose(int index) const noexcept {
  return impl_->fixtures[static_cast<std::size_t>(index)].pose;
}
void Controller::reset() noexcept {
  impl_->x.setZero();
  impl_->solver->reset();
}

}  // namespace vfkit
