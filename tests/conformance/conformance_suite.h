#pragma once
/// @file conformance_suite.h
/// The solver conformance suite: every solver plugin runs the same problem set (qp_problems.h)
/// through the real plugin loader. A solver's test instantiates it in one line:
///
/// @code
/// #include "conformance_suite.h"
/// VFKIT_QP_CONFORMANCE(QpConformance, "qp", vfkit::Json::object(), {});
/// @endcode
///
/// which registers one test per case, `Set/QpConformance.Solves/<case name>`. Each test loads
/// the plugin, configures it for the case's shape, solves cold from x = 0, then again from a
/// far-away guess with whatever warm-start state the solver kept, and checks both answers:
/// status (infeasible problems must say so), feasibility relative to each row's scale, the
/// objective and x against the independent reference, and a KKT certificate whose multipliers
/// are computed by the suite (NNLS), not taken from the solver.
///
/// Link `vfkit_conformance` (include tests/conformance/conformance.cmake).

#include <cstddef>
#include <string>

#include <gtest/gtest.h>

#include "qp_problems.h"
#include "vfkit/sdk/params.h"

namespace vfkit::conformance {

/// Acceptance thresholds; objective and feasibility default to issue 5's targets.
struct Tolerances {
  double objective = 1e-9;    ///< |f - f_ref| / (|f_ref| + |0.5 x'Hx| + |g'x|), and the KKT gap
  double feasibility = 1e-9;  ///< relative_violation
  double x = 1e-6;            ///< ||x - x_ref||_inf / ||x_ref||_inf (x* is unique: H > 0)
  /// KKT certificate's relative stationarity residual. The objective target is certified by
  /// the duality gap (checked against `objective`); stationarity is a consistency check of
  /// the active set, and an interior-point answer 1e-9 inside its active rows shows a few
  /// 1e-9 here while its gap is below 1e-10.
  double stationarity = 1e-8;
};

/// The conformance set, built once per process.
const std::vector<QpCase>& cases();
std::size_t case_count();
std::string case_name(std::size_t index);

/// Runs case `index` through solver plugin `plugin` created with `params`, with GoogleTest
/// assertions.
void run_case(const std::string& plugin, const Json& params, std::size_t index,
              const Tolerances& tolerances);

}  // namespace vfkit::conformance

/// Registers the conformance suite for one solver plugin (see the file comment).
#define VFKIT_QP_CONFORMANCE(SUITE, PLUGIN, PARAMS, ...)                                         \
  class SUITE : public ::testing::TestWithParam<std::size_t> {};                                 \
  TEST_P(SUITE, Solves) {                                                                        \
    ::vfkit::conformance::run_case(PLUGIN, PARAMS, GetParam(),                                   \
                                   ::vfkit::conformance::Tolerances __VA_ARGS__);                \
  }                                                                                              \
  INSTANTIATE_TEST_SUITE_P(Set, SUITE,                                                           \
                           ::testing::Range<std::size_t>(0, ::vfkit::conformance::case_count()), \
                           [](const ::testing::TestParamInfo<std::size_t>& info) {               \
                             return ::vfkit::conformance::case_name(info.param);                 \
                           })
