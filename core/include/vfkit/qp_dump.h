#pragma once
/// @file qp_dump.h
/// The QP dump format, so users can replay a cycle's problem through any solver:
/// `{"n", "m", "H" (n rows), "g", "A" (m rows), "lbA", "ubA", "lb", "ub"}`, infinite bounds
/// as null or |v| >= 1e20. Optional: `"n_dq"` and `"slacks"` ([[row, nonlinear], ...]) keep
/// the slack structure when the dump came from a controller.

#include <filesystem>
#include <string>

#include "vfkit/sdk/params.h"
#include "vfkit/sdk/problem.h"

namespace vfkit {

/// The dump of a linear problem (nonlinear constraints are not representable and rejected).
Json problem_to_json(const Problem& problem);

/// Reads a dump. Throws InputError with the JSON path of the bad value (`H[2][1]: expected a
/// number, got "x"`), for inconsistent sizes, a non-symmetric H, lb > ub or lbA > ubA, and
/// for declared slacks that break the structure of problem.h (coefficient -1 in one row only,
/// a positive diagonal entry of H and no coupling, one slack per row).
Problem problem_from_json(const Json& dump);

/// Reads a dump file; errors name the file.
Problem load_problem(const std::filesystem::path& file);

}  // namespace vfkit
