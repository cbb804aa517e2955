#pragma once
/// @file plugin.h
/// The plugin boundary. A plugin is a shared library exporting two symbols through Boost.DLL:
/// `vfkit_plugin_abi` (a uint32, read first, so a library of another ABI is refused before
/// any of its types is touched) and `vfkit_plugin_descriptor()` returning the descriptor.
/// Authors never write either by hand; they write one macro at the bottom of their source:
///
/// @code
/// VFKIT_PRIMITIVE_PLUGIN(StayOnPoint, StayOnPointParams, "Keep the frame origin near a point")
/// @endcode
///
/// The plugin's id and version come from the build (vfkit_add_plugin defines VFKIT_PLUGIN_NAME
/// and VFKIT_PLUGIN_VERSION), so the id is written once: the folder name.

#include <cstdint>
#include <memory>
#include <type_traits>
#include <vector>

#include <boost/config.hpp>

#include "vfkit/sdk/detail/plugin_factory.h"
#include "vfkit/sdk/params.h"
#include "vfkit/sdk/primitive.h"
#include "vfkit/sdk/robot.h"
#include "vfkit/sdk/solver.h"

namespace vfkit {

/// Version of the binary interface between the core and plugins: the public headers. It
/// changes whenever a public header changes in a way that affects layout or vtables.
inline constexpr std::uint32_t kAbiVersion = 5;

enum class PluginKind : std::uint32_t { robot, primitive, solver };
/// "robot", "primitive" or "solver".
const char* to_string(PluginKind kind) noexcept;

/// What a plugin library exports. Exactly one of the three factories is set, the one of `kind`.
/// Factories read `params` with the plugin's ParamSchema and throw InputError on bad values.
struct PluginDescriptor {
  PluginKind kind;
  const char* name;     ///< the plugin id: snake_case, unique among plugins
  const char* version;  ///< the plugin's own version (semver)
  const char* summary;  ///< one line for `vfkit plugins`
  std::vector<ParamInfo> (*parameters)();
  Robot* (*create_robot)(const Json& params, const ParamContext& context);
  Primitive* (*create_primitive)(const Json& params, const ParamContext& context);
  Solver* (*create_solver)(const Json& params, const ParamContext& context);
};

}  // namespace vfkit

#ifndef VFKIT_PLUGIN_NAME
#define VFKIT_PLUGIN_NAME "unnamed"
#endif
#ifndef VFKIT_PLUGIN_VERSION
#define VFKIT_PLUGIN_VERSION "0.0.0"
#endif

#define VFKIT_DETAIL_PLUGIN(KIND, BASE, CLASS, PARAMS, SUMMARY)                              \
  extern "C" BOOST_SYMBOL_EXPORT const std::uint32_t vfkit_plugin_abi;                       \
  const std::uint32_t vfkit_plugin_abi = ::vfkit::kAbiVersion;                               \
  extern "C" BOOST_SYMBOL_EXPORT const ::vfkit::PluginDescriptor* vfkit_plugin_descriptor(); \
  const ::vfkit::PluginDescriptor* vfkit_plugin_descriptor() {                               \
    static const ::vfkit::PluginDescriptor descriptor = [] {                                 \
      ::vfkit::PluginDescriptor d{};                                                         \
      d.kind = ::vfkit::PluginKind::KIND;                                                    \
      d.name = VFKIT_PLUGIN_NAME;                                                            \
      d.version = VFKIT_PLUGIN_VERSION;                                                      \
      d.summary = SUMMARY;                                                                   \
      d.parameters = &::vfkit::plugin_detail::parameters<PARAMS>;                            \
      d.create_##KIND = &::vfkit::plugin_detail::create<::vfkit::BASE, CLASS, PARAMS>;       \
      return d;                                                                              \
    }();                                                                                     \
    return &descriptor;                                                                      \
  }

/// Exports CLASS (derived from vfkit::Robot, constructible from const PARAMS&) as a robot plugin.
#define VFKIT_ROBOT_PLUGIN(CLASS, PARAMS, SUMMARY) \
  VFKIT_DETAIL_PLUGIN(robot, Robot, CLASS, PARAMS, SUMMARY)
/// Exports CLASS (derived from vfkit::Primitive) as a primitive plugin.
#define VFKIT_PRIMITIVE_PLUGIN(CLASS, PARAMS, SUMMARY) \
  VFKIT_DETAIL_PLUGIN(primitive, Primitive, CLASS, PARAMS, SUMMARY)
/// Exports CLASS (derived from vfkit::Solver) as a solver plugin.
#define VFKIT_SOLVER_PLUGIN(CLASS, PARAMS, SUMMARY) \
  VFKIT_DETAIL_PLUGIN(solver, Solver, CLASS, PARAMS, SUMMARY)
