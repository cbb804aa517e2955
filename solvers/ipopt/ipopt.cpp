/// @file ipopt.cpp
/// The nonlinear form of a cycle's problem through Ipopt (primal-dual interior point with a
/// filter line search), called through its C++ TNLP interface. README.md holds the details.

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "vfkit/sdk/plugin.h"

namespace vfkit {
namespace {

struct IpoptParams {
  int max_iterations = 500;
  double max_time = 1.0;
  double tolerance = 1e-10;
  double feasibility_tolerance = 1e-8;
  std::string hessian = "finite_difference";
  bool warm_start = true;

  static void describe(ParamSchema<IpoptParams>& s) {
    s.add("max_iterations", &IpoptParams::max_iterations,
          {.unit = "1",
           .description = "cap on Ipopt iterations per solve (max_iter); reaching it returns "
                          "max_iterations with the last iterate",
           .min = 1,
           .max = 100000});
    s.add("max_time", &IpoptParams::max_time,
          {.unit = "s",
           .description = "wall-time cap per solve, checked after every iteration; reaching "
                          "it returns max_iterations with the last iterate",
           .min = 0.0,
           .min_exclusive = true});
    s.add("tolerance", &IpoptParams::tolerance,
          {.unit = "1",
           .description = "Ipopt's tol on the scaled problem (variables, objective and "
                          "constraints scaled to unit size, see README), so relative",
           .min = 1e-14,
           .max = 1e-2});
    s.add("feasibility_tolerance", &IpoptParams::feasibility_tolerance,
          {.unit = "1",
           .description = "largest constraint violation, relative to the problem's scale, "
                          "with which a converged solve is reported optimal",
           .min = 1e-14,
           .max = 1e-2});
    s.choice("hessian", &IpoptParams::hessian, {"finite_difference", "limited_memory"},
             {.description = "Hessian of the Lagrangian with nonlinear constraints: "
                             "finite_difference (H plus central differences of the constraint "
                             "gradients) or limited_memory (Ipopt's L-BFGS); linear-only "
                             "problems always use the exact, constant H"});
    s.add("warm_start", &IpoptParams::warm_start,
          {.description = "start from the x passed in (the previous cycle's solution); "
                          "false: every solve starts from x = 0 (projected into the bounds)"});
  }
};

bool is_infinite(double v) noexcept { return std::abs(v) >= kInfinity; }

/// The TNLP view of a vfkit Problem: variables x, constraints [A x; c(x)], bounds
/// [lbA; -inf] <= . <= [ubA; 0]. Buffers are sized in configure().
class ProblemNlp final : public Ipopt::TNLP {
 public:
  using Index = Ipopt::Index;
  using Number = Ipopt::Number;

  ProblemNlp(const ProblemShape& shape, bool finite_difference_hessian)
      : n_(shape.n()),
        m_lin_(shape.m_linear),
        m_nl_(shape.m_nonlinear),
        fd_hessian_(finite_difference_hessian) {
    x_.setZero(n_);
    x_start_.setZero(n_);
    x_scaling_.setOnes(n_);
    g_scaling_.setOnes(m_lin_ + m_nl_);
    c_.setZero(m_nl_);
    dc_.setZero(m_nl_, n_);
    dc_plus_.setZero(m_nl_, n_);
    hess_.setZero(n_, n_);
    column_.setZero(n_);
    x_out_.setZero(n_);
    z_l_.setZero(n_);
    z_u_.setZero(n_);
    lambda_.setZero(m_lin_ + m_nl_);
  }

  // Per-solve inputs, set by the solver before OptimizeTNLP.
  const Problem* problem = nullptr;
  double obj_scaling = 1.0;
  double fd_step_scale = 1e-6;  ///< finite-difference step = this * variable scale
  std::chrono::steady_clock::time_point start;
  double max_time = 1.0;

  // Outputs.
  bool evaluation_failed = false;
  bool timed_out = false;
  int iterations = 0;
  Ipopt::SolverReturn status = Ipopt::UNASSIGNED;

