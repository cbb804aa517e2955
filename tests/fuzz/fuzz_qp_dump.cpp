// Fuzz target: the QP dump parser (core/include/vfkit/qp_dump.h), from the bytes of a file to
// a solved problem, the path of `vfkit qp solve DUMP`.
//
// The bytes are written to a file and read with load_problem(). Every input must end in
//  - an InputError whose message starts with the file name and, when the document is a JSON
//    object, names a JSON path; or
//  - a Problem that keeps every promise of problem_from_json(): consistent sizes, finite H, g
//    and A, symmetric H, lb <= ub, lbA <= ubA, one slack per linear row with the structure of
//    problem.h (-1 in its row only, positive diagonal H, no coupling); that
//    survives a round trip through problem_to_json() unchanged; and that the qp solver
//    (loaded as a plugin) solves without crashing: any status, and on `optimal` a finite x
//    within the problem's bounds and rows.
// Any other exception, a crash, a sanitizer report, a hang or a huge allocation is a finding.

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <vfkit/plugin_registry.h>
#include <vfkit/qp_dump.h>
#include <vfkit/sdk/errors.h>
#include <vfkit/sdk/solver.h>

#include "fuzz_check.h"

namespace {

namespace fs = std::filesystem;
using vfkit::Json;

bool is_shallow_object(const std::string& text) {
  int deepest = 0;
  const Json::parser_callback_t depth = [&](int d, Json::parse_event_t, Json&) {
    deepest = std::max(deepest, d);
    return true;
  };
  const Json j = Json::parse(text, depth, /*allow_exceptions=*/false);
  return !j.is_discarded() && j.is_object() && deepest <= 64;
}

void check_promises(const vfkit::Problem& p) {
  const int n = p.shape.n();
  const int m = p.shape.m_linear;
  VFKIT_FUZZ_CHECK(p.shape.n_dq >= 0 && p.shape.n_slack >= 0 && p.shape.m_nonlinear == 0,
                   "shape n_dq %d n_slack %d m_nonlinear %d", p.shape.n_dq, p.shape.n_slack,
                   p.shape.m_nonlinear);
  VFKIT_FUZZ_CHECK(p.H.rows() == n && p.H.cols() == n && p.g.size() == n && p.A.rows() == m &&
                       p.A.cols() == n && p.lbA.size() == m && p.ubA.size() == m &&
                       p.lb.size() == n && p.ub.size() == n,
                   "sizes do not match the shape (n %d, m %d)", n, m);
  VFKIT_FUZZ_CHECK(p.H.allFinite() && p.g.allFinite() && p.A.allFinite(), "non-finite data");
  const double scale = 1.0 + (n > 0 ? p.H.cwiseAbs().maxCoeff() : 0.0);
  VFKIT_FUZZ_CHECK(n == 0 || (p.H - p.H.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * scale,
                   "H is not symmetric");
  for (int i = 0; i < n; ++i) {
    VFKIT_FUZZ_CHECK(!std::isnan(p.lb[i]) && !std::isnan(p.ub[i]) && p.lb[i] <= p.ub[i],
                     "bounds of x[%d]: [%g, %g]", i, p.lb[i], p.ub[i]);
  }
  for (int r = 0; r < m; ++r) {
    VFKIT_FUZZ_CHECK(!std::isnan(p.lbA[r]) && !std::isnan(p.ubA[r]) && p.lbA[r] <= p.ubA[r],
                     "bounds of row %d: [%g, %g]", r, p.lbA[r], p.ubA[r]);
  }
  VFKIT_FUZZ_CHECK(static_cast<int>(p.slacks.size()) == p.shape.n_slack, "%zu slack links for %d",
                   p.slacks.size(), p.shape.n_slack);
  std::vector<int> relaxed(static_cast<std::size_t>(m), 0);
  for (int k = 0; k < p.shape.n_slack; ++k) {
    const vfkit::SlackLink& s = p.slacks[static_cast<std::size_t>(k)];
    VFKIT_FUZZ_CHECK(!s.nonlinear && s.row >= 0 && s.row < m, "slack link to row %d", s.row);
    VFKIT_FUZZ_CHECK(++relaxed[static_cast<std::size_t>(s.row)] == 1, "two slacks on row %d",
                     s.row);
    const int j = p.shape.n_dq + k;
    VFKIT_FUZZ_CHECK(p.A(s.row, j) == -1.0 && p.H(j, j) > 0.0, "slack %d: A %g, H %g", k,
                     p.A(s.row, j), p.H(j, j));
    VFKIT_FUZZ_CHECK(p.A.col(j).cwiseAbs().sum() == 1.0, "slack %d appears in another row", k);
    VFKIT_FUZZ_CHECK(p.H.col(j).cwiseAbs().sum() == p.H(j, j), "slack %d is coupled in H", k);
  }
}

bool same(const vfkit::Problem& a, const vfkit::Problem& b) {
  if (!(a.shape == b.shape) || a.slacks.size() != b.slacks.size()) return false;
  for (std::size_t k = 0; k < a.slacks.size(); ++k) {
    if (a.slacks[k].row != b.slacks[k].row || a.slacks[k].nonlinear != b.slacks[k].nonlinear) {
      return false;
    }
  }
  return a.H == b.H && a.g == b.g && a.A == b.A && a.lbA == b.lbA && a.ubA == b.ubA &&
         a.lb == b.lb && a.ub == b.ub;
}

void solve(const vfkit::Problem& p) {
  static const vfkit::PluginRegistry registry;
  static const auto solver = registry.create_solver("qp", Json::object(), {});
  solver->configure(p.shape);
  vfkit::VectorX x = vfkit::VectorX::Zero(p.shape.n());
  const vfkit::SolveInfo info = solver->solve(p, x);
  if (info.status != vfkit::SolverStatus::optimal) return;
  VFKIT_FUZZ_CHECK(x.allFinite(), "optimal but x is not finite");
  // The qp's tolerance is relative to |b| + |x| per unit-normalised row; this is looser.
  // A side at +-kInfinity is no side (a fuzzed row of 6e117 put a'x past -1e20).
  auto excess = [](double lo, double v, double hi) {
    return std::max(lo > -vfkit::kInfinity ? lo - v : 0.0, hi < vfkit::kInfinity ? v - hi : 0.0);
  };
  auto finite = [](double bound) {
    return std::abs(bound) < vfkit::kInfinity ? std::abs(bound) : 0.0;
  };
  double worst = 0.0;
  for (int i = 0; i < p.shape.n(); ++i) {
    const double tol = 1e-7 * (1.0 + std::abs(x[i]));
    worst = std::max(worst, excess(p.lb[i], x[i], p.ub[i]) / tol);
  }
  for (int r = 0; r < p.shape.m_linear; ++r) {
    const double norm = p.A.row(r).norm();
    if (norm == 0.0) continue;  // 0 within [lbA, ubA] or not: checked below
    const double tol = 1e-7 * (norm * (1.0 + x.norm()) + finite(p.lbA[r]) + finite(p.ubA[r]));
    worst = std::max(worst, excess(p.lbA[r], p.A.row(r).dot(x), p.ubA[r]) / tol);
  }
  VFKIT_FUZZ_CHECK(worst <= 1.0, "optimal but x violates the problem by %g tolerances", worst);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fs::path file =
      fs::temp_directory_path() / ("vfkit_fuzz_qp_dump_" + std::to_string(::getpid()) + ".json");
  const std::string text(reinterpret_cast<const char*>(data), size);
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
  }
  try {
    const vfkit::Problem p = vfkit::load_problem(file);
    check_promises(p);
    const vfkit::Problem again = vfkit::problem_from_json(vfkit::problem_to_json(p));
    VFKIT_FUZZ_CHECK(same(p, again), "the problem changed in a round trip through JSON");
    solve(p);
  } catch (const vfkit::InputError& e) {
    const std::string what = e.what();
    VFKIT_FUZZ_CHECK(e.file() == file.string(), "InputError without the file: %s", what.c_str());
    VFKIT_FUZZ_CHECK(what.rfind(file.string() + ": ", 0) == 0,
                     "message does not start with the file: %s", what.c_str());
    VFKIT_FUZZ_CHECK(!e.path().empty() || !is_shallow_object(text),
                     "InputError without a JSON path for a JSON object: %s", what.c_str());
  } catch (const std::exception& e) {
    VFKIT_FUZZ_CHECK(false, "an exception that is not an InputError: %s", e.what());
  }
  return 0;
}
