#include "vfkit/controller.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "assembly_check.h"
#include "task_frames.h"
#include "vfkit/polytope.h"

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

// One fixture as the controller runs it: its primitive, where its rows and slacks live in the
// problem, and the hyperplane normals of its linear form.
struct Fixture {
  std::string name;
  PluginPtr<Primitive> primitive;
  int frame = 0;
  double weight = 1.0;
  ConstraintSpec constraint;
  ErrorShape shape = ErrorShape::none;
  int dim = 0;
  bool constrained = false;
  bool linear = false;
  bool soft = false;
  ObjectiveBlock objective;
  int first_row = 0;    // linear rows in A, or the nonlinear constraint's index
  int rows = 0;         // linear rows (N, or 1 for a half-space); 1 if nonlinear
  int first_slack = 0;  // index among the slacks (variable n_dq + first_slack)
  int slacks = 0;
  Eigen::Matrix<double, Eigen::Dynamic, 3> normals;  // rows: n_k in error space
  double level_preferred = 0.0;                      // constraint level of the preferred region
  double level_limit = 0.0;                          // ... and of the forbidden boundary
};

// Level of a region of radius r in the units of the constraint value.
double level(ErrorShape shape, bool linear, double r) {
  if (linear || shape == ErrorShape::halfspace) return r;
  return 0.5 * r * r;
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

  bool evaluate(const Eigen::Ref<const VectorX>& xv, Eigen::Ref<VectorX> c,
                Eigen::Ref<MatrixX> dc_dx) const noexcept override;
  void build(const PluginRegistry& registry);
  void size_problem();
  CycleResult cycle(const Eigen::Ref<const VectorX>& q, const Vector6& wrench) noexcept;
  void assemble(const Eigen::Ref<const VectorX>& q) noexcept;
  double check_solution(int& culprit) const noexcept;
  int non_finite_culprit() noexcept;
  bool starts_beyond_its_boundary(const Fixture& f) const noexcept;
  void report() noexcept;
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
  q0 = VectorX::Zero(dof);
  for (int j = 0; j < dof; ++j) {
    q0[j] = assembly.robot.q0.empty() ? std::clamp(0.0, q_lower[j], q_upper[j])
                                      : assembly.robot.q0[static_cast<std::size_t>(j)];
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
    f.weight = spec.weight;
    f.constraint = spec.constraint;
    f.shape = f.primitive->shape();
    f.dim = error_dimension(f.shape);
    f.constrained = !spec.constraint.form.empty();
    if (f.constrained && f.shape == ErrorShape::none) {
      throw InputError(path + ".constraint", "primitive '" + spec.primitive +
                                                 "' has no constraint (objective only); remove "
                                                 "the constraint entry");
    }
    if (f.constrained && f.shape != ErrorShape::halfspace && spec.constraint.preferred < 0) {
      throw InputError(path + ".constraint.preferred",
                       "expected a non-negative radius, got " +
                           std::to_string(spec.constraint.preferred) +
                           " (only a half-space allows negative margins)");
    }
    f.linear = spec.constraint.form == "linear";
    f.soft = f.constrained && spec.constraint.soft();
    const int n_objective = f.primitive->objective_rows();
    if (n_objective < 0 || n_objective > 64) {
      throw InputError(path + ".primitive", "primitive declares " + std::to_string(n_objective) +
                                                " objective rows (expected 0..64)");
    }
    f.objective.rows.setZero(n_objective, 6);
    f.objective.target.setZero(n_objective);
    if (f.constrained && f.linear) {
      const int n = f.shape == ErrorShape::halfspace ? 1 : spec.constraint.hyperplanes;
      try {
        if (f.shape == ErrorShape::halfspace) {
          f.normals.setZero(1, 3);
          f.normals(0, 0) = 1.0;
        } else if (f.shape == ErrorShape::polygon) {
          const auto normals = polygon_normals(n);
          f.normals.setZero(n, 3);
          for (int k = 0; k < n; ++k)
            f.normals.row(k).head<2>() = normals[static_cast<std::size_t>(k)];
        } else {
          const auto normals = sphere_normals(n);
          f.normals.setZero(n, 3);
          for (int k = 0; k < n; ++k) f.normals.row(k) = normals[static_cast<std::size_t>(k)];
        }
      } catch (const InputError& e) {
        throw InputError(path + ".constraint.hyperplanes", e.message());
      }
      f.rows = n;
    } else if (f.constrained) {
      f.rows = 1;
    }
    f.slacks = f.soft ? f.rows : 0;
    f.level_preferred = level(f.shape, f.linear, spec.constraint.preferred);
    f.level_limit = level(f.shape, f.linear, spec.constraint.limit);
    fixtures.push_back(std::move(f));
  }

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
}