  VectorX x_start_, x_scaling_, g_scaling_;
  VectorX x_out_, z_l_, z_u_, lambda_;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = n_;
    m = m_lin_ + m_nl_;
    nnz_jac_g = m * n;
    nnz_h_lag = n * (n + 1) / 2;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    const Problem& p = *problem;
    for (Index i = 0; i < n; ++i) {
      x_l[i] = is_infinite(p.lb[i]) ? -kInfinity : p.lb[i];
      x_u[i] = is_infinite(p.ub[i]) ? kInfinity : p.ub[i];
    }
    for (Index r = 0; r < m_lin_; ++r) {
      g_l[r] = is_infinite(p.lbA[r]) ? -kInfinity : p.lbA[r];
      g_u[r] = is_infinite(p.ubA[r]) ? kInfinity : p.ubA[r];
    }
    for (Index j = m_lin_; j < m; ++j) {
      g_l[j] = -kInfinity;
      g_u[j] = 0.0;
    }
    return true;
  }

  bool get_scaling_parameters(Number& obj_scale, bool& use_x_scaling, Index n, Number* x_scaling,
                              bool& use_g_scaling, Index m, Number* g_scaling) override {
    obj_scale = obj_scaling;
    use_x_scaling = true;
    use_g_scaling = true;
    Eigen::Map<VectorX>(x_scaling, n) = x_scaling_;
    Eigen::Map<VectorX>(g_scaling, m) = g_scaling_;
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*, Number*, Index,
                          bool init_lambda, Number*) override {
    if (init_z || init_lambda) return false;  // no multiplier warm start (see README)
    if (init_x) Eigen::Map<VectorX>(x, n) = x_start_;
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& obj_value) override {
    const Eigen::Map<const VectorX> xv(x, n);
    column_.noalias() = problem->H * xv;
    obj_value = 0.5 * xv.dot(column_) + problem->g.dot(xv);
    return std::isfinite(obj_value);
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad_f) override {
    const Eigen::Map<const VectorX> xv(x, n);
    Eigen::Map<VectorX> g(grad_f, n);
    g.noalias() = problem->H * xv;
    g += problem->g;
    return g.allFinite();
  }

  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    const Eigen::Map<const VectorX> xv(x, n);
    Eigen::Map<VectorX> out(g, m);
    if (m_lin_ > 0) out.head(m_lin_).noalias() = problem->A * xv;
    if (m_nl_ > 0) {
      if (!evaluate(xv, dc_)) return false;
      out.tail(m_nl_) = c_;
    }
    return true;
  }

  bool eval_jac_g(Index n, const Number* x, bool, Index m, Index, Index* i_row, Index* j_col,
                  Number* values) override {
    if (values == nullptr) {  // dense structure, row-major
      for (Index r = 0; r < m; ++r) {
        for (Index k = 0; k < n; ++k) {
          i_row[r * n + k] = r;
          j_col[r * n + k] = k;
        }
      }
      return true;
    }
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    Eigen::Map<RowMajor> jac(values, m, n);
    if (m_lin_ > 0) jac.topRows(m_lin_) = problem->A;
    if (m_nl_ > 0) {
      const Eigen::Map<const VectorX> xv(x, n);
      if (!evaluate(xv, dc_)) return false;
      jac.bottomRows(m_nl_) = dc_;
    }
    return true;
  }

