#pragma once
/// @file maros_meszaros.h
/// The dense subset of the Maros-Meszaros convex QP set in tests/data/maros_meszaros/ (20
/// problems, 10 with a semidefinite H; see the README there for the source and how each
/// reference was certified), read through the dump reader, and the measures every solver's
/// answer is judged by: the objective against the certified one, feasibility relative to each
/// row's scale, and a KKT certificate computed here (qp_problems.h), not by the solver.

#include <string>
#include <vector>

#include "qp_problems.h"
#include "vfkit/sdk/problem.h"

namespace vfkit::conformance {

struct MarosMeszarosCase {
  std::string name;           ///< the problem's name in the set (HS21, QAFIRO, ...)
  Problem problem;            ///< NAME.json, as `vfkit qp solve` reads it
  VectorX x_ref;              ///< NAME.expect.json: a certified solution (unique only if H > 0)
  double objective_ref = 0;   ///< its 0.5 x'Hx + g'x (without the set's constant term)
  bool semidefinite = false;  ///< H singular to rounding (the expect file's note says "H PSD")
};

/// The 20 problems, read once per process (throws if a file is missing or malformed).
const std::vector<MarosMeszarosCase>& maros_meszaros_cases();

/// How far an answer x is from the certified reference.
struct MarosMeszarosError {
  /// |f(x) - f_ref| / max(1, |f_ref| + 0.5 |x_ref'H x_ref| + |g'x_ref|): relative to the size
  /// of the objective's terms, absolute below 1.
  double objective = 0.0;
  double feasibility = 0.0;  ///< relative_violation(problem, x)
  KktReport kkt;             ///< kkt_certificate(problem, x)
};
MarosMeszarosError maros_meszaros_error(const MarosMeszarosCase& c, const VectorX& x);

}  // namespace vfkit::conformance