void Controller::Impl::size_problem() {
  ProblemShape shape;
  shape.n_dq = dof;
  for (Fixture& f : fixtures) {
    if (f.constrained) {
      if (f.linear) {
        f.first_row = shape.m_linear;
        shape.m_linear += f.rows;
      } else {
        f.first_row = shape.m_nonlinear;
        shape.m_nonlinear += 1;
      }
    }
    f.first_slack = shape.n_slack;
    shape.n_slack += f.slacks;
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
    for (int k = 0; k < f.slacks; ++k) {
      problem.slacks[static_cast<std::size_t>(f.first_slack + k)] =
          SlackLink{f.first_row + k, !f.linear};
    }
  }
  // The structure that does not depend on q: slack columns, slack costs and bounds, the open
  // lower side of every row. assemble() rewrites only the dq columns.
  problem.lbA.setConstant(-kInfinity);
  for (const Fixture& f : fixtures) {
    if (!f.soft) continue;
    const double h = 2.0 * f.constraint.slack_weight * f.constraint.slack_weight;
    for (int k = 0; k < f.slacks; ++k) {
      const int v = dof + f.first_slack + k;
      problem.H(v, v) = h;
      problem.lb[v] = 0.0;
      problem.ub[v] = f.level_limit - f.level_preferred;
      if (f.linear) problem.A(f.first_row + k, v) = -1.0;
    }
  }
  x = VectorX::Zero(shape.n());
  task_joint.setZero(6, dof);
  error_joint.setZero(3, dof);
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
    const Jacobian& J = states[static_cast<std::size_t>(f.frame)].J_base;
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
    if (f.constrained && f.linear) {
      ErrorValue value;
      f.primitive->error(Vector6::Zero(), value);
      auto error_rows = error_joint.topRows(f.dim);
      error_rows.noalias() = value.de_ddx.topRows(f.dim).lazyProduct(J);
      const auto normals = f.normals.leftCols(f.dim);
      problem.A.block(f.first_row, 0, f.rows, n).noalias() = normals.lazyProduct(error_rows);
      const double bound = f.soft ? f.level_preferred : f.level_limit;
      problem.ubA.segment(f.first_row, f.rows).noalias() =
          -normals.lazyProduct(value.e.head(f.dim));
      problem.ubA.segment(f.first_row, f.rows).array() += bound;
    }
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

bool Controller::Impl::evaluate(const Eigen::Ref<const VectorX>& xv, Eigen::Ref<VectorX> c,
                                Eigen::Ref<MatrixX> dc_dx) const noexcept {
  const int n = dof;
  dc_dx.setZero();
  for (const Fixture& f : fixtures) {
    if (!f.constrained || f.linear) continue;
    const Jacobian& J = states[static_cast<std::size_t>(f.frame)].J_base;
    Vector6 dx;
    dx.noalias() = J * xv.head(n);
    ErrorValue value;
    f.primitive->error(dx, value);
    const int j = f.first_row;
    double v;
    Eigen::Matrix<double, 1, 6> gradient_task;
    if (f.shape == ErrorShape::halfspace) {
      v = value.e[0];
      gradient_task = value.de_ddx.row(0);
    } else {
      v = 0.5 * value.e.head(f.dim).squaredNorm();
      gradient_task.noalias() = value.e.head(f.dim).transpose() * value.de_ddx.topRows(f.dim);
    }
    c[j] = v - (f.soft ? f.level_preferred : f.level_limit);
    dc_dx.row(j).head(n).noalias() = gradient_task * J;
    if (f.soft) {
      c[j] -= xv[n + f.first_slack];
      dc_dx(j, n + f.first_slack) = -1.0;
    }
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
    const Jacobian& J = states[static_cast<std::size_t>(f.frame)].J_base;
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
    if (finite && f.constrained && f.linear) {
      finite = problem.A.block(f.first_row, 0, f.rows, dof).allFinite() &&
               problem.ubA.segment(f.first_row, f.rows).allFinite();
    }
    if (!finite) return static_cast<int>(i);
  }
  return -1;
}

// True if dq = 0 violates the fixture's forbidden boundary as posed: in the linear form its
// polytope (a start between the ball and a corner is inside and no culprit), in the nonlinear
// form the exact ball or half-space.
bool Controller::Impl::starts_beyond_its_boundary(const Fixture& f) const noexcept {
  if (!f.constrained) return false;
  if (!f.linear) return f.primitive->nominal_error() > f.constraint.limit;
  // Row k at dq = 0: n_k . e <= level_preferred + s_k (soft, s_k <= the band) or level_limit.
  const double band = f.soft ? f.level_limit - f.level_preferred : 0.0;
  return -problem.ubA.segment(f.first_row, f.rows).minCoeff() > band;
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
    if (!f.constrained) continue;
    double excess = 0.0;
    // A slack is used only up to its bound: a slack within the bounds' tolerance but past
    // the bound must not widen the forbidden boundary (for the nonlinear ball the slack is in
    // m^2: 1e-9 more at a 0.1 mm limit would be 4 um of radius).
    if (f.linear) {
      for (int k = 0; k < f.rows; ++k) {
        const int r = f.first_row + k;
        double beyond_bound = 0.0;
        if (f.soft && k < f.slacks) {
          const int js = n + f.first_slack + k;
          beyond_bound = std::max(0.0, x[js] - problem.ub[js]);
        }
        excess = std::max(excess, problem.A.row(r).dot(x) - problem.ubA[r] + beyond_bound);
      }
    } else {
      const Jacobian& J = states[static_cast<std::size_t>(f.frame)].J_base;
      Vector6 dx;
      dx.noalias() = J * x.head(n);
      ErrorValue value;
      f.primitive->error(dx, value);
      const int js = n + f.first_slack;
      const double s = f.soft ? std::min(x[js], problem.ub[js]) : 0.0;
      if (f.shape == ErrorShape::halfspace) {
        excess = value.e[0] - (f.soft ? f.level_preferred + s : f.level_limit);
      } else {
        const double allowed =
            std::sqrt(std::max(0.0, 2.0 * ((f.soft ? f.level_preferred + s : f.level_limit))));
        excess = value.e.head(f.dim).norm() - allowed;
      }
    }
    if (!(excess <= worst)) {
      worst = std::isnan(excess) ? std::numeric_limits<double>::infinity() : excess;
      culprit = static_cast<int>(i);
    }
  }
  return worst;
}

