#pragma once
/// @file assembly_check.h
/// The checks across an assembly's entries that its schema cannot make (names unique, frames
/// known, limit >= preferred, a slack weight for a band) and the core's numeric ranges. The
/// parser runs them on every file; the Controller runs them again, because an Assembly built
/// or edited in C++ (vfkit bench swaps solvers and N) has been through no parser.

#include "vfkit/assembly.h"

namespace vfkit {

/// Upper bounds of the fixture weights. Above them the objective's rows (w) or the band's
/// stiffness (w_s^2) leave the range where the solvers' tolerances mean anything: a weight of
/// 1e308 made every cycle overflow. A stiffer band is a hard boundary: set limit = preferred.
inline constexpr double kMaxFixtureWeight = 1e9;
inline constexpr double kMaxSlackWeight = 1e6;
/// A band stiffer than 1e9 N/m (1 um per kN) is a hard boundary: set limit = preferred.
inline constexpr double kMaxStiffness = 1e9;

/// Throws InputError with the JSON path of the first entry that is wrong.
void check_assembly(const Assembly& assembly);

}  // namespace vfkit