  /// obj_factor H + sum_j lambda_j Hess c_j, the constraint Hessians by central differences
  /// of their gradients (exact up to rounding for the quadratic constraints of the
  /// primitives with a constant Jacobian). Lower triangle, row by row.
  bool eval_h(Index n, const Number* x, bool, Number obj_factor, Index m, const Number* lambda,
              bool, Index, Index* i_row, Index* j_col, Number* values) override {
    if (values == nullptr) {
      Index k = 0;
      for (Index r = 0; r < n; ++r) {
        for (Index c = 0; c <= r; ++c, ++k) {
          i_row[k] = r;
          j_col[k] = c;
        }
      }
      return true;
    }
    hess_ = obj_factor * problem->H;
    if (m_nl_ > 0 && fd_hessian_) {
      const Eigen::Map<const VectorX> xv(x, n);
      const Eigen::Map<const VectorX> multipliers(lambda + m_lin_, m - m_lin_);
      if (multipliers.cwiseAbs().maxCoeff() > 0.0) {
        for (Index k = 0; k < n; ++k) {
          const double h = fd_step_scale / x_scaling_[k];
          x_ = xv;
          x_[k] += h;
          if (!evaluate(x_, dc_plus_)) return false;
          x_[k] = xv[k] - h;
          if (!evaluate(x_, dc_)) return false;
          column_.noalias() = (dc_plus_ - dc_).transpose() * multipliers;
          hess_.col(k) += column_ / (2.0 * h);
        }
      }
    }
    Index k = 0;
    for (Index r = 0; r < n; ++r) {
      for (Index c = 0; c <= r; ++c, ++k) values[k] = 0.5 * (hess_(r, c) + hess_(c, r));
    }
    return std::isfinite(hess_.sum());
  }

  void finalize_solution(Ipopt::SolverReturn solver_status, Index n, const Number* x,
                         const Number* z_l, const Number* z_u, Index m, const Number*,
                         const Number* lambda, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    status = solver_status;
    x_out_ = Eigen::Map<const VectorX>(x, n);
    z_l_ = Eigen::Map<const VectorX>(z_l, n);
    z_u_ = Eigen::Map<const VectorX>(z_u, n);
    lambda_ = Eigen::Map<const VectorX>(lambda, m);
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number, Number, Number, Number,
                             Number, Number, Number, Number, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    iterations = iter;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed > max_time) {
      timed_out = true;
      return false;
    }
    return true;
  }

  /// c(x) into c_, its Jacobian into `jacobian`.
  bool evaluate(const Eigen::Ref<const VectorX>& x, MatrixX& jacobian) {
    if (!problem->nonlinear->evaluate(x, c_, jacobian) || !c_.allFinite() ||
        !jacobian.allFinite()) {
      evaluation_failed = true;
      return false;
    }
    return true;
  }

  const VectorX& c() const { return c_; }

 private:
  int n_, m_lin_, m_nl_;
  bool fd_hessian_;
  VectorX x_, c_, column_;
  MatrixX dc_, dc_plus_, hess_;
};

class IpoptSolver final : public Solver {
 public:
  explicit IpoptSolver(const IpoptParams& params) : params_(params) {
    if (params_.hessian != "finite_difference" && params_.hessian != "limited_memory") {
      throw InputError("hessian", "expected one of: finite_difference, limited_memory; got \"" +
                                      params_.hessian + "\"");
    }
  }

  bool supports_nonlinear() const noexcept override { return true; }
  void reset() noexcept override { warm_ = false; }