void Controller::Impl::report() noexcept {
  const int n = dof;
  for (std::size_t i = 0; i < fixtures.size(); ++i) {
    const Fixture& f = fixtures[i];
    FixtureReport& r = reports[i];
    const Jacobian& J = states[static_cast<std::size_t>(f.frame)].J_base;
    Vector6 dx;
    dx.noalias() = J * x.head(n);
    r = FixtureReport{};
    if (f.objective.rows.rows() > 0 && f.weight > 0.0) {
      const Eigen::Index rows = f.objective.rows.rows();
      double sum = 0.0;
      for (Eigen::Index k = 0; k < rows; ++k) {
        const double residual = f.objective.rows.row(k).dot(dx) - f.objective.target[k];
        sum += residual * residual;
      }
      r.objective = f.weight * sum;
    }
    if (f.constrained) {
      r.nominal_error = f.primitive->nominal_error();
      ErrorValue value;
      f.primitive->error(dx, value);
      const bool halfspace = f.shape == ErrorShape::halfspace;
      r.error_after = halfspace ? value.e[0] : value.e.head(f.dim).norm();
      r.constraint = r.error_after - f.constraint.limit;
      for (int k = 0; k < f.slacks; ++k) {
        const double s = x[n + f.first_slack + k];
        r.slack = std::max(r.slack, s);
        r.slack_cost += f.constraint.slack_weight * f.constraint.slack_weight * s * s;
      }
    }
  }
}

CycleResult Controller::Impl::cycle(const Eigen::Ref<const VectorX>& q,
                                    const Vector6& wrench) noexcept {
  CycleResult result;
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

  // Step 2: the primitives' geometry of this cycle.
  for (std::size_t i = 0; i < fixtures.size(); ++i) {
    Fixture& f = fixtures[i];
    if (!f.primitive->update(states[static_cast<std::size_t>(f.frame)], user)) {
      result.status = CycleStatus::primitive_error;
      result.culprit = static_cast<int>(i);
      result.reason = "a primitive could not compute its geometry";
      return result;
    }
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
  return result;
}

int Controller::dof() const noexcept { return impl_->dof; }
const Robot& Controller::robot() const noexcept { return *impl_->robot; }
const Assembly& Controller::assembly() const noexcept { return impl_->assembly; }
const VectorX& Controller::initial_configuration() const noexcept { return impl_->q0; }
const Problem& Controller::problem() const noexcept { return impl_->problem; }
const VectorX& Controller::solution() const noexcept { return impl_->x; }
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
void Controller::reset() noexcept {
  impl_->x.setZero();
  impl_->solver->reset();
}

}  // namespace vfkit
