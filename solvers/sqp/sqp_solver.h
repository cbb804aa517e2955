#pragma once
/// @file sqp_solver.h
/// The `sqp` solver plugin: the nonlinear form of a cycle's problem through NLopt's SLSQP
/// (Kraft's sequential least-squares quadratic programming), called through NLopt's C API.
/// README.md holds the derivation. sqp.cpp defines the set-up of a solve (the change of
/// variables, the rows, the scaling) and NLopt's callbacks; answer_check.cpp the verification
/// of the point SLSQP returns (active set, least-squares multipliers, KKT residual, the
/// infeasibility certificate) that decides the status.

#include <nlopt.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "vfkit/sdk/plugin.h"

namespace vfkit::sqp {

struct SqpParams {
  int max_iterations = 0;
  int max_passes = 5;
  double max_time = 0.0;
  std::string time_cap_clock = "cpu";
  double tolerance = 1e-10;
  double feasibility_tolerance = 1e-9;
  double kkt_tolerance = 1e-7;
  std::string preconditioning = "cholesky";
  bool warm_start = true;

  static void describe(ParamSchema<SqpParams>& s) {
    s.add("max_iterations", &SqpParams::max_iterations,
          {.unit = "1",
           .description = "cap on SLSQP major iterations (gradient evaluations) per solve; "
                          "reaching it returns max_iterations with the best iterate; 0: "
                          "100 + 10 n for n variables",
           .min = 0,
           .max = 100000});
    s.add("max_passes", &SqpParams::max_passes,
          {.unit = "1",
           .description = "SLSQP runs per solve: a run whose result fails the KKT check is "
                          "restarted from it, preconditioned with the Lagrangian's Hessian at "
                          "the multipliers it revealed",
           .min = 1,
           .max = 20});
    s.add("max_time", &SqpParams::max_time,
          {.unit = "s",
           .description = "time cap per solve (on the clock chosen by time_cap_clock), "
                          "checked at every function evaluation; reaching it returns "
                          "max_iterations with the best iterate; 0: no time cap (the "
                          "iteration cap bounds the solve)",
           .min = 0.0});
    s.choice("time_cap_clock", &SqpParams::time_cap_clock, {"cpu", "wall"},
             {.description = "clock of max_time: cpu (the solving thread's CPU time, so a "
                             "solve preempted by the scheduler is not cut short; see README) "
                             "or wall (elapsed time, preemption included)"});
    s.add("tolerance", &SqpParams::tolerance,
          {.unit = "1",
           .description = "relative step and objective-change tolerance of SLSQP, applied "
                          "in the scaled variables (see README), so it is independent of "
                          "whether dq is 1 or 1e-3",
           .min = 1e-16,
           .max = 1e-2});
    s.add("feasibility_tolerance", &SqpParams::feasibility_tolerance,
          {.unit = "1",
           .description = "largest constraint violation accepted as feasible, relative to "
                          "the problem's scale (distance in the scaled variables)",
           .min = 1e-16,
           .max = 1e-2});
    s.add("kkt_tolerance", &SqpParams::kkt_tolerance,
          {.unit = "1",
           .description = "largest relative stationarity residual (least-squares "
                          "multipliers on the active constraints) for which a converged "
                          "SLSQP run is reported optimal; above it: numerical_error",
           .min = 1e-14,
           .max = 1.0});
    s.choice("preconditioning", &SqpParams::preconditioning, {"cholesky", "diagonal", "none"},
             {.description = "change of variables x = sigma T z: cholesky (T = L^-T with L L' "
                             "the Lagrangian's Hessian estimate, so SLSQP's initial quasi-Newton "
                             "matrix is exact), diagonal (T = diag(H)^-1/2), none (T = I)"});
    s.add("warm_start", &SqpParams::warm_start,
          {.description = "start from the x passed in (the previous cycle's solution); "
                          "false: every solve starts from dq = 0 with optimal slacks"});
  }
};

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

inline bool is_infinite(double v) noexcept { return std::abs(v) >= kInfinity; }

// A slack may move its row at most this many times more than dq does (per unit of z) before
// its column of T is scaled down (scale_slacks). Up to 100 the row's dq-part stays within
// two orders of the tolerances: the KKT check's 1e-7 is still reached with SLSQP's 1e-9
// feasibility; a stiff slack (nlp_bench: H_ss = 2e4, ratio about 7) keeps the exact
// curvature of the Cholesky variables.
inline constexpr double kSlackDominance = 100.0;

struct NloptDeleter {
  void operator()(nlopt_opt opt) const noexcept { nlopt_destroy(opt); }
};

class SqpSolver final : public Solver {
 public:
  explicit SqpSolver(const SqpParams& params);

  bool supports_nonlinear() const noexcept override { return true; }
  void reset() noexcept override { warm_ = false; }

 private:
  enum class Preconditioning { cholesky, diagonal, none };
  void do_configure(const ProblemShape& shape) override;
  SolveInfo do_solve(const Problem& problem, Eigen::Ref<VectorX> x) noexcept override;
  bool start_point(const Problem& problem, Eigen::Ref<VectorX> x, bool cold) noexcept;
  SolverStatus run_passes(const Problem& problem, Eigen::Ref<VectorX> x,
                          double& kkt_residual) noexcept;
  SolverStatus run_pass(const Problem& problem, Eigen::Ref<VectorX> x,
                        double& kkt_residual) noexcept;