 private:
  void do_configure(const ProblemShape& shape) override {
    n_ = shape.n();
    n_dq_ = shape.n_dq;
    m_lin_ = shape.m_linear;
    m_nl_ = shape.m_nonlinear;
    const bool fd = m_nl_ > 0 && params_.hessian == "finite_difference";
    nlp_ = new ProblemNlp(shape, fd);
    // No console journal: Ipopt prints nothing (print_level 0 and sb silence the rest).
    app_ = new Ipopt::IpoptApplication(false);
    Ipopt::OptionsList& o = *app_->Options();
    bool ok = o.SetIntegerValue("print_level", 0) && o.SetStringValue("sb", "yes");
    ok = ok && o.SetIntegerValue("max_iter", params_.max_iterations);
    ok = ok && o.SetNumericValue("max_cpu_time", params_.max_time);
    ok = ok && o.SetNumericValue("tol", params_.tolerance);
    // Absolute (unscaled) tolerances Ipopt also checks: disabled in favour of the scaled
    // tol and the solver's own relative feasibility check.
    ok = ok && o.SetNumericValue("dual_inf_tol", 1e20) &&
         o.SetNumericValue("constr_viol_tol", 1e20) && o.SetNumericValue("compl_inf_tol", 1e20);
    ok = ok && o.SetIntegerValue("acceptable_iter", 0);  // no "solved to acceptable level"
    // Ipopt relaxes every bound by bound_relax_factor * max(1, |bound|), an absolute 1e-8 for
    // the bounds of dq in radians (about 1e-3): off, so the answers hold at that scale.
    ok = ok && o.SetNumericValue("bound_relax_factor", 0.0);
    ok = ok && o.SetStringValue("nlp_scaling_method", "user-scaling");
    ok = ok && o.SetNumericValue("nlp_lower_bound_inf", -kInfinity) &&
         o.SetNumericValue("nlp_upper_bound_inf", kInfinity);
    ok = ok && o.SetStringValue("mu_strategy", "adaptive");
    if (m_nl_ == 0) {
      ok = ok && o.SetStringValue("hessian_constant", "yes") &&
           o.SetStringValue("jac_c_constant", "yes") && o.SetStringValue("jac_d_constant", "yes");
    } else if (!fd) {
      ok = ok && o.SetStringValue("hessian_approximation", "limited-memory");
    }
    if (!ok || app_->Initialize("") != Ipopt::Solve_Succeeded) {
      throw InputError("", "Ipopt refused the solver's options");
    }
    scaled_.setZero(n_);
    d_.setOnes(n_);
    dc_scratch_.setZero(m_nl_, n_);
    zero_.setZero(n_);
    warm_ = false;
  }

  SolveInfo do_solve(const Problem& problem, Eigen::Ref<VectorX> x) noexcept override {
    SolveInfo info;
    try {
      info.status = solve_with_ipopt(problem, x, info);
    } catch (...) {
      // Ipopt reports its own failures by status; anything thrown here (bad_alloc inside
      // Ipopt) is reported as a numerical failure of this solve.
      info.status = SolverStatus::numerical_error;
    }
    warm_ = true;
    return info;
  }

  SolverStatus solve_with_ipopt(const Problem& problem, Eigen::Ref<VectorX> x, SolveInfo& info) {
    ProblemNlp& nlp = *nlp_;
    nlp.problem = &problem;
    nlp.evaluation_failed = false;
    nlp.timed_out = false;
    nlp.iterations = 0;
    nlp.status = Ipopt::UNASSIGNED;
    nlp.max_time = params_.max_time;
    nlp.start = std::chrono::steady_clock::now();
    if (n_ == 0) return SolverStatus::invalid_input;

    if (!params_.warm_start || !warm_) x.setZero();
    x = x.cwiseMax(problem.lb).cwiseMin(problem.ub);
    nlp.x_start_ = x;
    if (!compute_scaling(problem, x)) return SolverStatus::numerical_error;

    const Ipopt::ApplicationReturnStatus status = app_->OptimizeTNLP(nlp_);
    info.iterations = nlp.iterations;
    if (nlp.status != Ipopt::UNASSIGNED) {
      x = nlp.x_out_.cwiseMax(problem.lb).cwiseMin(problem.ub);
      if (status == Ipopt::Solve_Succeeded) polish_separable(problem, x);
      info.kkt_residual = stationarity(problem, x);
    }
    if (nlp.evaluation_failed && status != Ipopt::Solve_Succeeded) {
      return SolverStatus::numerical_error;
    }
    switch (status) {
      case Ipopt::Solve_Succeeded:
        return feasible(problem, x) ? SolverStatus::optimal : SolverStatus::numerical_error;
      case Ipopt::Infeasible_Problem_Detected:
        return SolverStatus::infeasible;
      case Ipopt::Maximum_Iterations_Exceeded:
      case Ipopt::Maximum_CpuTime_Exceeded:
        return SolverStatus::max_iterations;
      case Ipopt::User_Requested_Stop:
        return nlp.timed_out ? SolverStatus::max_iterations : SolverStatus::numerical_error;
      case Ipopt::Not_Enough_Degrees_Of_Freedom:
      case Ipopt::Invalid_Problem_Definition:
        return SolverStatus::invalid_input;
      default:
        return SolverStatus::numerical_error;
    }
  }

  /// Variables scaled by sigma d_i (d_i = H_ii^-1/2, sigma the length of the unconstrained
  /// step and of the start in those units), the objective by sigma^-2 and each constraint to
  /// unit gradient in the scaled variables: Ipopt then works on a problem of unit size
  /// whether dq is in radians of 1e-3 or of 1.
  bool compute_scaling(const Problem& problem, const Eigen::Ref<const VectorX>& x) {
    ProblemNlp& nlp = *nlp_;
    for (int i = 0; i < n_; ++i) {
      const double h = problem.H(i, i);
      d_[i] = h > 0.0 ? 1.0 / std::sqrt(h) : 1.0;
    }
    // sigma: the size of the answer as the data set it, the unconstrained step and the
    // violation of the constraints at x = 0, not the start (a far-away guess would inflate it
    // and loosen every relative tolerance); the start only when both vanish.
    sigma_ = problem.g.cwiseProduct(d_).norm();
    if (m_nl_ > 0 && !nlp.evaluate(x, dc_scratch_)) return false;
    // Constraint weights: unit gradient in the scaled variables (as in the sqp solver).
    for (int r = 0; r < m_lin_; ++r) {
      const double norm = problem.A.row(r).transpose().cwiseProduct(d_).norm();
      nlp.g_scaling_[r] = norm > 0.0 ? 1.0 / norm : 1.0;
      double viol = 0.0;
      if (!is_infinite(problem.ubA[r])) viol = std::max(viol, -problem.ubA[r]);
      if (!is_infinite(problem.lbA[r])) viol = std::max(viol, problem.lbA[r]);
      sigma_ = std::max(sigma_, viol * nlp.g_scaling_[r]);
    }
    for (int i = 0; i < n_; ++i) {
      if (!is_infinite(problem.lb[i])) sigma_ = std::max(sigma_, problem.lb[i] / d_[i]);
      if (!is_infinite(problem.ub[i])) sigma_ = std::max(sigma_, -problem.ub[i] / d_[i]);
    }
    for (int j = 0; j < m_nl_; ++j) {
      const double grad = dc_scratch_.row(j).transpose().cwiseProduct(d_).norm();
      const double scale = std::max(grad, std::sqrt(2.0 * std::abs(nlp.c()[j])));
      nlp.g_scaling_[m_lin_ + j] = scale > 0.0 && std::isfinite(scale) ? 1.0 / scale : 1.0;
    }
    if (m_nl_ > 0) {
      zero_.setZero();
      if (!nlp.evaluate(zero_, dc_scratch_)) return false;
      for (int j = 0; j < m_nl_; ++j) {
        sigma_ = std::max(sigma_, nlp.c()[j] * nlp.g_scaling_[m_lin_ + j]);
      }
    }
    if (!(sigma_ > 1e-150) || !std::isfinite(sigma_)) sigma_ = x.cwiseQuotient(d_).norm();
    if (!(sigma_ > 1e-150) || !std::isfinite(sigma_)) sigma_ = 1.0;
    nlp.obj_scaling = 1.0 / (sigma_ * sigma_);
    nlp.x_scaling_ = d_.cwiseInverse() / sigma_;
    nlp.g_scaling_ /= sigma_;
    nlp.fd_step_scale = 1e-5;
    return true;
  }