  // Set-up of one solve

  static SolverStatus trivial_status(const Problem& problem) noexcept;
  static void clamp_to_bounds(const Problem& problem, Eigen::Ref<VectorX> x) noexcept;
  void set_optimal_slacks(const Problem& problem, Eigen::Ref<VectorX> x) noexcept;
  bool build_transform(const Problem& problem, const Eigen::Ref<const VectorX>& x) noexcept;
  bool scale_slacks(const Problem& problem, const Eigen::Ref<const VectorX>& x) noexcept;
  bool factor_into_t() noexcept;
  bool add_constraint_curvature(const Problem& problem,
                                const Eigen::Ref<const VectorX>& x) noexcept;
  void apply_t_inverse(const Eigen::Ref<const VectorX>& v, VectorX& out) const noexcept;
  void apply_t_inverse_transpose(const Eigen::Ref<const VectorX>& v, VectorX& out) const noexcept;
  bool add_row(double lo, double hi) noexcept;
  bool build_rows(const Problem& problem) noexcept;
  bool scale_nonlinear(const Problem& problem, const Eigen::Ref<const VectorX>& x) noexcept;
  double step_length(const Problem& problem) const noexcept;
  double initial_violation() const noexcept;
  void finish_scaling() noexcept;
  void update_constraint_layout() noexcept;
  static double thread_cpu_seconds() noexcept;
  bool out_of_time() const noexcept;

  // Callbacks (in z)

  static double objective_callback(unsigned n, const double* z, double* grad, void* data);
  static void inequality_callback(unsigned m, double* result, unsigned n, const double* z,
                                  double* grad, void* data);
  static void equality_callback(unsigned m, double* result, unsigned n, const double* z,
                                double* grad, void* data);
  double objective(unsigned n, const double* z_ptr, double* grad) noexcept;
  void inequality(unsigned m, double* result, unsigned n, const double* z_ptr,
                  double* grad) noexcept;
  void equality(unsigned m, double* result, unsigned n, const double* z_ptr, double* grad) noexcept;

  // Verification of the returned point

  bool collect(const Problem& problem, const Eigen::Ref<const VectorX>& x, int& cols,
               double& violation) noexcept;
  double restore_feasibility(const Problem& problem, Eigen::Ref<VectorX> x, int& cols,
                             double violation) noexcept;
  SolverStatus classify(const Problem& problem, Eigen::Ref<VectorX> x, nlopt_result result,
                        double& kkt_residual) noexcept;
  double stationarity_residual(int cols) noexcept;
  double nnls_multipliers(int cols, double max_slack) noexcept;
  void subset_least_squares(int cols, int rows) noexcept;
  int orthogonalise(int cols, int rows) noexcept;
  void least_squares(int cols, int rows) noexcept;
  bool infeasibility_certified(int cols) noexcept;
  SqpParams params_;
  const char* reason_ = nullptr;  // why the last pass did not end optimal (static text)
  int max_iterations_ = 100;      // params_.max_iterations, or its size-dependent default
  Preconditioning mode_ = Preconditioning::cholesky;
  Preconditioning mode_used_ = Preconditioning::cholesky;
  std::unique_ptr<nlopt_opt_s, NloptDeleter> opt_;
  int n_ = 0, n_dq_ = 0, m_lin_ = 0, m_nl_ = 0;
  const Problem* problem_ = nullptr;
  bool warm_ = false;
  MatrixX T_;
  VectorX col_scale_;       // D of T = T0 D: 1, or < 1 for a slack that dominated its row
  mutable VectorX scaled_;  // scratch of apply_t_inverse_transpose
  MatrixX Hz_;
  bool hz_identity_ = false;
  Eigen::LLT<MatrixX> llt_;
  std::vector<char> decoupled_;
  double sigma_ = 1.0;
  double feasibility_scale_ = 1.0;  // sigma / the problem's size without shrunk slacks (>= 1)
  VectorX gz_, y_, z_, last_z_, lbz_, ubz_, x_eval_, row_;

  MatrixX Gi_;  // inequality rows over z (unit length): Gi z <= hi
  VectorX hi_;
  int m_ineq_lin_ = 0;
  MatrixX Ge_;  // equality rows over z: Ge z = he
  VectorX he_;
  int m_eq_ = 0;
  VectorX c_;
  MatrixX dc_, dcz_;
  VectorX w_nl_;
  int added_ineq_ = -1, added_eq_ = -1;
  std::vector<double> tol_ineq_, tol_eq_;
  MatrixX V_, Q_, R_;
  VectorX lambda_, rhs_, target_, grad_z_, residual_;
  std::vector<char> is_equality_;
  std::vector<int> pivots_;
  std::vector<char> in_set_;  // passive set of nnls_multipliers()
  VectorX trial_, dual_;      // its least-squares solution and dual vector, per column

  MatrixX W_, dc_plus_;
  VectorX lambda_nl_;  // multipliers of the nonlinear constraints (x units), last solve
  std::vector<int> nl_column_;
  bool numerical_failure_ = false;
  bool capped_ = false;
  int pass_gradients_ = 0;
  int iterations_done_ = 0;
  std::chrono::steady_clock::time_point start_;
  double cpu_start_ = 0.0;
  bool cpu_clock_ = true;
};

}  // namespace vfkit::sqp