  /// An interior point method approaches a degenerate bound (active, zero multiplier) only
  /// like sqrt(mu); a slack at zero for an inactive row is exactly that. A variable k whose
  /// row and column of H are diagonal and that appears in at most one linear row (and in no
  /// nonlinear constraint) is separable: given the others, its optimum is -g_k / H_kk clamped
  /// to the interval its row and bounds allow. Setting it there can only lower the objective
  /// and keeps every constraint satisfied; it removes that sqrt(mu) error exactly.
  void polish_separable(const Problem& problem, Eigen::Ref<VectorX> x) {
    ProblemNlp& nlp = *nlp_;
    if (m_nl_ > 0 && !nlp.evaluate(x, dc_scratch_)) return;
    for (int k = 0; k < n_; ++k) {
      const double h = problem.H(k, k);
      if (!(h > 0.0)) continue;
      bool separable = true;
      for (int i = 0; i < n_ && separable; ++i) {
        separable = i == k || (problem.H(i, k) == 0.0 && problem.H(k, i) == 0.0);
      }
      for (int j = 0; j < m_nl_ && separable; ++j) separable = dc_scratch_(j, k) == 0.0;
      int row = -1;
      for (int r = 0; r < m_lin_ && separable; ++r) {
        if (problem.A(r, k) == 0.0) continue;
        separable = row < 0;
        row = r;
      }
      if (!separable) continue;
      double low = problem.lb[k], high = problem.ub[k];
      if (row >= 0) {
        const double a = problem.A(row, k);
        const double rest = problem.A.row(row).dot(x) - a * x[k];
        const double inf = std::numeric_limits<double>::infinity();
        const double s1 =
            is_infinite(problem.lbA[row]) ? -std::copysign(inf, a) : (problem.lbA[row] - rest) / a;
        const double s2 =
            is_infinite(problem.ubA[row]) ? std::copysign(inf, a) : (problem.ubA[row] - rest) / a;
        low = std::max(low, std::min(s1, s2));
        high = std::min(high, std::max(s1, s2));
      }
      if (!(low <= high)) continue;
      x[k] = std::clamp(-problem.g[k] / h, low, high);
    }
  }

  /// |grad f + A' lambda_A + dc' lambda_c - z_L + z_U|_inf at x, with Ipopt's multipliers.
  double stationarity(const Problem& problem, const Eigen::Ref<const VectorX>& x) {
    ProblemNlp& nlp = *nlp_;
    scaled_.noalias() = problem.H * x;
    scaled_ += problem.g;
    if (m_lin_ > 0) scaled_.noalias() += problem.A.transpose() * nlp.lambda_.head(m_lin_);
    if (m_nl_ > 0 && nlp.evaluate(x, dc_scratch_)) {
      scaled_.noalias() += dc_scratch_.transpose() * nlp.lambda_.tail(m_nl_);
    }
    scaled_ += nlp.z_u_ - nlp.z_l_;
    return scaled_.cwiseAbs().maxCoeff();
  }

  /// Largest violation relative to the problem's scale (sigma, row weights as in scaling).
  bool feasible(const Problem& problem, const Eigen::Ref<const VectorX>& x) {
    ProblemNlp& nlp = *nlp_;
    double worst = 0.0;
    for (int r = 0; r < m_lin_; ++r) {
      const double ax = problem.A.row(r).dot(x);
      double viol = 0.0;
      if (!is_infinite(problem.ubA[r])) viol = std::max(viol, ax - problem.ubA[r]);
      if (!is_infinite(problem.lbA[r])) viol = std::max(viol, problem.lbA[r] - ax);
      worst = std::max(worst, viol * nlp.g_scaling_[r]);
    }
    if (m_nl_ > 0) {
      if (!nlp.evaluate(x, dc_scratch_)) return false;
      for (int j = 0; j < m_nl_; ++j) {
        worst = std::max(worst, nlp.c()[j] * nlp.g_scaling_[m_lin_ + j]);
      }
    }
    return worst <= params_.feasibility_tolerance;
  }

  IpoptParams params_;
  int n_ = 0, n_dq_ = 0, m_lin_ = 0, m_nl_ = 0;
  bool warm_ = false;
  double sigma_ = 1.0;
  VectorX d_, scaled_, zero_;
  MatrixX dc_scratch_;
  Ipopt::SmartPtr<ProblemNlp> nlp_;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
};

}  // namespace
}  // namespace vfkit

VFKIT_SOLVER_PLUGIN(vfkit::IpoptSolver, vfkit::IpoptParams,
                    "Nonlinear form by Ipopt (primal-dual interior point, filter line search)")
